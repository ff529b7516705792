"""Records whose arrays a compiled call borrows: no reference counting inside the kernels.

Numba counts references to every array it holds: each compiled function increments the count of
every array in its arguments when it starts and decrements it at every exit, and so does every
named-tuple field it takes apart. A packed vehicle and section hold 30-60 arrays, and the count is an
atomic instruction (~20 cycles each): a run restarted by the searches at the cruise end (~60 steps)
spent a fifth of its time there (perf: ``NRT_incref``/``NRT_decref``), the eco family's records,
with their curve tables, more.

:func:`borrowed` returns the same record with every array's reference-count pointer (its NRT
``meminfo``) cleared: Numba skips the count of an array without one. The entry points called from
Python keep the real record, and so its arrays, alive for the whole call; inside it the kernels take
the borrowed one. A borrowed array must not outlive that call (none is returned or stored: the
kernels return scalars and fill the arrays they are given).
"""

from numba import types
from numba.core import cgutils
from numba.extending import intrinsic


def _holds_arrays(ty):
    if isinstance(ty, types.Array):
        return True
    return isinstance(ty, types.BaseTuple) and any(_holds_arrays(t) for t in ty.types)


def _cleared(builder, ty, value):
    if isinstance(ty, types.Array):
        # member 0 of Numba's array struct is the meminfo (numba.core.datamodel.models.ArrayModel)
        return builder.insert_value(value, cgutils.get_null_value(value.type.elements[0]), 0)
    for i, member in enumerate(ty.types):
        if _holds_arrays(member):
            value = builder.insert_value(value, _cleared(builder, member, builder.extract_value(value, i)), i)
    return value


@intrinsic
def borrowed(typingctx, record):
    """``record`` (an array or a tuple, named or not, of arrays, scalars and such tuples) with every
    array in it borrowed: the same data, shapes and values, no reference counting."""
    if not _holds_arrays(record):
        return None

    def codegen(context, builder, signature, args):
        value = _cleared(builder, record, args[0])
        # the result is a new reference by Numba's rules: a no-op for the cleared arrays, and right for
        # any other counted member a record might hold
        context.nrt.incref(builder, record, value)
        return value

    return record(record), codegen
