"""Extreme values of position and its derivatives per segment and joint.

Exact for polynomial segments (stationary points are the real roots of the next
derivative); for other families, sampling plus safeguarded Newton refinement with a
bound of what an unbracketed extremum could add.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..segments import PolynomialBlock, derivative_factors, readonly
from ..trajectory import Trajectory
from .spec import QUANTITIES, Limits

__all__ = ["Extremes"]

FloatArray = NDArray[np.float64]

#: Samples per segment for segment families without exact extremes (>= 2 cells).
_SAMPLES_PER_SEGMENT = 65

#: Safeguarded Newton steps refining a bracketed stationary point (quadratic
#: convergence; the value error is second order in the location error).
_REFINE_STEPS = 8

#: A coefficient below this fraction of the largest one (in unit local time)
#: does not count towards a polynomial's degree when its roots are sought.
_DEGREE_RTOL = 1e-14


@dataclass(frozen=True, eq=False)
class Extremes:
    """Extreme values of one quantity on every segment and joint.

    Attributes
    ----------
    max_value, min_value : (n_segments, n_joints) arrays
        Largest and smallest value on the closed segment (one-sided at its ends).
    max_time, min_time : (n_segments, n_joints) arrays
        Where they occur, seconds.
    accuracy : (n_segments, n_joints) array
        How far the true extreme may lie beyond the reported one: 0 (rounding
        only) for polynomial segments, an estimated bound for sampled families.
    """

    max_value: FloatArray
    max_time: FloatArray
    min_value: FloatArray
    min_time: FloatArray
    accuracy: FloatArray

    @property
    def peak(self) -> FloatArray:
        """Largest absolute value per joint over all segments, ``(n_joints,)``."""
        return np.maximum(np.abs(self.max_value), np.abs(self.min_value)).max(axis=0)


def _unit_interval_roots(a: FloatArray) -> FloatArray:
    """Real parts of the roots in [0, 1] of polynomials with ascending coefficients.

    `a` is ``(n, m + 1)``; returns ``(n, m)`` with NaN where there is no root.
    Real parts of complex roots are kept too (an extra candidate point can only
    make a maximum search safer). Rows whose leading coefficients are below
    ``_DEGREE_RTOL`` of the largest are solved at their effective degree.
    """
    n, m1 = a.shape
    m = m1 - 1
    out = np.full((n, max(m, 1)), np.nan)
    if m < 1 or n == 0:
        return out[:, :m] if m >= 1 else np.empty((n, 0))
    scale = np.abs(a).max(axis=1)
    significant = np.abs(a) > _DEGREE_RTOL * scale[:, None]
    # Effective degree: the highest significant coefficient (0 = constant or zero).
    eff = np.where(significant.any(axis=1), m - np.argmax(significant[:, ::-1], axis=1), 0)
    for d in range(1, m + 1):
        rows = np.flatnonzero(eff == d)
        if rows.size == 0:
            continue
        c = a[rows, : d + 1]
        if d == 1:
            roots = (-c[:, 0] / c[:, 1])[:, None]
        elif d == 2:
            c0, c1, c2 = c[:, 0], c[:, 1], c[:, 2]
            disc = c1 * c1 - 4.0 * c2 * c0
            sq = np.sqrt(np.maximum(disc, 0.0))
            qq = -0.5 * (c1 + np.where(c1 >= 0, sq, -sq))
            with np.errstate(divide="ignore", invalid="ignore"):
                r1 = qq / c2
                r2 = np.where(qq != 0, c0 / qq, r1)
            vertex = -c1 / (2.0 * c2)
            real = disc >= 0
            roots = np.stack([np.where(real, r1, vertex), np.where(real, r2, np.nan)], axis=1)
        else:
            comp = np.zeros((rows.size, d, d))
            comp[:, np.arange(1, d), np.arange(d - 1)] = 1.0
            comp[:, :, d - 1] = -c[:, :d] / c[:, d : d + 1]
            roots = np.asarray(np.linalg.eigvals(comp).real, dtype=np.float64)
        roots = np.where((roots >= 0.0) & (roots <= 1.0), roots, np.nan)
        out[rows, : roots.shape[1]] = roots
    return out


def _horner(coef: FloatArray, s: FloatArray) -> FloatArray:
    """Evaluate ``coef (S, d+1, J)`` (ascending) at ``s (S, J, K)`` -> ``(S, J, K)``."""
    acc = np.broadcast_to(coef[:, -1, :, None], s.shape).copy()
    for k in range(coef.shape[1] - 2, -1, -1):
        acc *= s
        acc += coef[:, k, :, None]
    return acc


def _polynomial_extremes(
    coeffs: FloatArray, h: FloatArray, orders: tuple[int, ...], times: bool = True
) -> dict[int, tuple[FloatArray, ...]]:
    """Exact extremes of derivative `r` of each polynomial segment on [0, h].

    Candidates are both ends and the real roots in (0, 1) of derivative ``r + 1``,
    in unit local time ``s = x / h`` (so the root finding is scale-free). Returns,
    per order, ``(max_value, max_x, min_value, min_x)``, each ``(S, J)``, with x the
    local time in seconds.
    """
    n_seg, d1, n_j = coeffs.shape
    deg = d1 - 1
    g = coeffs * (h[:, None, None] ** np.arange(d1)[None, :, None])  # coefficients in s
    out: dict[int, tuple[FloatArray, ...]] = {}
    for r in orders:
        if r > deg:
            z = np.zeros((n_seg, n_j))
            out[r] = (z, z.copy(), z.copy(), z.copy())
            continue
        gr = g[:, r:, :] * derivative_factors(deg, r)[None, :, None]  # derivative r in s
        m = deg - r  # degree of derivative r
        if m >= 2:
            dcoef = gr[:, 1:, :] * np.arange(1, m + 1)[None, :, None]  # (S, m, J)
            flat = np.moveaxis(dcoef, 1, 2).reshape(n_seg * n_j, m)
            roots = _unit_interval_roots(flat).reshape(n_seg, n_j, m - 1)
        else:
            roots = np.empty((n_seg, n_j, 0))
        ends = np.broadcast_to(np.array([0.0, 1.0]), (n_seg, n_j, 2))
        s = np.concatenate([ends, roots], axis=2)
        valid = ~np.isnan(s)
        s_eval = np.where(valid, s, 0.0)
        vals = _horner(gr, s_eval) / (h[:, None, None] ** r)
        hi = np.where(valid, vals, -np.inf)
        lo = np.where(valid, vals, np.inf)
        if not times:  # the scaling loop needs the values only
            z = np.zeros((n_seg, n_j))
            out[r] = (hi.max(axis=2), z, lo.min(axis=2), z)
            continue
        i_hi = np.argmax(hi, axis=2)[..., None]
        i_lo = np.argmin(lo, axis=2)[..., None]
        hs = h[:, None]
        out[r] = (
            np.take_along_axis(hi, i_hi, 2)[..., 0],
            np.take_along_axis(s_eval, i_hi, 2)[..., 0] * hs,
            np.take_along_axis(lo, i_lo, 2)[..., 0],
            np.take_along_axis(s_eval, i_lo, 2)[..., 0] * hs,
        )
    return out


def _sampled_extremes(
    block: Any, rows: NDArray[np.intp], h: FloatArray, orders: tuple[int, ...]
) -> dict[int, tuple[FloatArray, ...]]:
    """Extremes of a segment family without a closed form (e.g. trigonometric).

    Each segment is sampled at ``_SAMPLES_PER_SEGMENT`` equally spaced points;
    every sign change of derivative ``r + 1`` between two samples is refined to
    the stationary point by ``_REFINE_STEPS`` safeguarded Newton steps (bisection
    whenever Newton would leave the bracket). An extremum that is not bracketed
    (two stationary points inside one cell) needs ``|derivative r + 2| <= M3 *
    delta`` and ``|derivative r + 1| <= M3 * delta**2 / 2`` at both ends of its
    cell (Rolle) and lies within ``2 * M3 * delta**3`` of its end values, where
    ``delta`` is the cell width and ``M3`` the block's bound of
    ``|derivative r + 3|`` over the segment (`SegmentBlock.derivative_bound`; twice
    the largest sampled value for a family without one); how far such cells could
    reach beyond the reported
    extreme is returned as the accuracy (usually 0). Returns per order
    ``(max_value, max_x, min_value, min_x, accuracy)``.
    """
    n_seg = rows.size
    n_s = _SAMPLES_PER_SEGMENT
    s = np.linspace(0.0, 1.0, n_s)
    x = (h[:, None] * s[None, :]).reshape(-1)
    seg = np.repeat(rows, n_s)
    need = sorted({d for r in orders for d in (r, r + 1, r + 2, r + 3)})
    vals = dict(zip(need, block.evaluate(seg, x, need), strict=True))
    n_j = block.n_joints
    out: dict[int, tuple[FloatArray, ...]] = {}
    for r in orders:
        v = vals[r].reshape(n_seg, n_s, n_j)
        dv = vals[r + 1].reshape(n_seg, n_s, n_j)
        xs = np.broadcast_to((h[:, None] * s[None, :])[:, :, None], v.shape)
        # Brackets: sign changes of the next derivative between neighbouring samples.
        change = np.signbit(dv[:, :-1]) != np.signbit(dv[:, 1:])
        i_seg, i_cell, i_joint = np.nonzero(change)
        cand_v = [v]
        cand_x = [xs]
        if i_seg.size:
            a = xs[i_seg, i_cell, i_joint].copy()
            b = xs[i_seg, i_cell + 1, i_joint].copy()
            fa = dv[i_seg, i_cell, i_joint].copy()
            sel = np.arange(i_seg.size)
            mid = 0.5 * (a + b)
            best_x = mid.copy()
            best_d = np.full(mid.shape, np.inf)
            for _ in range(_REFINE_STEPS):
                # Safeguarded Newton on derivative r + 1 (bisection when a Newton step
                # would leave the bracket), keeping the sign change bracketed and the
                # point with the smallest |derivative r + 1| seen.
                d1, d2 = block.evaluate(rows[i_seg], mid, (r + 1, r + 2))
                d1, d2 = d1[sel, i_joint], d2[sel, i_joint]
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
            mid = best_x
            (vm,) = block.evaluate(rows[i_seg], mid, (r,))
            vm = vm[sel, i_joint]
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
        suspect = ~change & near[:, :-1] & near[:, 1:]
        bump = 2.0 * m3 * delta**3
        reach_hi = np.where(suspect, np.maximum(v[:, :-1], v[:, 1:]) + bump, -np.inf).max(axis=1)
        reach_lo = np.where(suspect, np.minimum(v[:, :-1], v[:, 1:]) - bump, np.inf).min(axis=1)
        accuracy = np.maximum(np.maximum(reach_hi - max_v, 0.0), np.maximum(min_v - reach_lo, 0.0))
        out[r] = (
            max_v,
            np.take_along_axis(cx, i_hi, 1)[:, 0],
            min_v,
            np.take_along_axis(cx, i_lo, 1)[:, 0],
            accuracy,
        )
    return out


def _extremes(
    traj: Trajectory, orders: tuple[int, ...], times: bool = True
) -> dict[int, Extremes]:
    """Extremes of the derivatives `orders` per segment and joint of `traj`
    (``times=False``: the values only, times left 0)."""
    breaks = traj.breakpoints
    h = np.diff(breaks)
    n_seg, n_j = traj.n_segments, traj.n_joints
    res = {
        r: [np.empty((n_seg, n_j)) for _ in range(4)] + [np.zeros((n_seg, n_j))] for r in orders
    }
    seg_block = traj.segment_block
    seg_index = traj.segment_index
    for k, block in enumerate(traj.blocks):
        sel = np.flatnonzero(seg_block == k)
        if sel.size == 0:
            continue
        rows = seg_index[sel]
        if isinstance(block, PolynomialBlock):
            part = _polynomial_extremes(block.coefficients[rows], h[sel], orders, times)
        else:
            part = _sampled_extremes(block, rows, h[sel], orders)
        for r in orders:
            for dst, src in zip(res[r], part[r], strict=False):
                dst[sel] = src
    t0 = breaks[:-1, None]
    out = {}
    for r in orders:
        mx, mxt, mn, mnt, acc = res[r]
        out[r] = Extremes(
            readonly(mx), readonly(mxt + t0), readonly(mn), readonly(mnt + t0), readonly(acc)
        )
    return out


def _usage(
    ext: Extremes, lower: FloatArray, upper: FloatArray, *, inflate: bool = False
) -> FloatArray:
    """Fraction of the limit used per segment and joint (1 = at the limit)."""
    mx = ext.max_value + (ext.accuracy if inflate else 0.0)
    mn = ext.min_value - (ext.accuracy if inflate else 0.0)
    return np.maximum(np.maximum(mx, 0.0) / upper, np.minimum(mn, 0.0) / lower)


def _position_usage(ext: Extremes, lower: FloatArray, upper: FloatArray) -> FloatArray:
    """Position excursion relative to the half range around the centre (1 = at a bound)."""
    mid = 0.5 * (upper + lower)
    half = 0.5 * (upper - lower)
    return np.maximum(ext.max_value - mid, mid - ext.min_value) / half


def _interval_of_segments(traj: Trajectory) -> NDArray[np.intp]:
    """Knot interval of each segment (extra knots put two segments in one interval)."""
    knots = traj.knot_times
    idx = np.searchsorted(knots, traj.breakpoints[:-1], side="right") - 1
    return np.clip(idx, 0, knots.size - 2)


def _interval_factors(traj: Trajectory, lim: Limits, n_int: int) -> FloatArray:
    """`_needed_factors` per knot interval (the largest of its segments), (n_int,)."""
    f = np.zeros(n_int)
    np.maximum.at(f, _interval_of_segments(traj), _needed_factors(traj, lim))
    return f


def _needed_factors(traj: Trajectory, lim: Limits) -> FloatArray:
    """Per segment: the time factor that would bring each derivative within its
    limit if the segment were scaled alone, ``max_r ratio_r**(1/r)``."""
    n_j = traj.n_joints
    orders = lim.derivative_orders
    ext = _extremes(traj, orders, times=False)
    f = np.zeros(traj.n_segments)
    for r in orders:
        q = QUANTITIES[r]
        lo, hi = lim.lower(q, n_j), lim.upper(q, n_j)
        if lo is None or hi is None:  # cannot happen: derivative_orders are limited
            continue
        usage = _usage(ext[r], lo, hi, inflate=True).max(axis=1)
        np.maximum(f, usage ** (1.0 / r), out=f)
    return f
