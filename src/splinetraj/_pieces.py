"""How a :class:`~splinetraj.Trajectory` stores its segments: flat tables, or pieces.

A *flat table* (`Flat`) is what evaluation works on: breakpoints, the segment blocks
and, per segment, which block and which row of it, and which breakpoints are via
points. A trajectory made by :meth:`~splinetraj.Trajectory.splice` is instead a short
sequence of *pieces* (`Pieces`): runs of consecutive segments of flat tables
(shifted in time by a constant), so that replacing a window of a long trajectory
costs O(number of pieces), not O(number of segments), and shares every table of the
old trajectory. The flat table of a spliced trajectory is built on first use
(`flatten`), once; the control-loop queries (a state at one time, a via point's
breakpoint, a one-sided state at a breakpoint) work on the pieces directly.

This module is private to ``trajectory.py`` (it reads no Trajectory attribute).
"""

from __future__ import annotations

import bisect
from collections.abc import Sequence
from functools import lru_cache
from itertools import accumulate
from typing import Any, cast

import numpy as np
from numpy.typing import NDArray

from . import _kernels
from ._validation import fmt
from .exceptions import InputError
from .segments import MAX_BLOCKS, SegmentBlock, compact_blocks, readonly

__all__ = ["Flat", "Pieces", "MAX_PIECES", "flatten", "splice", "splice_end", "knot_window"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

#: Beyond this many pieces a splice flattens the result (O(n) once every few dozen
#: splices), so that every query stays O(log) and evaluation tables stay small.
MAX_PIECES = 24


class Flat:
    """The flat segment table of a trajectory (immutable; lists built lazily)."""

    __slots__ = ("breaks", "blocks", "seg_block", "seg_index", "via", "single",
                 "_bl", "_cum", "_sb", "_si")

    def __init__(
        self,
        breaks: FloatArray,
        blocks: tuple[SegmentBlock, ...],
        seg_block: IntArray,
        seg_index: IntArray,
        via: NDArray[np.bool_],
        single: bool | None = None,
        bl: list[float] | None = None,
        cum: list[int] | None = None,
    ) -> None:
        self.breaks = breaks
        self.blocks = blocks
        self.seg_block = seg_block
        self.seg_index = seg_index
        self.via = via
        if single is None:  # one block holding every segment, in order?
            n_seg = breaks.shape[0] - 1
            single = len(blocks) == 1 and blocks[0].n_segments == n_seg and bool(
                np.array_equal(seg_index, np.arange(n_seg))
            )
        self.single = single
        self._bl = bl
        self._cum = cum
        self._sb: list[int] | None = None
        self._si: list[int] | None = None

    @property
    def n_seg(self) -> int:
        return self.breaks.shape[0] - 1

    @property
    def bl(self) -> list[float]:
        """The breakpoints as a list (for bisect and scalar reads)."""
        if self._bl is None:
            self._bl = self.breaks.tolist()  # benign race: the same list
        return self._bl

    @property
    def cum(self) -> list[int]:
        """``cum[i]``: number of via points among breakpoints ``0..i-1``."""
        if self._cum is None:  # (a Python sum is the quicker below a few hundred)
            via = self.via
            self._cum = (list(accumulate(via.tolist(), initial=0)) if via.shape[0] < 256
                         else [0, *np.cumsum(via).tolist()])
        return self._cum

    def row(self, i: int) -> tuple[SegmentBlock, int]:
        """Block and row of segment `i`."""
        sb, si = self._sb, self._si
        if sb is None or si is None:
            sb = self._sb = self.seg_block.tolist()
            si = self._si = self.seg_index.tolist()
        return self.blocks[sb[i]], si[i]


class _WindowFlat(Flat):
    """The flat table of one window block: its segment tables are class constants
    (`_window_class`), so making one costs three attributes."""

    __slots__ = ()


_WINDOW_CLASSES: dict[tuple[int, bool], type[_WindowFlat]] = {}


def _window_class(n: int, start_via: bool) -> type[_WindowFlat]:
    """A `_WindowFlat` subclass whose instances hold `n` segments of block 0 with via
    flags ``[start_via, True, ...]`` (read-only tables shared by all of them)."""
    key = (n, start_via)
    cls = _WINDOW_CLASSES.get(key)
    if cls is None:
        zeros, arange, via, cum = _window_tables(n, start_via)
        cls = type(f"_WindowFlat{n}{'v' if start_via else ''}", (_WindowFlat,), {
            "__slots__": (), "seg_block": zeros, "seg_index": arange, "via": via,
            "single": True, "_cum": cum, "_sb": [0] * n, "_si": list(range(n)),
        })
        _WINDOW_CLASSES[key] = cls  # benign race: equal classes
    return cls


#: One piece: segments ``lo .. hi-1`` of a flat table, shifted later by ``shift`` s.
Piece = tuple[Flat, int, int, float]


class Pieces:
    """A trajectory as pieces, with the prefix tables its O(log) queries use."""

    __slots__ = ("parts", "starts", "seg_off", "knot_off", "n_seg", "n_knots", "t0", "tn")

    def __init__(self, parts: Sequence[Piece]) -> None:
        self.parts = parts = tuple(parts)
        starts: list[float] = []
        seg_off: list[int] = []
        knot_off: list[int] = []
        add_start = starts.append
        add_seg = seg_off.append
        add_knot = knot_off.append
        n_seg = 0
        n_knots = 0
        bl: list[float] = []
        cum: list[int] = []
        for src, lo, hi, shift in parts:
            bl = src._bl if src._bl is not None else src.bl
            cum = src._cum if src._cum is not None else src.cum
            add_start(bl[lo] + shift if shift else bl[lo])
            add_seg(n_seg)
            add_knot(n_knots)
            n_seg += hi - lo
            n_knots += cum[hi] - cum[lo]
        self.starts = starts
        self.seg_off = seg_off
        self.knot_off = knot_off
        self.n_seg = n_seg
        self.n_knots = n_knots + cum[hi + 1] - cum[hi]
        self.t0 = starts[0]
        self.tn = bl[hi] + shift if shift else bl[hi]

    @classmethod
    def whole(cls, flat: Flat) -> Pieces:
        return cls(((flat, 0, flat.n_seg, 0.0),))

    # --------------------------------------------------------------- lookups
    def piece_of_segment(self, i: int) -> tuple[Flat, int, float]:
        """Flat table, its segment index and the shift of global segment `i`
        (``i = n_seg``: the final breakpoint, as the last piece's ``hi``)."""
        p = bisect.bisect_right(self.seg_off, i) - 1
        src, lo, _, shift = self.parts[p]
        return src, lo + i - self.seg_off[p], shift

    def breakpoint_time(self, i: int) -> float:
        src, k, shift = self.piece_of_segment(i)
        return src.bl[k] + shift if shift else src.bl[k]

    def knot_breakpoint(self, k: int) -> int:
        """Global breakpoint index of via point `k` (0-based, in range)."""
        if k == self.n_knots - 1:
            src, _, hi, _ = self.parts[-1]
            if src.via[hi]:
                return self.n_seg
        p = bisect.bisect_right(self.knot_off, k) - 1
        src, lo, _, _ = self.parts[p]
        target = src.cum[lo] + k - self.knot_off[p]
        i = bisect.bisect_left(src.cum, target + 1) - 1
        return self.seg_off[p] + i - lo

    def locate(self, t: float) -> int:
        """Global segment of time `t` in ``[t0, tn]`` (half-open, the last closed)."""
        p = bisect.bisect_right(self.starts, t) - 1
        if p < 0:
            p = 0
        src, lo, hi, shift = self.parts[p]
        i = _kernels.locate_shifted(src.breaks, shift, lo, hi, t)
        return self.seg_off[p] + i - lo

    def state(
        self, t: float, max_derivative: int, out: FloatArray | None, left: bool = False
    ) -> FloatArray:
        """Derivatives 0..max_derivative at `t` (in the domain): right-continuous, or
        `left`: at a breakpoint the segment that ends there (not at ``t0``)."""
        if left:
            i = self.locate(t)
            if i > 0 and self.breakpoint_time(i) == t:
                return self.segment_state(i - 1, None, max_derivative, out)
            return self.segment_state(i, t - self.breakpoint_time(i), max_derivative, out)
        p = bisect.bisect_right(self.starts, t) - 1
        if p < 0:
            p = 0
        src, lo, hi, shift = self.parts[p]
        if shift == 0.0 and src.single and (hi == src.n_seg or t < src.bl[hi]):
            got = src.blocks[0].state_at(src.breaks, t, max_derivative, out)
            if got is not None and got.shape[0]:
                return got
        i = _kernels.locate_shifted(src.breaks, shift, lo, hi, t)
        block, row = src.row(i)
        return block.state(row, t - (src.bl[i] + shift), max_derivative, out)

    def segment(self, i: int) -> tuple[SegmentBlock, int, float]:
        """Block, row and start time of global segment `i`."""
        src, k, shift = self.piece_of_segment(i)
        block, row = src.row(k)
        return block, row, src.bl[k] + shift if shift else src.bl[k]

    def segment_state(
        self, i: int, x: float | None, max_derivative: int, out: FloatArray | None = None
    ) -> FloatArray:
        """Derivatives of global segment `i` at local time `x` (None: at its end)."""
        src, k, shift = self.piece_of_segment(i)
        block, row = src.row(k)
        if x is None:
            x = self.breakpoint_time(i + 1) - (src.bl[k] + shift)
        return block.state(row, x, max_derivative, out)


def splice(
    pieces: Pieces, block: SegmentBlock, breaks: FloatArray, times: list[float], start: int,
    start_via: bool, end: int, shift: float, cache: list[Any] | None = None, k_head: int = -1,
    cell: int = -1,
) -> tuple[Pieces | None, Flat | None]:
    """The pieces of global segments ``0..start-1`` (the last one cut at ``times[0]``
    when that is not a breakpoint), the segments of `block` over `times` (read-only
    `breaks` as an array, owned by the result), then the
    segments from breakpoint `end` on, shifted by `shift`. Returns the new pieces, or
    (beyond `MAX_PIECES`) the flattened table.

    `k_head` >= 0 (an online replacement): the window keeps the number of via points,
    `k_head` of them before breakpoint `start`; without shift, pieces of one part are
    then spliced from these integers and the times alone, reading nothing of the
    source but its part (and no cache), so that what a request touches does not grow
    with the trajectory. Else `cache` (``cache[cell]`` if `cell` >= 0, read only when
    needed): a one-item list the caller keeps for this place
    of `pieces` alone (the same `start`, `start_via`, `end` and number of new
    segments; e.g. an online replanner's per via point), in which a splice without
    `shift` keeps what does not depend on the window (the pieces around it, their
    prefix tables), so that the next splice there only puts the new window between
    them."""
    parts = pieces.parts
    if k_head >= 0 and not shift and len(parts) == 1 and not parts[0][3]:
        n_new = len(times) - 1
        window: Flat = object.__new__(_ONLINE_CLASSES[start_via][n_new])
        window.breaks = breaks
        window.blocks = (block,)
        window._bl = times
        src, lo, hi, sh = parts[0]
        k_window = k_head + start_via + n_new - 1  # via points before the window's end
        made = object.__new__(Pieces)
        if lo + end < hi:  # a tail: it starts at the window's end, the same time
            after = (src, lo + end, hi, sh)
            if start:
                made.parts = ((src, lo, lo + start, sh), (window, 0, n_new, 0.0), after)
                made.starts = [pieces.t0, times[0], times[-1]]
                made.seg_off = [0, start, start + n_new]
                made.knot_off = [0, k_head, k_window]
            else:
                made.parts = ((window, 0, n_new, 0.0), after)
                made.starts = [times[0], times[-1]]
                made.seg_off = [0, n_new]
                made.knot_off = [0, k_window]
            made.n_seg = pieces.n_seg + start + n_new - end
            made.n_knots = pieces.n_knots
            made.tn = pieces.tn
        else:
            if start:
                made.parts = ((src, lo, lo + start, sh), (window, 0, n_new, 0.0))
                made.starts = [pieces.t0, times[0]]
                made.seg_off = [0, start]
                made.knot_off = [0, k_head]
            else:
                made.parts = ((window, 0, n_new, 0.0),)
                made.starts = [times[0]]
                made.seg_off = [0]
                made.knot_off = [0]
            made.n_seg = start + n_new
            made.n_knots = k_window + 1
            made.tn = times[-1]
        made.t0 = made.starts[0]
        return made, None
    if cell >= 0 and cache is not None:
        cache = cache[cell]
    if cache is not None and not shift:
        around = cache[0]
        if around is not None:
            return around.around(block, breaks, times), None
        new, flat = splice(pieces, block, breaks, times, start, start_via, end, shift)
        if new is not None:
            cache[0] = _Around(new, breaks, start_via)
        return new, flat
    n_new = len(times) - 1
    cls = _WINDOW_CLASSES.get((n_new, start_via)) or _window_class(n_new, start_via)
    window = object.__new__(cls)
    window.breaks = breaks
    window.blocks = (block,)
    window._bl = times
    if len(parts) == 1:  # a flat table: its head, the window, its tail; tables in O(1)
        src, lo, hi, sh = parts[0]
        cum = src.cum
        new = Pieces.__new__(Pieces)
        head = start > 0
        tail = lo + end < hi
        n_knots_head = cum[lo + start] - cum[lo]
        n_knots_window = int(start_via) + n_new - 1
        sh_tail = sh + shift
        t_tail = src.bl[lo + end] + sh_tail if sh_tail else src.bl[lo + end]
        new_parts: tuple[Piece, ...]
        if head and tail:
            new_parts = ((src, lo, lo + start, sh), (window, 0, n_new, 0.0),
                         (src, lo + end, hi, sh_tail))
            new.starts = [pieces.t0, times[0], t_tail]
            new.seg_off = [0, start, start + n_new]
            new.knot_off = [0, n_knots_head, n_knots_head + n_knots_window]
        elif head:
            new_parts = ((src, lo, lo + start, sh), (window, 0, n_new, 0.0))
            new.starts = [pieces.t0, times[0]]
            new.seg_off = [0, start]
            new.knot_off = [0, n_knots_head]
        elif tail:
            new_parts = ((window, 0, n_new, 0.0), (src, lo + end, hi, sh_tail))
            new.starts = [times[0], t_tail]
            new.seg_off = [0, n_new]
            new.knot_off = [0, n_knots_window]
        else:
            new_parts = ((window, 0, n_new, 0.0),)
            new.starts = [times[0]]
            new.seg_off = [0]
            new.knot_off = [0]
        new.parts = new_parts
        n_tail = hi - lo - end if tail else 0
        new.n_seg = start + n_new + n_tail
        knots = n_knots_head + n_knots_window
        if tail:
            knots += cum[hi] - cum[lo + end] + cum[hi + 1] - cum[hi]
            new.tn = src.bl[hi] + sh_tail if sh_tail else src.bl[hi]
        else:
            knots += 1  # the window's end is a via point
            new.tn = times[-1]
        new.n_knots = knots
        new.t0 = new.starts[0]
        return new, None
    new = _splice_parts(pieces, window, n_new, times, start, start_via, end, shift)
    if len(new.parts) > MAX_PIECES:
        return None, flatten(new)
    return new, None


def _splice_parts(
    pieces: Pieces, window: Flat, n_new: int, times: list[float], start: int, start_via: bool,
    end: int, shift: float,
) -> Pieces:
    """`splice` of pieces: the parts before the window and their prefix tables as they
    were (the last one cut), those after it moved by whole offsets (their start times
    and the end recomputed with the added shift, as `Pieces` computes them)."""
    parts, seg_off, knot_off = pieces.parts, pieces.seg_off, pieces.knot_off
    new = Pieces.__new__(Pieces)
    if start > 0:
        ph = bisect.bisect_right(seg_off, start - 1) - 1
        src, lo, _, sh = parts[ph]
        cut = lo + start - seg_off[ph]
        cum = src.cum
        k_head = knot_off[ph] + cum[cut] - cum[lo]
        head_parts = (*parts[:ph], (src, lo, cut, sh))
        starts = pieces.starts[: ph + 1]
        offs = seg_off[: ph + 1]
        knots = knot_off[: ph + 1]
    else:
        k_head = 0
        head_parts = ()
        starts, offs, knots = [], [], []
    starts.append(times[0])
    offs.append(start)
    knots.append(k_head)
    k_window = int(start_via) + n_new - 1
    n_tail = pieces.n_seg - end
    if n_tail:
        pt = bisect.bisect_right(seg_off, end) - 1
        src, lo, hi, sh = parts[pt]
        first = lo + end - seg_off[pt]
        cum = src.cum
        k_end = knot_off[pt] + cum[first] - cum[lo]  # knots before breakpoint `end`
        tail = [(src, first, hi, sh + shift if shift else sh)]
        tail.extend((s, a, b, h + shift if shift else h) for s, a, b, h in parts[pt + 1 :])
        for s, a, _, h in tail:
            bl = s._bl if s._bl is not None else s.bl
            starts.append(bl[a] + h if h else bl[a])
        d_seg = start + n_new - end
        d_knot = k_head + k_window - k_end
        offs.append(start + n_new)
        offs.extend(x + d_seg for x in seg_off[pt + 1 :])
        knots.append(k_head + k_window)
        knots.extend(x + d_knot for x in knot_off[pt + 1 :])
        s, _, b, h = tail[-1]
        new.tn = s.bl[b] + h if h else s.bl[b]
        new.n_knots = pieces.n_knots + d_knot
        new.parts = (*head_parts, (window, 0, n_new, 0.0), *tail)
    else:
        new.tn = times[-1]
        new.n_knots = k_head + k_window + 1  # the window's end is a via point
        new.parts = (*head_parts, (window, 0, n_new, 0.0))
    new.starts = starts
    new.seg_off = offs
    new.knot_off = knots
    new.n_seg = start + n_new + n_tail
    new.t0 = starts[0]
    return new


class _Around:
    """What a splice keeps of the pieces around its window (`splice`'s cache): the
    parts before and after it and their start times, and the prefix tables and totals
    of the result (shared, never modified, by every splice at that place)."""

    __slots__ = ("pre", "post", "starts_pre", "starts_post", "seg_off", "knot_off",
                 "n_seg", "n_knots", "t0", "tn", "window_class", "n_new")

    def __init__(self, made: Pieces, breaks: FloatArray, start_via: bool) -> None:
        w = next(i for i, part in enumerate(made.parts) if part[0].breaks is breaks)
        self.pre = made.parts[:w]
        self.post = made.parts[w + 1 :]
        self.starts_pre = made.starts[:w]
        self.starts_post = made.starts[w + 1 :]
        self.seg_off = made.seg_off
        self.knot_off = made.knot_off
        self.n_seg = made.n_seg
        self.n_knots = made.n_knots
        self.t0 = made.t0 if w else None  # None: the window's start, its end
        self.tn = made.tn if self.post else None
        self.n_new = n_new = breaks.shape[0] - 1
        self.window_class = _WINDOW_CLASSES[(n_new, start_via)]

    def around(self, block: SegmentBlock, breaks: FloatArray, times: list[float]) -> Pieces:
        window = object.__new__(self.window_class)
        window.breaks = breaks
        window.blocks = (block,)
        window._bl = times
        new = object.__new__(Pieces)
        new.parts = (*self.pre, (window, 0, self.n_new, 0.0), *self.post)
        new.starts = [*self.starts_pre, times[0], *self.starts_post]
        new.seg_off = self.seg_off
        new.knot_off = self.knot_off
        new.n_seg = self.n_seg
        new.n_knots = self.n_knots
        new.t0 = times[0] if self.t0 is None else self.t0
        new.tn = times[-1] if self.tn is None else self.tn
        return new


def splice_end(pieces: Pieces, times: list[float], shift: float) -> tuple[int, bool, int]:
    """Where `splice` over `times` cuts `pieces`: the first replaced segment, the via
    flag of the window's start, and the breakpoint ``t_c`` with ``t_c + shift ==
    times[-1]`` the kept tail starts at (InputError if there is none after the start)."""
    t0, t1 = times[0], times[-1]
    j = pieces.locate(t0)
    if pieces.breakpoint_time(j) == t0:  # segments 0..j-1 stay, t0 keeps its via flag
        src, k, _ = pieces.piece_of_segment(j)
        start, start_via = j, bool(src.via[k])
    else:  # segment j is cut at t0
        start, start_via = j + 1, False
    t_c = t1 - shift
    if pieces.t0 <= t_c <= pieces.tn:
        c = pieces.locate(t_c)
        for end in (c, c + 1, c - 1):
            if start <= end <= pieces.n_seg:
                b = pieces.breakpoint_time(end)
                if not shift and b == t1:
                    return start, start_via, end
                # a tail shifted before is shifted by the sum of its shifts (as the
                # flattened table computes it): either rounding names the breakpoint
                src, k, sh = pieces.piece_of_segment(end)
                if shift and (b + shift == t1 or src.bl[k] + (sh + shift) == t1):
                    return start, start_via, end
    raise InputError(
        f"`times[-1]`={fmt(t1)} s must be a breakpoint of the trajectory after `times[0]`, "
        f"plus `shift`={fmt(shift)} s"
    )


def knot_window(pieces: Pieces, k: int, m: int) -> tuple[Any, ...]:
    """What replacing via point `k` (1..n_knots-1) needs, in one pass: whether it is
    the final knot; the breakpoint indices of via points k-1, k and k+1 (k for the
    final one) and their times; the times of the breakpoints strictly between k-1 and k
    and ``(block, row, start)`` of the segments there; whether `pieces` is one part
    without shift (then `splice` splices it from counts); the one-sided state
    (derivatives 0..m-1) at the window's end: the right limit at via point k+1 (the
    left limit at t_n), or the left limit at the final knot."""
    final = k == pieces.n_knots - 1
    a = pieces.knot_breakpoint(k - 1)
    parts = pieces.parts
    flat = len(parts) == 1 and not parts[0][3]  # what `splice` splices from counts
    p = bisect.bisect_right(pieces.seg_off, a) - 1
    src, lo, hi, sh = parts[p]
    i = lo + a - pieces.seg_off[p]
    g = a
    vias: list[int] = []
    times: list[float] = []
    segs = []
    prev: tuple[SegmentBlock, int, float] | None = None
    while True:  # breakpoints a, a+1, ... (piece by piece) up to the via points needed
        bl = src.bl
        t = bl[i] + sh if sh else bl[i]
        times.append(t)
        cum = src.cum
        if g > a and cum[i + 1] > cum[i]:
            vias.append(g)
            if final or len(vias) == 2:
                break
        block, row = src.row(i)
        prev = (block, row, t)  # segment g
        if not vias:
            segs.append(prev)
        g += 1
        i += 1
        if i == hi and p + 1 < len(parts):
            p += 1
            src, lo, hi, sh = parts[p]
            i = lo
    b = vias[0]
    t_knot = times[b - a]
    inner = tuple(times[1 : b - a])
    block, row, start = cast(tuple[SegmentBlock, int, float], prev)
    if final:  # the left limit at the knot
        return (True, a, b, b, times[0], t_knot, t_knot, inner, tuple(segs), flat,
                block.state(row, t_knot - start, m - 1))
    if i < hi:  # the right limit at t_{k+1}
        block, row = src.row(i)
        end = block.state(row, 0.0, m - 1)
    else:  # the left limit at t_n
        end = block.state(row, times[-1] - start, m - 1)
    return (False, a, b, vias[1], times[0], t_knot, times[-1], inner, tuple(segs), flat, end)


def flatten(pieces: Pieces) -> Flat:
    """The flat table of `pieces`: tables concatenated (shifted breakpoints added in
    floating point, as the pieces' queries compute them), blocks shared; blocks that
    no segment uses are dropped and beyond `MAX_BLOCKS` those of one family and layout
    are merged (`compact_blocks`), so evaluation visits few blocks."""
    parts = pieces.parts
    breaks = []
    via = []
    seg_block = []
    seg_index = []
    blocks: list[SegmentBlock] = []
    where: dict[int, int] = {}
    for src, lo, hi, shift in parts:
        b = src.breaks[lo:hi]
        breaks.append(b + shift if shift else b)
        via.append(src.via[lo:hi])
        used = np.unique(src.seg_block[lo:hi])
        remap = np.empty(len(src.blocks), dtype=np.intp)
        for k in used.tolist():
            blk = src.blocks[k]
            pos = where.get(id(blk))
            if pos is None:
                pos = where[id(blk)] = len(blocks)
                blocks.append(blk)
            remap[k] = pos
        seg_block.append(remap[src.seg_block[lo:hi]])
        seg_index.append(src.seg_index[lo:hi])
    src, _, hi, shift = parts[-1]
    breaks.append(np.array([src.bl[hi] + shift]))
    via.append(src.via[hi : hi + 1])
    sb = np.concatenate(seg_block)
    si = np.concatenate(seg_index)
    if len(blocks) > MAX_BLOCKS:
        new_blocks, sb_l, si_l = compact_blocks(blocks, sb.tolist(), si.tolist())
        blocks = list(new_blocks)
        sb = np.array(sb_l, dtype=np.intp)
        si = np.array(si_l, dtype=np.intp)
    return Flat(
        readonly(np.concatenate(breaks)),
        tuple(blocks),
        readonly(sb),
        readonly(si),
        readonly(np.concatenate(via)),
    )


_TABLES: dict[tuple[int, bool], tuple[IntArray, IntArray, NDArray[np.bool_], list[int]]] = {}


def _window_tables(n: int, start_via: bool) -> tuple[IntArray, IntArray, NDArray[np.bool_],
                                                     list[int]]:
    """Segment tables of a window block of `n` segments (read-only, shared): block 0,
    rows 0..n-1, via flags ``[start_via, True, ...]`` and their counts (`Flat.cum`)."""
    key = (n, start_via)
    got = _TABLES.get(key)
    if got is None:
        via = [start_via] + [True] * n
        got = _TABLES[key] = (
            readonly(np.zeros(n, dtype=np.intp)),
            readonly(np.arange(n, dtype=np.intp)),
            readonly(np.array(via, dtype=bool)),
            [0] + np.cumsum(via).tolist(),
        )  # benign race: equal tables
    return got


def single_tables(n_seg: int, via: NDArray[np.bool_] | None
                  ) -> tuple[IntArray, IntArray, NDArray[np.bool_]]:
    """Read-only tables of one block holding `n_seg` segments in order: block 0, rows
    ``0..n_seg-1`` and the via flags (`via` flagged read-only, or all True); shared
    between trajectories up to 4096 segments (read-only: sharing is safe)."""
    zeros, index, ones = _single_tables(n_seg) if n_seg <= 4096 else _make_single(n_seg)
    return zeros, index, ones if via is None else readonly(via)


def _make_single(n_seg: int) -> tuple[IntArray, IntArray, NDArray[np.bool_]]:
    return (readonly(np.zeros(n_seg, dtype=np.intp)),
            readonly(np.arange(n_seg, dtype=np.intp)),
            readonly(np.ones(n_seg + 1, dtype=bool)))


_single_tables = lru_cache(maxsize=32)(_make_single)


#: The window classes of online replacements (one or two segments), by via flag.
_ONLINE_CLASSES: list[list[type[_WindowFlat]]] = [
    [_WindowFlat, *(_window_class(n, via) for n in (1, 2))] for via in (False, True)
]
