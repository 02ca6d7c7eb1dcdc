"""Actuator limits: exact limit checks, and time scaling that respects them.

The paper leaves the limits of the actuators to "a higher level of the
trajectory planner": if a limit is exceeded "it is necessary to increase some of
the spline times" (Section 5). This module is that level.

* :class:`Limits` holds per-joint (or common) limits on velocity, acceleration
  and jerk, optional position bounds and optional asymmetric minimums.
* :func:`check_limits` finds the extreme values of position, velocity,
  acceleration and jerk of every joint on every segment - exactly for
  polynomial segments (stationary points are the real roots of the next
  derivative), by bracketed refinement with an error estimate for other
  segment families - and lists every violation.
* :func:`scale_to_limits` makes a trajectory respect the limits, either by one
  uniform time factor (exact, for any trajectory) or by stretching only the
  intervals that violate, re-planning with the producer's own method and
  options (``info['producer']`` / ``info['options']``).
"""

from __future__ import annotations

import importlib
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._segments import PolynomialBlock, derivative_factors, readonly
from ._validation import as_choice, as_finite_scalar, as_float_array
from .exceptions import InfeasibleLimitsError, InputError, LimitsError
from .trajectory import Trajectory

__all__ = [
    "Limits",
    "Extremes",
    "Violation",
    "LimitsCheck",
    "check_limits",
    "scale_to_limits",
    "register_replanner",
    "QUANTITIES",
    "SCALING_METHODS",
]

FloatArray = NDArray[np.float64]

#: The checked quantities, indexed by derivative order.
QUANTITIES = ("position", "velocity", "acceleration", "jerk")

#: Values accepted by ``scale_to_limits(method=...)``.
SCALING_METHODS = ("uniform", "per_interval")

#: Samples per segment for segment families without exact extremes (>= 2 cells).
_SAMPLES_PER_SEGMENT = 65

#: Safeguarded Newton steps refining a bracketed stationary point (quadratic
#: convergence; the value error is second order in the location error).
_REFINE_STEPS = 8

#: A coefficient below this fraction of the largest one (in unit local time)
#: does not count towards a polynomial's degree when its roots are sought.
_DEGREE_RTOL = 1e-14


#: Per-interval scaling gives up when the duration has grown by this factor.
_MAX_STRETCH = 1e6

#: Per-interval scaling stops after this many re-plans without a shorter feasible timing.
_PATIENCE = 10

#: SLSQP iterations of the polish, and its trust region in log(h / h_start).
_POLISH_ITERATIONS = 30
_POLISH_FTOL = 1e-4
_TRUST = float(np.log(2.0))



# ====================================================================== Limits
def _limit_array(value: ArrayLike | None, name: str, sign: int) -> FloatArray | None:
    """Validate one limit: a scalar or one value per joint, finite, of `sign`."""
    if value is None:
        return None
    try:
        arr = as_float_array(value, name)
    except InputError as exc:
        raise LimitsError(str(exc)) from None
    if arr.ndim > 1 or (arr.ndim == 1 and arr.size == 0):
        raise LimitsError(
            f"`{name}` must be a scalar or have shape (n_joints,) (one per joint); "
            f"got shape {arr.shape}"
        )
    flat = arr.reshape(-1)
    for i, x in enumerate(flat):
        where = f"{name}[{i}]" if arr.ndim else name
        if np.isnan(x):
            raise LimitsError(f"`{name}` must not be NaN; {where}=nan")
        if sign == 0 and not np.isfinite(x):
            raise LimitsError(f"`{name}` must be finite; {where}={float(x)!r}")
        if sign > 0 and not x > 0:
            raise LimitsError(f"`{name}` must be > 0 (inf: no limit); {where}={float(x)!r}")
        if sign < 0 and not x < 0:
            raise LimitsError(
                f"`{name}` must be < 0 (it is a lower limit; -inf: none); {where}={float(x)!r}"
            )
    out = np.array(arr, dtype=np.float64)  # keeps 0-d scalars 0-d
    out.setflags(write=False)
    return out


