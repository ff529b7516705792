"""railtoolkit rolling stock and running paths (YAML, schema version 2022.05, as TrainRuns.jl reads them).

Sources: the railtoolkit schema (github.com/railtoolkit/schema, ``src/rolling-stock.json``,
``src/running-path.json``, version 2022.05) and TrainRuns.jl (github.com/railtoolkit/TrainRuns.jl,
``src/constructors.jl``: ``Train(file)`` and ``Path(file)``; examples in ``test/data/trains`` and
``test/data/paths``). Later schema versions (2024.07: resistance and traction objects in kN,
characteristic sections as mappings) are refused with a message saying so.

Rolling stock (``schema: https://railtoolkit.org/schema/rolling-stock.json``)::

    trains:   [{id, name, formation: [vehicle id, ...]}]
    vehicles: [{id, name, vehicle_type: traction unit | multiple unit | passenger | freight,
                mass [t], load_limit [t], mass_traction [t], speed_limit [km/h],
                a_braking [m/s^2, negative], rotation_mass [-],
                base_resistance, rolling_resistance, air_resistance [permille],
                tractive_effort: [[v km/h, F N], ...]}]

The train is built as TrainRuns.jl builds it: the mass is every vehicle's mass plus its load
limit; the top speed the lowest ``speed_limit``; braking, the effort curve and the traction
unit's resistance (Wende) come from the one traction or multiple unit; wagons add Sauthoff's
resistance (passenger trains: any passenger coach or multiple unit) or Strahl's (freight) with
the mean of their coefficients, on their loaded mass; the traction unit's resistance acts on its
empty mass. Defaults as in TrainRuns.jl: ``a_braking`` -0.375 m/s^2 (passenger) or -0.225 m/s^2
(freight), ``rotation_mass`` 1.09 (traction unit) and 1.06 (wagons), resistances 0. Where
TrainRuns.jl differs: ``mass_traction`` defaults to the whole mass (all axles driven),
``tractive_effort`` and a ``speed_limit`` are required, and a formation with more than one
traction unit is refused (TrainRuns.jl warns and uses the first).

Running path (``schema: https://railtoolkit.org/schema/running-path.json``)::

    paths: [{id, name, characteristic_sections: [[s m, v_limit km/h, resistance permille], ...],
             points_of_interest: [[s m, label, front | rear], ...]}]

Each characteristic section runs from its position to the next one's (the last row marks the
end); its path resistance is read as the gradient (permille, positive uphill; curve resistance
expressed as a gradient is part of it in railtoolkit's model). The line is one run from the first
to the last position (``return_journey = False``); with ``stops="points_of_interest"`` the train
also stops at every point of interest (named by its label).
"""

from collections import Counter
from fractions import Fraction

from ..errors import FastrailError
from ..vehicles.resistance import Composite, Sauthoff, Strahl, Wende
from ..vehicles.tractive_effort import TractiveEffortVehicle
from ..track import Track
from .documents import Doc, load_document

ROLLING_STOCK_SCHEMA = "https://railtoolkit.org/schema/rolling-stock.json"
RUNNING_PATH_SCHEMA = "https://railtoolkit.org/schema/running-path.json"
SCHEMA_VERSION = "2022.05"

_TOP_TRAIN = {"schema", "schema_version", "trains", "vehicles"}
_TRAIN_KEYS = {"id", "name", "UUID", "formation", "description"}
_VEHICLE_KEYS = {"id", "name", "UUID", "picture", "description", "power_type", "vehicle_type", "length", "mass",
                 "load_limit", "mass_traction", "speed_limit", "a_braking", "rotation_mass", "base_resistance",
                 "rolling_resistance", "air_resistance", "tractive_effort"}
_VEHICLE_TYPES = ("traction unit", "multiple unit", "passenger", "freight")
_TOP_PATH = {"schema", "schema_version", "paths"}
_PATH_KEYS = {"id", "name", "UUID", "description", "characteristic_sections", "points_of_interest"}
KMH = 3.6  # km/h per m/s: the files' speeds are divided by it


