"""Dynamic programming on a distance x kinetic-energy grid: the global-optimum reference.

Stage i is the interval [s_i, s_i + ds] of one subsection; the state is a node of the grid
e_k = k de of e = v^2 (speeds v_k = sqrt(e_k)). A transition j -> k over a stage runs at
constant acceleration a = (e_k - e_j) / (2 ds) and takes dt = 2 ds / (v_j + v_k). A grid uniform
in v^2 (not in v) makes the resolution of the acceleration, de / (2 ds), the same at every speed,
so that gentle phases (coasting, slow decelerations) are as well resolved at 30 m/s as at 3 m/s.

The transitions are stage-independent (flat arrays, ``t`` = ``off[j] + k - klo[j]``); what a
stage adds is its static force (rolling resistance and gradient, averaged over the stage) and its
speed limit. Stages that share a static force share one row of fuel costs, computed once by
:func:`transition_fuel` (independent of the time price); the price only enters :func:`solve`,
whose inner loop is two loads, an add and a compare per transition.

The vehicle model is the step kernels' (``kernels.section``): wheel force -> axle gear -> gearbox
(ratio, efficiency) -> torque converter in first gear below lock-up -> clutch C -> engine with the auxiliaries
of eq. (1) and the Willans fuel map; the engine idles when the wheels ask for no force. The
operating point of a transition is taken at its time-mean speed (v_j + v_k) / 2 (midpoint rule in
time). The gear is the cheapest one able to give the force at that speed, with the engine between
idle and its maximum speed: a relaxation of the heuristic's shift schedule.
"""

import math

import numpy as np

from ._jit import jit
from .borrow import borrowed
from .codes import SRC_GENSET
from .families import FAMILY_HYDRO, family_of, has_effort_curve
from .powertrain import (clamp_input_torque, engine_power, fuel_rate, pump_point, simple_force_max, table, table2,
                         traction_force_max)

INF = np.inf
KERNEL_STEP_S = 1.0  # the step of kernels.section: its traction limit lags the speed by up to this


@jit
def diesel_rate(f, v, body, eng, tr, kw, kf, av_t, ct_t, c_tr, c_trl):
    """(fuel rate of the whole vehicle [kg/s], gear) giving wheel force ``f`` > 0 at speed ``v``
    in the cheapest gear able to (inf, -1 if none): the step kernel's traction branch per gear.
    ``body``, ``eng``, ``tr``: the vehicle record's sub-records; the tables its arrays."""
    n_units = body.n_units
    w_idle, w_max = eng.idle_speed_rad_s, eng.max_speed_rad_s
    w_lock = tr.lockup_turbine_speed_rad_s
    cy_inv = tr.converter_y_inv_step
    cy_end = c_tr.shape[0] - 1
    y_max = cy_end / cy_inv
    best = INF
    best_g = -1
    for g in range(kw.shape[0]):
        w_t = kw[g] * v
        conv = g == 0 and w_t < w_lock
        if conv:
            t_in = table(w_t, tr.converter_torque_inv_step_s_rad, ct_t)
        else:
            # a locked gear turns the engine at w_t: between idle (no slipping clutch) and maximum
            if w_t < w_idle or w_t > w_max:
                continue
            t_in = clamp_input_torque(table(w_t, eng.full_load_inv_step_s_rad, av_t), w_t, w_max,
                                      tr.input_torque_max_nm)
        if f > min(body.adhesion_force_max_n, n_units * t_in * kf[g]) * (1.0 + 1e-12):  # at full load up to rounding
            continue
        t_t = f / (n_units * kf[g])
        if conv:
            w_e, t_p = pump_point(t_t, w_t, y_max, tr.converter_speed_ratio_max, cy_inv, c_tr, c_trl)
        else:
            w_e = w_t
            t_p = t_t
        w_e = max(w_e, w_idle)
        p_e = engine_power(t_p / tr.clutch_efficiency, w_e, eng)  # through clutch C, as the step kernel
        rate = n_units * fuel_rate(eng, w_e, p_e)
        if rate < best:
            best = rate
            best_g = g
    return best, best_g