@dataclass(frozen=True, eq=False)
class Limits:
    """Actuator limits of a robot: per joint, or one value for all joints.

    Parameters
    ----------
    max_velocity, max_acceleration, max_jerk : float or (n_joints,) array_like, optional
        Upper limits, position unit / s**r (r = 1, 2, 3); strictly positive. Omit
        one (``None``) to leave that quantity unlimited; ``inf`` leaves one joint
        unlimited.
    min_velocity, min_acceleration, min_jerk : float or (n_joints,) array_like, optional
        Asymmetric lower limits, strictly negative (``-inf``: none). Default
        ``-max_*``. A minimum needs its maximum.
    min_position, max_position : float or (n_joints,) array_like, optional
        Joint range, position unit; give both or neither, ``min < max``.

    Raises
    ------
    LimitsError
        A limit that is NaN, not > 0 (maxima) or not < 0 (minima), an infinite
        position bound, a limit that
        has the wrong shape, per-joint limits of different lengths, a minimum
        without its maximum, one position bound without the other, or
        ``min_position >= max_position``. The message names the argument, the
        joint index and the value.

    Notes
    -----
    Limits are checked against a trajectory's joints when used; a per-joint
    limit must then have exactly ``n_joints`` entries. Ready-made limits of the
    Franka Panda and the UR5e are in :mod:`splinetraj.robots`.

    Examples
    --------
    >>> lim = Limits(max_velocity=[2.0, 3.0], max_acceleration=10.0)
    >>> lim.n_joints
    2
    >>> lim.lower("velocity", 2).tolist(), lim.upper("acceleration", 2).tolist()
    ([-2.0, -3.0], [10.0, 10.0])
    >>> Limits(max_jerk=-1.0)
    Traceback (most recent call last):
    ...
    splinetraj.exceptions.LimitsError: `max_jerk` must be > 0 (inf: no limit); max_jerk=-1.0
    """

    max_velocity: ArrayLike | None = None
    max_acceleration: ArrayLike | None = None
    max_jerk: ArrayLike | None = None
    min_velocity: ArrayLike | None = None
    min_acceleration: ArrayLike | None = None
    min_jerk: ArrayLike | None = None
    min_position: ArrayLike | None = None
    max_position: ArrayLike | None = None
    _n_joints: int | None = field(default=None, init=False, repr=False)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        for q in ("velocity", "acceleration", "jerk"):
            hi = _limit_array(getattr(self, f"max_{q}"), f"max_{q}", +1)
            lo = _limit_array(getattr(self, f"min_{q}"), f"min_{q}", -1)
            if lo is not None and hi is None:
                raise LimitsError(f"`min_{q}` needs `max_{q}` as well")
            set_(self, f"max_{q}", hi)
            set_(self, f"min_{q}", lo)
        lo_p = _limit_array(self.min_position, "min_position", 0)
        hi_p = _limit_array(self.max_position, "max_position", 0)
        if (lo_p is None) != (hi_p is None):
            missing = "max_position" if hi_p is None else "min_position"
            raise LimitsError(f"give both position bounds or neither; `{missing}` is missing")
        set_(self, "min_position", lo_p)
        set_(self, "max_position", hi_p)
        n_joints: int | None = None
        first = ""
        for name in (
            "max_velocity", "max_acceleration", "max_jerk", "min_velocity",
            "min_acceleration", "min_jerk", "min_position", "max_position",
        ):
            arr = getattr(self, name)
            if arr is None or arr.ndim == 0:
                continue
            if n_joints is None:
                n_joints, first = arr.size, name
            elif arr.size != n_joints:
                raise LimitsError(
                    f"`{name}` has {arr.size} entries but `{first}` has {n_joints} "
                    "(per-joint limits need one entry per joint)"
                )
        set_(self, "_n_joints", n_joints)
        if lo_p is not None and hi_p is not None:
            lo_b, hi_b = np.broadcast_arrays(lo_p, hi_p)
            bad = np.flatnonzero(np.atleast_1d(lo_b >= hi_b))
            if bad.size:
                j = int(bad[0])
                lo_j, hi_j = float(np.atleast_1d(lo_b)[j]), float(np.atleast_1d(hi_b)[j])
                raise LimitsError(
                    f"`max_position` must be > `min_position`; joint {j}: "
                    f"max_position={hi_j!r} <= min_position={lo_j!r}"
                )

    @property
    def n_joints(self) -> int | None:
        """Number of joints fixed by per-joint limits, or None if all are scalars."""
        return self._n_joints

    @property
    def derivative_orders(self) -> tuple[int, ...]:
        """Derivative orders that have limits (1 velocity, 2 acceleration, 3 jerk)."""
        return tuple(r for r, q in enumerate(QUANTITIES)
                     if r >= 1 and getattr(self, f"max_{q}") is not None)

    def _check_joints(self, n_joints: int) -> None:
        if self._n_joints is not None and self._n_joints != n_joints:
            raise LimitsError(
                f"`limits` are given for {self._n_joints} joints but the trajectory has "
                f"{n_joints}"
            )

    def upper(self, quantity: str, n_joints: int) -> FloatArray | None:
        """Upper limit of `quantity` per joint, ``(n_joints,)``, or None if unlimited."""
        quantity = as_choice(quantity, "quantity", QUANTITIES)
        self._check_joints(n_joints)
        arr = getattr(self, f"max_{quantity}")
        return None if arr is None else np.broadcast_to(arr, (n_joints,)).astype(float)

    def lower(self, quantity: str, n_joints: int) -> FloatArray | None:
        """Lower limit of `quantity` per joint (``-max`` unless a minimum is given)."""
        quantity = as_choice(quantity, "quantity", QUANTITIES)
        self._check_joints(n_joints)
        lo = getattr(self, f"min_{quantity}")
        if lo is not None:
            return np.broadcast_to(lo, (n_joints,)).astype(float)
        hi = getattr(self, f"max_{quantity}")
        return None if hi is None or quantity == "position" else -np.broadcast_to(
            hi, (n_joints,)
        ).astype(float)


# ============================================================ exact extremes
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
    seg_block = traj._seg_block
    seg_index = traj._seg_index
    for k, block in enumerate(traj._blocks):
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


# ====================================================================== check
@dataclass(frozen=True)
class Violation:
    """One quantity of one joint beyond its limit on one segment (at its worst point).

    Attributes
    ----------
    quantity : {'position', 'velocity', 'acceleration', 'jerk'}
    joint, segment : int
    time : float
        Where the segment's extreme value occurs, seconds.
    value, limit : float
        The extreme value and the limit it crosses (the lower limit for a
        negative excursion), position unit / s**r.
    ratio : float
        ``value / limit`` (> 1; for positions: the excursion from the centre of the
        range over the half range). ``ratio - 1`` is the relative excess.
    """

    quantity: str
    joint: int
    segment: int
    time: float
    value: float
    limit: float
    ratio: float

    def __str__(self) -> str:
        return (
            f"{self.quantity} of joint {self.joint} is {self.value:.6g} at t={self.time:.6g} s "
            f"(segment {self.segment}); limit {self.limit:.6g}, ratio {self.ratio:.4f}"
        )


@dataclass(frozen=True, eq=False)
class LimitsCheck:
    """Result of :func:`check_limits`.

    Attributes
    ----------
    violations : tuple of Violation
        Every (quantity, joint, segment) whose extreme crosses a limit, in time order.
    extremes : mapping quantity -> Extremes
        Exact extremes per segment and joint, for every limited quantity.
    ratios : mapping quantity -> (n_segments, n_joints) array
        Fraction of the limit used (1 = at the limit); the margin is ``1 - ratio``.
    limits : Limits
    rtol : float
        A ratio above ``1 + rtol`` is a violation.
    """

    violations: tuple[Violation, ...]
    extremes: Mapping[str, Extremes]
    ratios: Mapping[str, FloatArray]
    limits: Limits
    rtol: float

    @property
    def ok(self) -> bool:
        """True when no limit is violated."""
        return not self.violations

    def max_ratio(self, quantity: str | None = None) -> float:
        """Largest ratio of one quantity, or of all (1 = exactly at a limit)."""
        if quantity is not None:
            quantity = as_choice(quantity, "quantity", tuple(self.ratios))
            return float(self.ratios[quantity].max())
        return max((float(r.max()) for r in self.ratios.values()), default=0.0)

    def summary(self, max_lines: int = 20) -> str:
        """A readable table: per quantity and joint the peak, the limit, the ratio;
        then the violations (at most `max_lines`)."""
        lines = []
        status = "OK" if self.ok else f"{len(self.violations)} violation(s)"
        lines.append(f"limits check: {status} (largest ratio {self.max_ratio():.4f})")
        lines.append(f"{'quantity':<13}{'joint':>5}{'min':>13}{'max':>13}{'ratio':>9}")
        for q, ext in self.extremes.items():
            ratio = self.ratios[q].max(axis=0)
            lo, hi = ext.min_value.min(axis=0), ext.max_value.max(axis=0)
            for j in range(ratio.size):
                flag = "  !" if ratio[j] > 1.0 + self.rtol else ""
                lines.append(
                    f"{q:<13}{j:>5}{lo[j]:>13.6g}{hi[j]:>13.6g}{ratio[j]:>9.4f}{flag}"
                )
        for v in self.violations[:max_lines]:
            lines.append("  " + str(v))
        if len(self.violations) > max_lines:
            lines.append(f"  ... and {len(self.violations) - max_lines} more")
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.summary()


