"""TOML input files: reading them with errors that name the file, the table and the key, and
building vehicles and tracks from them (the built-in ones live in ``fastrail/data/<name>.toml``,
each value with its source).
"""

import dataclasses
import sys
from pathlib import Path

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

from .. import validation as val
from ..errors import FastrailError
from ..track import KMH, Track
from ..validation import known_keys
from ..vehicles.components import Battery, Engine, Gearbox, MotorGenerator, TorqueConverter
from ..vehicles.conventional import HydroMechanicVehicle, SimpleVehicle
from ..vehicles.electric import ELECTRIC_KINDS, BatteryElectricVehicle, DieselElectricVehicle, ElectricVehicle
from ..vehicles.hybrid import HybridVehicle
from ..vehicles.resistance import law_from_dict
from ..vehicles.tractive_effort import DieselTractiveEffortVehicle, TractiveEffortVehicle
from .files import read_track_file, read_vehicle_file

_DATA = Path(__file__).resolve().parents[1] / "data"


def load_toml(path):
    try:
        with open(path, "rb") as fh:
            text = fh.read().decode("utf-8-sig")  # a byte-order mark (some Windows editors) is not TOML
        return tomllib.loads(text)
    except FileNotFoundError:
        raise FastrailError(f"no such file: {path}") from None
    except IsADirectoryError:
        raise FastrailError(f"{path} is a directory, not a TOML file") from None
    except OSError as exc:
        raise FastrailError(f"cannot read {path}: {exc.strerror or exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise FastrailError(f"{path} is not valid TOML: {exc}") from None
    except UnicodeDecodeError:
        raise FastrailError(f"{path} is not a UTF-8 text file") from None


def split_table(doc, name, where, allowed, required=False):
    """The table ``[name]`` of ``doc`` as a dict, refusing unknown keys."""
    table = doc.get(name)
    if table is None:
        if required:
            raise FastrailError(f"{where}: the table [{name}] is missing")
        return {}
    if not isinstance(table, dict):
        raise FastrailError(f"{where}: {name} must be a table [{name}]")
    known_keys(f"{where} [{name}]", table, allowed)
    return dict(table)


# --- vehicles


_BUILTIN_VEHICLES = ("vt642",)

_VEHICLE_KEYS = {f.name for f in dataclasses.fields(HydroMechanicVehicle)} - {"engine", "converter", "gearbox"}

_SIMPLE_KEYS = {f.name for f in dataclasses.fields(SimpleVehicle)}

def builtin_vehicles():
    return tuple(p.stem for p in sorted(_DATA.glob("*.toml")) if load_toml(p).get("kind") != "track")

def load_vehicle(name_or_path):
    """A built-in vehicle by name (e.g. ``"vt642"``) or a vehicle TOML file by path.

    Parameters
    ----------
    name_or_path : str or path
        A built-in name (``"vt642"``, ``"vt642-hybrid"``), a path to a vehicle TOML file, a
        railtoolkit rolling-stock (``.yaml``) or OSRD rolling-stock (``.json``) file, or a vehicle
        object (returned as it is).

    Returns
    -------
    HydroMechanicVehicle, HybridVehicle, SimpleVehicle, an electric vehicle or TractiveEffortVehicle
    """
    if isinstance(name_or_path, (HydroMechanicVehicle, SimpleVehicle)) or getattr(name_or_path, "kind", "") in (
            "hybrid", "electric", "diesel-electric", "battery-electric", "tractive-effort", "diesel-tractive-effort"):
        return name_or_path
    path = Path(str(name_or_path))
    if path.suffix.lower() in (".yaml", ".yml", ".json"):
        return read_vehicle_file(path)  # railtoolkit / OSRD rolling stock
    if not path.suffix:
        path = _DATA / f"{name_or_path}.toml"
        if not path.exists() or str(name_or_path) not in builtin_vehicles():
            raise FastrailError(
                f"unknown vehicle {name_or_path!r}; built-in vehicles: {', '.join(builtin_vehicles())}"
                " (or give a path to a .toml file)"
            )
    doc = load_toml(path)
    return vehicle_from_dict(doc, where=str(path))

def vehicle_from_dict(doc, where="vehicle"):
    """Build a vehicle from the nested dict of a vehicle TOML file."""
    kind = doc.get("kind")
    if kind == "hybrid":
        return _hybrid_from_dict(doc, where)
    if kind in ("electric", "diesel-electric", "battery-electric"):
        return electric_from_dict(doc, where)
    top = {k: v for k, v in doc.items() if k not in ("kind", "description", "sources")}
    if kind in ("tractive-effort", "diesel-tractive-effort"):
        return _effort_from_dict(top, kind, where)
    if kind == "simple":
        values = split_table(top, "vehicle", where, _SIMPLE_KEYS, required=True)
        return SimpleVehicle(**values)
    if kind != "hydro-mechanic":
        raise FastrailError(f"{where}: kind must be 'hydro-mechanic', 'hybrid', 'simple', 'electric', "
                            f"'diesel-electric', 'battery-electric', 'tractive-effort' or 'diesel-tractive-effort', "
                            f"got {kind!r}")
    val.known_keys(where, top, {"name", "vehicle", "engine", "converter", "gearbox"})
    values = split_table(top, "vehicle", where, _VEHICLE_KEYS, required=True)
    parts = _complete_tables(top, where, (("engine", Engine), ("converter", TorqueConverter), ("gearbox", Gearbox)))
    missing = sorted(_VEHICLE_KEYS - set(values) - {"name"})
    if missing:
        raise FastrailError(f"{where}: [vehicle] is missing {', '.join(missing)}")
    if "name" in top:
        values["name"] = top["name"]
    return HydroMechanicVehicle(**values, **parts)

def _effort_from_dict(top, kind, where):
    """A tractive-effort vehicle (``kind = "tractive-effort"``) or its diesel (``"diesel-tractive-effort"``):
    ``[vehicle]`` its scalar fields and ``effort_curve = [[v_m_s, F_n], ...]``, ``[resistance]`` the
    fields of one law (``fastrail.vehicles.resistance``, e.g. Davis ``a_n``, ``b_n_s_m``, ``c_n_s2_m2``),
    optionally ``[efficiency_map]`` (``speeds_m_s``, ``efforts_n``, ``efficiency``) in place of
    ``vehicle.efficiency``, and for the diesel ``[engine]`` (``power_w``, ``fuel_kg_s``, ``fuel_lhv_j_kg``)."""
    diesel = kind == "diesel-tractive-effort"
    cls = DieselTractiveEffortVehicle if diesel else TractiveEffortVehicle
    tables = {"vehicle", "resistance", "efficiency_map"} | ({"engine"} if diesel else set())
    val.known_keys(where, top, {"name"} | tables)
    keys = {f.name for f in dataclasses.fields(cls)} - {"name", "resistance", "efficiency_map", "engine"}
    values = split_table(top, "vehicle", where, keys, required=True)
    law = split_table(top, "resistance", where, set(top.get("resistance", {}) or {}), required=True)
    try:
        values["resistance"] = law_from_dict(law)
    except FastrailError as exc:
        raise FastrailError(f"{where}: [resistance]: {exc}") from None
    except TypeError as exc:
        raise FastrailError(f"{where}: [resistance]: {exc}") from None
    if "efficiency_map" in top:
        values["efficiency_map"] = split_table(top, "efficiency_map", where, {"speeds_m_s", "efforts_n", "efficiency"})
    if diesel:
        values["engine"] = split_table(top, "engine", where, {"power_w", "fuel_kg_s", "fuel_lhv_j_kg"}, required=True)
    if "name" in top:
        values["name"] = top["name"]
    try:
        return _build(where, cls, values)
    except FastrailError as exc:
        raise FastrailError(f"{where}: {exc}") from None


def _complete_tables(top, where, tables):
    """Build each (table name, dataclass) from its TOML table, which must give every field."""
    parts = {}
    for name, cls in tables:
        keys = {f.name for f in dataclasses.fields(cls)}
        sub = split_table(top, name, where, keys, required=True)
        missing = sorted(keys - set(sub))
        if missing:
            raise FastrailError(f"{where}: [{name}] is missing {', '.join(missing)}")
        parts[name] = cls(**sub)
    return parts

def _hybrid_from_dict(doc, where):
    top = {k: v for k, v in doc.items() if k not in ("kind", "description", "sources")}
    val.known_keys(where, top, {"name", "diesel", "hybrid", "motor_generator", "battery"})
    base = top.get("diesel")
    if not isinstance(base, str):
        raise FastrailError(f"{where}: diesel must name the diesel vehicle (a built-in name or a path)")
    if "/" in base or base.endswith(".toml"):
        base = str((Path(where).parent / base).resolve())
    diesel = load_vehicle(base)
    if not isinstance(diesel, HydroMechanicVehicle):
        raise FastrailError(f"{where}: diesel must be a hydro-mechanic vehicle")
    parts = _complete_tables(top, where, (("motor_generator", MotorGenerator), ("battery", Battery)))
    extra = split_table(top, "hybrid", where, {"extra_mass_kg", "aux_electric_share"})
    return HybridVehicle(diesel=diesel, name=top.get("name", "hybrid"), **parts, **extra)


_EV_KEYS = {f.name for f in dataclasses.fields(ElectricVehicle)}

_DE_KEYS = {f.name for f in dataclasses.fields(DieselElectricVehicle)} - {"engine"}

_BAT_KEYS = {f.name for f in dataclasses.fields(Battery)}

def electric_from_dict(doc, where):
    """Build an electric, battery-electric or diesel-electric vehicle from its TOML dict.

    Parameters
    ----------
    doc : dict
        The parsed TOML file (``kind`` one of ``"electric"``, ``"battery-electric"``, ``"diesel-electric"``).
    where : str
        The file, for error messages.
    """
    kind = doc.get("kind")
    top = {k: v for k, v in doc.items() if k not in ("kind", "description", "sources")}
    if kind == "electric":
        val.known_keys(where, top, {"name", "vehicle"})
        values = split_table(top, "vehicle", where, _EV_KEYS, required=True)
        if "name" in top:
            values["name"] = top["name"]
        return _build(where, ElectricVehicle, values)
    if kind == "battery-electric":
        val.known_keys(where, top, {"name", "vehicle", "battery", "charging"})
        values = split_table(top, "vehicle", where, _EV_KEYS, required=True)
        battery = _build(where, Battery, split_table(top, "battery", where, _BAT_KEYS, required=True))
        charging = split_table(top, "charging", where, {"charging_efficiency"})
        name = top.get("name", "battery-electric")
        traction = _build(where, ElectricVehicle, {**values, "name": name})
        return BatteryElectricVehicle(traction=traction, battery=battery, name=name, **charging)
    if kind == "diesel-electric":
        val.known_keys(where, top, {"name", "vehicle", "engine"})
        values = split_table(top, "vehicle", where, _DE_KEYS, required=True)
        engine = _build(where, Engine, split_table(top, "engine", where, {f.name for f in dataclasses.fields(Engine)},
                                                   required=True))
        if "name" in top:
            values["name"] = top["name"]
        return _build(where, DieselElectricVehicle, {**values, "engine": engine})
    raise FastrailError(f"{where}: kind must be one of {', '.join(ELECTRIC_KINDS)}, got {kind!r}")

def _build(where, cls, values):
    try:
        return cls(**values)
    except TypeError as exc:  # a required key missing
        raise FastrailError(f"{where}: {cls.__name__}: {exc}") from None


# --- tracks


_TRACK_KEYS = {"stations_m", "names", "dwell_s", "return_journey", "v_start_m_s", "v_end_m_s"}

def builtin_tracks():
    return tuple(p.stem for p in sorted(_DATA.glob("*.toml")) if load_toml(p).get("kind") == "track")

def load_track(name_or_path):
    """A built-in line by name (e.g. ``"maintalbahn"``) or a line TOML file by path.

    Parameters
    ----------
    name_or_path : str, path or Track
        A built-in name (``"maintalbahn"``), a path to a line TOML file, a railtoolkit
        running-path (``.yaml``) or TTOBench track (``.json``) file, or a Track (returned as it is).

    Returns
    -------
    Track
    """
    if isinstance(name_or_path, Track):
        return name_or_path
    path = Path(str(name_or_path))
    if path.suffix.lower() in (".yaml", ".yml", ".json"):
        return read_track_file(path)  # railtoolkit running path / TTOBench track
    if not path.suffix:
        if str(name_or_path) not in builtin_tracks():
            raise FastrailError(
                f"unknown track {name_or_path!r}; built-in tracks: {', '.join(builtin_tracks())}"
                " (or give a path to a .toml file)"
            )
        path = _DATA / f"{name_or_path}.toml"
    doc = load_toml(path)
    return track_from_dict(doc, where=str(path))

def _kmh_pieces(where, table, key):
    rows = table.get(key, [])
    if not isinstance(rows, list):
        raise FastrailError(f"{where}: {key} must be a list of [start_m, end_m, v_kmh]")
    out = []
    for i, r in enumerate(rows):
        if not isinstance(r, list) or len(r) != 3:
            raise FastrailError(f"{where}: {key}[{i}] must be [start_m, end_m, v_kmh], got {r!r}")
        out.append((r[0], r[1], val.number(f"{key}[{i}].v_kmh", r[2], 0.0, 540.0, lo_open=True) * KMH))
    return out

def track_from_dict(doc, where="track"):
    if doc.get("kind") != "track":
        raise FastrailError(f"{where}: kind must be 'track', got {doc.get('kind')!r}")
    val.known_keys(where, doc, {"kind", "name", "description", "sources", "line", "speed_limits"})
    line = split_table(doc, "line", where, _TRACK_KEYS, required=True)
    if "stations_m" not in line:
        raise FastrailError(f"{where}: [line] is missing stations_m")
    limits = split_table(doc, "speed_limits", where, {"forth_kmh", "back_kmh", "gradients"}, required=True)
    forth = _kmh_pieces(where, limits, "forth_kmh")
    back = _kmh_pieces(where, limits, "back_kmh") if "back_kmh" in limits else None
    grads = [tuple(r) for r in limits.get("gradients", [])]
    return Track(
        stations_m=line["stations_m"], speed_limits=forth, gradients=grads,
        dwell_s=line.get("dwell_s", 0.0), names=line.get("names"), speed_limits_back=back,
        return_journey=line.get("return_journey", True), name=doc.get("name", "custom"),
        v_start_m_s=line.get("v_start_m_s", 0.0), v_end_m_s=line.get("v_end_m_s", 0.0),
    )
