"""Memoising on the identity of frozen inputs: what a library call asks again and again.

Vehicles, tracks and their sections are frozen, so whatever is derived from one object (its packed
kernel record, a check that it passed) can be kept for the next call with the same object. Hashing
them by value costs microseconds (a vehicle is a tree of dataclasses, a section holds arrays and has
no hash); a dictionary look-up by ``id`` costs a tenth of that. The arguments are held with the
result, so their ids cannot be taken by other objects while the entry stands.
"""

import functools
import operator

_MISSING = object()


def by_identity(maxsize=256):
    """Decorator: memoise ``fn(*args)`` on the identity of every argument (an equal but other object
    is a miss, so pass the objects themselves, not numbers built per call). At most ``maxsize``
    entries, all dropped when full; an exception is never memoised. ``wrapper.cache_clear()`` empties it."""

    def decorate(fn):
        table = {}

        @functools.wraps(fn)
        def wrapper(*args):
            key = tuple(map(id, args))
            hit = table.get(key, _MISSING)
            if hit is not _MISSING and all(map(operator.is_, hit[0], args)):
                return hit[1]
            value = fn(*args)
            if len(table) >= maxsize:
                table.clear()
            table[key] = (args, value)
            return value

        wrapper.cache_clear = table.clear
        return wrapper

    return decorate