def _as_limits(limits: Any) -> Limits:
    if not isinstance(limits, Limits):
        raise LimitsError(f"`limits` must be a splinetraj.Limits; got {type(limits).__name__}")
    return limits


def _as_trajectory(trajectory: Any) -> Trajectory:
    if not isinstance(trajectory, Trajectory):
        raise InputError(
            f"`trajectory` must be a splinetraj.Trajectory; got {type(trajectory).__name__}"
        )
    return trajectory


def check_limits(trajectory: Trajectory, limits: Limits, *, rtol: float = 1e-12) -> LimitsCheck:
    """Exact extreme values per joint and segment, and every limit violation.

    Parameters
    ----------
    trajectory : Trajectory
        Any trajectory of this library (cubic, trigonometric, mixed, scaled).
    limits : Limits
        Only the quantities with limits are checked.
    rtol : float
        Relative tolerance: a ratio above ``1 + rtol`` is a violation (the default
        forgives rounding only).

    Returns
    -------
    LimitsCheck
        ``ok``, ``violations`` (joint, segment, time, value, limit, ratio), the
        extremes and usage ratios per segment and joint, and ``summary()``.

    Raises
    ------
    LimitsError
        If `limits` is not a :class:`Limits` or has per-joint entries for another
        number of joints.
    InputError
        If `trajectory` is not a :class:`Trajectory` or `rtol` is negative.

    Notes
    -----
    Extremes of derivative ``r`` on a segment lie at its ends (one-sided values:
    a jerk that jumps at a knot is checked on both sides) or at stationary
    points, the roots of derivative ``r + 1``. For polynomial segments (the
    cubics of eqs 1-3, quintic ends) these roots are computed exactly - closed
    form up to degree 2, companion-matrix eigenvalues above - in unit local time,
    vectorised over all segments and joints. For other families (the
    trigonometric segments of eqs 4-7) each segment is sampled at 65 points,
    every sign change of derivative ``r + 1`` is refined by safeguarded Newton
    steps to machine precision, and ``Extremes.accuracy`` bounds what an
    unbracketed extremum (two stationary points in one cell) could add: such a
    cell has ``|derivative r + 2| <= M3 * delta`` and ``|derivative r + 1| <= M3 *
    delta**2 / 2`` at both ends, and its values stay within ``2 * M3 * delta**3``
    of the end values (``delta`` the cell width, ``M3`` a bound of
    ``|derivative r + 3|`` from the segment's coefficients, so the accuracy is a
    bound too, up to rounding); it is usually exactly 0. The value
    of a trajectory at ``t_0`` and ``t_n`` is checked, not the jump from or to
    rest outside the trajectory (a clamped cubic starts with a non-zero
    acceleration unless its end accelerations are fixed).

    Examples
    --------
    >>> from splinetraj import cubic_spline
    >>> traj = cubic_spline([0.0, 1.0, 2.0], [0.0, 1.0, 0.0])
    >>> report = check_limits(traj, Limits(max_velocity=1.0, max_acceleration=10.0))
    >>> report.ok, round(report.max_ratio("velocity"), 6)
    (False, 1.5)
    >>> print(report.violations[0])
    velocity of joint 0 is 1.5 at t=0.5 s (segment 0); limit 1, ratio 1.5000
    """
    traj = _as_trajectory(trajectory)
    lim = _as_limits(limits)
    rtol = as_finite_scalar(rtol, "rtol")
    if rtol < 0:
        raise InputError(f"`rtol` must be >= 0; got {rtol!r}")
    n_j = traj.n_joints
    lim._check_joints(n_j)
    orders = ((0,) if lim.max_position is not None else ()) + lim.derivative_orders
    ext = _extremes(traj, orders)
    extremes: dict[str, Extremes] = {}
    ratios: dict[str, FloatArray] = {}
    found: list[Violation] = []
    for r in orders:
        q = QUANTITIES[r]
        e = ext[r]
        lo, hi = lim.lower(q, n_j), lim.upper(q, n_j)
        if lo is None or hi is None:  # cannot happen: `orders` hold limited ones only
            continue
        usage = _position_usage(e, lo, hi) if r == 0 else _usage(e, lo, hi)
        extremes[q] = e
        ratios[q] = readonly(usage)
        if r == 0:
            slack = rtol * 0.5 * (hi - lo)
            up = e.max_value > hi + slack
            down = e.min_value < lo - slack
        else:
            up = e.max_value > hi * (1.0 + rtol)
            down = e.min_value < lo * (1.0 + rtol)
        for side_mask, val, tim, lim_arr in (
            (up, e.max_value, e.max_time, hi),
            (down, e.min_value, e.min_time, lo),
        ):
            for s, j in zip(*np.nonzero(side_mask), strict=True):
                if r == 0:
                    ratio = abs(val[s, j] - 0.5 * (hi[j] + lo[j])) / (0.5 * (hi[j] - lo[j]))
                else:
                    ratio = val[s, j] / lim_arr[j]
                found.append(
                    Violation(q, int(j), int(s), float(tim[s, j]), float(val[s, j]),
                              float(lim_arr[j]), float(ratio))
                )
    found.sort(key=lambda v: (v.time, QUANTITIES.index(v.quantity), v.joint))
    return LimitsCheck(
        tuple(found), MappingProxyType(extremes), MappingProxyType(ratios), lim, rtol
    )


# ================================================================ re-planning
Replanner = Callable[..., Trajectory]

#: producer name -> function(times, positions, **options) or "module:function".
_REPLANNERS: dict[str, Replanner | str] = {
    "cubic_spline": "splinetraj.cubic:cubic_spline",
    "trig_spline": "splinetraj.trig:trig_spline",
}


def register_replanner(producer: str, function: Replanner) -> None:
    """Let ``scale_to_limits(method='per_interval')`` re-plan trajectories of `producer`.

    Parameters
    ----------
    producer : str
        The value a producer writes to ``info['producer']``.
    function : callable
        ``function(times, positions, **info['options']) -> Trajectory``; it must
        reproduce the trajectory when called with its own knot times.

    Examples
    --------
    >>> from splinetraj import cubic_spline
    >>> register_replanner("cubic_spline", cubic_spline)
    """
    if not isinstance(producer, str) or not producer:
        raise InputError(f"`producer` must be a non-empty string; got {producer!r}")
    if not callable(function):
        raise InputError(f"`function` must be callable; got {function!r}")
    _REPLANNERS[producer] = function


