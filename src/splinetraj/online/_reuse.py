"""Output buffers of a window kernel, reused once nothing outside refers to them.

A replacement's result is a view of the buffer its window kernel filled (the new
block's arrays, its breakpoints, the knot's derivatives), so a buffer cannot be
refilled while any of those is alive. Making a fresh buffer and its views per
request is about a fifth of a replacement's cost; a `Pool` keeps a few buffers
with their views made once (a *slot*) and hands out one that nobody else holds.

"Nobody else holds it" is read from the reference counts: a slot's arrays are
referenced by the slot and by each other (the views by the slot, the buffer also by
the views' ``base``), and by nothing else while no result uses them. Anything
outside that keeps one alive (a trajectory, its block, an ``info`` entry, a view the
user made of one of them: numpy makes every view's ``base`` the buffer itself)
raises one count, so the sum of the counts equals the sum taken when the slot was
made exactly when the slot is free. A busy slot is left alone; when every slot is
busy (results kept, or shared by later trajectories) a new one is made and kept
in the place of a busy one beyond `MAX_SLOTS` (the results holding that one keep it).
So a result handed out is never written again, whatever the caller keeps, and
results kept for good do not stop the reuse.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import Any

__all__ = ["Pool", "MAX_SLOTS"]

#: Slots a pool keeps at most.
MAX_SLOTS = 4

#: Slots tried per request before a new one is made (a busy slot costs a few checks).
_TRIES = 2

_count = sys.getrefcount


class Pool:
    """Slots ``(buffer, views...)`` made by `make` (the kernel writes the buffer, every
    view is read-only; the last view is one the block holds, tried first: a slot kept
    by a live result is usually kept by its block); :meth:`take` returns a free one.
    Every slot is made by the same code, so the counts of a free one are the same for
    all: taken on the first, when nothing else can refer to it. Not thread-safe: one
    per replanner's buffers (one thread at a time)."""

    __slots__ = ("_make", "_ring", "_next", "_probe", "_total")

    def __init__(self, make: Callable[[], tuple[Any, ...]]) -> None:
        self._make = make
        self._ring: list[tuple[Any, ...]] = []
        self._next = 0
        self._probe = self._total = -1

    def take(self) -> tuple[Any, ...]:
        """A slot whose arrays nothing outside the pool refers to (its buffer may be
        overwritten): the next in turn, else the one after it, else a new one, which
        takes the place of the first tried once `MAX_SLOTS` are kept (the slot it
        replaces stays with the results that hold it)."""
        ring = self._ring
        i = self._next
        if i < len(ring):
            slot = ring[i]
            if _count(slot[-1]) == self._probe and sum(map(_count, slot)) == self._total:
                self._next = i + 1 if i + 1 < len(ring) else 0
                return slot
        return self._take_other()

    def _take_other(self) -> tuple[Any, ...]:
        ring = self._ring
        n = len(ring)
        first = i = self._next
        for _ in range(min(_TRIES, n) - 1):
            i = i + 1 if i + 1 < n else 0
            slot = ring[i]
            if _count(slot[-1]) == self._probe and sum(map(_count, slot)) == self._total:
                self._next = i + 1 if i + 1 < n else 0
                return slot
        slot = self._make()
        if not ring:
            self._probe = _count(slot[-1])
            self._total = sum(map(_count, slot))
        if n < MAX_SLOTS:
            ring.append(slot)
            self._next = 0
        else:
            ring[first] = slot
            self._next = first + 1 if first + 1 < n else 0
        return slot
