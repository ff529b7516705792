"""Compiled powertrain pieces shared by the step kernels: scalar physics and one table lookup.

Diesel: traction limit, shifting, engine power and fuel. Hybrid: M/G losses, converter, battery.

Performance rules of this module:
* a helper that takes an array has no branch. Numba counts references to array arguments of an
  inlined helper, and its reference-count pruning only removes the pairs inside a single basic
  block; a branchy helper with array arguments leaves two atomic library calls per array per step on
  the hot path (measured: 16 ns -> 34 ns for one lookup). Branchy physics therefore takes scalars;
* ``jit_inline`` (copied into the caller's IR) only for the larger branchy helpers of every step
  (shift, pump_point, the hybrid's split); the rest are ``jit`` and LLVM inlines them
  (``kernels._jit`` gives the measurements).
"""

import math

from ._jit import jit, jit_inline


@jit
def table(x, inv_dx, tab):
    """Linear interpolation in ``tab`` sampled on the uniform grid 0, dx, 2 dx, ... (clamped).

    Branch-free: uniform grids make a lookup O(1), unlike a binary search whose data-dependent
    branches cost more than the rest of a step.
    """
    n = tab.shape[0] - 1
    u = min(max(x * inv_dx, 0.0), float(n))
    i = min(int(u), n - 1)
    return tab[i] + (u - i) * (tab[i + 1] - tab[i])


@jit
def table2(x, y, inv_dx, inv_dy, ny, tab):
    """Bilinear interpolation in ``tab``, a row-major table of rows of ``ny`` values over y sampled on
    the uniform grids 0, dx, 2 dx, ... (rows) and 0, dy, 2 dy, ... (columns), clamped at the edges.

    Branch-free, like :func:`table`. A table whose four corners of a cell are equal returns that
    value exactly (a constant map is the constant, bit for bit).
    """
    nx = tab.shape[0] // ny - 1
    u = min(max(x * inv_dx, 0.0), float(nx))
    i = min(int(u), nx - 1)
    w = min(max(y * inv_dy, 0.0), float(ny - 1))
    j = min(int(w), ny - 2)
    k = i * ny + j
    lo = tab[k] + (w - j) * (tab[k + 1] - tab[k])
    hi = tab[k + ny] + (w - j) * (tab[k + ny + 1] - tab[k + ny])
    return lo + (u - i) * (hi - lo)


@jit
def clamp_input_torque(t, w_e, w_max, t_in_max):
    """Available gearbox input torque: 0 above the engine's maximum speed, else in [0, t_in_max]."""
    if w_e > w_max:
        return 0.0
    return min(max(t, 0.0), t_in_max)


@jit_inline
def shift(gear, n_gears, w_t, load, tr):
    """One shift at most from the previous step's gear, decided on input speed and previous load
    (``tr`` the :class:`~fastrail.kernels.params.Transmission`)."""
    up = tr.upshift_part_rad_s + load * (tr.upshift_full_rad_s - tr.upshift_part_rad_s)
    dn = tr.downshift_part_rad_s + load * (tr.downshift_full_rad_s - tr.downshift_part_rad_s)
    if gear < n_gears - 1 and w_t >= up:
        return gear + 1
    if gear > 0 and w_t < dn:
        return gear - 1
    return gear


@jit
def simple_force_max(f_cap, p_cap, v):
    """Traction force cap of the simple vehicle: min(force cap, power cap / v) [N]."""
    if v > 0.0 and p_cap < f_cap * v:
        return p_cap / v
    return f_cap


@jit
def traction_force_max(drv, effort, v):
    """Traction force limit of a record with an effort curve [N]: min(force cap, power cap / v, F(v)).

    ``drv`` the :class:`~fastrail.kernels.params.Drive` record, ``effort`` the record's
    ``effort_force_n`` table (a tractive-effort vehicle's caps are its curve's maximum and inf). Records
    without a curve take :func:`simple_force_max` alone (``kernels.families.has_effort_curve``)."""
    return min(simple_force_max(drv.force_max_n, drv.power_max_w, v), table(v, drv.effort_inv_step_s_m, effort))


@jit
def engine_power(t_p, w_e, eng):
    """Engine shaft power [W] feeding gearbox input power t_p * w_e and the auxiliaries of eq. (1):
    P_ICE = P_in + P_aux,c + p_m P_ICE (``eng`` the :class:`~fastrail.kernels.params.Engine`)."""
    return (t_p * w_e + eng.aux_power_w) / (1.0 - eng.aux_cooling_share)