def _replanner(traj: Trajectory) -> tuple[Replanner, dict[str, Any]]:
    producer = traj.info.get("producer")
    entry = _REPLANNERS.get(producer) if isinstance(producer, str) else None
    if entry is None:
        raise InputError(
            f"`trajectory` cannot be re-planned with new interval times: its producer "
            f"info['producer']={producer!r} is not one of {sorted(_REPLANNERS)} (mixed or "
            "replanned trajectories have no single method); use method='uniform', which "
            "works for every trajectory, or register_replanner()"
        )
    if isinstance(entry, str) and isinstance(producer, str):
        module, _, name = entry.partition(":")
        try:
            entry = getattr(importlib.import_module(module), name)
        except (ImportError, AttributeError) as exc:
            raise InputError(
                f"re-planner {entry!r} for {producer!r} is unavailable: {exc}"
            ) from None
        _REPLANNERS[producer] = entry
    if not callable(entry):
        raise InputError(f"re-planner for {producer!r} is not callable: {entry!r}")
    options = traj.info.get("options", {})
    if not isinstance(options, Mapping):
        raise InputError(f"`trajectory.info['options']` must be a mapping; got {options!r}")
    return entry, dict(options)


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


def _with_info(traj: Trajectory, extra: Mapping[str, Any]) -> Trajectory:
    return Trajectory(
        traj.breakpoints,
        traj._blocks,
        traj._seg_block,
        traj._seg_index,
        via=traj.via_mask,
        method=traj.method,
        info={**traj.info, **extra},
        scalar_joint=traj.scalar_joint,
    )


def _raise_positions(traj: Trajectory, lim: Limits) -> None:
    if lim.max_position is None:
        return
    pos = check_limits(traj, Limits(min_position=lim.min_position, max_position=lim.max_position))
    if not pos.ok:
        raise InfeasibleLimitsError(
            "position limits are crossed by the path itself, which time scaling cannot "
            f"change: {pos.violations[0]} ({len(pos.violations)} violation(s)); choose "
            "other via points or intervals"
        )


# ================================================================== scaling
def scale_to_limits(
    trajectory: Trajectory,
    limits: Limits,
    method: str = "uniform",
    *,
    shrink: bool | None = None,
    tolerance: float = 1e-3,
    max_iterations: int = 30,
    polish: bool | None = None,
) -> Trajectory:
    """The trajectory through the same via points, re-timed to respect `limits`.

    Parameters
    ----------
    trajectory : Trajectory
        Any trajectory for ``'uniform'``; for ``'per_interval'`` one whose
        ``info['producer']`` can re-plan it (``cubic_spline``, ``trig_spline`` or a
        producer added with :func:`register_replanner`).
    limits : Limits
        At least one of velocity, acceleration and jerk limits. Position limits
        are not a time-scaling matter: they are checked on the result.
    method : {'uniform', 'per_interval'}
        * ``'uniform'``: the same path ``k`` times slower (``Trajectory.time_scaled``),
          with the exact smallest ``k = max_r max (peak_r / limit_r)**(1/r)`` over
          velocity (r=1), acceleration (r=2) and jerk (r=3), every joint and
          segment. Works for every trajectory, mixed ones included.
        * ``'per_interval'``: only the knot intervals whose segments violate are
          stretched, re-planning with the producer's method and options each
          time, until every limit holds (see Notes).
    shrink : bool, optional
        Whether the result may be faster than `trajectory`. Default: True for
        ``'uniform'`` (``k < 1`` speeds up a slow trajectory), False for
        ``'per_interval'`` (intervals are only lengthened, the paper's "increase
        some of the spline times"). ``shrink=True`` with ``'per_interval'``
        frees every interval: the search then looks for the shortest timing
        through the via points with every interval at a limit.
    tolerance : float
        ``'per_interval'``: stop when every free interval uses at least
        ``1 - tolerance`` of its tightest limit. In (0, 0.5).
    max_iterations : int
        ``'per_interval'``: re-plans before giving up on tightness (the best
        feasible timing found so far is returned).
    polish : bool, optional
        ``'per_interval'``: finish with a local constrained minimisation of the
        total duration (SLSQP, see Notes). Default (None): whenever two or more
        intervals are free (one free interval at its limit is already optimal).
        ``False``: the fixed-point iteration alone (faster; typically 2-4x less
        planning time, durations up to ~25 % longer, see docs/limits.md).

    Returns
    -------
    Trajectory
        ``info['limits_scaling']`` records the method, the factor (uniform) or
        the interval factors ``h_new / h_old``, which intervals were stretched,
        the iterations and whether the search converged. Per interval, the
        producer's ``info['producer']``/``info['options']`` are kept, so the
        result can be scaled again.

    Raises
    ------
    LimitsError
        Malformed `limits`, or no velocity, acceleration or jerk limit.
    InfeasibleLimitsError
        Position limits crossed by the path; or (per interval) no timing found
        that meets the limits, e.g. fixed boundary velocities above the velocity
        limit (re-planning keeps the producer's boundary values, while uniform
        scaling divides them by ``k``).
    InputError
        Bad `method`, `tolerance`, `max_iterations`; per interval, a trajectory
        whose producer cannot re-plan it, or whose ``info`` does not reproduce it.

    Notes
    -----
    Time scaling ``t -> t_0 + k (t - t_0)`` divides derivative ``r`` by ``k**r``, so
    uniform scaling is exact: the limiting quantity ends exactly at its limit
    (rounding aside), the others below it.

    Per interval (the paper's Section 5 remedy), with knot intervals ``h_i``:

    1. *Needed local factor* ``f_i = max_r max (peak_r / limit_r)**(1/r)`` over the
       segments and joints of interval ``i``: the factor that would fix it if it
       could be scaled alone (exact law ``f ~ 1/h`` for one interval).
    2. Intervals with ``f_i > 1`` become *free* (with `shrink`, all are, and the
       search starts from the uniformly scaled timing). Free intervals take a
       Newton step in ``log h`` towards ``f_i = 1 - tolerance/2``, with the
       coupling between intervals (re-planning moves every knot velocity of a
       cubic) learnt by Broyden updates from the iterates and ``-I`` (the exact
       single-interval law) as the start; never below their original length
       unless `shrink`. The spline is re-planned with all joints on one time
       axis after every step.
    3. Safeguards: a step that makes the worst violation worse is retried at half
       length; after four halvings all free intervals are stretched alike (exact
       when all are free and the boundary values are zero); a timing the producer
       refuses (e.g. an ill-conditioned trigonometric segment) is retried
       shorter.
    4. Stop when no limit is violated and every free interval that is not at its
       lower bound has ``f_i >= 1 - tolerance``; or after `max_iterations`
       re-plans, or 10 re-plans without a shorter feasible timing.
    5. Tighten (step 7) the best timing, then polish it (`polish`; by default when
       two or more intervals are free): a local minimisation of ``sum(h)`` over the
       free intervals, warm-started from the best feasible timing found, by SLSQP in
       ``z = log(h / h_start)`` (objective tolerance 1e-4) within a trust region
       ``|z| <= log 2`` (and ``h >= h_original`` without `shrink`). The nonsmooth
       "largest usage <= 1" is split into one constraint per segment, joint and
       limited derivative, ``(peak / limit)**(1/r) <= 1``, each smooth while its
       extreme stays at one stationary point or end (entries below a quarter of the
       largest are left out: they cannot become active inside the trust region). The
       constraint Jacobian is a forward difference of re-planned splines evaluated
       at the extremes' *fixed* unit local times (envelope theorem: at an interior
       extreme the derivative in local time is 0), one re-plan per free interval and
       no new extreme search. The SLSQP point is then repaired with exact checks:
       every free interval stretched by the largest needed factor (exact when the
       producer is homogeneous, as a rest-to-rest cubic or an eq (7)-normalised
       trigonometric spline is), else the violating ones; kept only if shorter. This
       matters where the shortest timing has an interval *below* its own limits
       (shortening it would push a neighbour over through the spline's coupling):
       there is no fixed point "every interval at a limit" and step 2 stalls.
    6. If the polish won, tighten its result too.
    7. Tighten: a feasible timing whose largest needed factor is ``g < 1`` has
       its free intervals multiplied by ``g`` (not below their original length
       without `shrink`), verified exactly; kept if it passes. For a
       homogeneous producer with every interval free this puts the tightest
       limit at exactly 1.

    Guarantees: the result meets every limit (checked exactly, never assumed);
    it is never longer than the best feasible timing of the fixed-point
    iteration (``info['limits_scaling']['fixed_point_duration']``) nor than the
    result with ``polish=False`` (the polish starts from it, tightened); without
    `shrink`, an interval that never violated in any visited timing keeps its
    length (``interval_factors == 1.0``; knots before the first stretched
    interval keep their exact times) and no interval gets shorter; with
    `shrink`, the result is never longer than uniform scaling (the search
    starts there). A polished result is a local optimum of SLSQP (to its
    tolerance, inside the trust region), an unpolished converged fixed point
    has every free interval at one of its limits to within `tolerance`. Neither
    is a proven global minimum (polishing from other starts, the uniform timing
    or equal intervals, reached durations within 0.3 % on benchmark sets in a one-off
    experiment; for
    trigonometric splines eq (7)'s ``s = n pi / (m T_tot)`` couples every
    segment to the total duration, which the re-plans take into account).
    ``info['limits_scaling']`` says what was reached (``converged``,
    ``polished``, ``polish_replans``, ``tightened``).

    Examples
    --------
    >>> from splinetraj import cubic_spline
    >>> traj = cubic_spline([0, 1, 2, 3], [0.0, 2.0, 1.0, 1.5])
    >>> lim = Limits(max_velocity=1.0, max_acceleration=2.0)
    >>> fast = scale_to_limits(traj, lim)
    >>> round(fast.duration, 4), check_limits(fast, lim).ok
    (8.3903, True)
    >>> local = scale_to_limits(traj, lim, method="per_interval")
    >>> check_limits(local, lim).ok, local.duration < fast.duration
    (True, True)
    """
    traj = _as_trajectory(trajectory)
    lim = _as_limits(limits)
    method = as_choice(method, "method", SCALING_METHODS)
    lim._check_joints(traj.n_joints)
    if not lim.derivative_orders:
        raise LimitsError(
            "`limits` need at least one of `max_velocity`, `max_acceleration`, `max_jerk` "
            "for time scaling"
        )
    if shrink is None:
        shrink = method == "uniform"
    elif not isinstance(shrink, (bool, np.bool_)):
        raise InputError(f"`shrink` must be a bool or None; got {shrink!r}")
    tol = as_finite_scalar(tolerance, "tolerance", positive=True)
    if tol >= 0.5:
        raise InputError(f"`tolerance` must be in (0, 0.5); got {tol!r}")
    if isinstance(max_iterations, bool) or not isinstance(max_iterations, (int, np.integer)) or (
        max_iterations < 1
    ):
        raise InputError(f"`max_iterations` must be a positive integer; got {max_iterations!r}")
    if polish is not None and not isinstance(polish, (bool, np.bool_)):
        raise InputError(f"`polish` must be a bool or None; got {polish!r}")
    if method == "uniform":
        return _scale_uniform(traj, lim, bool(shrink))
    return _scale_per_interval(traj, lim, bool(shrink), tol, int(max_iterations), polish)


