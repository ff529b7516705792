"""Coasting curves into every limit drop (issue 14, item 2): the ``method="eco"`` regime family.

For every lower limit ahead (not the stop) the curve of coasting -- resistance and gradient only, no
brake, no traction -- integrated backward from (x_drop, v_limit_after) with the braking-curve
builder of ``kernels.braking`` and a brake law of zero (F_b = 0). Where the coasting deceleration is
not positive (a descent at least as steep as the coasting equilibrium) coasting cannot bring the
speed down: the curve ends there (before it, "above every speed", never met) and the braking curve
governs. The stop has no coasting curve: it keeps the paper's structure (cruise to s_cr, coast,
brake along the real braking curve).

A coasting curve is met only from below (``braking.curve_crossing(..., coasting=True)``): a train
above one cannot coast along it, and its first node, where a steep descent ends it, is no wall. The
eco family's other rule, rolling freely where holding the speed would need the brake, lives in the
step loop (``kernels.section``, ``floating``).

The eco section (``kernels.section_records.EcoSection``) is the curve section plus the coasting
curves; these share the braking curves' offsets (the same cap per target: the section start).
:func:`uses_coast` is a compile-time constant of the record class, so the paper's and the curve
method's loops carry no coasting code. The curves depend on the body only
(mass, resistance): :func:`ensure_coast` rebuilds them in place when that changes.
"""

from numba.extending import overload

from ._jit import jit, jit_inline
from .braking import BUILD_OK, LAW_STEP, LAW_V_TOP, integrate_curve, section_parts
from .section_records import METHOD_ECO, method_of_type, uses_coast

# coast_key layout: the body the curves were built for
CK_MEFF, CK_MASS_G, CK_RC, CK_RL, CK_RQ = 0, 1, 2, 3, 4
N_COAST_KEY = 5


def coast_parts(sec):
    """(w, nodes) of an eco section's coasting curves; placeholders (never read) otherwise."""
    if uses_coast(sec):
        return sec.coast_w, sec.coast_nodes
    return sec.v_start_m_s, sec.v_start_m_s


@overload(coast_parts, inline="always")
def _coast_parts_compiled(sec):
    if method_of_type(sec) == METHOD_ECO:
        return lambda sec: (sec.coast_w, sec.coast_nodes)
    if method_of_type(sec) is not None:
        return lambda sec: (sec.v_start_m_s, sec.v_start_m_s)


@jit
def build_coast_curves(sec, meff, mass_g, rc, rl, rq):
    """(Re)build every limit drop's coasting curve of an eco section in place for this body."""
    lim_x, lim_v, grd_x, grd_g, tgt_x, tgt_v, v_init = section_parts(sec)
    coff, law = sec.curve_offset, sec.curve_law
    ow, on, key = sec.coast_w, sec.coast_nodes, sec.coast_key
    inv_meff = 1.0 / meff
    n_tgt = tgt_x.shape[0]
    for j in range(n_tgt):
        if j == n_tgt - 1:
            on[j] = 0  # the stop: no coasting curve
            continue
        off = int(coff[j])
        cap = int(coff[j + 1]) - off
        # a brake of zero force: resistance and gradient alone
        n, _st, _x, _v, _g = integrate_curve(tgt_x[j], tgt_v[j], law[LAW_STEP], 0.0, 0.0, 0.0, mass_g, rc, rl, rq,
                                            inv_meff, grd_x, grd_g, lim_x, lim_v, law[LAW_V_TOP], ow, off, cap)
        # st != BUILD_OK: coasting cannot slow the train there (a steep descent) -- the curve ends at its
        # last node (before it: NO_CURVE_W, never met) and the braking curve governs
        on[j] = n
    key[CK_MEFF] = meff
    key[CK_MASS_G] = mass_g
    key[CK_RC] = rc
    key[CK_RL] = rl
    key[CK_RQ] = rq
    return BUILD_OK


def ensure_coast(sec, meff, mass_g, rc, rl, rq):
    """The coasting curves for this body, rebuilt only where the key differs (nothing to do for a
    section without coasting curves; the compiled version is typed per section tuple)."""
    if not uses_coast(sec):
        return BUILD_OK
    return _ensure_coast(sec, meff, mass_g, rc, rl, rq)


@jit_inline
def _ensure_coast(sec, meff, mass_g, rc, rl, rq):
    key = sec.coast_key
    if key[CK_MEFF] == meff and key[CK_MASS_G] == mass_g and key[CK_RC] == rc and key[CK_RL] == rl \
            and key[CK_RQ] == rq:
        return BUILD_OK
    return build_coast_curves(sec, meff, mass_g, rc, rl, rq)


@overload(ensure_coast, inline="always")
def _ensure_coast_compiled(sec, meff, mass_g, rc, rl, rq):
    if method_of_type(sec) == METHOD_ECO:
        return lambda sec, meff, mass_g, rc, rl, rq: _ensure_coast(sec, meff, mass_g, rc, rl, rq)
    return lambda sec, meff, mass_g, rc, rl, rq: BUILD_OK
