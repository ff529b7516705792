"""Compiled kernels: named records, arrays and scalars in, named records or preallocated arrays out;
no Python objects beyond ``typing.NamedTuple`` records, no I/O.

The Python API (``fastrail.optimise`` and friends) validates input, packs it with
``fastrail.kernels.pack`` into the records of ``kernels.params`` and calls these; ``fastrail.testing.twin``
is their slow plain-Python twin.
"""

from ._jit import cache_is_cold

__all__ = ["cache_is_cold"]