def _scale_uniform(traj: Trajectory, lim: Limits, shrink: bool) -> Trajectory:
    _raise_positions(traj, lim)
    f = float(_needed_factors(traj, lim).max())
    if f == 0.0:  # nothing moves: every factor meets the limits
        f = 1.0
    k = f if shrink else max(f, 1.0)
    out = traj.time_scaled(k) if k != 1.0 else traj
    return _with_info(
        out, {"limits_scaling": {"method": "uniform", "factor": k, "converged": True}}
    )


def _scale_per_interval(
    traj: Trajectory,
    lim: Limits,
    shrink: bool,
    tol: float,
    max_iterations: int,
    polish: bool | None,
) -> Trajectory:
    replan, options = _replanner(traj)
    knots = np.asarray(traj.knot_times)
    positions = np.asarray(traj.knot_positions)
    h0 = np.diff(knots)
    n_int = h0.size

    refused: list[str] = []

    def plan(h: FloatArray) -> Trajectory | None:
        # Shift the original knot times by the accumulated stretch, so knots before
        # the first changed interval keep their exact values. A timing the producer
        # refuses (e.g. an ill-conditioned trigonometric segment) gives None.
        shift = np.concatenate([[0.0], np.cumsum(h - h0)])
        try:
            return replan(knots + shift, positions, **options)
        except InputError as exc:
            refused.append(str(exc))
            return None

    first = replan(knots, positions, **options)
    _check_reproduces(traj, first)
    lower = h0.copy() if not shrink else np.full(n_int, 1e-9 * float(h0.sum()))
    free = np.zeros(n_int, dtype=bool) if not shrink else np.ones(n_int, dtype=bool)
    ever = np.zeros(n_int, dtype=bool)
    segment_interval = _interval_of_segments(first)
    h = h0.copy()
    current = first
    best: tuple[float, FloatArray, Trajectory] | None = None
    if shrink:
        # Every interval is free: start from the uniformly scaled timing (feasible
        # and exact for producers whose boundary values are zero), so the result is
        # never longer than uniform scaling.
        k = float(_needed_factors(first, lim).max())
        if k > 0.0 and k != 1.0:
            start = plan(h0 * k)
            if start is not None:
                h, current = h0 * k, start
    target = 1.0 - 0.5 * tol
    converged = False
    iterations = 0
    alpha = 1.0  # fraction of the step taken; halved when a step makes things worse
    accepted: tuple[FloatArray, float, FloatArray] | None = None  # (h, merit, log step)
    uniform_steps = 0
    # Broyden's estimate of d log f / d log h; -I is the exact law of one interval
    # scaled alone, the off-diagonal terms learn how re-planning couples intervals.
    jac = -np.eye(n_int)
    last: tuple[FloatArray, FloatArray] | None = None  # (log h, log f) of the last iterate
    log_lower = np.log(lower)
    last_ok: tuple[FloatArray, FloatArray] | None = None  # last planned point and its step
    best_at = 0
    current_or_none: Trajectory | None = current
    least_bad: tuple[float, FloatArray] | None = None  # (merit, h) of the mildest violation
    for iterations in range(1, max_iterations + 1):  # noqa: B007 (reported below)
        if current_or_none is None:
            # The producer refused the timing: retry the last step shorter.
            alpha *= 0.5
            jac = -np.eye(n_int)
            last = None
            if last_ok is None or alpha < 1.0 / 16.0:
                break
            h = np.where(free, np.maximum(last_ok[0] * np.exp(alpha * last_ok[1]), lower),
                         last_ok[0])
            current_or_none = plan(h)
            continue
        current = current_or_none
        if current.n_segments != segment_interval.size:
            segment_interval = _interval_of_segments(current)
        f = np.zeros(n_int)
        np.maximum.at(f, segment_interval, _needed_factors(current, lim))
        violating = f > 1.0
        ever |= violating
        free |= violating
        merit = float(f.max())
        if violating.any() and (least_bad is None or merit < least_bad[0]):
            least_bad = (merit, h.copy())
        x = np.log(h)
        g = np.log(np.maximum(f, 1e-300))
        if last is not None:
            dx, dg = x - last[0], g - last[1]
            nrm = float(dx @ dx)
            if nrm > 0.0:
                jac += np.outer(dg - jac @ dx, dx) / nrm
        last = (x, g)
        if best is not None and iterations - best_at > _PATIENCE:
            break  # no shorter feasible timing for a while: keep the best one
        if not violating.any():
            total = float(h.sum())
            if best is None or total < best[0]:
                best = (total, h.copy(), current)
                best_at = iterations
            at_bound = h <= lower * (1.0 + 1e-12)
            if not (free & ~at_bound & (f < 1.0 - tol)).any():
                converged = True
                break
            accepted, alpha = None, 1.0
        elif accepted is not None and merit > accepted[1] * (1.0 + 1e-9):
            # The last step made the worst violation worse: retry it shorter; when that
            # no longer helps, stretch every free interval alike (exact if all are free).
            h_prev, merit_prev, step_prev = accepted
            alpha *= 0.5
            jac = -np.eye(n_int)
            last = None
            if alpha < 1.0 / 16.0:
                uniform = np.where(free, np.log(merit_prev / target), 0.0)
                h = np.where(free, h_prev * (merit_prev / target), h_prev)
                accepted, alpha = None, 1.0
                uniform_steps += 1
                last_ok = (h_prev, uniform)
            else:
                h = np.where(free, np.maximum(h_prev * np.exp(alpha * step_prev), lower), h_prev)
                last_ok = (h_prev, step_prev)
            if float(h.sum()) > _MAX_STRETCH * float(h0.sum()):
                break
            current_or_none = plan(h)
            continue
        # Solve for the free intervals not held at their lower bound (a clamped
        # interval whose limits are slack stays there).
        active = free & ~((h <= lower * (1.0 + 1e-12)) & (f < target))
        resid = g - np.log(target)
        step = np.zeros(n_int)
        if active.any():
            sub = jac[np.ix_(active, active)]
            try:
                step[active] = -np.linalg.solve(sub, resid[active])
            except np.linalg.LinAlgError:
                step[active] = resid[active]
            if not np.all(np.isfinite(step)) or np.any(step[active] * resid[active] < -1e-12 *
                                                       np.abs(resid[active]).max()):
                # A learnt coupling that asks a violating interval to shrink is not
                # trusted: fall back to the exact single-interval law.
                jac = -np.eye(n_int)
                step[active] = resid[active]
        np.clip(step, np.log(0.1), np.log(10.0), out=step)
        if violating.any():
            accepted = (h.copy(), merit, step)
        last_ok = (h.copy(), step)
        # An interval that is not free keeps its bits.
        h = np.where(free, np.exp(np.maximum(x + alpha * step, log_lower)), h)
        if float(h.sum()) > _MAX_STRETCH * float(h0.sum()):
            break  # a million times slower and still violating: give up (raised below)
        current_or_none = plan(h)
    if best is None and least_bad is not None:
        # No feasible iterate (e.g. the budget ran out a few per cent short): stretch
        # the free intervals of the mildest violation until it is feasible (the needed
        # factor first, exact for homogeneous producers; see `_stretch_to_feasible`).
        repaired = _stretch_to_feasible(plan, least_bad[1], least_bad[0], free, lim)
        if repaired is not None:
            best = (float(repaired[0].sum()), repaired[0], repaired[1])
            ever |= repaired[2] & ~free  # they violated in a visited timing
            free |= repaired[2]
    polished = False
    fixed_point = best[0] if best is not None else None
    if polish is None:
        # auto: whenever two or more intervals are free (one free interval at its
        # limit is already the shortest timing)
        polish = int(free.sum()) >= 2
    polish_plans = 0
    tightened = False
    if best is not None:
        # Tighten before polishing too, so the polish competes with (and starts from)
        # the timing polish=False would return.
        tight = _tighten(plan, best[1], best[2], free, lower, lim)
        if tight is not None and float(tight[0].sum()) < best[0]:
            best = (float(tight[0].sum()), tight[0], tight[1])
            tightened = True
    polish_rounds = 0
    if polish and free.any() and float(h.sum()) <= _MAX_STRETCH * float(h0.sum()):
        polish_rounds = 1  # one round (the trust region is centred on the best timing)
        h_round = best[1] if best is not None else h
        cand = _polish(plan, h_round, free, lower, lim)
        if cand is not None:
            polish_plans += cand[2]
            if best is None or float(cand[0].sum()) < best[0] * (1 - 1e-12):
                best = (float(cand[0].sum()), cand[0], cand[1])
                polished = True
                converged = True
    if best is not None and polished:
        tight = _tighten(plan, best[1], best[2], free, lower, lim)
        if tight is not None and float(tight[0].sum()) < best[0]:
            best = (float(tight[0].sum()), tight[0], tight[1])
            tightened = True
    if best is None:
        seg_f = _needed_factors(current, lim)
        why = f"; the producer refused timings: {refused[-1]}" if refused else ""
        raise InfeasibleLimitsError(
            f"per-interval scaling found no timing within the limits after {iterations} "
            f"re-plans (largest needed factor {float(seg_f.max()):.4g}); the producer's "
            f"fixed boundary values may exceed a limit; try method='uniform'{why}"
        )
    _, h_best, result = best
    _raise_positions(result, lim)
    factors = h_best / h0
    info = {
        "limits_scaling": {
            "method": "per_interval",
            "interval_factors": factors.tolist(),
            "stretched": (h_best > h0).tolist(),
            "ever_violated": ever.tolist(),
            "iterations": iterations,
            "converged": converged,
            "uniform_steps": uniform_steps,
            "polished": polished,
            "polish_replans": polish_plans,
            "polish_rounds": polish_rounds,
            "tightened": tightened,
            "fixed_point_duration": fixed_point,
            "tolerance": tol,
            "shrink": shrink,
        }
    }
    return _with_info(result, info)


