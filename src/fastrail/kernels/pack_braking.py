"""Pack a section for a braking method: the paper's constant deceleration, or curves from the real brake.

The brake gives at the wheel F_b(v) = q min(a_cap k1 m, F_cap, P_cap / v) (:func:`brake_law`): a_cap
is the vehicle's full braking deceleration (the paper's b at q = 1, a force that scales with the
vehicle); F_cap and P_cap are finite only for an all-electric brake (``ElectricVehicle(friction_brake=
False)`` and the battery-electric vehicle built on it): the electric brake's caps.
:func:`packed_section` adds the curve tables of ``kernels.braking`` to the paper's arrays and builds
them for ``q``; a brake that cannot hold a descent at any speed is a FastrailError naming the place,
and where it holds one only below the limit (a power-capped electric brake), :func:`held_section`
lowers the limit there to the speed it holds.
"""

import dataclasses
import math
import threading

import numpy as np
from scipy.optimize import brentq

from ..errors import FastrailError
from ..memo import by_identity
from .braking import (
    BUILD_OK,
    CURVE_STEP_M,
    ERR_GRADE,
    ERR_STATUS,
    ERR_TARGET,
    ERR_V,
    ERR_X,
    KEY_Q,
    LAW_DECEL_CAP,
    LAW_F_CAP,
    LAW_P_CAP,
    LAW_STEP,
    LAW_V_TOP,
    N_LAW,
    build_curves,
)
from .coasting import N_COAST_KEY, build_coast_curves, descent_feet
from .pack import pack_section, pack_vehicle
from .section_records import METHOD_CURVE, METHOD_ECO, CurveSection

BRAKING_METHODS = ("paper", "curve")
HOLD_MARGIN = 1e-3  # a lowered limit lies this share below the speed the full brake just holds
# what a packed section carries: a braking method's tables, or "eco" -- the curve method's plus the
# coasting curves of the eco regime family (kernels.coasting)
SECTION_KINDS = (*BRAKING_METHODS, "eco", "eco-drops")  # "eco-drops": no coasting ahead of descents
ECO_KINDS = ("eco", "eco-drops")
# the eco family's p_va searches reach this on a section with a limit drop or a steep descent: above 1
# the hold speed stays the top speed and the time price grows (the drops' coast-to-brake speed, the
# descents' coasting points: kernels.coasting), up to braking nearly from the hold speed (W / V = 0.97
# for the test vehicles at 2)
ECO_P_CEIL = 2.0
_PACKED = threading.local()  # packed_section's records with curves, per thread
_PACKED_MAX = 256  # records kept per thread (~45 kB each on the built-in line), all dropped when full


def check_braking(braking):
    """The braking method, or a FastrailError naming the allowed ones."""
    if braking not in BRAKING_METHODS:
        raise FastrailError(f"braking must be one of {', '.join(repr(m) for m in BRAKING_METHODS)}, got {braking!r}")
    return braking


def brake_law(vehicle):
    """(a_cap [m/s^2], F_cap [N], P_cap [W]) of the vehicle's brake at the wheel (module docstring)."""
    from ..vehicles.electric import ElectricVehicle

    ev = vehicle.as_electric() if hasattr(vehicle, "as_electric") else vehicle
    if isinstance(ev, ElectricVehicle):
        # the unlowered full deceleration: the planner's b of an all-electric brake is its weakest point
        if not ev.friction_brake:
            f_reg = math.inf if ev.regen_force_max_n is None else ev.regen_force_max_n
            p_reg = math.inf if ev.regen_power_max_w is None else ev.regen_power_max_w
            return ev.brake_decel_m_s2, f_reg, p_reg
        return ev.brake_decel_m_s2, math.inf, math.inf
    return pack_vehicle(vehicle).body.brake_decel_m_s2, math.inf, math.inf


def packed_section(section, vehicle, braking="paper", q=1.0):
    """The packed section record (``kernels.section_records``) of ``section`` for ``braking``: :func:`fastrail.kernels.pack.pack_section` for
    ``"paper"``; for ``"curve"`` that plus the curve tables, built for ``vehicle`` at ``q``; for
    ``"eco"`` (a SECTION_KINDS value: the eco regime family) that plus the coasting curves (``"eco-drops"``:
    of the limit drops only, no descent's).

    The records with curves are kept per thread for the same ``section`` and ``vehicle`` objects, ``braking``
    and ``q``: building their curves was ~10 % of a warm eco journey (137 records a Hybrid 1 journey). A
    run rebuilds a record's curves in place where its key differs (``kernels.braking.ensure_curves``,
    ``kernels.coasting.ensure_coast``; the same curves, bit for bit, whatever it held before), so one
    record must not run on two threads at once: hence per thread."""
    if braking not in SECTION_KINDS:
        check_braking(braking)
    if braking == "paper":
        return _packed_section(section, vehicle, braking, q)
    table = getattr(_PACKED, "table", None)
    if table is None:
        table = _PACKED.table = {}
    key = (id(section), id(vehicle), braking, q)
    hit = table.get(key)
    if hit is not None and hit[0] is section and hit[1] is vehicle:
        return hit[2]
    sec = _packed_section(section, vehicle, braking, q)
    if len(table) >= _PACKED_MAX:
        table.clear()
    table[key] = (section, vehicle, sec)  # the objects held: their ids are not reused while it stands
    return sec


