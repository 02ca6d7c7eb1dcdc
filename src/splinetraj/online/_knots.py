"""What a :class:`~splinetraj.online.Replanner` keeps per via point (`Knot`), and how
it carries that across a replacement (`Lineage`), so that successive replacements of a
running trajectory find their windows already looked up.

A replacement of via point ``k`` changes the trajectory only between its window's
start and ``t_{k+1}``; the via points keep their indices and, unless limits stretched
the window, every breakpoint after it keeps its time. So the look-up of via point
``j`` made on the old trajectory holds on the new one: as it is for ``j <= k - 3``
(its window ends at or before ``t_{k-2}``), with its breakpoint indices moved by the
number of segments the window gained for ``j >= k + 2`` (for ``j = k + 2`` without
the left limit at ``t_{k+1}``, which is new). Nothing else is carried.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..segments import PolynomialBlock
from ..trajectory import Trajectory

__all__ = ["Knot", "Lineage", "MAX_LINEAGE"]

FloatArray = NDArray[np.float64]

#: A replanner moved on to a result looks up to this many revisions back.
MAX_LINEAGE = 8


class Knot:
    """What a replacement of one via point needs from the trajectory, found once: the
    window's breakpoints, the old segments before the knot, and the kernel's data rows
    with the window end's state (`inside`; the start's rows are written per request)
    and, on the first request from before the window, a copy with the state at
    ``t_{i-1}`` (`before`)."""

    __slots__ = ("a", "b", "c", "t_prev", "t_knot", "t_end", "inner", "segs", "final",
                 "before", "inside", "left_inside", "splices")

    def __init__(self, traj: Trajectory, k: int, m: int) -> None:
        (self.final, self.a, self.b, self.c, self.t_prev, self.t_knot, self.t_end,
         self.inner, segs, flat, end) = traj._knot_window(k, m)
        # ``(block, row, start, coefficients)`` of the old segments before the knot; the
        # coefficients of a polynomial one, which the window kernel evaluates itself
        self.segs = tuple(
            (blk, row, t, _c_contiguous_readonly(blk.coefficients)
             if isinstance(blk, PolynomialBlock) else None)
            for blk, row, t in segs
        )
        self.inside = inside = np.zeros((3 * m, traj.n_joints))
        if self.final:  # by default the end conditions are kept
            inside[2 * m + 1 :] = end[1:]
        else:
            inside[m + 1 : 2 * m + 1] = end
        self.left_inside = inside[:m]
        self.before: FloatArray | None = None
        # the splice's cache cells, for this trajectory only: from before the window,
        # then from inside it after 0, 1, ... breakpoints between t_{i-1} and t_i (none
        # for a flat trajectory: it is spliced from the window's counts)
        self.splices: list[list[Any]] | None = (
            None if flat else [[None] for _ in range(len(self.segs) + 1)])

    def before_data(self, traj: Trajectory, m: int) -> FloatArray:
        """The data rows of a request from before the window (made on the first)."""
        data = self.inside.copy()
        if self.a > 0:  # the left limit at t_{i-1} (the side already executed)
            block, row, start = traj.segment(self.a - 1)
            block.state(row, self.t_prev - start, m - 1, data[:m])
        else:
            block, row, _, _ = self.segs[0]
            block.state(row, 0.0, m - 1, data[:m])
        self.before = data
        return data

    def moved(self, delta: int, keep_before: bool) -> Knot:
        """This look-up for another trajectory, with its breakpoint indices `delta`
        later (the same times, segments and rows; the state at ``t_{i-1}`` only if
        `keep_before`; not the splice's cache, which is the old trajectory's)."""
        new = object.__new__(Knot)
        for name in Knot.__slots__:
            setattr(new, name, getattr(self, name))
        new.a = self.a + delta
        new.b = self.b + delta
        new.c = self.c + delta
        if not keep_before:
            new.before = None
        new.splices = [[None] for _ in range(len(self.segs) + 1)]  # (pieces, then)
        return new


class Lineage:
    """How a trajectory came from the one a replanner last replaced: the old
    replanner's look-ups (`knots`), the replaced via point, the window's end
    breakpoint before and after (for ``j >= k + 2`` only if no time was added), and
    the old trajectory's own lineage (`parent`, at most `MAX_LINEAGE` deep)."""

    __slots__ = ("knots", "k", "delta", "tail", "parent", "depth")

    def __init__(self, knots: list[Knot | None], k: int, old_end: int, new_end: int,
                 same_tail: bool, parent: Lineage | None) -> None:
        self.knots = knots
        self.k = k
        self.delta = new_end - old_end
        self.tail = same_tail
        depth: int = parent.depth + 1 if parent is not None else 1
        if depth > MAX_LINEAGE:
            parent, depth = None, 1
        self.parent: Lineage | None = parent
        self.depth: int = depth

    def find(self, j: int) -> Knot | None:
        """The look-up of via point `j` on the new trajectory, if one was made on an
        older one that still holds (see the module's docstring); else None."""
        node: Lineage | None = self
        delta = 0
        keep_before = True
        while node is not None:
            k = node.k
            if j >= k + 2 and node.tail:
                delta += node.delta
                keep_before = keep_before and j != k + 2
            elif j > k - 3:
                return None
            got = node.knots[j]
            if got is not None:
                return got.moved(delta, keep_before)
            node = node.parent
        return None


def lineage_of(last: Any, trajectory: Trajectory, knots: list[Knot | None],
               parent: Lineage | None) -> Lineage | None:
    """The lineage of `trajectory` if it is `last`'s result (``(result, k, old end
    breakpoint, new end breakpoint, added time)`` of a replanner's last replacement)."""
    if last is None or last[0] is not trajectory:
        return None
    _, k, old_end, new_end, shift = last
    return Lineage(knots, k, old_end, new_end, not shift, parent)


def _c_contiguous_readonly(c: FloatArray) -> FloatArray | None:
    """Polynomial coefficients in the one layout the window kernels take, else None."""
    if c.dtype == np.float64 and c.flags.c_contiguous and not c.flags.writeable:
        return c
    return None