def _usage_vector(traj: Trajectory, lim: Limits) -> FloatArray:
    """``ratio_r**(1/r)`` for every segment, joint and limited derivative, flattened
    (homogeneous of degree -1 in a common time factor)."""
    n_j = traj.n_joints
    ext = _extremes(traj, lim.derivative_orders, times=False)
    parts = []
    for r in lim.derivative_orders:
        q = QUANTITIES[r]
        lo, hi = lim.lower(q, n_j), lim.upper(q, n_j)
        if lo is None or hi is None:  # cannot happen: derivative_orders are limited
            continue
        parts.append(_usage(ext[r], lo, hi, inflate=True).reshape(-1) ** (1.0 / r))
    return np.concatenate(parts)


#: Where usage entries are attained: (r, segment, joint, unit local time, limit of that side).
_UsagePoints = list[tuple[int, NDArray[np.intp], NDArray[np.intp], FloatArray, FloatArray]]


def _usage_points(traj: Trajectory, lim: Limits) -> tuple[FloatArray, _UsagePoints]:
    """The usage vector of :func:`_usage_vector` and, per limited derivative ``r``,
    where each entry is attained: ``(r, segment, joint, unit local time s, limit of
    the attaining side)``. Re-evaluating derivative ``r`` of a re-planned spline at
    the same unit local times gives each entry to first order in the interval
    changes (envelope theorem: at an interior extreme the derivative in ``s`` is
    0; at an end, ``s`` is fixed), without searching for the extremes again."""
    n_j = traj.n_joints
    ext = _extremes(traj, lim.derivative_orders, times=True)
    t0 = traj.breakpoints[:-1, None]
    h = np.diff(traj.breakpoints)[:, None]
    parts, points = [], []
    for r in lim.derivative_orders:
        q = QUANTITIES[r]
        lo, hi = lim.lower(q, n_j), lim.upper(q, n_j)
        if lo is None or hi is None:  # cannot happen: derivative_orders are limited
            continue
        e = ext[r]
        up = np.maximum(e.max_value + e.accuracy, 0.0) / hi
        down = np.minimum(e.min_value - e.accuracy, 0.0) / lo
        use_up = up >= down
        parts.append(np.maximum(up, down).reshape(-1) ** (1.0 / r))
        s = np.where(use_up, e.max_time - t0, e.min_time - t0) / h
        side = np.where(use_up, hi[None, :], lo[None, :])
        seg, joint = np.indices(s.shape)
        points.append((r, seg.reshape(-1), joint.reshape(-1), np.clip(s.reshape(-1), 0.0, 1.0),
                       side.reshape(-1)))
    return np.concatenate(parts), points


