"""Kernel families: the class of the vehicle record tells the kernels which loop to compile.

Numba compiles one version of every kernel per argument type, and each family has its own record
class (``kernels.params``: :class:`SimpleParams`, :class:`DieselParams`, :class:`HybridParams`).
:func:`family_of` maps the class to a constant, folded at compile time inside the kernels, so each
family's step loop carries no code of the others; :func:`has_effort_curve` does the same for the
simple family's record with an effort curve. :func:`timing_record` gives the record a search that
needs only a run's time (and trajectory) can simulate with instead.
"""

from numba.extending import overload

from .params import DieselParams, HybridParams, SimpleEffortParams, SimpleParams

FAMILY_SIMPLE = 1  # simple, electric, battery-electric, diesel-electric
FAMILY_HYDRO = 2  # hydro-mechanic diesel (a hybrid with its M/G off too)
FAMILY_HYBRID = 3  # parallel hybrid with its M/G on

_FAMILY = {SimpleParams: FAMILY_SIMPLE, SimpleEffortParams: FAMILY_SIMPLE, DieselParams: FAMILY_HYDRO,
           HybridParams: FAMILY_HYBRID}


def family_of(params):
    """The family constant of a vehicle record (in Python and, as a compile-time constant, in kernels)."""
    return _FAMILY[type(params)]


@overload(family_of, inline="always")
def _family_of_compiled(params):
    family = _FAMILY.get(getattr(params, "instance_class", None))
    if family is not None:
        return lambda params: family


def has_effort_curve(params):
    """True for a record whose traction limit includes an effort curve (:class:`SimpleEffortParams`; in
    kernels a compile-time constant, so the other records' loops carry no lookup)."""
    return type(params) is SimpleEffortParams


@overload(has_effort_curve, inline="always")
def _has_effort_curve_compiled(params):
    cls = getattr(params, "instance_class", None)
    if cls in _FAMILY:
        flag = cls is SimpleEffortParams
        return lambda params: flag


def timing_record(params):
    """The record whose runs have this record's trajectories, times and steps, bit for bit, at the
    least cost per step: a parallel hybrid's as a diesel record (:class:`DieselParams` with the same
    fields; the hybrid's trajectory never depends on its M/G, battery or x: ``kernels.section``),
    every other record itself. Its costs are not this record's: only for searches that need times."""
    if type(params) is HybridParams:
        return DieselParams(*params)
    return params


@overload(timing_record, inline="always")
def _timing_record_compiled(params):
    cls = getattr(params, "instance_class", None)
    if cls is HybridParams:
        return lambda params: DieselParams(*params)
    if cls in _FAMILY:
        return lambda params: params
