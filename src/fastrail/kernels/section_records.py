"""Packed sections, one record class per planning method: the class tells the kernels which loop to compile.

A packed section is the paper's seven arrays (:class:`PaperSection`); the ``"curve"`` braking method
adds the braking-curve tables of ``kernels.braking`` (:class:`CurveSection`), the eco regime family
also the coasting curves of ``kernels.coasting`` (:class:`EcoSection`). As with the vehicle records
(``kernels.families``), Numba compiles one version of every kernel per record class, and
:func:`section_method` maps the class to a constant folded at compile time, so the paper's loop
carries no curve code. Every array is float64 (offsets and node counts too: one array type).
"""

from collections import namedtuple

from numba.extending import overload

PAPER_ARRAYS = ("limit_x_m", "limit_v_m_s", "grade_x_m", "grade", "target_x_m", "target_v_m_s", "v_start_m_s")
CURVE_ARRAYS = ("curve_w", "curve_offset", "curve_nodes", "curve_law")
COAST_ARRAYS = ("coast_w", "coast_nodes", "coast_key", "coast_offset", "coast_foot")

PaperSection = namedtuple("PaperSection", PAPER_ARRAYS)
CurveSection = namedtuple("CurveSection", PAPER_ARRAYS + CURVE_ARRAYS)
EcoSection = namedtuple("EcoSection", PAPER_ARRAYS + CURVE_ARRAYS + COAST_ARRAYS)

METHOD_PAPER, METHOD_CURVE, METHOD_ECO = 0, 1, 2
_METHOD = {PaperSection: METHOD_PAPER, CurveSection: METHOD_CURVE, EcoSection: METHOD_ECO}


def section_method(sec):
    """The method constant of a packed section (in Python and, as a compile-time constant, in kernels)."""
    try:
        return _METHOD[type(sec)]
    except KeyError:
        raise TypeError(f"not a packed section record: {type(sec).__name__} (kernels.pack.pack_section, "
                        "kernels.pack_braking.packed_section)") from None


def method_of_type(sec_type):
    """The method constant of a Numba section type (for overloads, at typing time), None if not a record."""
    return _METHOD.get(getattr(sec_type, "instance_class", None))


@overload(section_method, inline="always")
def _section_method_compiled(sec):
    method = method_of_type(sec)
    if method is not None:
        return lambda sec: method


def _method_flag(name, doc, holds):
    """A predicate on the section's method, folded to a constant in kernels."""

    def flag(sec):
        return holds(section_method(sec))

    flag.__name__ = flag.__qualname__ = name
    flag.__doc__ = doc

    @overload(flag, inline="always")
    def _compiled(sec):
        method = method_of_type(sec)
        if method is not None:
            value = holds(method)
            return lambda sec: value

    return flag


uses_curves = _method_flag("uses_curves", "True for a section of the curve method or the eco family.",
                           lambda m: m != METHOD_PAPER)
uses_coast = _method_flag("uses_coast", "True for a section of the eco family.", lambda m: m == METHOD_ECO)