def _usage_at(traj: Trajectory, points: _UsagePoints) -> FloatArray:
    """The usage entries of `traj` at the fixed points of :func:`_usage_points`."""
    h = np.diff(traj.breakpoints)
    parts = []
    for r, seg, joint, s, side in points:
        vals = np.empty(seg.size)
        for k, block in enumerate(traj._blocks):
            sel = np.flatnonzero(traj._seg_block[seg] == k)
            if sel.size == 0:
                continue
            sg = seg[sel]
            (v,) = block.evaluate(traj._seg_index[sg], s[sel] * h[sg], (r,))
            vals[sel] = v[np.arange(sel.size), joint[sel]]
        parts.append(np.maximum(vals / side, 0.0) ** (1.0 / r))
    return np.concatenate(parts)


def _polish(
    plan: Callable[[FloatArray], Trajectory | None],
    h_start: FloatArray,
    free: NDArray[np.bool_],
    lower: FloatArray,
    lim: Limits,
) -> tuple[FloatArray, Trajectory, int] | None:
    """Local minimum of the total duration over the free intervals subject to every
    limit, from a feasible start, then made exactly feasible.

    SLSQP in ``z = log(h / h_start)`` (free intervals only, a trust region of
    ``|z| <= log 2``): minimise ``sum(h)`` subject to one smooth constraint per
    segment, joint and limited derivative, ``usage <= 1`` (the max over segments
    and joints is split into its parts, so each constraint is smooth where its
    extreme stays at one stationary point or end). Constraint Jacobian by forward
    differences of re-planned splines evaluated at the extremes' fixed unit local
    times (:func:`_usage_points`; one re-plan and no extreme search per free
    interval). The SLSQP point is then repaired: all free intervals stretched by
    the largest needed factor (exact when the producer is homogeneous, e.g. rest
    to rest), else the violating ones, until :func:`_needed_factors` (the exact
    check) shows no violation. Returns ``(h, trajectory, re-plans)`` or None.
    """
    from scipy.optimize import minimize

    idx = np.flatnonzero(free)
    start = plan(h_start)
    if start is None or idx.size == 0:
        return None
    u0, points = _usage_points(start, lim)
    n_cons = u0.size
    plans = [1]
    total0 = float(h_start.sum())
    # Entries far from their limit cannot become active inside the trust region.
    keep = np.flatnonzero(u0 >= 0.25 * float(u0.max()))
    cache: dict[bytes, tuple[FloatArray, Trajectory | None, _UsagePoints | None]] = {}

    def full(z: FloatArray) -> FloatArray:
        h = h_start.copy()
        h[idx] = h_start[idx] * np.exp(z)
        return h

    def at(z: FloatArray) -> tuple[FloatArray, Trajectory | None, _UsagePoints | None]:
        key = z.tobytes()
        hit = cache.get(key)
        if hit is None:
            plans[0] += 1
            traj = plan(full(z))
            u, pts = _usage_points(traj, lim) if traj is not None else (None, None)
            if u is None or u.size != n_cons:
                u, traj, pts = np.full(n_cons, 2.0), None, None
            hit = (u, traj, pts)
            cache.clear()
            cache[key] = hit
        return hit

    def cons(z: FloatArray) -> FloatArray:
        return 1.0 - at(z)[0][keep]

    def cons_jac(z: FloatArray) -> FloatArray:
        _, traj, pts = at(z)
        if traj is None or pts is None:
            return np.zeros((keep.size, idx.size))
        base = _usage_at(traj, pts)[keep]
        jac = np.zeros((keep.size, idx.size))
        step = 1e-6
        for c in range(idx.size):
            zc = z.copy()
            zc[c] += step
            plans[0] += 1
            other = plan(full(zc))
            if other is None or other.n_segments != traj.n_segments:
                continue
            jac[:, c] = -(_usage_at(other, pts)[keep] - base) / step
        return jac

    lo = np.maximum(np.log(np.maximum(lower[idx], 1e-300) / h_start[idx]), -_TRUST)
    lo = np.minimum(lo, 0.0)
    try:
        with np.errstate(all="ignore"):
            res = minimize(
                lambda z: float(full(z).sum()) / total0,
                np.zeros(idx.size),
                jac=lambda z: full(z)[idx] / total0,
                method="SLSQP",
                bounds=[(float(a), _TRUST) for a in lo],
                constraints=[{"type": "ineq", "fun": cons, "jac": cons_jac}],
                options={"maxiter": _POLISH_ITERATIONS, "ftol": _POLISH_FTOL},
            )
    except (ValueError, np.linalg.LinAlgError, InputError):
        return None
    if not np.all(np.isfinite(res.x)):
        return None
    h = full(res.x)
    # SLSQP meets the constraints to its own tolerance; repair with exact checks.
    for attempt in range(20):
        plans[0] += 1
        traj = plan(h)
        if traj is None:
            return None
        f = _interval_factors(traj, lim, h.size)
        if not np.any(f > 1.0):
            return h, traj, plans[0]
        if attempt < 2:
            # One factor for every free interval: exact if the producer is homogeneous.
            h = np.where(free, h * float(f.max()) * (1.0 + 1e-12 * attempt), h)
        else:  # otherwise stretch the violating ones
            h = np.where(free & (f > 1.0), h * f * (1.0 + 1e-12), h)
    return None


