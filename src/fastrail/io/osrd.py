"""OSRD rolling stock (railjson, JSON) -> :class:`~fastrail.TractiveEffortVehicle`.

Source: OSRD (github.com/OpenRailAssociation/osrd), ``editoast/editoast_schemas/src/rolling_stock/``
(``rolling_stockdocuments.rs``, ``effort_curves.rs``, ``rolling_resistance.rs``, ``gamma.rs``) and
the example files ``tests/data/rolling_stocks/*.json`` (railjson_version 3.x)::

    mass [kg], inertia_coefficient [-], max_speed [m/s], comfort_acceleration [m/s^2],
    const_gamma [m/s^2]  (older files: gamma {type: CONST, value [m/s^2]}),
    rolling_resistance {type: davis, A [N], B [N s/m], C [N s^2/m^2]},
    effort_curves {default_mode, modes {<mode>: {is_electric, default_curve {speeds [m/s],
                   max_efforts [N]}, curves [...]}}}

Read: the default curve of the default mode (or of ``mode=``); the conditional curves (comfort,
electrical profile, power restriction) are not used. ``is_electric`` must be true or false but
changes nothing: the vehicle's energy is its traction work / efficiency either way (default
efficiency 1, no regeneration: OSRD's rolling stock gives neither). The other railjson fields
(length, loading gauge, signalling systems, ETCS brake parameters, ...) are accepted and not used.
Early OSRD versions documented the Davis coefficients in kN and km/h; current files, and these
readers, use N, N s/m and N s^2/m^2.
"""

from ..vehicles.resistance import Davis
from ..vehicles.tractive_effort import TractiveEffortVehicle
from .documents import Doc, load_document

_KEYS = {"id", "name", "label", "railjson_version", "version", "locked", "metadata", "effort_curves",
         "base_power_class", "length", "max_speed", "startup_time", "startup_acceleration", "comfort_acceleration",
         "gamma", "const_gamma", "etcs_brake_params", "inertia_coefficient", "mass", "rolling_resistance",
         "loading_gauge", "power_restrictions", "energy_sources", "electrical_power_startup_time",
         "raise_pantograph_time", "supported_signaling_systems", "primary_category", "other_categories", "liveries"}
_REQUIRED = ("mass", "inertia_coefficient", "rolling_resistance", "max_speed", "effort_curves")


def read_osrd_rolling_stock(path, mode=None):
    """A :class:`~fastrail.TractiveEffortVehicle` from an OSRD railjson rolling-stock JSON file.

    Parameters
    ----------
    path : str or path
        The JSON file.
    mode : str, optional
        The traction mode of ``effort_curves.modes`` (default: ``effort_curves.default_mode``, or
        the only mode).

    Returns
    -------
    TractiveEffortVehicle
    """
    return osrd_rolling_stock_from_dict(load_document(path), str(path), mode=mode)


def osrd_rolling_stock_from_dict(doc, where="rolling stock", mode=None):
    """Build the vehicle from the parsed content of an OSRD rolling-stock file."""
    d = Doc(where)
    d.table(doc, "", _KEYS, required=_REQUIRED)
    mass = d.number(doc["mass"], "mass", "kg", 1000.0, 1e8)
    rot = d.number(doc["inertia_coefficient"], "inertia_coefficient", "-", 1.0, 2.0)
    v_max = d.number(doc["max_speed"], "max_speed", "m/s", 1.0, 150.0)
    accel = float("inf")
    if doc.get("comfort_acceleration") is not None:
        accel = d.number(doc["comfort_acceleration"], "comfort_acceleration", "m/s^2", 0.0, 5.0, lo_open=True)
    brake = None
    if "const_gamma" in doc:
        brake = d.number(doc["const_gamma"], "const_gamma", "m/s^2", 0.05, 5.0)
    if "gamma" in doc:
        g = d.table(doc["gamma"], "gamma", {"type", "value"}, required=("type", "value"))
        d.text(g["type"], "gamma.type", ("CONST",))
        value = d.number(g["value"], "gamma.value", "m/s^2", 0.05, 5.0)
        if brake is not None and value != brake:
            raise d.fail("gamma.value", f"= {value:g} contradicts const_gamma = {brake:g} [m/s^2]")
        brake = value
    if brake is None:
        raise d.fail("", "missing key const_gamma (the constant braking deceleration [m/s^2])")
    rr = d.table(doc["rolling_resistance"], "rolling_resistance", {"type", "A", "B", "C"},
                 required=("type", "A", "B", "C"))
    d.text(rr["type"], "rolling_resistance.type", ("davis",))
    davis = Davis(d.number(rr["A"], "rolling_resistance.A", "N", 0.0, 1e7),
                  d.number(rr["B"], "rolling_resistance.B", "N s/m", 0.0, 1e7),
                  d.number(rr["C"], "rolling_resistance.C", "N s^2/m^2", 0.0, 1e7))
    ec = d.table(doc["effort_curves"], "effort_curves", {"modes", "default_mode"}, required=("modes",))
    modes = d.table(ec["modes"], "effort_curves.modes")
    if not modes:
        raise d.fail("effort_curves.modes", "holds no traction mode")
    if mode is None:
        if ec.get("default_mode") is not None:
            mode = d.text(ec["default_mode"], "effort_curves.default_mode")
        elif len(modes) == 1:
            mode = next(iter(modes))
        else:
            raise d.fail("effort_curves.default_mode", f"missing; choose one of {', '.join(modes)} with mode=...")
    if mode not in modes:
        raise d.fail("effort_curves.modes", f"has no mode {mode!r}; modes: {', '.join(modes)}")
    mkey = f"effort_curves.modes.{mode}"
    m = d.table(modes[mode], mkey, {"curves", "default_curve", "is_electric"}, required=("default_curve",))
    if "is_electric" in m and not isinstance(m["is_electric"], bool):
        raise d.fail(f"{mkey}.is_electric", f"must be true or false, got {m['is_electric']!r}")
    d.array(m.get("curves", []), f"{mkey}.curves")
    ckey = f"{mkey}.default_curve"
    c = d.table(m["default_curve"], ckey, {"speeds", "max_efforts"}, required=("speeds", "max_efforts"))
    speeds = d.array(c["speeds"], f"{ckey}.speeds", min_len=1)
    efforts = d.array(c["max_efforts"], f"{ckey}.max_efforts", min_len=1)
    if len(speeds) != len(efforts):
        raise d.fail(ckey, f"speeds and max_efforts must have the same length ({len(speeds)} != {len(efforts)})")
    curve = []
    for i, (v, f) in enumerate(zip(speeds, efforts)):
        v = d.number(v, f"{ckey}.speeds[{i}]", "m/s", 0.0, 150.0)
        if curve and v <= curve[-1][0]:
            raise d.fail(f"{ckey}.speeds[{i}]", f"speeds must be strictly increasing: {v:g} m/s follows "
                                                f"{curve[-1][0]:g} m/s")
        curve.append((v, d.number(f, f"{ckey}.max_efforts[{i}]", "N", 0.0, 1e8)))
    name = doc.get("name", "osrd")
    return d.build(TractiveEffortVehicle, mass_kg=mass, rot_factor=rot, effort_curve=tuple(curve),
                   brake_decel_m_s2=brake, resistance=davis, speed_max_m_s=v_max, accel_max_m_s2=accel,
                   name=name if isinstance(name, str) else "osrd")
