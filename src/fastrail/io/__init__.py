"""Files in and out: fastrail's own TOML vehicles and lines (built-in ones in ``fastrail/data``), and
other tools' formats.

Vehicles: railtoolkit rolling stock (YAML, as TrainRuns.jl reads it) and OSRD railjson rolling
stock (JSON), both as :class:`fastrail.TractiveEffortVehicle`. Lines: railtoolkit running paths
(YAML) and TTOBench tracks (JSON), as :class:`fastrail.Track`. :func:`read_vehicle_file` and
:func:`read_track_file` tell the formats apart by their content (``fastrail.load_vehicle`` and
``fastrail.load_track`` call them for ``.yaml``, ``.yml`` and ``.json`` paths). Results go out as
CSV or pandas data frames (``JourneyResult.to_csv`` / ``to_frame``). YAML needs PyYAML and data
frames need pandas: ``pip install "fastrail[formats]"``.
"""

from .files import read_track_file, read_vehicle_file
from .osrd import read_osrd_rolling_stock
from .railtoolkit import read_railtoolkit_path, read_railtoolkit_train
from .sweep_store import read_sweep
from .toml import load_track, load_vehicle
from .ttobench import read_ttobench_track

__all__ = ["load_track", "load_vehicle", "read_osrd_rolling_stock", "read_railtoolkit_path", "read_railtoolkit_train",
           "read_sweep", "read_track_file", "read_ttobench_track", "read_vehicle_file"]
