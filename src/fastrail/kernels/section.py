"""The 1 s step loop of one subsection (departure at rest to arrival at rest), planner inside.

Structure of a step (paper Fig. 2 with the planner of Sec. II-B):

1. at most one regime transition (T1-T5 of Fig. 3) from the state at the step start;
2. the gear for this step from the previous step's gear and load (the paper's footnote);
3. the speed-dependent resistance and the gear held over the step from its start speed (explicit
   Euler in speed); the engine's and the M/G's operating point in each phase from the phase's mean
   speed ds / tau = v + a tau / 2, so that the shaft does the wheel work F ds through the
   efficiencies (energy balances per phase, like the electric kinds' F ds / efficiency and the DP's
   time-mean speed); and so that the engine can deliver that point, a diesel's traction limit in a
   phase is the lower of its full-load forces at the phase-start speed and at the phase's farthest
   mean speed v + a0 tau / 2 (a0 the acceleration the first allows: a predictor step). The
   full-load force is concave in speed within one converter state (the converter's falls with
   turbine speed; a locked gear's is the engine's full-load torque less the auxiliaries' P / w), so
   the engine stays within its full-load torque and the gearbox input limit at every mean speed the
   phase can take;
4. the step is cut into phases at the events that fall inside it -- the cruise end s_cr (T4),
   a braking curve reached (T6), the final braking speed or the stop reached (T3), the start of a
   new gradient or speed-limit piece (forces and cruise speed change there, T2 where the limit
   rises), the converter's lock-up speed (first gear locks there) -- so that time and fuel are
   continuous in p_va and s_cr, and the stop lands on the station.

Braking curves: for every speed-limit drop ahead and for the stop, v^2 = v_b^2 + 2 b (x_b - s); the
planner brakes along the lowest of them at b = q * braking deceleration, so the limit is never
exceeded and the train stops at the station.

Restarts (``simulate_from``): a run saves its state at the start of the first step in which its
cruise end s_cr decides anything; up to there every run with a larger s_cr is the same run, so the
bisections on s_cr (``kernels.search``) go on from that state. Its plain-Python twin is the run
from departure: the tests hold the two equal bit for bit (tests/test_search_reuse.py).
"""

import math

import numpy as np

from ._jit import jit, jit_inline
from .borrow import borrowed
from .families import FAMILY_HYBRID, FAMILY_HYDRO, family_of, has_effort_curve
from .codes import ACCEL, BRAKE, BRAKE_WEAK, COAST, CRUISE, OK, OVERRUN, SRC_BATTERY, SRC_GENSET, STALL, STEP_CAP
from .braking import (
    LAW_STEP,
    ON_CURVE_REL_TOL,
    curve_chord,
    curve_crossing,
    curve_parts,
    curve_w,
    ensure_curves,
    section_parts,
    time_to_distance,
)
from .coasting import coast_parts, ensure_coast
from .layout import (
    NREC,
    REC_A,
    REC_DT,
    REC_F_BRAKE,
    REC_F_GRAD,
    REC_F_REGEN,
    REC_F_RES,
    REC_F_TRAC,
    REC_FUEL_RATE,
    REC_GEAR,
    REC_I_BATT,
    REC_MODE,
    REC_P_BATT,
    REC_P_CHEM,
    REC_P_DC,
    REC_P_MG,
    REC_P_MG_EL,
    REC_P_SUPPLY,
    REC_REGIME,
    REC_S,
    REC_SOC,
    REC_T,
    REC_T_ENG,
    REC_V,
    REC_W_ENG,
)
from .params import RunTotals
from .powertrain import (
    battery_current,
    battery_window,
    clamp_input_torque,
    ecms_share,
    engine_power,
    fuel_rate,
    hybrid_power,
    pump_point,
    mg_chain,
    mg_electric,
    mg_torque_limit,
    shift,
    simple_force_max,
    table,
    table2,
    traction_force_max,
)
from .section_records import uses_coast, uses_curves

EPS_X = 1e-6  # [m] positions closer than this are the same point
EPS_V = 1e-9  # [m/s]
V_COAST_MIN = 1.0  # [m/s] a coasting train holds this crawl speed with traction instead of stalling
NO_COAST = 1e300  # s_cr meaning "never coast"

# The state a run carries from one step to the next, saved by ``simulate_from`` at the start of the
# first step in which the cruise end s_cr decides anything (a prefix every later s_cr shares), with
# the run's other inputs, so that a restart from it is checked to be one of the same run
ST_VALID = 0  # 1.0 once filled
ST_LENGTH = 1
ST_P_VA = 2
ST_S_CR = 3  # the s_cr of the run that saved it: valid for every s_cr >= this
ST_Q = 4
ST_X = 5
ST_SOC0 = 6
ST_MAX_STEPS = 7
ST_S = 8
ST_V = 9
ST_T = 10
ST_LOAD = 11
ST_COST = 12
ST_W_TRAC = 13
ST_W_BRAKE = 14
ST_COS_G = 15
ST_F_GRAD = 16
ST_SOC = 17
ST_E_REC = 18
ST_REGIME = 19
ST_GEAR = 20
ST_I_LIM = 21
ST_I_GRD = 22
ST_I_TGT = 23
ST_K = 24
ST_DEPARTED = 25
ST_ENGAGED = 26
ST_CONV = 27
ST_COASTING_IN = 28
ST_FLOATING = 29
ST_FLOAT_UNTIL = 30
STATE_SIZE = 31

EV_NONE = 0
EV_SCR = 1  # cruise end reached -> coast
EV_CURVE = 2  # braking curve reached -> brake
EV_VB = 3  # braking target speed reached -> cruise / coast, or the stop
EV_ZERO = 4  # speed fell to zero while not braking for the stop
EV_PIECE = 5  # a gradient or speed-limit piece starts: forces and the cruise speed change here
EV_ARRIVE = 6  # the station reached outside braking (an arrival speed above zero)
EV_COAST_IN = 7  # eco family: a limit drop's coasting curve reached -> coast along it into the drop
EV_LOCKUP = 8  # the converter's turbine reaches the lock-up speed: first gear locks for the rest of the step
EV_HOLD = 9  # eco family: a train rolling freely above the hold speed is back at it -> cruise


@jit_inline
def starts_floating(v, vcap, a_free):
    """Whether a cruise of the eco family rolls freely instead (it never brakes to hold a speed below
    the limit): it runs above the hold speed ``vcap``, or it is at it where the track speeds the train
    up (``a_free`` > 0, a descent steeper than the coasting equilibrium)."""
    return v > vcap + EPS_V or (a_free > 0.0 and v >= vcap - EPS_V)


