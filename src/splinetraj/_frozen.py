"""Deeply immutable copies of plain data: ``Trajectory.info`` and everything in it.

:func:`frozen` turns mappings into :class:`FrozenDict` and lists into :class:`FrozenList`
(both still ``==`` to dicts and lists and written by ``json.dumps``), flags arrays
read-only and refuses data nested deeper than :data:`MAX_INFO_DEPTH` levels (saved
files are untrusted input).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from .exceptions import InputError

__all__ = ["frozen", "FrozenDict", "FrozenList", "MAX_INFO_DEPTH"]


#: Deepest nesting of lists and mappings accepted in ``Trajectory.info``.
MAX_INFO_DEPTH = 32


class FrozenDict(dict):  # type: ignore[type-arg]
    """A dict that refuses changes (``json.dumps`` and ``==`` with dicts still work)."""

    def _refuse(self, *args: Any, **kwargs: Any) -> None:
        raise TypeError("this mapping is read-only (part of an immutable trajectory)")

    __setitem__ = __delitem__ = __ior__ = _refuse  # type: ignore[assignment]
    clear = pop = popitem = setdefault = update = _refuse  # type: ignore[assignment]

    def __reduce__(self) -> tuple[Any, ...]:
        return (FrozenDict, (dict(self),))


class FrozenList(list):  # type: ignore[type-arg]
    """A list that refuses changes (``==`` with lists and ``json.dumps`` still work)."""

    def _refuse(self, *args: Any, **kwargs: Any) -> None:
        raise TypeError("this list is read-only (part of an immutable trajectory)")

    __setitem__ = __delitem__ = __iadd__ = __imul__ = _refuse  # type: ignore[assignment]
    append = clear = extend = insert = pop = remove = reverse = sort = _refuse  # type: ignore

    def __reduce__(self) -> tuple[Any, ...]:
        return (FrozenList, (list(self),))


_ATOMS = frozenset({str, float, int, bool, type(None)})


def frozen(value: Any, name: str = "info", depth: int = 0, _path: Any = None) -> Any:
    """A deeply immutable copy of plain data: mappings become :class:`FrozenDict`,
    lists :class:`FrozenList` (tuples stay tuples, sets become frozensets); writable
    arrays are copied and flagged read-only. Already frozen containers are reused.

    Every producer's result passes here, so the common cases are tested by exact type
    first (leaves return at once, plain dicts and lists skip the abstract-class tests),
    and the path that names a too-deep value (``name['key'][0]``) is kept as a chain of
    (parent, key) pairs and spelt out only for the error."""
    cls = value.__class__
    if cls in _ATOMS or isinstance(value, (FrozenDict, FrozenList)):
        return value  # a leaf, or built by this function: frozen all the way down
    if depth > MAX_INFO_DEPTH:
        keys = []
        while _path is not None:
            _path, key = _path
            keys.append(key)
        where = name + "".join(f"[{k!r}]" for k in reversed(keys))
        raise InputError(f"`{where}` is nested deeper than {MAX_INFO_DEPTH} levels")
    if isinstance(value, np.ndarray):
        if value.flags.writeable:
            value = value.copy()
            value.setflags(write=False)
        return value

    d = depth + 1
    if cls is dict or (cls is not list and cls is not tuple and isinstance(value, Mapping)):
        out = {}
        for k, v in value.items():  # leaves, frozen values, tables, read-only arrays inline
            vc = v.__class__
            if vc in _ATOMS or vc is FrozenList or vc is FrozenDict or (
                vc is np.ndarray and not v.flags.writeable and d <= MAX_INFO_DEPTH
            ):
                out[k] = v
            elif vc is list and d <= MAX_INFO_DEPTH and (table := _table(v, d)) is not None:
                out[k] = table
            else:
                out[k] = frozen(v, name, d, (_path, k))
        return FrozenDict(out)
    if isinstance(value, (list, tuple)):
        if _ATOMS.issuperset(map(type, value)):  # leaves only (one C loop)
            items = value
        else:  # lists of leaves inline (rows of a table), the rest recursively
            items = [v if v.__class__ in _ATOMS else FrozenList(v) if (
                v.__class__ is list and d <= MAX_INFO_DEPTH and _ATOMS.issuperset(map(type, v))
            ) else frozen(v, name, d, (_path, i)) for i, v in enumerate(value)]
        return FrozenList(items) if isinstance(value, list) else tuple(items)
    if isinstance(value, (set, frozenset)):
        return frozenset(value)
    return value


def _table(rows: list[Any], depth: int) -> FrozenList | None:
    """`rows` (a list at `depth`) frozen if it holds only leaves, or only lists of
    leaves one level deeper (a table, e.g. per-joint end derivatives); else None."""
    if _ATOMS.issuperset(map(type, rows)):
        return FrozenList(rows)
    if depth < MAX_INFO_DEPTH and all(
        r.__class__ is list and _ATOMS.issuperset(map(type, r)) for r in rows
    ):
        return FrozenList([FrozenList(r) for r in rows])
    return None
