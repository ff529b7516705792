"""Packed sections, one record class per step loop: the class tells the kernels which loop to compile.

A packed section is the paper's seven arrays (:class:`PaperSection`) or, for the ``"curve"`` braking
method and the eco regime family, those plus the braking-curve tables of ``kernels.braking``, the
coasting curves of ``kernels.coasting`` and a ``method`` entry (:class:`CurveSection`). As with the
vehicle records (``kernels.families``), Numba compiles one version of every kernel per record class:
whether a section uses curves at all is a constant folded at compile time (:func:`uses_curves`), so the
paper's loop carries no curve code (a run-time flag there cost the paper's step ~10 %, measured), while
the eco family's rules are a run-time flag of the one curve loop (:func:`uses_coast`): the curve method
and the eco family share one compiled stack, which halves what an eco journey compiles (it runs both).
The curve method's section holds coasting placeholders (no curves, no feet), never read. Every array
is float64 (offsets, node counts and the method too: one array type).
"""

from collections import namedtuple

from numba.extending import overload

PAPER_ARRAYS = ("limit_x_m", "limit_v_m_s", "grade_x_m", "grade", "target_x_m", "target_v_m_s", "v_start_m_s")
CURVE_ARRAYS = ("curve_w", "curve_offset", "curve_nodes", "curve_law")
# coast_x_m / coast_v_m_s: where each target's coasting curve ends (the target itself, or, where the eco
# family brakes into a limit drop, the point of its braking curve at the coast-to-brake speed)
COAST_ARRAYS = ("coast_w", "coast_nodes", "coast_key", "coast_offset", "coast_foot", "coast_x_m", "coast_v_m_s")

PaperSection = namedtuple("PaperSection", PAPER_ARRAYS)
CurveSection = namedtuple("CurveSection", PAPER_ARRAYS + CURVE_ARRAYS + COAST_ARRAYS + ("method",))

METHOD_PAPER, METHOD_CURVE, METHOD_ECO = 0, 1, 2
_RECORDS = (PaperSection, CurveSection)


def section_method(sec):
    """The method constant of a packed section: METHOD_PAPER, METHOD_CURVE or METHOD_ECO."""
    if type(sec) is PaperSection:
        return METHOD_PAPER
    if type(sec) is CurveSection:
        return int(sec.method[0])
    raise TypeError(f"not a packed section record: {type(sec).__name__} (kernels.pack.pack_section, "
                    "kernels.pack_braking.packed_section)")


def is_curve_type(sec_type):
    """For overloads, at typing time: True for a Numba :class:`CurveSection` type, False for a
    :class:`PaperSection` one, None for anything else."""
    cls = getattr(sec_type, "instance_class", None)
    return None if cls not in _RECORDS else cls is CurveSection


def uses_curves(sec):
    """True for a section of the curve method or the eco family (a compile-time constant in kernels)."""
    return section_method(sec) != METHOD_PAPER


@overload(uses_curves, inline="always")
def _uses_curves_compiled(sec):
    curves = is_curve_type(sec)
    if curves is not None:
        return lambda sec: curves


def uses_coast(sec):
    """True for a section of the eco family (in kernels: False at compile time for the paper's record,
    a run-time read of ``method`` for the curve record)."""
    return section_method(sec) == METHOD_ECO


@overload(uses_coast, inline="always")
def _uses_coast_compiled(sec):
    curves = is_curve_type(sec)
    if curves is True:
        return lambda sec: sec.method[0] == METHOD_ECO
    if curves is False:
        return lambda sec: False