@jit_inline
def _curve_crossing(s, v, a, b, xj, vj, tau_max):
    """Time at which a phase (s, v, a) meets the braking curve of target (xj, vj) before
    ``tau_max``, or inf.

    Solves (v + a t)^2 = vj^2 + 2 b (xj - s - v t - a t^2 / 2) for the smallest t >= 0; only
    crossings at or before the target position count.
    """
    c0 = 2.0 * b * (xj - s) + vj * vj - v * v
    if c0 <= 0.0:
        return 0.0 if v > vj else np.inf
    if a + b <= 0.0:
        return np.inf
    # the gap to the curve, c0 - (a + b) (a t^2 + 2 v t), only shrinks while v > 0: no crossing
    # if it is still open at the end of the phase (the common case, no square root needed)
    # (while decelerating, the closed part peaks where the speed reaches zero)
    t_chk = tau_max if v + a * tau_max >= 0.0 else -v / a
    if c0 > (a + b) * (a * t_chk * t_chk + 2.0 * v * t_chk):
        return np.inf
    c1 = c0 / (a + b)
    disc = v * v + a * c1
    if disc < 0.0:
        return np.inf
    den = v + math.sqrt(disc)
    if den <= 0.0:
        return np.inf
    tau = c1 / den
    if s + v * tau + 0.5 * a * tau * tau > xj + EPS_X:
        return np.inf
    return tau