def read_railtoolkit_train(path, train_id=None):
    """A :class:`~fastrail.TractiveEffortVehicle` from a railtoolkit rolling-stock YAML file (2022.05).

    Parameters
    ----------
    path : str or path
        The YAML (or JSON) file.
    train_id : str, optional
        The train of ``trains`` to read (default: the only one).

    Returns
    -------
    TractiveEffortVehicle
    """
    return railtoolkit_train_from_dict(load_document(path), str(path), train_id=train_id)


def read_railtoolkit_path(path, path_id=None, stops="ends"):
    """A :class:`~fastrail.Track` from a railtoolkit running-path YAML file (2022.05).

    Parameters
    ----------
    path : str or path
        The YAML (or JSON) file.
    path_id : str, optional
        The path of ``paths`` to read (default: the only one).
    stops : str
        ``"ends"``: one run from the first to the last position; ``"points_of_interest"``: stop
        at every point of interest too.

    Returns
    -------
    Track
    """
    return railtoolkit_path_from_dict(load_document(path), str(path), path_id=path_id, stops=stops)


def _check_schema(d, doc, schema):
    if doc["schema"] != schema:
        raise d.fail("schema", f"must be {schema!r}, got {doc['schema']!r}")
    version = doc["schema_version"]
    if isinstance(version, float) and f"{version:.2f}" == SCHEMA_VERSION:  # unquoted 2022.05 in YAML
        version = SCHEMA_VERSION
    if version != SCHEMA_VERSION:
        raise d.fail("schema_version", f"fastrail reads railtoolkit schema version {SCHEMA_VERSION!r} (as TrainRuns.jl "
                                       f"does), got {version!r}")


def _pick(d, items, key, wanted, what):
    ids = []
    for i, item in enumerate(items):
        d.table(item, f"{key}[{i}]")
        ids.append(item.get("id"))
    if wanted is None:
        if len(items) != 1:
            raise d.fail(key, f"holds {len(items)} {what}s ({', '.join(map(str, ids))}); choose one with "
                              f"{what}_id=...")
        return 0
    if wanted not in ids:
        raise d.fail(key, f"has no {what} with id {wanted!r}; ids: {', '.join(map(str, ids))}")
    return ids.index(wanted)


