"""Extreme values of position and its derivatives per segment and joint, and the
usage of the limits they give.

Each block answers for its own segments (:meth:`SegmentBlock.extremes
<splinetraj.segments.SegmentBlock.extremes>`): exactly for polynomial segments
(stationary points are the real roots of the next derivative); for other families by
sampling plus safeguarded Newton refinement with a bound of what an unbracketed
extremum could add.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..segments import readonly
from ..trajectory import Trajectory
from .spec import QUANTITIES, Limits

__all__ = ["Extremes"]

FloatArray = NDArray[np.float64]

@dataclass(frozen=True, eq=False)
class Extremes:
    """Extreme values of one quantity on every segment and joint.

    Attributes
    ----------
    max_value, min_value : (n_segments, n_joints) arrays
        Largest and smallest value on the closed segment (one-sided at its ends).
    max_time, min_time : (n_segments, n_joints) arrays
        Where they occur, seconds.
    max_accuracy, min_accuracy : (n_segments, n_joints) arrays
        How far the true maximum (above) / minimum (below) may lie beyond the reported
        one: 0 (rounding only) for polynomial segments, a bound for sampled families
        (:mod:`splinetraj._sampled`), usually 0.
    """

    max_value: FloatArray
    max_time: FloatArray
    min_value: FloatArray
    min_time: FloatArray
    max_accuracy: FloatArray
    min_accuracy: FloatArray

    @property
    def accuracy(self) -> FloatArray:
        """The larger of `max_accuracy` and `min_accuracy`, per segment and joint."""
        return np.maximum(self.max_accuracy, self.min_accuracy)

    @property
    def peak(self) -> FloatArray:
        """Largest absolute value per joint over all segments, ``(n_joints,)``."""
        return np.maximum(np.abs(self.max_value), np.abs(self.min_value)).max(axis=0)


def _extremes(
    traj: Trajectory, orders: tuple[int, ...], times: bool = True
) -> dict[int, Extremes]:
    """Extremes of the derivatives `orders` per segment and joint of `traj`
    (``times=False``: the values only, times left 0)."""
    breaks = traj.breakpoints
    h = np.diff(breaks)
    n_seg, n_j = traj.n_segments, traj.n_joints
    res = {
        r: [np.empty((n_seg, n_j)) for _ in range(4)] + [np.zeros((n_seg, n_j)) for _ in range(2)]
        for r in orders
    }
    seg_block = traj.segment_block
    seg_index = traj.segment_index
    for k, block in enumerate(traj.blocks):
        sel = np.flatnonzero(seg_block == k)
        if sel.size == 0:
            continue
        part = block.extremes(seg_index[sel], h[sel], orders, times=times)
        if sel.size == n_seg:  # one block holds every segment: its arrays as they are
            res = {r: list(part[r]) for r in orders}
            break
        for r in orders:
            for dst, src in zip(res[r], part[r], strict=True):
                dst[sel] = src
    t0 = breaks[:-1, None]
    out = {}
    for r in orders:
        mx, mxt, mn, mnt, acc_hi, acc_lo = res[r]
        out[r] = Extremes(readonly(mx), readonly(mxt + t0), readonly(mn), readonly(mnt + t0),
                          readonly(acc_hi), readonly(acc_lo))
    return out


def _usage(
    ext: Extremes, lower: FloatArray, upper: FloatArray, *, inflate: bool = False
) -> FloatArray:
    """Fraction of the limit used per segment and joint (1 = at the limit)."""
    mx = ext.max_value + (ext.max_accuracy if inflate else 0.0)
    mn = ext.min_value - (ext.min_accuracy if inflate else 0.0)
    return np.maximum(np.maximum(mx, 0.0) / upper, np.minimum(mn, 0.0) / lower)


def _position_usage(
    ext: Extremes, lower: FloatArray, upper: FloatArray, *, inflate: bool = False
) -> FloatArray:
    """Position excursion relative to the half range around the centre (1 = at a bound);
    0 for a joint without a range (infinite bounds)."""
    ranged = np.isfinite(upper) & np.isfinite(lower)
    lo, hi = np.where(ranged, lower, -1.0), np.where(ranged, upper, 1.0)
    centre, half = 0.5 * hi + 0.5 * lo, 0.5 * hi - 0.5 * lo  # halves first: no overflow
    mx = ext.max_value + (ext.max_accuracy if inflate else 0.0)
    mn = ext.min_value - (ext.min_accuracy if inflate else 0.0)
    usage = np.maximum(mx - centre, centre - mn) / half
    return np.where(ranged, usage, 0.0)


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
    # a segment whose extremes are not finite (e.g. a timing stretched until its powers
    # overflow) cannot be made to pass by any factor: inf, so that `f > 1` holds there
    f[np.isnan(f)] = np.inf
    return f
