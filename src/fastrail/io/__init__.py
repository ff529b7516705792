"""Files in and out: TOML vehicles and lines (built-in ones in ``fastrail/data``)."""

from .toml import load_track, load_vehicle

__all__ = ["load_track", "load_vehicle"]