#: Stretch rounds `_stretch_to_feasible` may take.
_REPAIR_ROUNDS = 24


def _stretch_to_feasible(
    plan: Callable[[FloatArray], Trajectory | None],
    h: FloatArray,
    factor: float,
    free: NDArray[np.bool_],
    lim: Limits,
) -> tuple[FloatArray, Trajectory, NDArray[np.bool_]] | None:
    """Stretch the free intervals of a violating timing by a common factor until it
    meets the limits; the feasible ``(h, trajectory, free)`` or None.

    The first factor is the needed `factor` (> 1, exact for homogeneous producers),
    with a little padding for rounding. Re-planning couples the intervals (fixed
    boundary values, quintic ends), so the stretched timing may still violate: the
    next factor comes from a secant step on ``log(largest needed factor)`` against
    ``log(stretch)``, and intervals that start violating join the free ones (as in
    the fixed point; the secant restarts then).
    """
    free = free.copy()
    stretch = factor
    history: list[tuple[float, float]] = []  # (log stretch, log largest needed factor)
    for _ in range(_REPAIR_ROUNDS):
        f = None
        for pad in (1e-12, 1e-9, 1e-6, 1e-3):
            cand = np.where(free, h * (stretch * (1.0 + pad)), h)
            out = plan(cand)
            if out is None:
                continue
            f = _interval_factors(out, lim, h.size)
            if not np.any(f > 1.0):
                return cand, out, free
        if f is None:
            return None
        f_max = float(f.max())
        if np.any((f > 1.0) & ~free):
            free |= f > 1.0
            history = []
        history.append((math.log(stretch), math.log(f_max)))
        step = math.log(f_max)  # the homogeneous law: slope -1
        if len(history) >= 2:
            (x0, y0), (x1, y1) = history[-2], history[-1]
            if x1 != x0 and (y1 - y0) / (x1 - x0) < 0.0:
                step = -y1 / ((y1 - y0) / (x1 - x0))
        stretch *= math.exp(min(max(step, math.log(f_max)), 20.0 * math.log(f_max)))
    return None


def _tighten(
    plan: Callable[[FloatArray], Trajectory | None],
    h: FloatArray,
    traj: Trajectory,
    free: NDArray[np.bool_],
    lower: FloatArray,
    lim: Limits,
) -> tuple[FloatArray, Trajectory] | None:
    """Shrink the free intervals of a feasible timing by its largest needed factor
    ``g < 1`` (not below `lower`); exact for homogeneous producers (all intervals
    free, rest to rest), verified in every case. Returns the shorter feasible
    ``(h, trajectory)`` or None."""
    g = float(_needed_factors(traj, lim).max())
    if not 0.0 < g < 1.0:
        return None
    for pad in (1e-14, 1e-12):  # rounding may leave the limiting entry a few ulp above 1
        cand = np.where(free, np.maximum(h * (g * (1.0 + pad)), lower), h)
        if float(cand.sum()) >= float(h.sum()):
            return None
        out = plan(cand)
        if out is not None and not np.any(_needed_factors(out, lim) > 1.0):
            return cand, out
    return None


def _check_reproduces(traj: Trajectory, replanned: Trajectory) -> None:
    """Raise if re-planning at the trajectory's own knot times does not give it back."""
    if replanned.n_segments != traj.n_segments or replanned.n_joints != traj.n_joints:
        ok = False
    else:
        mids = 0.5 * (traj.breakpoints[:-1] + traj.breakpoints[1:])
        pts = np.concatenate([traj.breakpoints, mids])
        dur = traj.duration
        # Derivative d times duration**d: one scale (position units) for all orders.
        a = [np.asarray(traj.evaluate(pts, d)) * dur**d for d in (0, 1, 2)]
        b = [np.asarray(replanned.evaluate(pts, d)) * dur**d for d in (0, 1, 2)]
        scale = max(max(float(np.abs(x).max()) for x in a), 1e-300)
        ok = all(float(np.abs(x - y).max()) <= 1e-9 * scale for x, y in zip(a, b, strict=True))
    if not ok:
        raise InputError(
            "`trajectory` is not reproduced by re-planning with its own info['options'] at "
            "its knot times (was it modified after planning, e.g. time_scaled with non-zero "
            "boundary velocities?); use method='uniform'"
        )
