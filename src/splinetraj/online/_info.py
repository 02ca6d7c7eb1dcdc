"""The ``info`` of a replacement's result: a read-only mapping made from one tuple.

A request fills twelve entries; a dict per result (a copy of a template and eight
item stores, then a read-only proxy) is about a twentieth of a replacement's cost, so
the result's ``info`` is a `ReplaceInfo`: a :class:`~collections.abc.Mapping` over a
tuple of the values in the order of `KEYS`, which every request makes at once.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from typing import Any

__all__ = ["ReplaceInfo", "KEYS"]

#: The entries of a replacement's ``info``, in order.
KEYS = ("producer", "base_method", "replaced_index", "replace_method", "order", "equalize",
        "window", "knot_time", "original_knot_time", "knot_derivatives", "added_time",
        "window_stretch")

_INDEX = {key: i for i, key in enumerate(KEYS)}


class ReplaceInfo(Mapping[str, Any]):
    """Read-only ``info`` of a replaced trajectory (the values of `KEYS`, immutable:
    floats, ints, tuples and read-only arrays)."""

    __slots__ = ("_values",)

    def __init__(self, values: tuple[Any, ...]) -> None:
        self._values = values

    def __getitem__(self, key: str) -> Any:
        return self._values[_INDEX[key]]

    def __iter__(self) -> Iterator[str]:
        return iter(KEYS)

    def __len__(self) -> int:
        return len(KEYS)

    def __contains__(self, key: object) -> bool:
        return key in _INDEX

    def __repr__(self) -> str:
        return repr(dict(zip(KEYS, self._values, strict=True)))
