"""Which reader for which file: railtoolkit, OSRD and TTOBench files told apart by their content."""

from ..errors import FastrailError
from .documents import load_document
from .osrd import osrd_rolling_stock_from_dict
from .railtoolkit import ROLLING_STOCK_SCHEMA, RUNNING_PATH_SCHEMA, railtoolkit_path_from_dict, railtoolkit_train_from_dict
from .ttobench import ttobench_track_from_dict


def _kind(doc):
    if not isinstance(doc, dict):
        return None
    schema = doc.get("schema")
    if schema == ROLLING_STOCK_SCHEMA:
        return "railtoolkit-train"
    if schema == RUNNING_PATH_SCHEMA:
        return "railtoolkit-path"
    if "effort_curves" in doc or "railjson_version" in doc:
        return "osrd"
    if "speed limits" in doc or ("metadata" in doc and ("stops" in doc or "length" in doc)):
        return "ttobench"
    return None


_WHAT = {"railtoolkit-train": "a railtoolkit rolling-stock file", "railtoolkit-path": "a railtoolkit running path",
         "osrd": "an OSRD rolling stock", "ttobench": "a TTOBench track"}


def read_vehicle_file(path):
    """A vehicle from a railtoolkit rolling-stock (YAML) or OSRD rolling-stock (JSON) file, told apart
    by the content.

    Parameters
    ----------
    path : str or path
        The file.

    Returns
    -------
    TractiveEffortVehicle
    """
    return _read(path, "vehicle")


def read_track_file(path):
    """A line from a railtoolkit running-path (YAML) or TTOBench track (JSON) file, told apart by
    the content.

    Parameters
    ----------
    path : str or path
        The file.

    Returns
    -------
    Track
    """
    return _read(path, "line")


def _read(path, wanted):
    readers = {"vehicle": {"railtoolkit-train": railtoolkit_train_from_dict, "osrd": osrd_rolling_stock_from_dict},
               "line": {"railtoolkit-path": railtoolkit_path_from_dict, "ttobench": ttobench_track_from_dict}}
    doc = load_document(path)
    kind = _kind(doc)
    if kind in readers[wanted]:
        return readers[wanted][kind](doc, str(path))
    if kind is not None:
        other = "load_track" if wanted == "vehicle" else "load_vehicle"
        raise FastrailError(f"{path} is {_WHAT[kind]}, not a {wanted}: read it with {other}")
    raise FastrailError(f"{path} is not a {wanted} file fastrail reads: expected {_EXPECTED[wanted]}")


_EXPECTED = {"vehicle": "railtoolkit rolling stock (schema: https://railtoolkit.org/schema/rolling-stock.json) or "
                        "OSRD rolling stock (effort_curves)",
             "line": "a railtoolkit running path (schema: https://railtoolkit.org/schema/running-path.json) or a "
                     "TTOBench track (metadata, stops, speed limits)"}