@jit
def fuel_rate(eng, w_e, p_e):
    """Fuel mass flow [kg/s] of one engine ``eng`` at speed ``w_e`` delivering shaft power ``p_e``.

    Willans form: indicated power = shaft power + friction power (fmep rising with speed).
    """
    return eng.fuel_k_kg_j * (p_e + (eng.friction_nm + eng.friction_nm_s_rad * w_e) * w_e)


# --- parallel hybrid: motor/generator, current converter, battery (all scalar)


@jit
def mg_torque_limit(w, t_max, p_max, w_max):
    """M/G torque limit at shaft speed ``w`` [N m]: constant to the base speed, then power."""
    if w > w_max:
        return 0.0
    if w * t_max <= p_max:
        return t_max
    return p_max / w


@jit
def mg_electric(p_mg, w, kcu, kfe, p0):
    """Electrical power at the M/G terminals [W] for mechanical power ``p_mg`` (> 0 motoring).

    P_el = P_mech + copper * T^2 + iron * w + constant: the same formula both ways.
    """
    t = p_mg / w
    return p_mg + kcu * t * t + kfe * w + p0


@jit
def mg_mech_for_electric(p_el, w, kcu, kfe, p0):
    """Inverse of :func:`mg_electric` at speed ``w``: the mechanical power giving ``p_el``."""
    a = kcu / (w * w)
    c = kfe * w + p0 - p_el
    disc = 1.0 - 4.0 * a * c
    if disc <= 0.0:
        return -0.5 / a  # the most electrical power the machine can generate at this speed
    return -2.0 * c / (1.0 + math.sqrt(disc))


@jit
def dc_power(p_el, eta):
    """Converter DC-side power [W] for M/G terminal power ``p_el`` (> 0 motoring)."""
    return p_el / eta if p_el > 0.0 else p_el * eta


@jit
def el_for_dc(p_dc, eta):
    return p_dc * eta if p_dc > 0.0 else p_dc / eta


@jit
def battery_current(p_batt, u0, r):
    """Discharge current [A] (negative charging) for terminal power P = U_oc I - R I^2."""
    disc = u0 * u0 - 4.0 * r * p_batt
    if disc < 0.0:
        disc = 0.0
    return 2.0 * p_batt / (u0 + math.sqrt(disc))


@jit_inline
def battery_window(soc, u0, tau, bat):
    """Terminal power range [W] the battery ``bat`` allows over a phase of ``tau`` s: power and current
    limits, and no current that would carry the SOC out of its window within the phase."""
    q_as, r = bat.capacity_as, bat.resistance_ohm
    i_hi = min(bat.current_discharge_max_a, max(soc - bat.soc_min, 0.0) * q_as / tau)
    i_lo = -min(bat.current_charge_max_a, max(bat.soc_max - soc, 0.0) * q_as / tau)
    return (max(-bat.power_charge_max_w, u0 * i_lo - r * i_lo * i_lo),
            min(bat.power_discharge_max_w, u0 * i_hi - r * i_hi * i_hi))


@jit_inline
def mg_chain(p_mg, w, engaged, mg):
    """(P_el, P_dc, P_batt) for M/G ``mg`` at mechanical power ``p_mg`` and speed ``w`` (engaged or not)."""
    p_el = mg_electric(p_mg, w, mg.loss_copper_w_per_nm2, mg.loss_iron_w_s, mg.loss_constant_w) if engaged else 0.0
    p_dc = dc_power(p_el, mg.converter_efficiency)
    return p_el, p_dc, p_dc + mg.aux_electric_w


@jit
def mg_for_battery(p_batt, w, mg):
    """Mechanical power of the M/G ``mg`` that makes the battery terminal power ``p_batt``."""
    return mg_mech_for_electric(el_for_dc(p_batt - mg.aux_electric_w, mg.converter_efficiency), w,
                                mg.loss_copper_w_per_nm2, mg.loss_iron_w_s, mg.loss_constant_w)