def _packed_section(section, vehicle, braking, q):
    section = held_section(section, vehicle) if q == 1.0 else held_section.__wrapped__(section, vehicle, q)
    base = pack_section(section)
    if braking == "paper":
        return base
    a_cap, f_cap, p_cap = brake_law(vehicle)
    body = pack_vehicle(vehicle).body
    foot = np.zeros(base[4].shape[0])
    if braking == "eco":
        # the eco family also coasts ahead of every steep descent (kernels.coasting): its foot is a
        # coasting target among the braking targets, before the stop, with no braking curve of its own
        feet = feet_of(base, section, body)
        if feet:
            xs = np.concatenate([base[4][:-1], [x for x, _ in feet]])
            vs = np.concatenate([base[5][:-1], [v for _, v in feet]])
            flags = np.concatenate([np.zeros(base[4].shape[0] - 1), np.ones(len(feet))])
            order = np.argsort(xs, kind="stable")
            base = base._replace(target_x_m=np.append(xs[order], base[4][-1]),
                                 target_v_m_s=np.append(vs[order], base[5][-1]))
            foot = np.append(flags[order], 0.0)
    tgt_x = base[4]
    h = CURVE_STEP_M
    full = np.floor(np.maximum(tgt_x, 0.0) / h).astype(np.int64) + 3
    caps = np.where(foot == 1.0, 1, full)  # a foot's braking curve is its one node: never met
    offsets = np.concatenate([[0], np.cumsum(caps)]).astype(np.float64)
    law = np.full(N_LAW, np.nan)
    law[LAW_DECEL_CAP], law[LAW_F_CAP], law[LAW_P_CAP], law[LAW_STEP] = a_cap, f_cap, p_cap, h
    law[LAW_V_TOP] = max(float(np.max(base[1])), float(base[6][0]))
    n_tgt = tgt_x.shape[0]
    # the curve method's coasting entries: no curves (every node count 0), no feet
    sec = CurveSection(*base, np.zeros(int(offsets[-1])), offsets, np.zeros(n_tgt), law, np.zeros(1), np.zeros(n_tgt),
                       np.full(N_COAST_KEY, np.nan), np.zeros(n_tgt + 1), foot, tgt_x.copy(), base[5].copy(),
                       np.array([float(METHOD_CURVE)]))
    status = build_curves(sec, float(q), body.rot_factor * body.mass_kg, body.mass_kg * body.gravity_m_s2,
                          body.res_const_n, body.res_linear_n_s_m, body.res_quad_n_s2_m2)
    if status != BUILD_OK:
        raise_brake_weak(section, law, tgt_x, base[5])
    assert law[KEY_Q] == q
    if braking in ECO_KINDS:
        key = np.full(N_COAST_KEY, np.nan)
        coast_offsets = np.concatenate([[0], np.cumsum(full)]).astype(np.float64)
        sec = sec._replace(coast_w=np.zeros(int(coast_offsets[-1])), coast_key=key, coast_offset=coast_offsets,
                           method=np.array([float(METHOD_ECO)]))
        # built for a time price of zero (every drop coasted into); a run rebuilds them for its own p_va
        build_coast_curves(sec, body.rot_factor * body.mass_kg, body.mass_kg * body.gravity_m_s2, body.res_const_n,
                           body.res_linear_n_s_m, body.res_quad_n_s2_m2, 0.0, 0.0)
    return sec