@jit
def diesel_force_max(v, body, eng, tr, kw, kf, av_t, ct_t):
    """Largest wheel force of the vehicle at speed ``v`` in any gear :func:`diesel_rate` may use [N]."""
    w_idle, w_max = eng.idle_speed_rad_s, eng.max_speed_rad_s
    best = 0.0
    for g in range(kw.shape[0]):
        w_t = kw[g] * v
        if g == 0 and w_t < tr.lockup_turbine_speed_rad_s:
            t_in = table(w_t, tr.converter_torque_inv_step_s_rad, ct_t)
        elif w_t < w_idle or w_t > w_max:
            continue
        else:
            t_in = clamp_input_torque(table(w_t, eng.full_load_inv_step_s_rad, av_t), w_t, w_max,
                                      tr.input_torque_max_nm)
        best = max(best, min(body.adhesion_force_max_n, body.n_units * t_in * kf[g]))
    return best


@jit
def traction_envelope(veh, v):
    """Traction force limit [N] at each speed of ``v`` (the simple family's caps and effort curve, or
    the diesel's best gear); ``veh`` a vehicle record (``kernels.params``)."""
    veh = borrowed(veh)  # the helpers below take its tables once per speed (kernels.borrow)
    body, eng, tr, drv = veh.body, veh.engine, veh.transmission, veh.drive
    kw, kf, av_t, ct_t = veh.gear_turbine_speed, veh.gear_wheel_force, veh.available_torque_nm, \
        veh.converter_turbine_torque_nm
    out = np.empty(v.shape[0])
    for i in range(v.shape[0]):
        if family_of(veh) >= FAMILY_HYDRO:
            out[i] = diesel_force_max(v[i], body, eng, tr, kw, kf, av_t, ct_t)
        elif has_effort_curve(veh):
            out[i] = traction_force_max(drv, veh.effort_force_n, v[i])
        else:
            out[i] = simple_force_max(drv.force_max_n, drv.power_max_w, v[i])
    return out


@jit
def transition_fuel(veh, f_static, ds, a, dt, vm, f_dyn, out, gear):
    """Fuel [kg] (simple vehicle on the wire: energy [J]; a generator set's: fuel [kg]) of every
    transition under static force ``f_static`` [N]; inf where infeasible. Also the gear (0-based, -1:
    none / simple vehicle).

    ``a``, ``dt``, ``vm``, ``f_dyn`` per transition: acceleration, duration, time-mean speed and the
    wheel force less the static part (m_eff a + speed-dependent resistance, averaged over the stage).
    Feasible: traction F > 0 within the traction limit and |a| <= the comfort limit; F <= 0 with
    a >= -braking deceleration (the brake supplies -F). The diesel's operating point is at the
    time-mean speed; where F exceeds the limit there, at the speed one kernel step (1 s) earlier,
    at most the slower end of the transition: the step kernel's explicit Euler takes the limit at
    its step-start speed, up to 1 s earlier, and the DP must not be stricter than the heuristic.
    The simple vehicle's limit, falling with speed, is taken at that speed.
    """
    veh = borrowed(veh)  # the helpers below take its tables once per transition (kernels.borrow)
    body, eng, tr, drv = veh.body, veh.engine, veh.transmission, veh.drive
    kw, kf, av_t, ct_t = veh.gear_turbine_speed, veh.gear_wheel_force, veh.available_torque_nm, \
        veh.converter_turbine_torque_nm
    c_tr, c_trl = veh.converter_torque_ratio, veh.converter_tr_capacity
    hydro = family_of(veh) >= FAMILY_HYDRO
    amax, bdec = body.accel_max_m_s2, body.brake_decel_m_s2
    idle_rate = 0.0
    # fuel from a generator-set table over supply power, as the step kernel: the diesel-electric, and
    # the diesel tractive-effort vehicle (the same tables over engine power)
    genset = not hydro and drv.supply == SRC_GENSET
    aux_rate = table(drv.aux_power_w, drv.genset_inv_step_1_w, veh.genset_fuel_kg_s)
    if hydro:
        w_idle = eng.idle_speed_rad_s
        idle_rate = body.n_units * fuel_rate(eng, w_idle, engine_power(0.0, w_idle, eng))
    for t in range(a.shape[0]):
        f = f_dyn[t] + f_static
        cost = INF
        g = -1
        if dt[t] < INF:
            if f > 0.0:
                if abs(a[t]) <= amax:
                    # beyond the limit at the time-mean speed, the limit one kernel step earlier
                    # counts (the step kernel takes it at the step-start speed, up to 1 s before)
                    v_lo = max(vm[t] - 0.5 * abs(a[t]) * dt[t], vm[t] - abs(a[t]) * KERNEL_STEP_S)
                    if hydro:
                        rate, g = diesel_rate(f, vm[t], body, eng, tr, kw, kf, av_t, ct_t, c_tr, c_trl)
                        if g < 0:
                            rate, g = diesel_rate(f, v_lo, body, eng, tr, kw, kf, av_t, ct_t, c_tr, c_trl)
                        cost = rate * dt[t]
                    else:
                        cap = traction_force_max(drv, veh.effort_force_n, v_lo) if has_effort_curve(veh) else \
                            simple_force_max(drv.force_max_n, drv.power_max_w, v_lo)
                        if f <= cap * (1.0 + 1e-12):
                            eff = drv.efficiency
                            if has_effort_curve(veh) and drv.effmap_on == 1:  # its map at the time-mean speed
                                eff = table2(vm[t], f, drv.effmap_inv_step_s_m, drv.effmap_inv_step_1_n,
                                             drv.effmap_n_efforts, veh.efficiency_map)
                            cost = f * ds / eff
                            if genset:  # a diesel's fuel map at engine power = wheel power / eff + aux
                                cost = table(f * vm[t] / eff + drv.aux_power_w, drv.genset_inv_step_1_w,
                                             veh.genset_fuel_kg_s) * dt[t]
            elif a[t] >= -bdec:
                cost = idle_rate * dt[t] if hydro else drv.regen_share * f * ds
                if genset:  # the engine drives the auxiliaries alone
                    cost = aux_rate * dt[t]
        out[t] = cost
        gear[t] = g