@jit_inline
def hybrid_power(p_mg_req, w, coupled, soc, tau, u0, mg, bat):
    """One phase of the electric path of M/G ``mg`` and battery ``bat``: (P_mg, P_el, P_dc, P_batt, I,
    M/G on).

    ``coupled``: the M/G turns at ``w`` and is asked for ``p_mg_req`` (traction share or
    recuperation), limited by its torque and power. Clutch C2 closes only for a non-zero power: an M/G
    with nothing to do (mode 1, x = 0, a limit of zero) is decoupled and draws no no-load loss (paper
    Sec. III: C2 separates the M/G from the drive shaft). Otherwise it stands by, decoupled, and the
    battery feeds the electrical auxiliaries alone -- unless the battery cannot (SOC at its floor):
    then the engine drives the M/G at ``w`` to feed them. Last, the battery's power, current and SOC
    window over the phase cap the M/G power (the rest goes to the engine or the friction brake).
    """
    pb_lo, pb_hi = battery_window(soc, u0, tau, bat)
    t_lim = mg_torque_limit(w, mg.torque_max_nm, mg.power_max_w, mg.speed_max_rad_s)
    p_mg = min(max(p_mg_req, -t_lim * w), t_lim * w) if coupled else 0.0
    on = coupled and p_mg != 0.0
    p_el, p_dc, p_batt = mg_chain(p_mg, w, on, mg)
    if p_batt > pb_hi or p_batt < pb_lo:
        if p_batt > pb_hi:
            on = True  # the SOC floor: the M/G must generate for the auxiliaries
        if on:
            target = min(max(p_batt, pb_lo), pb_hi)
            p_mg = min(max(mg_for_battery(target, w, mg), -t_lim * w), t_lim * w)
            p_el, p_dc, p_batt = mg_chain(p_mg, w, True, mg)
    return p_mg, p_el, p_dc, p_batt, battery_current(p_batt, u0, bat.resistance_ohm), on


# --- ECMS (equivalent consumption minimisation) in a traction phase, per propulsion unit
#
# Cost rate J(P_mg) = fuel rate [kg/s] + s * U_oc * I [W] with s [kg/J]: the chemical power U_oc I
# is what the SOC pays for (the SOC falls by I dt / Q; U_oc is fixed over a phase), and it includes
# the battery's resistive loss, the convex part of the electric path. With the engine running the
# fuel rate is affine in its shaft power, so J is convex in P_mg between the kinks at P_mg = 0
# (clutch C2 efficiency applied the other way) and P_el = 0 (converter efficiency the other way);
# on each of the three pieces dJ/dP_mg = 0 is a quadratic in P_mg. The pure-electric point
# (clutch C1 open, engine idling) is a separate candidate: its fuel jumps down to the idle flow.


ECMS_TIE_BAND = 1e-3  # width of the pure-electric tie band, in idle fuel flows [-]
ECMS_TIE_EPS = 1e-12  # cost differences below this many idle fuel flows are rounding [-]


@jit
def ecms_stationary(a, c, eta_k, price, s_eq, u0, r, p_aux_el):
    """P_mg where the marginal battery cost equals ``price`` (the fuel saved per W of P_mg).

    On a piece where the battery power is P_b = eta_k (P_mg + a P_mg^2 + c) + p_aux_el:
    d(s U_oc I)/dP_mg = s U_oc eta_k (1 + 2 a P_mg) / sqrt(U_oc^2 - 4 R P_b) = price, squared:
    a P^2 + P + C = 0; the root with 1 + 2 a P >= 0, in the form that also holds for a = 0.
    """
    k = s_eq * u0 * eta_k
    m = a * k * k + price * price * r * eta_k
    d0 = u0 * u0 - 4.0 * r * (eta_k * c + p_aux_el)
    cc = (k * k - price * price * d0) / (4.0 * m)
    return -2.0 * cc / (1.0 + math.sqrt(max(0.0, 1.0 - 4.0 * a * cc)))


@jit_inline
def ecms_cost(p_mg, p_shaft, w, s_eq, u0, inv_c1, inv_1mpm, eng, mg, bat):
    """J [kg/s] of one unit with the M/G at ``p_mg`` and the engine running for the rest."""
    c2_eta = mg.clutch_mg_efficiency
    d = p_mg * c2_eta if p_mg > 0.0 else p_mg / c2_eta
    fuel = fuel_rate(eng, w, ((p_shaft - d) * inv_c1 + eng.aux_power_w) * inv_1mpm)
    p_batt = mg_chain(p_mg, w, p_mg != 0.0, mg)[2]  # at zero C2 is open: no no-load loss
    return fuel + s_eq * u0 * battery_current(p_batt, u0, bat.resistance_ohm)