@jit
def simulate_from(veh, sec, length, p_va, s_cr, q, x, soc0, max_steps, rec, start, keep):
    """:func:`simulate`, restarted from a saved state and saving one.

    ``start``: a state (a (1, ``STATE_SIZE``) array, ``ST_*``; 2-D like ``rec``, so that
    ``simulate`` passes ``rec`` here and no array is allocated per call) that a run of the same subsection with the
    same ``length``, ``p_va``, ``q``, ``x``, ``soc0`` and ``max_steps`` and a cruise end <= ``s_cr``
    saved; the run goes on from it, with the totals it had there. Any other ``start`` (an empty
    array, another run's state, a record to fill) is ignored: the run starts at departure. The
    result is the same, bit for bit, either way: up to that state no test of s_cr came out otherwise
    than it would have for any larger s_cr.
    ``keep``: if of that shape, filled with this run's state at the start of the
    first step in which s_cr decided anything (or of its last step): the ``start`` of every later
    run with a cruise end >= ``s_cr``. ``keep`` may be ``start`` itself.
    """
    # the family is the record's class (kernels.families), a compile-time constant: each family
    # gets its own compiled loop with the other families' branches folded away
    family = family_of(veh)
    hydro = family >= FAMILY_HYDRO
    # parallel hybrid: the trajectory never depends on x (traction limit and shift load come from
    # the engine's side alone), so time can be solved first and the SOC balance after
    hyb = family == FAMILY_HYBRID
    # scalar sub-records (no reference counts: helpers on the hot path take them) and the tables
    body, drv, eng, tr, mg, bat = veh.body, veh.drive, veh.engine, veh.transmission, veh.mg, veh.battery
    kw, kf = veh.gear_turbine_speed, veh.gear_wheel_force
    tq_t, av_t, ct_t = veh.full_load_torque_nm, veh.available_torque_nm, veh.converter_turbine_torque_nm
    c_tr, c_trl, ocv_t = veh.converter_torque_ratio, veh.converter_tr_capacity, veh.ocv_v
    de_fuel, de_speed = veh.genset_fuel_kg_s, veh.genset_speed_rad_s
    effort, effmap = veh.effort_force_n, veh.efficiency_map
    effort_on = has_effort_curve(veh)  # a compile-time constant, like the family
    lim_x, lim_v, grd_x, grd_g, tgt_x, tgt_v, v_init = section_parts(sec)
    # braking curves from the real brake (kernels.braking): a compile-time constant of the section type
    curve = uses_curves(sec)
    cw, coff, cn, claw = curve_parts(sec)
    # derived once
    meff = body.rot_factor * body.mass_kg
    inv_meff = 1.0 / meff
    amax = body.accel_max_m_s2
    b = q * body.brake_decel_m_s2
    c_h = claw[LAW_STEP] if curve else 1.0  # curve grid step [m]
    c_inv_h = 1.0 / c_h
    if curve and ensure_curves(sec, q, meff, body.mass_kg * body.gravity_m_s2, body.res_const_n,
                               body.res_linear_n_s_m, body.res_quad_n_s2_m2) != 0:
        return RunTotals(BRAKE_WEAK, 0.0, 0.0, 0.0, 0.0, 0, 0.0, soc0, 0.0)
    # eco family (kernels.coasting): coast along a limit drop's coasting curve into the drop; False at
    # compile time for the paper's section type, a run-time flag of the curve type (curve method or eco)
    eco = uses_coast(sec)
    ow, on_, ooff, foot, cx, cv = coast_parts(sec)
    # the hold speed fraction; above 1 (the eco family's searches reach 2) the hold speed stays the top
    # speed and only the time price grows: the drops' coast-to-brake speed, the descents' coasting points
    # (kernels.coasting)
    v_d = min(p_va, 1.0) * body.speed_max_m_s
    ensure_coast(sec, meff, body.mass_kg * body.gravity_m_s2, body.res_const_n, body.res_linear_n_s_m,
                 body.res_quad_n_s2_m2, p_va * body.speed_max_m_s, v_d)
    coasting_in = False  # coasting along a coasting curve (regime COAST) until its drop
    floating = False  # eco: rolling freely (regime COAST) where holding the speed would need the brake
    float_until = 0.0  # eco: a coast ahead of a steep descent rolls on at least to its foot [m]
    j_in = 0  # the coasting curve a phase meets (EV_COAST_IN)
    inv_1mpm = 1.0 / (1.0 - eng.aux_cooling_share)
    w_idle = eng.idle_speed_rad_s
    tq_inv, ct_inv, cy_inv = eng.full_load_inv_step_s_rad, tr.converter_torque_inv_step_s_rad, tr.converter_y_inv_step
    n_gears = kw.shape[0]
    cy_end = c_tr.shape[0] - 1
    y_max = cy_end / cy_inv if hydro else 0.0
    v_lock = tr.lockup_turbine_speed_rad_s / kw[0] if hydro else 0.0  # train speed at the lock-up
    conv = False
    p_idle = engine_power(0.0, w_idle, eng)
    t_idle = p_idle / w_idle if hydro else 0.0
    idle_rate = body.n_units * fuel_rate(eng, w_idle, p_idle) if hydro else 0.0
    c2_eta = mg.clutch_mg_efficiency
    # electric traction of the simple kind: supply
    src = -1 if hydro else drv.supply
    bev = src == SRC_BATTERY
    genset = src == SRC_GENSET
    de_inv = drv.genset_inv_step_1_w
    v_end = tgt_v[tgt_v.shape[0] - 1]
    c1_eta = tr.clutch_efficiency if hydro else 1.0  # clutch C (a hybrid's C1): one model for both
    inv_c1 = 1.0 / c1_eta
    # ECMS: x in [-1, 1] maps monotonically to the equivalence factor s = s0 8^(-x) [kg/J] (a larger
    # x makes the battery cheaper, so the SOC ends lower: balance_soc's contract holds unchanged)
    ecms = hyb and mg.strategy == 1
    s_eq = mg.ecms_s0_kg_j * 8.0 ** (-min(x, 1.0))
    idle_unit = fuel_rate(eng, w_idle, p_idle)
    soc = soc0
    e_rec = 0.0
    n_rec = rec.shape[1]
    n_lim = lim_x.shape[0]
    n_grd = grd_x.shape[0]
    n_tgt = tgt_x.shape[0]

    s = 0.0
    v = v_init[0]
    t = 0.0
    regime = ACCEL
    # T4 (coast once past s_cr) also ends a later acceleration, e.g. after a limit rise, so that
    # time is continuous in s_cr; only the departure acceleration always runs to v_d (Sec. II-B)
    departed = False
    gear = 0
    load = 1.0
    engaged = False
    i_lim = 0
    i_grd = 0
    i_tgt = 0
    cost = 0.0  # fuel [kg] or energy [J] by family (kernels.params)
    w_trac = 0.0
    w_brake = 0.0
    status = STEP_CAP
    k = 0
    cos_g = 1.0 / math.sqrt(1.0 + grd_g[0] * grd_g[0])
    f_grad = body.mass_kg * body.gravity_m_s2 * grd_g[0] * cos_g
    # a restart (the searches' shared prefix): only from a state of this very run, never into a record
    if (n_rec == 0 and start.shape[0] == 1 and start.shape[1] == STATE_SIZE and start[0, ST_VALID] == 1.0 and start[0, ST_LENGTH] == length
            and start[0, ST_P_VA] == p_va and start[0, ST_S_CR] <= s_cr and start[0, ST_Q] == q and start[0, ST_X] == x
            and start[0, ST_SOC0] == soc0 and start[0, ST_MAX_STEPS] == max_steps):
        s, v, t = start[0, ST_S], start[0, ST_V], start[0, ST_T]
        load, cost, w_trac, w_brake = start[0, ST_LOAD], start[0, ST_COST], start[0, ST_W_TRAC], start[0, ST_W_BRAKE]
        cos_g, f_grad, soc, e_rec = start[0, ST_COS_G], start[0, ST_F_GRAD], start[0, ST_SOC], start[0, ST_E_REC]
        regime, gear = int(start[0, ST_REGIME]), int(start[0, ST_GEAR])
        i_lim, i_grd, i_tgt, k = int(start[0, ST_I_LIM]), int(start[0, ST_I_GRD]), int(start[0, ST_I_TGT]), int(start[0, ST_K])
        departed, engaged = start[0, ST_DEPARTED] == 1.0, start[0, ST_ENGAGED] == 1.0
        conv, coasting_in = start[0, ST_CONV] == 1.0, start[0, ST_COASTING_IN] == 1.0
        floating, float_until = start[0, ST_FLOATING] == 1.0, start[0, ST_FLOAT_UNTIL]
    keeping = keep.shape[0] == 1 and keep.shape[1] == STATE_SIZE
    # s_cr has decided something in this run (a test of it came out otherwise than for any larger
    # s_cr): from this step on the run is its own, and ``keep`` holds the state where it began
    decided = False
    while k < max_steps:
        if keeping and not decided:
            keep[0, ST_VALID] = 1.0
            keep[0, ST_LENGTH], keep[0, ST_P_VA], keep[0, ST_S_CR], keep[0, ST_Q] = length, p_va, s_cr, q
            keep[0, ST_X], keep[0, ST_SOC0], keep[0, ST_MAX_STEPS] = x, soc0, max_steps
            keep[0, ST_S], keep[0, ST_V], keep[0, ST_T] = s, v, t
            keep[0, ST_LOAD], keep[0, ST_COST], keep[0, ST_W_TRAC], keep[0, ST_W_BRAKE] = load, cost, w_trac, w_brake
            keep[0, ST_COS_G], keep[0, ST_F_GRAD], keep[0, ST_SOC], keep[0, ST_E_REC] = cos_g, f_grad, soc, e_rec
            keep[0, ST_REGIME], keep[0, ST_GEAR] = regime, gear
            keep[0, ST_I_LIM], keep[0, ST_I_GRD], keep[0, ST_I_TGT], keep[0, ST_K] = i_lim, i_grd, i_tgt, k
            keep[0, ST_DEPARTED], keep[0, ST_ENGAGED] = 1.0 if departed else 0.0, 1.0 if engaged else 0.0
            keep[0, ST_CONV], keep[0, ST_COASTING_IN] = 1.0 if conv else 0.0, 1.0 if coasting_in else 0.0
            keep[0, ST_FLOATING], keep[0, ST_FLOAT_UNTIL] = 1.0 if floating else 0.0, float_until
        if i_grd + 1 < n_grd and grd_x[i_grd + 1] <= s + EPS_X:
            while i_grd + 1 < n_grd and grd_x[i_grd + 1] <= s + EPS_X:
                i_grd += 1
            cos_g = 1.0 / math.sqrt(1.0 + grd_g[i_grd] * grd_g[i_grd])
            f_grad = body.mass_kg * body.gravity_m_s2 * grd_g[i_grd] * cos_g
        while i_lim + 1 < n_lim and lim_x[i_lim + 1] <= s + EPS_X:
            i_lim += 1
        vcap = min(v_d, lim_v[i_lim])
        # 1. one transition at most (Fig. 3); braking transitions happen inside the step
        if regime == ACCEL:
            # the departure acceleration runs to v_d even past s_cr, then coasts at once: a cruise of
            # one step there would make time jump where s_cr crosses the point v_d is reached
            if s > s_cr and (departed or v >= vcap - EPS_V):
                regime = COAST
                decided = True
            elif v >= vcap - EPS_V:
                regime = CRUISE
        elif regime == CRUISE:
            if s > s_cr:
                regime = COAST
                decided = True
            elif v < vcap - EPS_V:
                regime = ACCEL
        # 2.-3. forces held over the step; gear and traction limit when first needed (not while
        # coasting: the clutch is open), from the step-start speed
        f_res = body.res_const_n * cos_g + body.res_linear_n_s_m * v + body.res_quad_n_s2_m2 * v * v
        was_engaged = engaged
        f_max = -1.0
        geared = False  # gear of this step chosen: once, from the step-start speed
        locked_up = False  # the lock-up clutch closed inside this step (EV_LOCKUP)
        a_trac = 0.0
        stalled = False
        s0 = s
        v0 = v
        regime0 = regime
        engaged = False
        step_cost = 0.0
        step_wt = 0.0
        step_wb = 0.0
        step_wres = 0.0
        step_wgrad = 0.0
        w_eng = w_idle
        t_eng = t_idle
        tau_rem = 1.0
        arrived = False
        soc_step = soc
        mode0 = -1
        e_mg = e_el = e_dc = e_batt = e_i = e_chem = 0.0
        e_sup = 0.0
        step_wrg = 0.0
        # 4. phases of the step
        for _phase in range(8):
            while i_lim + 1 < n_lim and lim_x[i_lim + 1] <= s + EPS_X:
                i_lim += 1
            while i_tgt < n_tgt - 1 and tgt_x[i_tgt] <= s + EPS_X:
                i_tgt += 1
            vcap = min(v_d, lim_v[i_lim])
            if regime != ACCEL:
                departed = True
            c_j = -1
            c_d = 0.0
            trac_due = False
            if eco and coasting_in:
                # the lowest coasting curve ahead (solutions of one ODE never cross), along its chord;
                # off every one (its drop reached) the run cruises on -- decided before the traction
                # limit is looked up, which a cruise needs
                w_act = np.inf
                for j in range(i_tgt, n_tgt - 1):
                    if foot[j] == 0.0 and cv[j] < v - EPS_V and cx[j] - s > EPS_X:
                        wj = curve_w(s, cx[j], ow, int(ooff[j]), int(on_[j]), c_inv_h)
                        if wj < w_act:
                            w_act = wj
                            c_j = j
                on_curve = False
                if c_j >= 0:
                    vt2 = cv[c_j] * cv[c_j]
                    on_curve = v * v - vt2 >= (w_act - vt2) * (1.0 - ON_CURVE_REL_TOL)
                if on_curve:
                    c_d = curve_chord(s, v, tau_rem, cx[c_j], cv[c_j], ow, int(ooff[c_j]), int(on_[c_j]), c_h, c_inv_h)
                else:
                    coasting_in = False
                    c_j = -1
                    regime = CRUISE if s <= s_cr else COAST
                    decided = decided or s > s_cr
            if eco and not coasting_in:
                # the eco family never brakes to hold a speed below the limit: where the track would
                # push the train past the hold speed (a descent steeper than the coasting equilibrium
                # there) or it runs above it, it rolls freely, up to the limit, until it is back at the
                # hold speed on track that slows it (Howlett, Pudney: no partial braking below the limit)
                a_free = -(f_res + f_grad) * inv_meff
                if floating:
                    if s > s_cr:
                        floating = False  # the coast to the stop goes on
                        decided = True
                    elif a_free <= 0.0 and v <= vcap + EPS_V and s >= float_until:
                        floating = False
                        regime = CRUISE
                elif regime == CRUISE and starts_floating(v, vcap, a_free):
                    floating = True
                    regime = COAST
            # a coast that would fall below the crawl speed holds it with traction instead (continuous
            # in s_cr, and the train never stalls short of the station)
            crawl = False
            if regime == COAST and not coasting_in:
                crawl = v - (f_res + f_grad) * inv_meff * tau_rem < V_COAST_MIN
            if hydro and (regime != COAST or crawl):
                if not geared:
                    geared = True
                    if was_engaged:
                        gear = shift(gear, n_gears, kw[gear] * v0, load, tr)
                    else:
                        # clutch closing: the gear an acceleration from rest reaches at this load
                        up = tr.upshift_full_rad_s if regime == ACCEL else tr.upshift_part_rad_s
                        gear = 0
                        while gear < n_gears - 1 and kw[gear] * v0 >= up:
                            gear += 1
                # the converter drives below the lock-up speed; a phase that reaches it ends there
                # (EV_LOCKUP), so that every phase's operating point lies in one state
                conv = gear == 0 and v < v_lock and not locked_up
                trac_due = True  # the force itself once the braking decisions below are made
            elif f_max < 0.0 and (regime != COAST or crawl):
                if effort_on:
                    f_max = traction_force_max(drv, effort, v0)
                else:
                    f_max = simple_force_max(drv.force_max_n, drv.power_max_w, v0)
                a_trac = (f_max - f_res - f_grad) * inv_meff
                if v <= 0.0 and regime == ACCEL and a_trac <= 0.0:
                    stalled = True
                    break
            j_act = c_j
            d_act = c_d
            free_roll = False
            if regime == BRAKE and s >= length:
                arrived = True  # rounding put the last crawl a hair past the station
                break
            if regime == BRAKE and curve:
                # the lowest curve ahead (curves of one ODE never cross: it stays lowest to its target)
                w_act = np.inf
                for j in range(i_tgt, n_tgt):
                    dx = tgt_x[j] - s
                    if tgt_v[j] < v - EPS_V and (dx > EPS_X or (j == n_tgt - 1 and dx > 0.0)):
                        wj = curve_w(s, tgt_x[j], cw, int(coff[j]), int(cn[j]), c_inv_h)
                        if wj < w_act:
                            w_act = wj
                            j_act = j
                final_crawl = j_act == n_tgt - 1 and tgt_x[j_act] - s < 1e-3
                on_curve = False
                if j_act >= 0:
                    vt2 = tgt_v[j_act] * tgt_v[j_act]
                    on_curve = v * v - vt2 >= (w_act - vt2) * (1.0 - ON_CURVE_REL_TOL)
                    if on_curve:
                        d_act = curve_chord(s, v, tau_rem, tgt_x[j_act], tgt_v[j_act], cw, int(coff[j_act]),
                                            int(cn[j_act]), c_h, c_inv_h)
                        if i_grd + 1 < n_grd:
                            # a chord across a gradient change averages the two pieces' slopes of the
                            # curve: on the piece that slows the train less it would brake beyond the
                            # brake. The phase ends on the curve at the change instead (EV_PIECE).
                            x_g = grd_x[i_grd + 1]
                            if (EPS_X < x_g - s and x_g < tgt_x[j_act]
                                    and v * tau_rem - 0.5 * d_act * tau_rem * tau_rem > x_g - s):
                                w_g = curve_w(x_g, tgt_x[j_act], cw, int(coff[j_act]), int(cn[j_act]), c_inv_h)
                                d_act = (v * v - w_g) / (2.0 * (x_g - s))
                    elif final_crawl:
                        d_act = (v * v - vt2) / (2.0 * (tgt_x[j_act] - s))
                if j_act < 0 or not (on_curve or final_crawl):
                    regime = CRUISE if s <= s_cr else COAST
                    decided = decided or s > s_cr
                    if eco and regime == CRUISE and starts_floating(v, vcap, -(f_res + f_grad) * inv_meff):
                        # off the braking curve at a limit drop above the hold speed, or on a descent: the
                        # eco family rolls freely here too (a cruise would brake down to the hold speed at
                        # the comfort limit, beyond the brake on a steep descent)
                        floating = True
                        regime = COAST
            elif regime == BRAKE:
                for j in range(i_tgt, n_tgt):
                    dx = tgt_x[j] - s
                    # the stop stays a target however close: the last braking step may end a
                    # hair before the station at a crawl
                    if tgt_v[j] < v - EPS_V and (dx > EPS_X or (j == n_tgt - 1 and dx > 0.0)):
                        d = (v * v - tgt_v[j] * tgt_v[j]) / (2.0 * dx)
                        if d > d_act:
                            d_act = d
                            j_act = j
                # keep braking only while on a braking curve (T3 once off it, e.g. a limit reached);
                # the last millimetre before the stop is exempt: there d = v^2 / 2 dx is all rounding
                final_crawl = j_act == n_tgt - 1 and tgt_x[j_act] - s < 1e-3
                if j_act < 0 or (d_act < b * (1.0 - 1e-6) and not final_crawl):
                    regime = CRUISE if s <= s_cr else COAST
                    decided = decided or s > s_cr
            # the traction limit of a hydro-mechanic phase, where it can decide the acceleration; on a
            # braking curve whose deceleration the brake alone gives (net force <= 0) it cannot
            # bind (f_max >= 0), and a coast off the crawl needs none
            if trac_due and regime == BRAKE and (f_res + f_grad) * inv_meff <= d_act:
                trac_due = False
                a_trac = -d_act
            elif trac_due and not (regime == COAST and not crawl):
                trac_due = False
                # the engine's operating point is booked at each phase's mean speed (below), so the
                # force must be one the engine holds there: the lower of the full-load forces at the
                # phase start and at its farthest mean speed v + a0 tau_rem / 2, a0 the phase's
                # acceleration at the first force (a cruise or an acceleration to the cap asks for
                # no more than reaches the cap); the full-load force is concave in speed, so it holds
                # at every speed between. A phase holding its speed needs no second look-up.
                f_max = body.adhesion_force_max_n
                v_ev = v
                for _ev in range(2):
                    if _ev == 1:
                        a_far = min(amax, (f_max - f_res - f_grad) * inv_meff)
                        if regime == ACCEL or regime == CRUISE:
                            a_to = vcap - v if tau_rem == 1.0 else (vcap - v) / tau_rem
                            if regime == ACCEL:
                                a_far = min(a_far, a_to)
                            else:
                                a_far = min(a_far, max(-amax, min(amax, a_to)))
                        v_ev = max(0.0, v + 0.5 * a_far * tau_rem)
                        if v_ev == v:
                            break
                    w_t = kw[gear] * v_ev
                    if conv:
                        # converter: max turbine torque with the engine on its full-load curve
                        t_in = table(w_t, ct_inv, ct_t)
                    else:
                        w_e = max(w_t, w_idle)
                        t_in = clamp_input_torque(table(w_e, tq_inv, av_t), w_e, eng.max_speed_rad_s, tr.input_torque_max_nm)
                    f_max = min(f_max, body.n_units * t_in * kf[gear])
                a_trac = (f_max - f_res - f_grad) * inv_meff
                if v <= 0.0 and regime == ACCEL and a_trac <= 0.0:
                    stalled = True
                    break
            a_cap = vcap - v if tau_rem == 1.0 else (vcap - v) / tau_rem
            if regime == ACCEL:
                a = min(amax, a_trac, a_cap)
            elif regime == CRUISE:
                # track the cap within the comfort limits, never beyond the traction limit
                a = min(a_trac, max(-amax, min(amax, a_cap)))
            elif eco and coasting_in:
                a = -d_act  # along the coasting curve: no traction, no brake
                free_roll = True
            elif regime == COAST:
                a = -(f_res + f_grad) * inv_meff
                free_roll = True
                # the eco family rolls freely up to the limit itself, the paper's to the hold speed
                v_top = min(lim_v[i_lim], body.speed_max_m_s) if eco else vcap
                if v + a * tau_rem > v_top:
                    a = v_top - v if tau_rem == 1.0 else (v_top - v) / tau_rem  # hold the limit with the brake
                    free_roll = False
                elif crawl:
                    v_to = V_COAST_MIN - v if tau_rem == 1.0 else (V_COAST_MIN - v) / tau_rem
                    a = min(a_trac, max(-amax, min(amax, v_to)))
                    free_roll = False
            else:
                # the braking curve asks for -d; a climb steeper than full traction can hold slows
                # the train harder (it then falls below the curve and may stand short, EV_ZERO)
                a = min(-d_act, a_trac)
            # earliest event inside the remaining step
            tau = tau_rem
            ev = EV_NONE
            if regime == CRUISE or (regime == ACCEL and departed):
                if s > s_cr:
                    decided = True
                elif s_cr < length and v * tau + 0.5 * a * tau * tau > s_cr - s:
                    decided = True
                    tc = time_to_distance(v, a, s_cr - s)
                    if tc < tau:
                        tau = tc
                        ev = EV_SCR
            if regime == BRAKE:
                tb = (v - tgt_v[j_act]) / -a
                if tb <= tau:
                    tau = tb
                    ev = EV_VB if (a == -d_act or tgt_v[j_act] > 0.0) else EV_ZERO
            else:
                if eco and coasting_in and a < 0.0:
                    tb = (v - cv[j_act]) / -a
                    if tb <= tau:
                        tau = tb
                        ev = EV_VB
                if eco and floating and a < 0.0 and v > vcap:
                    tb = (v - vcap) / -a
                    if tb <= tau:
                        tau = tb
                        ev = EV_HOLD
                for j in range(i_tgt, n_tgt):
                    # coasting into a drop, its own braking curve meets the coasting curve only there
                    if tgt_x[j] > s + EPS_X and not (eco and coasting_in and j == j_act):
                        if curve:
                            tx = curve_crossing(s, v, a, tau, tgt_x[j], tgt_v[j], cw, int(coff[j]), int(cn[j]), c_h,
                                                c_inv_h)
                        else:
                            tx = _curve_crossing(s, v, a, b, tgt_x[j], tgt_v[j], tau)
                        if tx < tau:
                            tau = tx
                            ev = EV_CURVE
                if eco and (regime == ACCEL or regime == CRUISE or (regime == COAST and not coasting_in and not free_roll
                                                                     and not crawl)):
                    # powered running (or holding the limit with the brake) meets a limit drop's coasting
                    # curve (after its braking curves: a tie brakes)
                    for j in range(i_tgt, n_tgt - 1):
                        # a descent's locus of coasting points is met by powered running only, as a wall: a
                        # train above it coasts at once
                        if cx[j] > s + EPS_X and (foot[j] == 0.0 or (not floating and (regime == ACCEL
                                                                                        or regime == CRUISE))):
                            tx = curve_crossing(s, v, a, tau, cx[j], cv[j], ow, int(ooff[j]), int(on_[j]), c_h, c_inv_h,
                                                foot[j] == 0.0)
                            if tx < tau:
                                tau = tx
                                ev = EV_COAST_IN
                                j_in = j
                if a < 0.0 and v + a * tau < 0.0:
                    tau = -v / a
                    ev = EV_ZERO
                if conv and a > 0.0 and (regime != COAST or crawl) and v + a * tau > v_lock:
                    tl = (v_lock - v) / a
                    if tl < tau:
                        tau = tl
                        ev = EV_LOCKUP
            # next gradient or speed-limit piece inside the phase: cut there, so that position-
            # dependent forces change where the track changes and not at the next step start
            x_next = length
            if i_grd + 1 < n_grd:
                x_next = grd_x[i_grd + 1]
            if i_lim + 1 < n_lim and lim_x[i_lim + 1] < x_next:
                x_next = lim_x[i_lim + 1]
            if x_next < length and v * tau + 0.5 * a * tau * tau > x_next - s:
                tp = time_to_distance(v, a, x_next - s)
                if tp < tau:
                    tau = tp
                    ev = EV_PIECE
            # arriving above zero speed: the station may be reached without braking to it
            if v_end > 0.0 and regime != BRAKE and v * tau + 0.5 * a * tau * tau >= length - s:
                ta = time_to_distance(v, a, length - s) if length - s > 0.0 else 0.0
                if ta <= tau:
                    tau = ta
                    ev = EV_ARRIVE
            # advance the phase
            p_mg = p_el = p_dc = p_batt = i_b = u0 = 0.0
            mode = 0
            ds = v * tau + 0.5 * a * tau * tau
            f_net = 0.0 if (regime == COAST and free_roll) else meff * a + f_res + f_grad
            if f_net > 0.0 and (regime != COAST or crawl):
                step_wt += f_net * ds
                engaged = True
                if hydro:
                    # engine operating point: wheel -> axle gear -> gearbox -> converter -> engine
                    # the force comes from the step-start state (explicit Euler), the operating point
                    # from the phase's mean speed ds / tau: shaft work = wheel work F ds / efficiencies
                    t_t = f_net / (body.n_units * kf[gear])
                    w_t = kw[gear] * (v + 0.5 * a * tau)
                    if conv:
                        w_e, t_p = pump_point(t_t, w_t, y_max, tr.converter_speed_ratio_max, cy_inv, c_tr, c_trl)
                    else:
                        w_e = w_t
                        t_p = t_t
                    # the clutch / converter slips so that the engine never drops below idle
                    w_e = max(w_e, w_idle)
                    p_shaft = t_p * w_e  # into the gearbox input (the converter's pump in first gear)
                    # shift load as if the engine gave all of it: gears (so the trajectory) stay free of x
                    load = min(1.0, (p_shaft * inv_c1 + eng.aux_power_w) * inv_1mpm / (w_e * table(w_e, tq_inv, tq_t)))
                    p_ice_shaft = p_shaft
                    w_pe = 0.0
                    if hyb:
                        u0 = table(soc, bat.ocv_inv_step, ocv_t)
                        cap = table(w_e, tq_inv, av_t) * w_e
                        if ecms:
                            # the M/G power minimising fuel rate + s U_oc I (kernels.powertrain)
                            pb_lo, pb_hi = battery_window(soc, u0, tau, bat)
                            share, w_pe = ecms_share(p_shaft, w_e, cap, s_eq, pb_lo, pb_hi, u0, inv_c1, inv_1mpm,
                                                     idle_unit, eng, mg, bat)
                        else:
                            # eq. (9): the M/G takes the share x of the shaft power (through clutch C2)
                            share = min(x, 1.0) * p_shaft
                        p_mg, p_el, p_dc, p_batt, i_b, on = hybrid_power(
                            share / c2_eta if share > 0.0 else share * c2_eta, w_e, True, soc, tau, u0, mg, bat)
                        req = share / c2_eta if share > 0.0 else share * c2_eta
                        if p_mg == req:
                            p_ice_shaft = p_shaft - share
                        else:
                            p_ice_shaft = p_shaft - (p_mg * c2_eta if p_mg > 0.0 else p_mg / c2_eta)
                        if p_ice_shaft > cap and p_mg < 0.0:
                            # charging more than the engine can spare on top of traction: charge less
                            p_mg, p_el, p_dc, p_batt, i_b, on = hybrid_power(
                                min(0.0, (p_shaft - cap) * c2_eta), w_e, True, soc, tau, u0, mg, bat)
                            p_ice_shaft = p_shaft - (p_mg * c2_eta if p_mg > 0.0 else p_mg / c2_eta)
                        mode = 1 if p_mg == 0.0 else (2 if p_ice_shaft <= 0.0 else (3 if p_mg > 0.0 else 4))
                    if p_ice_shaft > 0.0:
                        p_e = (p_ice_shaft * inv_c1 + eng.aux_power_w) * inv_1mpm  # eq. (1) / (8)
                        w_eng = w_e
                    else:
                        p_e = p_idle  # pure M/G: clutch C1 open, the engine idles for the auxiliaries
                        w_eng = w_idle
                    rate = fuel_rate(eng, w_eng, p_e)
                    if w_pe > 0.0:
                        # ECMS at its pure-electric tie: pure electric for the share w_pe of the phase
                        # (time sharing; flows and fuel are the phase means, the mode the larger share's)
                        p_pe = p_shaft / c2_eta
                        pe_el, pe_dc, pe_batt = mg_chain(p_pe, w_e, True, mg)
                        p_mg += w_pe * (p_pe - p_mg)
                        p_el += w_pe * (pe_el - p_el)
                        p_dc += w_pe * (pe_dc - p_dc)
                        p_batt += w_pe * (pe_batt - p_batt)
                        i_b += w_pe * (battery_current(pe_batt, u0, bat.resistance_ohm) - i_b)
                        rate += w_pe * (idle_unit - rate)
                        if w_pe >= 0.5:
                            mode = 2
                            p_e = p_idle
                            w_eng = w_idle
                    step_cost += body.n_units * rate * tau
                    t_eng = p_e / w_eng
                else:
                    # electric traction: wheel work / efficiency from the supply, plus the auxiliaries
                    eff = drv.efficiency
                    if effort_on and drv.effmap_on == 1:
                        # the tractive-effort vehicle's efficiency map at the phase's mean speed and force
                        # (a constant map gives the constant, bit for bit)
                        eff = table2(v + 0.5 * a * tau, f_net, drv.effmap_inv_step_s_m, drv.effmap_inv_step_1_n,
                                     drv.effmap_n_efforts, effmap)
                    p_sup = f_net * (v + 0.5 * a * tau) / eff + drv.aux_power_w  # = (f_net ds / eff) / tau + aux
                    if genset:
                        step_cost += table(p_sup, de_inv, de_fuel) * tau
                        w_eng = table(p_sup, de_inv, de_speed)
                        # generator shaft torque of the whole set; a fuel map has no engine speeds (0: not known)
                        t_eng = 0.0 if effort_on else p_sup / drv.generator_efficiency / w_eng
                        e_sup += p_sup * tau
                    elif bev:
                        u0 = table(soc, bat.ocv_inv_step, ocv_t)
                        p_batt = p_sup
                        i_b = battery_current(p_batt, u0, bat.resistance_ohm)
                    else:
                        step_cost += f_net * ds / eff
                        step_cost += drv.aux_power_w * tau
                        e_sup += f_net * ds / eff + drv.aux_power_w * tau
            else:
                if f_net < 0.0:
                    step_wb -= f_net * ds
                if hyb:
                    u0 = table(soc, bat.ocv_inv_step, ocv_t)
                    g_rec = -1
                    p_in = 0.0
                    w_g = 0.0
                    if f_net < 0.0 and v0 > 0.0:
                        # recuperation (mode 6) in the gear that recuperates the most: the M/G's
                        # generated terminal power is the largest within the gearbox input torque limit and
                        # the M/G's torque, power and speed limits (the controller picks the gear while
                        # braking, not the part-load shift schedule); locked gears only, lowest gear on a
                        # tie. The point at the phase's mean speed, like traction: the braking work is F ds.
                        # Which gears are locked and within the M/G's speed: at the step-start speed.
                        v_m = v + 0.5 * a * tau
                        p_wheel = -f_net / body.n_units * v_m
                        # x in (1, 2]: the share 2 - x of what the gear could take (the friction brake the rest)
                        rec_share = max(2.0 - x, 0.0) if x > 1.0 else 1.0
                        best = 0.0
                        for g in range(n_gears):
                            w0 = kw[g] * v0
                            w_c = kw[g] * v_m
                            if w0 > mg.speed_max_rad_s or (g == 0 and w0 < tr.lockup_turbine_speed_rad_s) or w_c <= 0.0:
                                continue
                            # braking power at the gearbox input after axle and gear losses, capped by the
                            # input torque limit; what the M/G and battery cannot take, the friction brake does
                            p_g = min(p_wheel * kf[g] / kw[g], tr.input_torque_max_nm * w_c) * rec_share
                            p_gen = min(p_g * c2_eta, mg_torque_limit(w_c, mg.torque_max_nm, mg.power_max_w,
                                                                      mg.speed_max_rad_s) * w_c)
                            p_el_g = mg_electric(-p_gen, w_c, mg.loss_copper_w_per_nm2, mg.loss_iron_w_s,
                                                 mg.loss_constant_w)
                            if p_el_g < best:
                                best = p_el_g
                                g_rec = g
                                p_in = p_g
                                w_g = w_c
                    if g_rec >= 0:
                        p_mg, p_el, p_dc, p_batt, i_b, on = hybrid_power(
                            -p_in * c2_eta, w_g, True, soc, tau, u0, mg, bat)
                        if p_dc < 0.0:
                            e_rec -= body.n_units * p_dc * tau
                        mode = 6
                        if p_mg < -p_in * c2_eta:
                            p_e = ((-p_in - p_mg / c2_eta) / c1_eta + eng.aux_power_w) * inv_1mpm
                            step_cost += body.n_units * fuel_rate(eng, w_g, p_e) * tau
                        else:
                            step_cost += idle_rate * tau
                    else:
                        # coasting or standing (mode 5): clutches open, the engine idles
                        p_mg, p_el, p_dc, p_batt, i_b, on = hybrid_power(
                            0.0, w_idle, False, soc, tau, u0, mg, bat)
                        mode = 5
                        # at the SOC floor the engine drives the M/G for the electrical auxiliaries
                        p_e = p_idle - p_mg / (c1_eta * c2_eta) * inv_1mpm if on else p_idle
                        step_cost += body.n_units * fuel_rate(eng, w_idle, p_e) * tau
                elif hydro:
                    step_cost += idle_rate * tau
                else:
                    # the electric brake takes the braking force within its caps (power at the phase's
                    # highest speed); the friction brake the rest. It returns regen of its work.
                    f_e = f_net
                    if f_net < 0.0:
                        cap = simple_force_max(drv.regen_force_max_n, drv.regen_power_max_w, max(v, v + a * tau))
                        if -f_net > cap:
                            f_e = -cap
                    if genset:
                        step_cost += table(drv.aux_power_w, de_inv, de_fuel) * tau  # no recovery: the set feeds the auxiliaries
                        w_eng = table(drv.aux_power_w, de_inv, de_speed)
                        t_eng = 0.0 if effort_on else drv.aux_power_w / drv.generator_efficiency / w_eng
                        e_sup += drv.aux_power_w * tau
                    elif bev:
                        u0 = table(soc, bat.ocv_inv_step, ocv_t)
                        p_back = -drv.regen_share * f_e * (v + 0.5 * a * tau)
                        p_batt = drv.aux_power_w - p_back
                        if tau > 0.0:
                            pb_lo = battery_window(soc, u0, tau, bat)[0]
                            if p_batt < pb_lo:
                                # the battery takes no more: the friction brake takes the rest
                                f_e = f_e * (drv.aux_power_w - pb_lo) / p_back
                                p_back = drv.aux_power_w - pb_lo
                                p_batt = pb_lo
                        i_b = battery_current(p_batt, u0, bat.resistance_ohm)
                        if f_e < 0.0:
                            e_rec += p_back * tau
                            step_wrg -= f_e * ds
                    else:
                        step_cost += drv.regen_share * f_e * ds
                        step_cost += drv.aux_power_w * tau
                        e_sup += drv.aux_power_w * tau + drv.regen_share * f_e * ds
                        if f_e < 0.0:
                            e_rec -= drv.regen_share * f_e * ds
                            step_wrg -= f_e * ds
            if bev:
                # the battery is the supply: chemical energy U_oc I is the cost
                soc -= i_b * tau / bat.capacity_as
                step_cost += u0 * i_b * tau
                e_sup += p_batt * tau
                e_batt += p_batt * tau
                e_i += i_b * tau
                e_chem += u0 * i_b * tau
            if hyb:
                if mode0 < 0:
                    mode0 = mode
                soc -= i_b * tau / bat.capacity_as
                e_mg += p_mg * tau
                e_el += p_el * tau
                e_dc += p_dc * tau
                e_batt += p_batt * tau
                e_i += i_b * tau
                e_chem += u0 * i_b * tau
            step_wres += f_res * ds
            step_wgrad += f_grad * ds
            s += ds
            v += a * tau
            tau_rem -= tau
            if ev == EV_SCR:
                regime = COAST
            elif ev == EV_CURVE:
                regime = BRAKE
                coasting_in = False
                floating = False
            elif ev == EV_COAST_IN and foot[j_in] == 1.0:
                # a coasting point ahead of a steep descent: roll freely from here to its foot at least,
                # braking only at the limit (kernels.coasting.build_descent_locus)
                regime = COAST
                floating = True
                float_until = tgt_x[j_in]
            elif ev == EV_COAST_IN:
                regime = COAST
                coasting_in = True
                floating = False
            elif ev == EV_HOLD:
                v = vcap
                floating = False
                regime = CRUISE if s <= s_cr else COAST
                decided = decided or s > s_cr
            elif ev == EV_VB and coasting_in and cv[j_act] > tgt_v[j_act]:
                # the end of a coasting curve on a drop's braking curve: brake along it into the drop
                coasting_in = False
                v = cv[j_act]
                regime = BRAKE
            elif ev == EV_VB:
                coasting_in = False
                v = tgt_v[j_act]
                # the station: on its braking curve (a = -d there), or at rest; an arrival speed
                # reached short of it off the curve (a steep climb) runs on
                if j_act == n_tgt - 1 and (tgt_v[j_act] <= 0.0 or a == -d_act):
                    arrived = True
                    break
                regime = CRUISE if s <= s_cr else COAST
                decided = decided or s > s_cr
            elif ev == EV_ARRIVE:
                s = length
                arrived = True
                break
            elif ev == EV_ZERO:
                v = 0.0
                regime = ACCEL
            elif ev == EV_LOCKUP:
                v = v_lock
                locked_up = True
            elif ev == EV_PIECE:
                s = x_next  # exactly on the boundary, so the pointers below move on
                if i_grd + 1 < n_grd and grd_x[i_grd + 1] <= s + EPS_X:
                    while i_grd + 1 < n_grd and grd_x[i_grd + 1] <= s + EPS_X:
                        i_grd += 1
                    cos_g = 1.0 / math.sqrt(1.0 + grd_g[i_grd] * grd_g[i_grd])
                    f_grad = body.mass_kg * body.gravity_m_s2 * grd_g[i_grd] * cos_g
                    f_res = body.res_const_n * cos_g + body.res_linear_n_s_m * v0 + body.res_quad_n_s2_m2 * v0 * v0
                    a_trac = (f_max - f_res - f_grad) * inv_meff
                while i_lim + 1 < n_lim and lim_x[i_lim + 1] <= s + EPS_X:
                    i_lim += 1
                if regime == CRUISE and v < min(v_d, lim_v[i_lim]) - EPS_V:
                    if s <= s_cr:
                        regime = ACCEL  # T2 where a higher limit starts
                    else:
                        decided = True
            if tau_rem <= 1e-12:
                break
        if stalled:
            status = STALL
            break
        dt = 1.0 - tau_rem
        if k < n_rec:
            step_ds = s - s0
            rec[REC_T, k] = t
            rec[REC_S, k] = s0
            rec[REC_V, k] = v0
            rec[REC_A, k] = (v - v0) / dt if dt > 0.0 else 0.0
            rec[REC_GEAR, k] = gear + 1 if hydro else 0
            rec[REC_REGIME, k] = regime0
            rec[REC_W_ENG, k] = w_eng
            rec[REC_T_ENG, k] = t_eng
            rec[REC_FUEL_RATE, k] = step_cost / dt if dt > 0.0 else 0.0
            rec[REC_F_TRAC, k] = step_wt / step_ds if step_ds > 0.0 else 0.0
            rec[REC_F_BRAKE, k] = step_wb / step_ds if step_ds > 0.0 else 0.0
            rec[REC_DT, k] = dt
            rec[REC_F_RES, k] = step_wres / step_ds if step_ds > 0.0 else f_res
            rec[REC_F_GRAD, k] = step_wgrad / step_ds if step_ds > 0.0 else f_grad
            rec[REC_SOC, k] = soc_step if (hyb or bev) else 0.0
            rec[REC_MODE, k] = max(mode0, 0)
            inv_dt = 1.0 / dt if dt > 0.0 else 0.0
            rec[REC_P_MG, k] = e_mg * inv_dt
            rec[REC_P_MG_EL, k] = e_el * inv_dt
            rec[REC_P_DC, k] = e_dc * inv_dt
            rec[REC_P_BATT, k] = e_batt * inv_dt
            rec[REC_I_BATT, k] = e_i * inv_dt
            rec[REC_P_CHEM, k] = e_chem * inv_dt
            rec[REC_P_SUPPLY, k] = e_sup * inv_dt
            rec[REC_F_REGEN, k] = step_wrg / step_ds if step_ds > 0.0 else 0.0
        if s > length + 1e-3:
            status = OVERRUN  # passed the stop: a planner bug, never a result
            break
        cost += step_cost
        w_trac += step_wt
        w_brake += step_wb
        t += dt
        k += 1
        if arrived:
            status = OK
            break
    return RunTotals(status, t, cost, w_trac, w_brake, k, s, soc, e_rec)


