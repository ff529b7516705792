"""Kernel families: the class of the vehicle record tells the kernels which loop to compile.

Numba compiles one version of every kernel per argument type, and each family has its own record
class (``kernels.params``: :class:`SimpleParams`, :class:`DieselParams`, :class:`HybridParams`).
:func:`family_of` maps the class to a constant, folded at compile time inside the kernels, so each
family's step loop carries no code of the others.
"""

from numba.extending import overload

from .params import DieselParams, HybridParams, SimpleParams

FAMILY_SIMPLE = 1  # simple, electric, battery-electric, diesel-electric
FAMILY_HYDRO = 2  # hydro-mechanic diesel (a hybrid with its M/G off too)
FAMILY_HYBRID = 3  # parallel hybrid with its M/G on

_FAMILY = {SimpleParams: FAMILY_SIMPLE, DieselParams: FAMILY_HYDRO, HybridParams: FAMILY_HYBRID}


def family_of(params):
    """The family constant of a vehicle record (in Python and, as a compile-time constant, in kernels)."""
    return _FAMILY[type(params)]


@overload(family_of, inline="always")
def _family_of_compiled(params):
    family = _FAMILY.get(getattr(params, "instance_class", None))
    if family is not None:
        return lambda params: family