@jit_inline
def ecms_share(p_shaft, w, cap, s_eq, pb_lo, pb_hi, u0, inv_c1, inv_1mpm, idle_unit, eng, mg, bat):
    """ECMS in a traction phase: (shaft power [W] the M/G delivers (< 0: takes) with the engine
    running, share w [-] of the phase run pure electric instead).

    Feasible M/G powers: its torque limit; the battery's window over the phase; at most the whole
    shaft power (pure electric); charging no more than the engine's spare power ``cap`` - shaft
    power (the battery window wins where both cannot hold: SOC floor). Candidates: the stationary
    point of each convex piece clipped to it and to the feasible range, and pure electric.
    ``pb_lo``, ``pb_hi``: the battery's terminal power range over the phase (:func:`battery_window`).
    ``inv_c1``, ``inv_1mpm``: 1 / clutch C1's efficiency and 1 / (1 - p_m); ``idle_unit`` the idle fuel
    flow of one engine [kg/s].
    """
    c2_eta, eta_conv = mg.clutch_mg_efficiency, mg.converter_efficiency
    kcu, kfe, p0 = mg.loss_copper_w_per_nm2, mg.loss_iron_w_s, mg.loss_constant_w
    r, p_aux_el, fuel_k = bat.resistance_ohm, mg.aux_electric_w, eng.fuel_k_kg_j
    t_lim = mg_torque_limit(w, mg.torque_max_nm, mg.power_max_w, mg.speed_max_rad_s) * w
    e_hi = p_shaft / c2_eta
    hi = min(e_hi, mg_for_battery(pb_hi, w, mg))
    lo = max(min(0.0, (p_shaft - cap) * c2_eta), mg_for_battery(pb_lo, w, mg))
    lo = min(lo, hi)
    lo = min(max(lo, -t_lim), t_lim)
    hi = min(max(hi, -t_lim), t_lim)
    a = kcu / (w * w)
    c = kfe * w + p0
    p_z = mg_mech_for_electric(0.0, w, kcu, kfe, p0)  # P_el = 0: generating just the M/G's losses
    price_gen = fuel_k * inv_c1 * inv_1mpm / c2_eta
    inv_eta = 1.0 / eta_conv
    p1 = min(max(min(ecms_stationary(a, c, eta_conv, price_gen, s_eq, u0, r, p_aux_el), p_z), lo), hi)
    p2 = min(max(min(max(ecms_stationary(a, c, inv_eta, price_gen, s_eq, u0, r, p_aux_el), p_z), 0.0), lo), hi)
    p3 = min(max(max(ecms_stationary(a, c, inv_eta, price_gen * c2_eta * c2_eta, s_eq, u0, r, p_aux_el), 0.0),
                 lo), hi)
    j1 = ecms_cost(p1, p_shaft, w, s_eq, u0, inv_c1, inv_1mpm, eng, mg, bat)
    j2 = ecms_cost(p2, p_shaft, w, s_eq, u0, inv_c1, inv_1mpm, eng, mg, bat)
    j3 = ecms_cost(p3, p_shaft, w, s_eq, u0, inv_c1, inv_1mpm, eng, mg, bat)
    # motoring (or no M/G power) first; a piece wins only by more than rounding, so that a tie of
    # practically equal costs (e.g. a charge of 1e-11 W against none) is decided the same way always
    eps = ECMS_TIE_EPS * idle_unit
    best, j_best = p3, j3
    if j2 < j_best - eps:
        best, j_best = p2, j2
    if j1 < j_best - eps:
        best, j_best = p1, j1
    share = best * c2_eta if best > 0.0 else best / c2_eta
    if hi < e_hi:
        return share, 0.0
    # pure electric (C1 open, the engine idles) for the share w of the phase: 1 where it is cheaper by
    # more than half the tie band, 0 where dearer, linear in between -- time sharing at the tie, so that
    # the SOC at the end moves continuously with s and can be balanced
    p_batt = mg_chain(e_hi, w, True, mg)[2]
    j_pe = idle_unit + s_eq * u0 * battery_current(p_batt, u0, r)
    return share, min(max(0.5 + (j_best - j_pe) / (ECMS_TIE_BAND * idle_unit), 0.0), 1.0)


@jit_inline
def pump_point(t_t, w_t, y_max, nu_cap, cy_inv, c_tr, c_trl):
    """(engine speed [rad/s], pump torque [N m]) of the converter delivering turbine torque ``t_t``
    at turbine speed ``w_t``, from the inversion tables over y = w_t / sqrt(T_t) (packing); above the
    tables the speed ratio is capped. The caller lifts the engine to idle if it falls below."""
    root = math.sqrt(t_t)
    cy_end = c_tr.shape[0] - 1
    if w_t >= y_max * root:
        return w_t / nu_cap, t_t / c_tr[cy_end]
    y = w_t / root
    return math.sqrt(t_t / table(y, cy_inv, c_trl)), t_t / table(y, cy_inv, c_tr)