@jit
def solve(lam, fuel, dt, klo, khi, off, gid, j_in, j_out, theta, e_c, value, policy):
    """Backward DP over the stages for time price ``lam``: cost = fuel + lam * dt.

    ``fuel`` (n_static, n_transitions) from :func:`transition_fuel`; ``gid[i]`` the static row
    of stage i. Speed limits: on stage i the start node j <= ``j_in[i]``, the end node
    k <= ``j_out[i]``, and where a limit changes inside the stage (at the fraction ``theta[i]`` > 0
    of it) also (1 - theta) j + theta k <= ``e_c[i]`` (v^2 at the change, in grid steps).
    ``value`` (n_nodes,) work space; ``policy`` (n_stages, n_nodes) receives the next node.
    Start and end at rest (node 0). Returns (cost, fuel, time) of the optimal path from rest.
    """
    n_st = gid.shape[0]
    n_nodes = value.shape[0]
    n_u = fuel.shape[0]
    n_t = dt.shape[0]
    # price each static row once: the inner loop then adds one number to the cost-to-go
    priced = np.empty((n_u, n_t))
    for u in range(n_u):
        for t in range(n_t):
            priced[u, t] = fuel[u, t] + lam * dt[t]
    nxt = np.full(n_nodes, INF)
    nxt[0] = 0.0
    for i in range(n_st - 1, -1, -1):
        u = gid[i]
        th = theta[i]
        for j in range(n_nodes):
            value[j] = INF
            policy[i, j] = -1
        j_hi = min(j_in[i], n_nodes - 1) if i > 0 else 0  # the first stage leaves from rest
        for j in range(j_hi + 1):
            lo = klo[j]
            hi = min(khi[j], j_out[i])
            if th > 0.0:
                hi = min(hi, int(math.floor((e_c[i] - (1.0 - th) * j) / th + 1e-9)))
            o = off[j] - lo
            best = INF
            bk = -1
            for k in range(lo, hi + 1):
                c = priced[u, o + k] + nxt[k]
                if c < best:
                    best = c
                    bk = k
            value[j] = best
            policy[i, j] = bk
        for j in range(n_nodes):
            nxt[j] = value[j]
    total_fuel = 0.0
    total_time = 0.0
    j = 0
    for i in range(n_st):
        k = policy[i, j]
        if k < 0:
            return INF, INF, INF
        t = off[j] + k - klo[j]
        total_fuel += fuel[gid[i], t]
        total_time += dt[t]
        j = k
    return nxt[0], total_fuel, total_time
