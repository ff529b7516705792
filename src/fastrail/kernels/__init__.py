"""Compiled kernels: flat arrays and scalars in, numbers or preallocated arrays out; no objects, no I/O.

The Python API (``fastrail.optimise`` and friends) validates input, packs it with
``fastrail.kernels.pack`` and calls these; ``fastrail.testing.twin`` is their slow plain-Python twin.
"""