@jit
def simulate(veh, sec, length, p_va, s_cr, q, x, soc0, max_steps, rec):
    """Simulate one subsection.

    Parameters: ``veh`` the vehicle record (``kernels.params``: ``SimpleParams``, ``DieselParams`` or
    ``HybridParams``) and ``sec`` the section tuple of ``fastrail.kernels.pack``; ``length`` [m];
    ``p_va`` desired-speed fraction; ``s_cr`` cruise end [m] (``NO_COAST`` never coasts); ``q``
    braking-force factor; ``x`` boosting factor of eq. (9) in [-1, 2] and ``soc0`` the starting
    state of charge (hybrid and battery-electric only; ignored otherwise) -- x in (1, 2] is a hybrid
    that drives as at x = 1 and recuperates only the share 2 - x of what it could (the friction
    brake takes the rest: the SOC balance on a long descent); ``rec`` a (NREC, n) array filled
    per step when n > 0.

    Returns a :class:`~fastrail.kernels.params.RunTotals` (its ``cost``: fuel [kg] or energy [J] by
    family, see ``kernels.params``).
    """
    return simulate_from(borrowed(veh), borrowed(sec), length, p_va, s_cr, q, x, soc0, max_steps, rec, rec, rec)


@jit
def run(veh, sec, length, p_va, s_cr, q, x, soc0, max_steps):
    """``simulate`` without a trajectory record."""
    empty = np.empty((NREC, 0))
    return simulate_from(borrowed(veh), borrowed(sec), length, p_va, s_cr, q, x, soc0, max_steps, empty, empty, empty)


@jit
def run_from(veh, sec, length, p_va, s_cr, q, x, soc0, max_steps, start, keep):
    """``simulate_from`` without a trajectory record: the searches' restart of a run (``kernels.search``)."""
    return simulate_from(borrowed(veh), borrowed(sec), length, p_va, s_cr, q, x, soc0, max_steps, np.empty((NREC, 0)), start,
                         keep)