def railtoolkit_train_from_dict(doc, where="rolling stock", train_id=None):
    """Build the vehicle from the parsed content of a railtoolkit rolling-stock file."""
    d = Doc(where)
    d.table(doc, "", _TOP_TRAIN, required=("schema", "schema_version", "trains", "vehicles"))
    _check_schema(d, doc, ROLLING_STOCK_SCHEMA)
    trains = d.array(doc["trains"], "trains", min_len=1)
    k = _pick(d, trains, "trains", train_id, "train")
    tkey = f"trains[{k}]"
    train = d.table(trains[k], tkey, _TRAIN_KEYS, required=("id", "formation"))
    formation = d.array(train["formation"], f"{tkey}.formation", min_len=1)
    for i, vid in enumerate(formation):
        d.text(vid, f"{tkey}.formation[{i}]")
    vehicles = {}
    for i, v in enumerate(d.array(doc["vehicles"], "vehicles", min_len=1)):
        key = f"vehicles[{i}]"
        d.table(v, key, _VEHICLE_KEYS, required=("id", "vehicle_type", "mass"))
        vid = d.text(v["id"], f"{key}.id")
        if vid in vehicles:
            raise d.fail(f"{key}.id", f"{vid!r} is given twice")
        d.text(v["vehicle_type"], f"{key}.vehicle_type", _VEHICLE_TYPES)
        vehicles[vid] = (key, v)
    counts = Counter(formation)
    for vid in counts:
        if vid not in vehicles:
            raise d.fail(f"{tkey}.formation", f"vehicle {vid!r} is not among vehicles (ids: {', '.join(vehicles)})")
    used = [(vehicles[vid][0], vehicles[vid][1], n) for vid, n in counts.items()]
    locos = [(key, v, n) for key, v, n in used if v["vehicle_type"] in ("traction unit", "multiple unit")]
    if not locos:
        raise d.fail(f"{tkey}.formation", "has no traction unit or multiple unit")
    if len(locos) > 1 or locos[0][2] > 1:
        names = ", ".join(f"{v['id']} x{n}" for _, v, n in locos)
        raise d.fail(f"{tkey}.formation", f"has more than one traction unit ({names}); fastrail reads one")
    lkey, loco, _ = locos[0]
    cars = [(key, v, n) for key, v, n in used if v is not loco]
    passenger = any(v["vehicle_type"] in ("passenger", "multiple unit") for _, v, _ in used)

    def mass_t(key, v, name, lo_open=False, default=0.0):
        if name not in v:
            return default
        return d.number(v[name], f"{key}.{name}", "t", 0.0, 1000.0, lo_open=lo_open)  # one vehicle

    m_full = m_empty = 0.0
    v_limit = None
    for key, v, n in used:
        mass = mass_t(key, v, "mass", lo_open=True)
        m_empty += mass * n * 1000.0
        m_full += (mass + mass_t(key, v, "load_limit")) * n * 1000.0
        if "speed_limit" in v:
            lim = d.number(v["speed_limit"], f"{key}.speed_limit", "km/h", 0.0, 540.0, lo_open=True) / KMH
            v_limit = lim if v_limit is None else min(v_limit, lim)
    if v_limit is None:
        raise d.fail(f"{tkey}.formation", "no vehicle of the formation gives speed_limit [km/h]")

    m_loco = mass_t(lkey, loco, "mass", lo_open=True) * 1000.0
    m_td = mass_t(lkey, loco, "mass_traction", default=m_loco / 1000.0) * 1000.0
    if m_td > m_loco:
        raise d.fail(f"{lkey}.mass_traction", f"= {m_td / 1000:g} t exceeds the vehicle's mass {m_loco / 1000:g} t")
    if "a_braking" in loco:
        a_br = d.number(loco["a_braking"], f"{lkey}.a_braking", "m/s^2", -5.0, 0.0, hi_open=True)
        if a_br > -0.05:
            raise d.fail(f"{lkey}.a_braking", f"= {a_br:g} is outside the allowed range [-5, -0.05] [m/s^2] "
                                              "(a deceleration, negative)")
        brake = -a_br
    else:
        brake = 0.375 if passenger else 0.225  # TrainRuns.jl's defaults (Bruenger & Dahlhaus 2014, p. 74)

    def coeff(key, v, name):
        return d.number(v.get(name, 0.0), f"{key}.{name}", "permille", 0.0, 100.0)

    def rot(key, v, default):
        return d.number(v.get("rotation_mass", default), f"{key}.rotation_mass", "-", 1.0, 2.0)

    wende = Wende(coeff(lkey, loco, "base_resistance"), coeff(lkey, loco, "rolling_resistance"),
                  coeff(lkey, loco, "air_resistance"), traction_mass_share=m_td / m_loco)
    rot_mass = rot(lkey, loco, 1.09) * m_loco
    parts = [(wende, m_loco)]
    if cars:
        f0 = f1 = f2 = Fraction(0)  # exact sums: the mean of equal values is that value
        n_cars = m_cars = 0
        for key, v, n in cars:
            f0 += Fraction(coeff(key, v, "base_resistance")) * n
            f1 += Fraction(coeff(key, v, "rolling_resistance")) * n
            f2 += Fraction(coeff(key, v, "air_resistance")) * n
            if not passenger and "rolling_resistance" in v:
                raise d.fail(f"{key}.rolling_resistance", "a freight train's wagons follow Strahl's formula, which "
                                                          "has no rolling term [permille]")
            n_cars += n
            mass = mass_t(key, v, "mass", lo_open=True)
            m_cars += (mass + mass_t(key, v, "load_limit")) * n * 1000.0
            rot_mass += rot(key, v, 1.06) * mass * n * 1000.0
        f0, f1, f2 = (float(f / n_cars) for f in (f0, f1, f2))
        parts.append((Sauthoff(f0, f1, f2) if passenger else Strahl(f0, f2), m_cars))
    resistance = wende if len(parts) == 1 and m_full == m_loco else Composite(tuple(parts))

    if "tractive_effort" not in loco:
        raise d.fail(lkey, "missing key tractive_effort ([[v km/h, F N], ...]); fastrail needs the effort curve")
    curve = []
    rows = d.array(loco["tractive_effort"], f"{lkey}.tractive_effort", min_len=1)
    for i, r in enumerate(rows):
        key = f"{lkey}.tractive_effort[{i}]"
        d.row(r, key, 2, "v km/h, F N")
        v = d.number(r[0], f"{key}[0]", "km/h", 0.0, 540.0) / KMH
        f = d.number(r[1], f"{key}[1]", "N", 0.0, 1e8)
        if curve and v <= curve[-1][0]:
            raise d.fail(f"{key}[0]", f"speeds must be strictly increasing: {r[0]!r} km/h follows "
                                      f"{rows[i - 1][0]!r} km/h")
        curve.append((v, f))
    name = train.get("name", train["id"])
    return d.build(TractiveEffortVehicle, mass_kg=m_full, rot_factor=rot_mass / m_empty, effort_curve=tuple(curve),
                   brake_decel_m_s2=brake, resistance=resistance, speed_max_m_s=v_limit,
                   name=name if isinstance(name, str) else str(train["id"]))


