"""The extreme search of segment families without a closed form (e.g. trigonometric):
samples, safeguarded Newton refinement of the bracketed stationary points, sub-cells of
the cells that could hide more (their brackets refined too, rev9), and Taylor bounds of
what an unbracketed one could add on the sub-cells flat enough to hide one (issue 16:
the whole-cell bound ``2 M3 delta**3`` was up to 1.9 % of the peak at flat extrema). The default of
:meth:`splinetraj.segments.SegmentBlock.extremes`; the trigonometric block runs a compiled
copy of `sampled_extremes` (:mod:`splinetraj.trig._extreme_kernels`, the same bits), so a
change here must be made there too (``tests/trig/test_extremes_kernel.py`` compares them)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["MONOTONE_ORDERS", "SAMPLE_GRID", "SUBCELLS", "bracket_ends", "refine",
           "sampled_extremes", "subcell_bounds"]

FloatArray = NDArray[np.float64]

#: Sub-cells of each cell that could hide an extremum ("suspect" cells, see
#: `sampled_extremes`): the accuracy bound there falls with their width cubed.
SUBCELLS = 32

#: Samples per segment for segment families without exact extremes (>= 2 cells).
_SAMPLES_PER_SEGMENT = 65

#: Derivatives above the first that `_monotone_bounds` reads at the ends of a flat
#: sub-cell (a rest of a trigonometric spline of order m has derivatives 1 .. m - 1 zero).
MONOTONE_ORDERS = 6

#: Safeguarded Newton steps refining a bracketed stationary point (quadratic
#: convergence; the value error is second order in the location error).
_REFINE_STEPS = 8

#: What a compiled copy of `sampled_extremes` needs to give the same bits (the
#: trigonometric block's, ``splinetraj.trig._extreme_kernels``): the unit sample grid,
#: the unit sub-cell grid and the Newton steps.
SAMPLE_GRID = (np.linspace(0.0, 1.0, _SAMPLES_PER_SEGMENT), np.linspace(0.0, 1.0, SUBCELLS + 1),
               _REFINE_STEPS)


def sampled_extremes(
    block: Any, rows: NDArray[np.intp], h: FloatArray, orders: Sequence[int],
    offsets: FloatArray | None = None,
) -> dict[int, tuple[FloatArray, ...]]:
    """Extremes of a segment family without a closed form (e.g. trigonometric), on
    the segments' local times ``[0, h]``, or ``[offsets, offsets + h]`` (a part of each
    segment, e.g. cut by a window: :mod:`splinetraj.metrics`).

    Each segment is sampled at ``_SAMPLES_PER_SEGMENT`` equally spaced points;
    every sign change of derivative ``r + 1`` between two samples is refined to
    the stationary point by ``_REFINE_STEPS`` safeguarded Newton steps (bisection
    whenever Newton would leave the bracket). An extremum that is not bracketed
    (two stationary points inside one cell) needs ``|derivative r + 2| <= M3 *
    delta`` and ``|derivative r + 1| <= M3 * delta**2 / 2`` at both ends of its
    cell (Rolle) and lies within ``2 * M3 * delta**3`` of its end values, where
    ``delta`` is the cell width and ``M3`` the block's bound of
    ``|derivative r + 3|`` over the segment (`SegmentBlock.derivative_bound`; twice
    the largest sampled value for a family without one). Three stationary points in one
    cell need the same and change the sign, so a sign change does not clear a cell. Such
    "suspect" cells are cut into ``SUBCELLS`` sub-cells (:func:`subcell_bounds`): the sign
    changes between their samples are refined as the cells' are, and only sub-cells that
    pass the same test at their scale are bounded by Taylor's theorem from their value,
    slope and curvature (the remainder ``M3 d**3 / 6`` is ``12 * SUBCELLS**3`` times
    smaller than the cell's bound); how far they could reach beyond the reported extreme
    is returned as the accuracy: 0 unless a sub-cell is flat to that test, then
    ~``M3 d**3 / 6`` (at most ~1e-7 of the peak; 1.9 % before issue 16), but at a rest
    (derivatives ``r + 1`` and ``r + 2`` both 0), flat at every scale, where the sub-cell
    is shown monotone (`_monotone_bounds`) and the accuracy is rounding-sized. Returns per order
    ``(max_value, max_x, min_value, min_x, max_accuracy, min_accuracy)``: each side its
    own accuracy (a rest at the minimum leaves the maximum exact).
    """
    n_seg = rows.size
    n_s = _SAMPLES_PER_SEGMENT
    s = np.linspace(0.0, 1.0, n_s)
    grid = h[:, None] * s[None, :]
    if offsets is not None:
        grid = grid + offsets[:, None]
    x = grid.reshape(-1)
    seg = np.repeat(rows, n_s)
    need = sorted({d for r in orders for d in (r, r + 1, r + 2, r + 3)})
    vals = dict(zip(need, block.evaluate(seg, x, need), strict=True))
    n_j = block.n_joints
    out: dict[int, tuple[FloatArray, ...]] = {}
    for r in orders:
        v = vals[r].reshape(n_seg, n_s, n_j)
        dv = vals[r + 1].reshape(n_seg, n_s, n_j)
        xs = np.broadcast_to(grid[:, :, None], v.shape)
        # Brackets: sign changes of the next derivative between neighbouring samples.
        left, right = bracket_ends(dv[:, :-1], dv[:, 1:])
        change = np.signbit(left) != np.signbit(right)
        i_seg, i_cell, i_joint = np.nonzero(change)
        cand_v = [v]
        cand_x = [xs]
        if i_seg.size:
            a = xs[i_seg, i_cell, i_joint].copy()
            b = xs[i_seg, i_cell + 1, i_joint].copy()
            fa = left[i_seg, i_cell, i_joint].copy()
            mid = refine(block, rows[i_seg], i_joint, a, b, fa, r)
            (vm,) = block.evaluate(rows[i_seg], mid, (r,))
            vm = vm[np.arange(i_seg.size), i_joint]
            # Several brackets may share a (segment, joint): give each its own column.
            key = i_seg * n_j + i_joint
            order = np.argsort(key, kind="stable")
            key_s = key[order]
            starts = np.concatenate([[0], np.flatnonzero(np.diff(key_s)) + 1])
            sizes = np.diff(np.concatenate([starts, [key_s.size]]))
            rank = np.arange(key_s.size) - np.repeat(starts, sizes)
            n_col = int(rank.max()) + 1
            extra_v = np.full((n_seg, n_col, n_j), np.nan)
            extra_x = np.zeros((n_seg, n_col, n_j))
            extra_v[i_seg[order], rank, i_joint[order]] = vm[order]
            extra_x[i_seg[order], rank, i_joint[order]] = mid[order]
            cand_v.append(extra_v)
            cand_x.append(extra_x)
        cv = np.concatenate(cand_v, axis=1)
        cx = np.concatenate(cand_x, axis=1)
        hi = np.where(np.isfinite(cv), cv, -np.inf)
        lo = np.where(np.isfinite(cv), cv, np.inf)
        i_hi = np.argmax(hi, axis=1)[:, None]
        i_lo = np.argmin(lo, axis=1)[:, None]
        max_v = np.take_along_axis(hi, i_hi, 1)[:, 0]
        min_v = np.take_along_axis(lo, i_lo, 1)[:, 0]
        # Two stationary points c1 < c2 in one cell without a sign change need a
        # root of f'' between them (Rolle), so at both ends of the cell
        # |f''| <= M3 delta and |f'| <= M3 delta**2 / 2; only such "suspect" cells
        # can hide an extremum, at most 2 M3 delta**3 beyond their end values (M3: the
        # block's bound of |derivative r + 3| over the segment, or, for a family
        # without one, twice its sampled maximum, an estimate).
        delta = (h / (n_s - 1))[:, None, None]
        bound = block.derivative_bound(rows, r + 3)  # rigorous where the family has one
        if bound is None:
            bound = 2.0 * np.abs(vals[r + 3].reshape(n_seg, n_s, n_j)).max(axis=1)
        m3 = bound[:, None, :]
        d2v = vals[r + 2].reshape(n_seg, n_s, n_j)
        near = (np.abs(dv) <= m3 * delta**2 / 2.0) & (np.abs(d2v) <= m3 * delta)
        # A sign change does not clear a cell: three stationary points (max, min, max)
        # change the sign too, and Newton finds one of them.
        suspect = near[:, :-1] & near[:, 1:]
        max_t = np.take_along_axis(cx, i_hi, 1)[:, 0]
        min_t = np.take_along_axis(cx, i_lo, 1)[:, 0]
        reach_hi = np.full((n_seg, n_j), -np.inf)
        reach_lo = np.full((n_seg, n_j), np.inf)
        if suspect.any():
            subcell_bounds(block, rows, h, r, suspect, m3[:, 0, :], n_s,
                           (max_v, max_t, min_v, min_t), reach_hi, reach_lo, offsets)
        out[r] = (max_v, max_t, min_v, min_t, np.maximum(reach_hi - max_v, 0.0),
                  np.maximum(min_v - reach_lo, 0.0))
    return out


def refine(block: Any, seg_rows: NDArray[np.intp], joint: NDArray[np.intp], a: FloatArray,
           b: FloatArray, fa: FloatArray, r: int) -> FloatArray:
    """The stationary points of derivative r bracketed by ``[a, b]`` (derivative ``r + 1``
    changes sign; `fa` its value at `a` as `bracket_ends` reads it) on segments `seg_rows`,
    joints `joint`: ``_REFINE_STEPS`` safeguarded Newton steps on derivative ``r + 1``
    (bisection when a Newton step would leave the bracket), keeping the sign change
    bracketed; returns the point with the smallest ``|derivative r + 1|`` seen."""
    a, b, fa = a.copy(), b.copy(), fa.copy()
    sel = np.arange(a.size)
    mid = 0.5 * (a + b)
    best_x = mid.copy()
    best_d = np.full(mid.shape, np.inf)
    for _ in range(_REFINE_STEPS):
        d1, d2 = block.evaluate(seg_rows, mid, (r + 1, r + 2))
        d1, d2 = d1[sel, joint], d2[sel, joint]
        better = np.abs(d1) < best_d
        best_x = np.where(better, mid, best_x)
        best_d = np.where(better, np.abs(d1), best_d)
        left = np.signbit(d1) == np.signbit(fa)
        a = np.where(left, mid, a)
        fa = np.where(left, d1, fa)
        b = np.where(left, b, mid)
        with np.errstate(divide="ignore", invalid="ignore"):
            newton = mid - d1 / d2
        inside = np.isfinite(newton) & (newton >= a) & (newton <= b)
        mid = np.where(inside, newton, 0.5 * (a + b))
    return best_x


def _monotone_bounds(
    block: Any, seg_rows: NDArray[np.intp], joint: NDArray[np.intp], r: int, x_l: FloatArray,
    x_r: FloatArray, f_l: FloatArray, f_r: FloatArray, d: FloatArray,
) -> tuple[FloatArray, FloatArray]:
    """Bounds of derivative r on the sub-cells ``[x_l, x_r]`` (width `d`, values `f_l`,
    `f_r` at the ends) where it is monotone up to a small slope: the first derivative
    ``f^(k)`` (of f = derivative r, k = 1 .. `MONOTONE_ORDERS`) at an end whose size
    exceeds ``M d`` (M the block's bound of ``f^(k+1)``) keeps its sign s over the
    sub-cell, so ``s f' >= sum_{j<k} s f^(j) u**(j-1) / (j-1)! >= -e`` and the values lie
    within ``e d`` of ``[min(f_l, f_r), max(f_l, f_r)]`` (e: the negative terms; 0 at an
    exact rest, rounding-sized at a computed one). From the right end the same with
    ``(-1)**j f^(j)``. ``(+inf, -inf)`` where neither end shows such a derivative, or the
    family has no bound."""
    n_k = MONOTONE_ORDERS
    bounds = [block.derivative_bound(seg_rows, r + k + 1) for k in range(1, n_k + 1)]
    none = np.full(x_l.shape, np.inf)
    if any(b is None for b in bounds):
        return none, -none
    sel = np.arange(x_l.size)
    m = [b[sel, joint] for b in bounds]
    e_best = none.copy()
    for x, flip in ((x_l, False), (x_r, True)):
        ders = block.evaluate(seg_rows, x, tuple(range(r + 1, r + n_k + 1)))
        c = [(-v[sel, joint] if (flip and k % 2) else v[sel, joint])
             for k, v in enumerate(ders, start=1)]
        e_side = none.copy()
        done = np.zeros(x.shape, dtype=bool)
        for k in range(1, n_k + 1):
            hit = ~done & (np.abs(c[k - 1]) > m[k - 1] * d)
            sg = np.where(c[k - 1] > 0.0, 1.0, -1.0)
            e = np.zeros(x.shape)
            p = np.ones(x.shape)
            for j in range(1, k):
                e = e + np.maximum(-(sg * c[j - 1]), 0.0) * p
                p = p * d / j
            e_side = np.where(hit, e, e_side)
            done |= hit
        e_best = np.minimum(e_best, e_side)
    return np.maximum(f_l, f_r) + e_best * d, np.minimum(f_l, f_r) - e_best * d


def bracket_ends(fa: FloatArray, fb: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The values of derivative ``r + 1`` at the two ends of each cell as the sign test
    reads them: an end where it is exactly 0 (and the other end is not) takes the
    other end's opposite sign. A zero at a sample then brackets the cells on both
    sides, and Newton finds a stationary point beside it (``signbit(+0.0)`` counts as
    positive: an extremum just after a zero, e.g. a joint starting at rest, was
    bracketed nowhere and left to the sub-cells, which missed it by up to their
    accuracy; review8). Where the zero is the only root the refinement ends on it."""
    left = np.where((fa == 0.0) & (fb != 0.0), -fb, fa)
    right = np.where((fb == 0.0) & (fa != 0.0), -fa, fb)
    return left, right


def subcell_bounds(
    block: Any,
    rows: NDArray[np.intp],
    h: FloatArray,
    r: int,
    suspect: NDArray[np.bool_],
    m3: FloatArray,
    n_s: int,
    found: tuple[FloatArray, FloatArray, FloatArray, FloatArray],
    reach_hi: FloatArray,
    reach_lo: FloatArray,
    offsets: FloatArray | None = None,
) -> None:
    """Bound derivative r over the suspect cells (segment, cell, joint) of
    `sampled_extremes`, in place.

    Each suspect cell is cut into ``SUBCELLS`` sub-cells of width ``d``. A sub-cell can
    hold two stationary points or three only if ``|f'| <= M3 d**2 / 2`` and ``|f''| <= M3
    d`` at both its ends (the cell's Rolle test at its scale; ``f`` derivative r, ``M3``
    the block's bound of ``|derivative r + 3|``); any other holds at most one, where
    ``f'`` changes sign between its ends. Those sign changes are refined (:func:`refine`)
    and their values, like the sub-cell samples, are attained: they update the found
    extremes `found` = (max, max time, min, min time) in place. On the flat sub-cells
    Taylor's theorem from the value, slope and curvature at the left end gives ``f(x + u)
    <= max_{0<=u<=d} (f + f' u + f'' u**2 / 2) + M3 d**3 / 6`` (and the mirror lower
    bound), which goes to `reach_hi` / `reach_lo` (in place). `offsets`: as in
    `sampled_extremes`.
    """
    max_v, max_t, min_v, min_t = found
    n_cells = n_s - 1
    i_s, i_c, i_j = np.nonzero(suspect)
    key, inv = np.unique(i_s * n_cells + i_c, return_inverse=True)
    ps, pc = key // n_cells, key % n_cells
    k = SUBCELLS
    width = h[ps] / n_cells  # (P,)
    x = (pc[:, None] + np.linspace(0.0, 1.0, k + 1)[None, :]) * width[:, None]  # (P, k+1)
    if offsets is not None:  # parts of segments from local time `offsets`
        x = x + offsets[ps][:, None]
    f0, f1, f2 = (v.reshape(ps.size, k + 1, -1)[inv, :, i_j] for v in block.evaluate(
        np.repeat(rows[ps], k + 1), x.reshape(-1), (r, r + 1, r + 2)))  # (n_suspect, k+1)
    times = x[inv]
    n_sus = i_s.size
    d = (width / k)[inv][:, None]
    m = m3[i_s, i_j][:, None]
    # Sub-cells that can hide a stationary point unbracketed (the cell's Rolle test at the
    # sub-cell's scale): only these are bounded by Taylor; the others hold at most one,
    # bracketed by a sign change of derivative r + 1 and refined as the cells' are.
    near = (np.abs(f1) <= m * (d * d) / 2.0) & (np.abs(f2) <= m * d)
    flat = near[:, :-1] & near[:, 1:]
    a0, a1, a2 = f0[:, :-1], f1[:, :-1], f2[:, :-1]
    end = a0 + a1 * d + 0.5 * a2 * d * d
    with np.errstate(divide="ignore", invalid="ignore"):
        u = -a1 / a2
        vertex = a0 - 0.5 * a1 * a1 / a2
    inside = (u > 0.0) & (u < d)
    rem = m * d**3 / 6.0
    up = np.maximum(np.maximum(a0, end), np.where(inside & (a2 < 0), vertex, -np.inf)) + rem
    down = np.minimum(np.minimum(a0, end), np.where(inside & (a2 > 0), vertex, np.inf)) - rem
    f_n, f_k = np.nonzero(flat)
    if f_n.size:  # a rest can be flat to the Rolle test at every scale: monotone?
        mono_up, mono_down = _monotone_bounds(block, rows[i_s[f_n]], i_j[f_n], r,
                                              times[f_n, f_k], times[f_n, f_k + 1],
                                              f0[f_n, f_k], f0[f_n, f_k + 1], d[f_n, 0])
        up[f_n, f_k] = np.minimum(up[f_n, f_k], mono_up)
        down[f_n, f_k] = np.maximum(down[f_n, f_k], mono_down)
    up = np.where(flat, up, -np.inf).max(axis=1)
    down = np.where(flat, down, np.inf).min(axis=1)
    np.maximum.at(reach_hi, (i_s, i_j), up)
    np.minimum.at(reach_lo, (i_s, i_j), down)
    # The sign changes of derivative r + 1 between sub-cell samples, refined.
    left, right = bracket_ends(f1[:, :-1], f1[:, 1:])
    b_n, b_k = np.nonzero(np.signbit(left) != np.signbit(right))
    b_hi = np.full(n_sus, -np.inf)
    b_lo = np.full(n_sus, np.inf)
    b_hi_t = np.zeros(n_sus)
    b_lo_t = np.zeros(n_sus)
    if b_n.size:
        seg_rows = rows[i_s[b_n]]
        mid = refine(block, seg_rows, i_j[b_n], times[b_n, b_k], times[b_n, b_k + 1],
                     left[b_n, b_k], r)
        (vm,) = block.evaluate(seg_rows, mid, (r,))
        vm = vm[np.arange(b_n.size), i_j[b_n]]
        fin = np.isfinite(vm)
        # per suspect cell, the first largest / smallest (brackets in time order)
        for sign, best, when in ((1.0, b_hi, b_hi_t), (-1.0, b_lo, b_lo_t)):
            for n, v, t in zip(b_n[fin].tolist(), vm[fin].tolist(), mid[fin].tolist(),
                               strict=True):
                if sign * v > sign * best[n]:
                    best[n], when[n] = v, t
    # The samples and the refined points are attained values: better extremes where they
    # exceed (a sample only where it exceeds the cell's refined points).
    j_hi, j_lo = f0.argmax(axis=1), f0.argmin(axis=1)
    all_n = np.arange(n_sus)
    s_hi, s_lo = f0.max(axis=1), f0.min(axis=1)
    c_hi = np.where(s_hi > b_hi, s_hi, b_hi)
    t_hi = np.where(s_hi > b_hi, times[all_n, j_hi], b_hi_t)
    c_lo = np.where(s_lo < b_lo, s_lo, b_lo)
    t_lo = np.where(s_lo < b_lo, times[all_n, j_lo], b_lo_t)
    for val, t, sign, best, when in ((c_hi, t_hi, 1.0, max_v, max_t),
                                     (c_lo, t_lo, -1.0, min_v, min_t)):
        # Against the running extreme: two suspect cells of one segment and joint can
        # both exceed the extreme found before the sub-cells, and the larger must win.
        for n in np.flatnonzero(sign * (val - best[i_s, i_j]) > 0):
            if sign * val[n] > sign * best[i_s[n], i_j[n]]:
                best[i_s[n], i_j[n]] = val[n]
                when[i_s[n], i_j[n]] = t[n]
