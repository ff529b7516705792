"""TTOBench track files (JSON) -> :class:`~fastrail.Track`.

Source: TTOBench, D. Kouzoupis, I. Pendharkar, F. Corman, "TTOBench -- an Open-Source Library for
Train Trajectory Optimization", Operations Research Forum 4 (2023) 67; format in
github.com/nuorail/ttobench ``tracks/README.md`` and ``utils/validate_tracks.py``::

    metadata {id, library version, description, created by, license}
    stops {unit: m | km, values: [0, ..., S]}      (or, TTOBench v1.6: length {unit, value})
    speed limits {units {position: m | km, velocity: km/h | m/s}, values [[position, limit], ...]}
    gradients {units {position: m | km, slope: permil}, values [[position, slope], ...]}
    altitude {unit, value}, curvatures {...}, tunnels {...}

Positions are where a piece begins (the first at 0, strictly increasing, before the end); a
piece runs to the next position or the end of the track. The line is one run through every stop
(``return_journey = False``, no dwell: TTOBench gives none). fastrail has neither curve nor tunnel
resistance: ``curvatures`` and ``tunnels`` are checked, not used, and a ``UserWarning`` says so
when they are not straight / empty. ``altitude`` is not used (the gradients carry the profile).
Journey files (timing points) are not read.
"""

import math
import warnings

from ..track import Track
from .documents import Doc, load_document

_KEYS = {"metadata", "stops", "length", "altitude", "speed limits", "gradients", "curvatures", "tunnels"}
_METADATA = {"id", "library version", "description", "created by", "license"}
_POSITION = {"m": 1.0, "km": 1000.0}
_VELOCITY = {"km/h": 1.0 / 3.6, "m/s": 1.0}


def read_ttobench_track(path):
    """A :class:`~fastrail.Track` from a TTOBench track JSON file.

    Parameters
    ----------
    path : str or path
        The JSON file.

    Returns
    -------
    Track
    """
    return ttobench_track_from_dict(load_document(path), str(path))


def _unit(d, obj, key, choices):
    d.text(obj, key, tuple(choices))
    return choices[obj]


def _steps(d, table, key, value_unit, scale_value, lo, hi, length_m, lo_open=False):
    """``(start, end, value)`` pieces from ``[[position, value], ...]``."""
    units = d.table(table["units"], f"{key}.units", {"position", value_unit[0]}, required=("position", value_unit[0]))
    scale_x = _unit(d, units["position"], f"{key}.units.position", _POSITION)
    unit_v = d.text(units[value_unit[0]], f"{key}.units.{value_unit[0]}", tuple(scale_value))
    rows = d.array(table["values"], f"{key}.values", min_len=1)
    xs, vs = [], []
    for i, r in enumerate(rows):
        rk = f"{key}.values[{i}]"
        d.row(r, rk, 2, f"position {units['position']}, {value_unit[0]} {unit_v}")
        x = d.number(r[0], f"{rk}[0]", units["position"], 0.0, math.inf) * scale_x
        if i == 0 and x != 0.0:
            raise d.fail(f"{rk}[0]", f"the first position must be 0, got {r[0]!r} {units['position']}")
        if xs and x <= xs[-1]:
            raise d.fail(f"{rk}[0]", f"positions must be strictly increasing: {r[0]!r} follows "
                                     f"{rows[i - 1][0]!r} {units['position']}")
        if x >= length_m and i > 0:
            raise d.fail(f"{rk}[0]", f"= {r[0]!r} {units['position']} is not before the end of the track "
                                     f"({length_m:g} m)")
        xs.append(x)
        vs.append(d.number(r[1], f"{rk}[1]", unit_v, lo, hi, lo_open=lo_open) * scale_value[unit_v])
    ends = xs[1:] + [length_m]
    return [(a, b, v) for a, b, v in zip(xs, ends, vs)]


def ttobench_track_from_dict(doc, where="track"):
    """Build the line from the parsed content of a TTOBench track file."""
    d = Doc(where)
    d.table(doc, "", _KEYS, required=("metadata", "speed limits"))
    meta = d.table(doc["metadata"], "metadata", _METADATA, required=("id",))
    name = d.text(meta["id"], "metadata.id")
    stations = None
    if "stops" in doc:
        st = d.table(doc["stops"], "stops", {"unit", "values"}, required=("unit", "values"))
        scale = _unit(d, st["unit"], "stops.unit", _POSITION)
        values = d.array(st["values"], "stops.values", min_len=2)
        stations = []
        for i, x in enumerate(values):
            x = d.number(x, f"stops.values[{i}]", st["unit"], 0.0, math.inf) * scale
            if i == 0 and x != 0.0:
                raise d.fail("stops.values[0]", f"the first stop must be at 0, got {values[0]!r} {st['unit']}")
            if stations and x <= stations[-1]:
                raise d.fail(f"stops.values[{i}]", f"stops must be strictly increasing: {values[i]!r} follows "
                                                   f"{values[i - 1]!r} {st['unit']}")
            stations.append(x)
    if "length" in doc:
        ln = d.table(doc["length"], "length", {"unit", "value"}, required=("unit", "value"))
        scale = _unit(d, ln["unit"], "length.unit", _POSITION)
        length = d.number(ln["value"], "length.value", ln["unit"], 0.0, math.inf, lo_open=True) * scale
        if stations is not None and abs(stations[-1] - length) > 1e-6:
            raise d.fail("length.value", f"= {length:g} m contradicts the last stop at {stations[-1]:g} m")
        if stations is None:
            stations = [0.0, length]
    if stations is None:
        raise d.fail("", "missing key stops (or length): the track needs its stops [m]")
    length = stations[-1]
    limits = _steps(d, d.table(doc["speed limits"], "speed limits", {"units", "values"}, required=("units", "values")),
                    "speed limits", ("velocity",), _VELOCITY, 0.0, 540.0, length, lo_open=True)
    grades = []
    if "gradients" in doc:
        g = d.table(doc["gradients"], "gradients", {"units", "values"}, required=("units", "values"))
        grades = [p for p in _steps(d, g, "gradients", ("slope",), {"permil": 0.001}, -100.0, 100.0, length)
                  if p[2] != 0.0]
    _ignored(d, doc)
    return d.build(Track, stations_m=stations, speed_limits=limits, gradients=grades, return_journey=False,
                   names=[f"stop {i}" for i in range(len(stations))], name=name)


def _ignored(d, doc):
    curved = False
    if "curvatures" in doc:
        c = d.table(doc["curvatures"], "curvatures", {"units", "values"}, required=("units", "values"))
        for i, r in enumerate(d.array(c["values"], "curvatures.values")):
            d.row(r, f"curvatures.values[{i}]", 3, "position, radius at start, radius at end")
            curved = curved or any(not (isinstance(x, str) and x.strip().lower() in ("infinity", "inf"))
                                   and not (isinstance(x, (int, float)) and math.isinf(x)) for x in r[1:])
    tunnels = False
    if "tunnels" in doc:
        t = d.table(doc["tunnels"], "tunnels", {"units", "values"}, required=("units", "values"))
        tunnels = bool(d.array(t["values"], "tunnels.values"))
    what = [w for w, on in (("curvatures", curved), ("tunnels", tunnels)) if on]
    if what:
        warnings.warn(f"{d.where}: {' and '.join(what)} not used (fastrail models neither curve nor tunnel "
                      "resistance)", UserWarning, stacklevel=3)