def railtoolkit_path_from_dict(doc, where="running path", path_id=None, stops="ends"):
    """Build the line from the parsed content of a railtoolkit running-path file."""
    if stops not in ("ends", "points_of_interest"):
        raise FastrailError(f"stops must be 'ends' or 'points_of_interest', got {stops!r}")
    d = Doc(where)
    d.table(doc, "", _TOP_PATH, required=("schema", "schema_version", "paths"))
    _check_schema(d, doc, RUNNING_PATH_SCHEMA)
    paths = d.array(doc["paths"], "paths", min_len=1)
    k = _pick(d, paths, "paths", path_id, "path")
    pkey = f"paths[{k}]"
    p = d.table(paths[k], pkey, _PATH_KEYS, required=("id", "characteristic_sections"))
    rows = d.array(p["characteristic_sections"], f"{pkey}.characteristic_sections", min_len=2)
    xs, vs, gs = [], [], []
    for i, r in enumerate(rows):
        key = f"{pkey}.characteristic_sections[{i}]"
        d.row(r, key, 3, "s m, v_limit km/h, resistance permille")
        x = d.number(r[0], f"{key}[0]", "m", -1e7, 1e7)
        if xs and x <= xs[-1]:
            raise d.fail(f"{key}[0]", f"positions must be strictly increasing: {x:g} m follows {xs[-1]:g} m")
        xs.append(x)
        vs.append(d.number(r[1], f"{key}[1]", "km/h", 0.0, 540.0, lo_open=True) / KMH)
        gs.append(d.number(r[2], f"{key}[2]", "permille", -100.0, 100.0) / 1000.0)
    limits = [(xs[i], xs[i + 1], vs[i]) for i in range(len(xs) - 1)]
    grades = [(xs[i], xs[i + 1], gs[i]) for i in range(len(xs) - 1) if gs[i] != 0.0]
    points = []
    for i, r in enumerate(d.array(p.get("points_of_interest", []), f"{pkey}.points_of_interest")):
        key = f"{pkey}.points_of_interest[{i}]"
        d.row(r, key, 3, "s m, label, front | rear")
        x = d.number(r[0], f"{key}[0]", "m", xs[0], xs[-1])
        label = r[1] if isinstance(r[1], str) else str(r[1])
        d.text(r[2], f"{key}[2]", ("front", "rear"))
        points.append((x, label, key))
    stations, names = [xs[0], xs[-1]], ["start", "end"]
    if stops == "points_of_interest":
        inner = sorted(pt for pt in points if xs[0] < pt[0] < xs[-1])
        for (x0, _, _), (x1, _, key) in zip(inner, inner[1:]):
            if x1 == x0:
                raise d.fail(f"{key}[0]", f"two points of interest at {x1:g} m: stops need distinct positions")
        names = ["start"] + [lab for _, lab, _ in inner] + ["end"]
        names[0] = next((lab for x, lab, _ in points if x == xs[0]), "start")
        names[-1] = next((lab for x, lab, _ in points if x == xs[-1]), "end")
        stations = [xs[0]] + [x for x, _, _ in inner] + [xs[-1]]
    name = p.get("name", p["id"])
    return d.build(Track, stations_m=stations, speed_limits=limits, gradients=grades, names=names,
                   return_journey=False, name=name if isinstance(name, str) else str(p["id"]))