@by_identity()
def held_section(section, vehicle, q=1.0):
    """``section`` with its limit lowered wherever the vehicle's full brake (:func:`brake_law`, at
    ``q``) cannot hold the train at the limit on a descent but holds it at a lower speed: there the
    limit is that speed (less ``HOLD_MARGIN``), a limit drop with its braking target. Faster, the
    train would speed up whatever it brakes; at the limit it would brake with more than its brake
    gives. ``section`` itself where nothing is lowered (a friction brake holds every gradient of
    the fuzzed lines); a descent the brake cannot hold at any speed is left to the curve build, which
    names it."""
    if not np.any(section.grade < 0.0):
        return section
    a_cap, f_cap, p_cap = brake_law(vehicle)
    body = pack_vehicle(vehicle).body
    f_full = min(a_cap * body.rot_factor * body.mass_kg, f_cap)

    def net_n(v, grade):
        # brake, resistance and gradient force against the motion, as kernels.braking.decel_m_s2
        cos_g = 1.0 / math.sqrt(1.0 + grade * grade)
        f_b = f_full if v * f_full <= p_cap else p_cap / v
        return (q * f_b + body.res_const_n * cos_g + body.res_linear_n_s_m * v + body.res_quad_n_s2_m2 * v * v
                + body.mass_kg * body.gravity_m_s2 * grade * cos_g)

    xs = np.union1d(section.limit_x_m, section.grade_x_m)
    lim = section.limit_v_m_s[np.searchsorted(section.limit_x_m, xs, side="right") - 1]
    grade = section.grade[np.searchsorted(section.grade_x_m, xs, side="right") - 1]
    held = lim.copy()
    for k, (v, g) in enumerate(zip(lim, grade)):
        if g < 0.0 and net_n(v, g) <= 0.0 < net_n(0.0, g):
            held[k] = brentq(net_n, 0.0, v, args=(g,), xtol=1e-12) * (1.0 - HOLD_MARGIN)
    if np.array_equal(held, lim):
        return section
    keep = np.concatenate([[True], held[1:] != held[:-1]])
    lx, lv = xs[keep], held[keep]
    drop = np.flatnonzero(lv[1:] < lv[:-1]) + 1
    return dataclasses.replace(section, limit_x_m=lx, limit_v_m_s=lv,
                               target_x_m=np.append(lx[drop], section.length_m),
                               target_v_m_s=np.append(lv[drop], section.v_end_m_s))


def p_ceil_for(psec):
    """The highest p_va the searches of the packed section ``psec`` try: ECO_P_CEIL for the eco family on
    a section with a limit drop or a steep descent (a target before the stop), else 1."""
    if type(psec) is CurveSection and int(psec.method[0]) == METHOD_ECO and psec.coast_foot.shape[0] > 1:
        return ECO_P_CEIL
    return 1.0


def has_descent_feet(section, vehicle):
    """Whether the eco family coasts ahead of a steep descent on ``section`` (its packed section for
    ``"eco"`` differs from the one for ``"eco-drops"``)."""
    section = held_section(section, vehicle)
    return bool(feet_of(pack_section(section), section, pack_vehicle(vehicle).body))


def feet_of(packed, section, body):
    """:func:`kernels.coasting.descent_feet` of the packed section ``packed`` of ``section`` for the body
    record ``body`` (mass, resistance, top speed)."""
    return descent_feet(packed, section.length_m, body.mass_kg * body.gravity_m_s2, body.res_const_n,
                        body.res_linear_n_s_m, body.res_quad_n_s2_m2, body.speed_max_m_s)


def eco_is_curve(section, vehicle):
    """Whether the eco family's run on ``section`` is the paper's family's on the braking curves, for every
    p_va and s_cr: no target but the stop (so no coasting curve), a start from rest, and no gradient piece
    whose downhill force exceeds the running resistance at rest (so coasting never speeds the train up,
    and the eco family never rolls freely). ``solve.journey.eco_fallback`` then searches it once."""
    body = pack_vehicle(vehicle).body
    sec = pack_section(held_section(section, vehicle))
    if sec.target_x_m.shape[0] > 1 or sec.v_start_m_s > 0.0:
        return False
    # the resistance at rest is rc cos(g) and the downhill force -m g g cos(g): cos(g) > 0 cancels
    return bool(np.all(body.res_const_n + body.mass_kg * body.gravity_m_s2 * sec.grade >= 0.0))


def raise_brake_weak(section, law, tgt_x, tgt_v):
    """The FastrailError of a curve build that failed: the brake cannot hold the line there (the target
    ``law[ERR_TARGET]`` of the packed targets ``tgt_x``, ``tgt_v``)."""
    j = int(law[ERR_TARGET])
    what = "the stop" if j == len(tgt_x) - 1 else f"the {tgt_v[j] * 3.6:.0f} km/h limit at {tgt_x[j]:.0f} m"
    raise FastrailError(
        f"subsection {section.origin} - {section.destination}: braking for {what}, the brake cannot hold the "
        f"train at {law[ERR_V] * 3.6:.1f} km/h on the {law[ERR_GRADE] * 100:+.2f} % gradient at "
        f"{law[ERR_X]:.0f} m from {section.origin} (brake force and resistance below the downhill force; "
        f"status {int(law[ERR_STATUS])}): lower the limit there or give the vehicle a stronger brake")
