"""The start of :func:`~splinetraj.min_time_spline`'s search (:mod:`splinetraj.trig._slp`,
step 1): the clamped cubic spline's knot data, drawn towards the chord where they
leave the joint range, each interval scaled to the limits by its own factor."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["StartMixin"]

FloatArray = NDArray[np.float64]

#: Rounds of per-interval scaling of the start (each: the clamped cubic at the current
#: intervals, every interval scaled by its own factor to the limits).
_START_ROUNDS = 4

#: Halvings of the start's knot data (towards the chord) in an (interval, joint) pair
#: whose positions leave the range, before its data are set to the chord's.
_START_SHRINK = 3


class StartMixin:
    """The start of :class:`~splinetraj.trig._slp.Search` (its attributes: the via
    points and knot layout, the limits, the extremes and scalings)."""

    via: NDArray[np.bool_]
    free: NDArray[np.bool_]
    interval: NDArray[np.intp]
    d: FloatArray
    h: FloatArray
    m: int
    nj: int
    n_seg: int
    lims: dict[int, Any]
    range_ok: tuple[FloatArray, FloatArray]

    if TYPE_CHECKING:  # Search's own
        def extremes_of(self, h: FloatArray, d: FloatArray, r: int) -> Any: ...
        def _segment_needed(self, h: FloatArray, d: FloatArray) -> FloatArray: ...
        def needed(self, h: FloatArray, d: FloatArray) -> float: ...
        def scaled(self, h: FloatArray, d: FloatArray, g: float
                   ) -> tuple[FloatArray, FloatArray]: ...

    def _clamped_cubic(self, h: FloatArray) -> FloatArray:
        """Position, velocity, acceleration and jerk (4, S+1, J) at every knot of the C2
        cubic spline through the via points at intervals `h`, at rest at both ends (its
        jerk, constant per interval, averaged at an interior via point). Written out
        rather than through :class:`scipy.interpolate.CubicSpline` (``bc_type='clamped'``,
        which gives the same knot data: ``tests/trig/test_min_time.py``): its
        construction and evaluations took 3-4 ms of a 5-point plan's ~25 ms (branch
        ``issue13g``, the engineer's profile); a plan calls it 5 times or more."""
        t = np.concatenate([[0.0], np.cumsum(h)])
        tv, q = t[self.via], self.d[self.via, 0]
        dt = np.diff(tv)
        slope = np.diff(q, axis=0) / dt[:, None]
        v = np.zeros_like(q)
        if dt.size > 1:  # the interior velocities: C2 at the via points (tridiagonal)
            from scipy.linalg import solve_banded

            band = np.zeros((3, dt.size - 1))
            band[0, 1:] = dt[:-2]
            band[1] = 2.0 * (dt[:-1] + dt[1:])
            band[2, :-1] = dt[2:]
            rhs = 3.0 * (dt[1:, None] * slope[:-1] + dt[:-1, None] * slope[1:])
            v[1:-1] = solve_banded((1, 1), band, rhs)
        c2 = (3.0 * slope - 2.0 * v[:-1] - v[1:]) / dt[:, None]
        c3 = (v[:-1] + v[1:] - 2.0 * slope) / (dt * dt)[:, None]
        per = self.n_seg // dt.size
        i = np.minimum(np.arange(self.n_seg + 1) // per, dt.size - 1)
        x = (t - tv[i])[:, None]
        out = np.empty((4, self.n_seg + 1, q.shape[1]))
        out[0] = q[i] + x * (v[i] + x * (c2[i] + x * c3[i]))
        out[1] = v[i] + x * (2.0 * c2[i] + 3.0 * x * c3[i])
        out[2] = 2.0 * c2[i] + 6.0 * x * c3[i]
        out[3] = 6.0 * c3[i]
        out[3, per:-1:per] = 3.0 * (c3[:-1] + c3[1:])
        return out

    def _cubic_data(self, h: FloatArray, keep: FloatArray) -> FloatArray:
        """Knot data of the clamped cubic spline through the via points at intervals `h`
        (positions at the free knots, velocity and acceleration, the mean of the jerks
        on both sides, higher derivatives 0), drawn towards the chord by the factors
        `keep` (n_int, J) in [0, 1] (at a via point the smaller of its two intervals'):
        free positions ``chord + keep (cubic - chord)``, derivatives ``keep`` times the
        cubic's (0: each segment moves monotonically between its knots, inside the
        range). The data pinned (via positions, both ends at rest) keep their values."""
        d = self.d.copy()
        cubic = self._clamped_cubic(h)
        for c in range(min(self.m, 4)):
            d[self.free[:, c], c] = cubic[c][self.free[:, c]]
        if np.any(keep < 1.0):
            per = self.n_seg // keep.shape[0]
            at_knot = np.ones((self.n_seg + 1, self.nj))
            for e in range(per + 1):
                np.minimum(at_knot[e:e + self.n_seg:per][:keep.shape[0]], keep,
                           out=at_knot[e:e + self.n_seg:per][:keep.shape[0]])
            d[:, 0] = self.d[:, 0] + at_knot * (d[:, 0] - self.d[:, 0])
            d[:, 1:] *= at_knot[:, None, :]
        return d

    def _inside_range(self, h: FloatArray, keep: FloatArray) -> tuple[FloatArray, FloatArray]:
        """:meth:`_cubic_data`, with `keep` halved in the (interval, joint) pairs whose
        positions leave the range until none does (0 after `_START_SHRINK` halvings;
        positions do not depend on a uniform time scale)."""
        d = self._cubic_data(h, keep)
        if 0 not in self.lims:
            return d, keep
        lo_ok, hi_ok = self.range_ok
        for _ in range(keep.shape[0] * _START_SHRINK + 1):
            _, p_max, _, p_min = self.extremes_of(h, d, 0)
            bad = (p_max > hi_ok) | (p_min < lo_ok)
            if not bad.any():
                break
            bad_pair = bad.reshape(keep.shape[0], -1, self.nj).any(axis=1)
            keep = np.where(bad_pair, keep * 0.5, keep)
            keep[keep < 0.5**_START_SHRINK] = 0.0
            d = self._cubic_data(h, keep)
        else:  # pragma: no cover - a pair with keep 0 cannot leave: all 0 then
            keep = np.zeros_like(keep)
            d = self._cubic_data(h, keep)
        return d, keep

    def start(self) -> None:
        """Step 1 of the search: the clamped cubic's knot data (:meth:`_inside_range`),
        each interval scaled by its own factor to the limits `_START_ROUNDS` times (the
        cubic follows the new intervals), then one uniform scaling."""
        per = self.n_seg // (self.interval[-1] + 1)
        keep = np.ones((self.interval[-1] + 1, self.nj))
        h = self.h
        for _ in range(_START_ROUNDS):
            d, keep = self._inside_range(h, keep)
            g = self._segment_needed(h, d).reshape(-1, per).max(axis=1)
            h = h * np.repeat(np.where(g > 0, g, 1.0), per)
        d, keep = self._inside_range(h, keep)
        self.h, self.d = self.scaled(h, d, self.needed(h, d))
