"""The model's steady full-load tractive effort at the wheel F(v) of a hydro-mechanic vehicle (or of
a hybrid's engine side), to hold against a timetable tool's curve such as DB's FBS.

The force is the one the step kernel (``kernels/section.py``) takes as its traction limit, from the
same packed record and the same kernel helpers: the engine on its full-load curve less the
auxiliaries of eq. (1), through the converter in first gear below lock-up (its full-load turbine
torque table) or the locked gear, the gearbox input torque limit, gearbox and axle efficiencies,
and the adhesion cap. The gear is the one a full-load acceleration from rest holds at ``v``: up one
gear each time the input speed reaches the full-load upshift speed (the kernel's own rule when the
clutch closes at full load). In a run the kernel decides the shift on the previous step's speed, so
it shifts up to one step (< 1 s) later than this steady curve.
"""

import numpy as np

from ..errors import FastrailError
from ..kernels.pack import pack_vehicle
from ..kernels.powertrain import clamp_input_torque, table

KINDS = ("hydro-mechanic", "hybrid")


def full_load_gear(record, v_m_s):
    """0-based gear a full-load acceleration holds at each speed.

    Parameters
    ----------
    record : a hydro-mechanic kernel record (``kernels.pack.pack_vehicle``)
    v_m_s : numpy.ndarray
        Speeds [m/s].
    """
    kw, up = record.gear_turbine_speed, record.transmission.upshift_full_rad_s
    gears = np.zeros(np.shape(v_m_s), dtype=np.int64)
    for g in range(kw.shape[0] - 1):
        gears += (gears == g) & (kw[g] * np.asarray(v_m_s) >= up)
    return gears


def full_load_effort_n(vehicle, v_m_s):
    """Steady full-load tractive effort at the wheel of the whole vehicle [N] and the gear (0-based).

    Parameters
    ----------
    vehicle : HydroMechanicVehicle or HybridVehicle
        For a hybrid, the engine side alone (the M/G's boost is not part of the kernel's traction
        limit either).
    v_m_s : float or array_like
        Speeds >= 0 [m/s].

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        Force [N] and gear at each speed.
    """
    if getattr(vehicle, "kind", None) not in KINDS:
        raise FastrailError(f"vehicle must be of kind {' or '.join(KINDS)}, got {getattr(vehicle, 'kind', vehicle)!r}")
    v = np.atleast_1d(np.asarray(v_m_s, dtype=np.float64))
    if not np.all(np.isfinite(v)) or np.any(v < 0.0):
        raise FastrailError("v_m_s: speeds must be finite and >= 0 m/s")
    rec = pack_vehicle(vehicle)
    body, eng, tr = rec.body, rec.engine, rec.transmission
    kw, kf = rec.gear_turbine_speed, rec.gear_wheel_force
    gears = full_load_gear(rec, v)
    force = np.empty_like(v)
    for i, (vi, g) in enumerate(zip(v, gears)):
        w_t = kw[g] * vi
        if g == 0 and w_t < tr.lockup_turbine_speed_rad_s:
            t_in = table(w_t, tr.converter_torque_inv_step_s_rad, rec.converter_turbine_torque_nm)
        else:
            w_e = max(w_t, eng.idle_speed_rad_s)
            t_in = clamp_input_torque(table(w_e, eng.full_load_inv_step_s_rad, rec.available_torque_nm), w_e,
                                      eng.max_speed_rad_s, tr.input_torque_max_nm)
        force[i] = min(body.adhesion_force_max_n, body.n_units * t_in * kf[g])
    return force, gears
