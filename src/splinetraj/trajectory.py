"""The immutable piecewise trajectory that every method of splinetraj returns.

A :class:`Trajectory` is a sequence of segments over breakpoints
``t_0 < t_1 < ... < t_n`` (seconds). Segment ``i`` covers the half-open interval
``[t_i, t_{i+1})``; the last one is closed. Segments may be polynomials (cubic,
quintic, ...) or trigonometric segments of any order, mixed freely, so a cubic
trajectory, a trigonometric one and a cubic with a replanned trigonometric
window are all the same type and can all be fed back into every function of the
library.

Arrays are time-major: evaluating at ``n_samples`` times gives
``(n_samples, n_joints)``, or ``(n_samples,)`` when the knots were given as a
1-D array (one joint). A scalar time drops the sample axis.
"""

from __future__ import annotations

import bisect
import json
from collections.abc import Mapping, Sequence
from types import MappingProxyType
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _kernels
from ._validation import as_choice, as_derivative_order, as_finite_scalar, as_float_array, fmt
from .exceptions import FileFormatError, InputError, TimeDomainError
from .segments import (
    BLOCK_TYPES,
    MAX_BLOCKS,
    PolynomialBlock,
    SegmentBlock,
    compact_blocks,
    readonly,
)

__all__ = ["Trajectory", "Samples"]

FloatArray = NDArray[np.float64]

_FORMAT_NAME = "splinetraj.trajectory"
_FORMAT_VERSION = 1


class Samples(NamedTuple):
    """Time-major samples of a trajectory.

    Attributes
    ----------
    time : (n_samples,) array, seconds.
    position, velocity, acceleration, jerk : (n_samples, n_joints) arrays
        (``(n_samples,)`` for a one-joint trajectory built from 1-D knots), in the
        user's position unit per s**k.
    """

    time: FloatArray
    position: FloatArray
    velocity: FloatArray
    acceleration: FloatArray
    jerk: FloatArray


#: Largest number of block changes along the samples for which a multi-block
#: trajectory evaluates runs of samples as slices (else one gather per block).
_MAX_RUNS = 64


class Trajectory:
    """A piecewise trajectory: position and all its derivatives at any time.

    Producers (:func:`~splinetraj.cubic_spline`, :func:`~splinetraj.trig_spline`,
    :func:`~splinetraj.replace_via_point`, :func:`~splinetraj.scale_to_limits`,
    ...) build these; users evaluate them. To build one from raw polynomial
    coefficients use :meth:`from_polynomials`.

    Parameters
    ----------
    breakpoints : (n_segments + 1,) array
        Strictly increasing segment boundaries, seconds.
    blocks : sequence of SegmentBlock
        The segment blocks (private API, see ``_segments``); segments of one family
        may be spread over several blocks (replanning appends one per request).
    segment_block, segment_index : (n_segments,) int arrays
        Segment ``i`` is segment ``segment_index[i]`` of ``blocks[segment_block[i]]``.
    via : (n_segments + 1,) bool array, optional
        Which breakpoints are via points (knots given by the user). Default: all.
    method : str
        Name of the producer, for ``repr`` and the saved format.
    info : mapping, optional
        Producer-specific read-only data (e.g. the extra knots of a cubic).
    scalar_joint : bool
        True when results drop the joint axis (knots were given as 1-D).

    Notes
    -----
    Instances are immutable: every array handed out is read-only, and
    operations that change a trajectory return a new one. Evaluation is
    vectorised: samples are grouped by segment with one ``searchsorted`` (or,
    for sorted times, one pass) and each segment family is evaluated with a
    handful of array operations, O(log n) per sample.

    Examples
    --------
    >>> import numpy as np
    >>> from splinetraj import cubic_spline
    >>> traj = cubic_spline([0.0, 1.0, 2.0], [0.0, 1.0, 0.0])
    >>> traj
    Trajectory(method='cubic', n_joints=1, n_segments=2, t=[0, 2] s)
    >>> float(traj.evaluate(1.0))
    1.0
    >>> traj.evaluate([0.0, 0.5], derivative=1).shape
    (2,)
    """

    __slots__ = (
        "_breaks",
        "_blocks",
        "_seg_block",
        "_seg_index",
        "_single",
        "_via",
        "_method",
        "_info",
        "_scalar_joint",
        "_n_joints",
    )

    def __init__(
        self,
        breakpoints: ArrayLike,
        blocks: Sequence[SegmentBlock],
        segment_block: ArrayLike,
        segment_index: ArrayLike,
        *,
        via: ArrayLike | None = None,
        method: str = "custom",
        info: Mapping[str, Any] | None = None,
        scalar_joint: bool = False,
    ) -> None:
        breaks = np.asarray(breakpoints, dtype=np.float64)
        n_seg = breaks.shape[0] - 1
        if breaks.ndim != 1 or n_seg < 1:
            raise InputError(f"`breakpoints` must be 1-D with >= 2 entries; got {breaks.shape}")
        if not np.all(np.isfinite(breaks)) or np.any(np.diff(breaks) <= 0):
            raise InputError("`breakpoints` must be finite and strictly increasing")
        seg_block = np.asarray(segment_block, dtype=np.intp)
        seg_index = np.asarray(segment_index, dtype=np.intp)
        if seg_block.shape != (n_seg,) or seg_index.shape != (n_seg,):
            raise InputError("`segment_block` and `segment_index` need one entry per segment")
        blocks = tuple(blocks)
        if not blocks or len({b.n_joints for b in blocks}) != 1:
            raise InputError("`blocks` must be non-empty and agree on the number of joints")
        for k, b in enumerate(blocks):
            sel = seg_index[seg_block == k]
            if sel.size and (sel.min() < 0 or sel.max() >= b.n_segments):
                raise InputError(f"`segment_index` out of range for block {k}")
        if via is None:
            via_arr = np.ones(n_seg + 1, dtype=bool)
        else:
            via_arr = np.asarray(via, dtype=bool)
            if via_arr.shape != (n_seg + 1,):
                raise InputError("`via` needs one entry per breakpoint")
        self._set(
            readonly(breaks.copy()),
            blocks,
            readonly(seg_block.copy()),
            readonly(seg_index.copy()),
            readonly(via_arr.copy()),
            method,
            info,
            scalar_joint,
        )

    def _set(
        self,
        breaks: FloatArray,
        blocks: tuple[SegmentBlock, ...],
        seg_block: NDArray[np.intp],
        seg_index: NDArray[np.intp],
        via: NDArray[np.bool_],
        method: str,
        info: Mapping[str, Any] | None,
        scalar_joint: bool,
        single: bool | None = None,
    ) -> None:
        self._breaks = breaks
        self._blocks = blocks
        self._seg_block = seg_block
        self._seg_index = seg_index
        if single is None:  # one block holding every segment, in order?
            n_seg = breaks.shape[0] - 1
            single = len(blocks) == 1 and blocks[0].n_segments == n_seg and bool(
                np.array_equal(seg_index, np.arange(n_seg))
            )
        self._single = single
        self._via = via
        self._method = str(method)
        self._info = MappingProxyType(dict(info or {}))
        self._scalar_joint = bool(scalar_joint)
        self._n_joints = blocks[0].n_joints

    @classmethod
    def _trusted(
        cls,
        breaks: FloatArray,
        block: SegmentBlock,
        *,
        via: NDArray[np.bool_] | None = None,
        method: str,
        info: Mapping[str, Any] | None,
        scalar_joint: bool,
    ) -> Trajectory:
        """Producers' constructor: one block holding every segment in order, inputs
        already validated by the producer (no checks, no copies: `breaks` and the arrays
        in `info` must be fresh arrays that nobody else holds; they are flagged
        read-only)."""
        for val in (info or {}).values():
            if isinstance(val, np.ndarray):
                val.setflags(write=False)
        n_seg = breaks.shape[0] - 1
        self = object.__new__(cls)
        self._set(
            readonly(breaks),
            (block,),
            readonly(np.zeros(n_seg, dtype=np.intp)),
            readonly(np.arange(n_seg, dtype=np.intp)),
            readonly(np.ones(n_seg + 1, dtype=bool) if via is None else via),
            method,
            info,
            scalar_joint,
            single=True,
        )
        return self

    # ------------------------------------------------------------------ build
    @classmethod
    def from_polynomials(
        cls,
        breakpoints: ArrayLike,
        coefficients: ArrayLike,
        *,
        method: str = "polynomial",
    ) -> Trajectory:
        """A trajectory from polynomial coefficients in local time.

        Parameters
        ----------
        breakpoints : (n_segments + 1,) array, seconds.
        coefficients : (n_segments, degree + 1) or (n_segments, degree + 1, n_joints) array
            ``coefficients[i, k]`` multiplies ``(t - t_i)**k`` on segment ``i``.

        Examples
        --------
        >>> traj = Trajectory.from_polynomials([0.0, 2.0], [[0.0, 0.0, 1.0]])  # q = t**2
        >>> float(traj.evaluate(2.0)), float(traj.evaluate(2.0, derivative=1))
        (4.0, 4.0)
        """
        from ._validation import as_times, check_finite

        breaks = as_times(breakpoints, "breakpoints")
        c = as_float_array(coefficients, "coefficients")
        scalar = c.ndim == 2
        if scalar:
            c = c[:, :, None]
        if c.ndim != 3 or c.shape[0] != breaks.size - 1:
            raise InputError(
                f"`coefficients` must have shape ({breaks.size - 1}, degree+1[, n_joints]); "
                f"got {np.shape(coefficients)}"
            )
        check_finite(c, "coefficients")
        # `breaks` is a fresh validated copy (as_times); the coefficients are copied so
        # that the caller's array is not flagged read-only.
        return cls._trusted(
            breaks, PolynomialBlock(c.copy()), method=method, info=None, scalar_joint=scalar
        )

    # ------------------------------------------------------------ properties
    @property
    def breakpoints(self) -> FloatArray:
        """All segment boundaries ``t_0 < ... < t_n`` (seconds), read-only."""
        return self._breaks

    @property
    def knot_times(self) -> FloatArray:
        """Times of the via points (seconds); a subset of `breakpoints`."""
        return readonly(self._breaks[self._via])

    @property
    def knot_positions(self) -> FloatArray:
        """Positions at the via points: ``(n_knots,)`` or ``(n_knots, n_joints)``."""
        return readonly(self.evaluate(self.knot_times))

    @property
    def via_mask(self) -> NDArray[np.bool_]:
        """Which breakpoints are via points, read-only."""
        return self._via

    @property
    def t_start(self) -> float:
        return float(self._breaks[0])

    @property
    def t_end(self) -> float:
        return float(self._breaks[-1])

    @property
    def duration(self) -> float:
        """``t_n - t_0`` in seconds."""
        return float(self._breaks[-1] - self._breaks[0])

    @property
    def n_joints(self) -> int:
        return self._n_joints

    @property
    def n_segments(self) -> int:
        return self._breaks.shape[0] - 1

    @property
    def scalar_joint(self) -> bool:
        """True when results drop the joint axis (one joint given as 1-D knots)."""
        return self._scalar_joint

    @property
    def method(self) -> str:
        return self._method

    @property
    def info(self) -> Mapping[str, Any]:
        """Producer-specific read-only data (documented by each producer)."""
        return self._info

    @property
    def segment_kinds(self) -> tuple[str, ...]:
        """Family of each segment: ``'polynomial'`` or ``'trigonometric'``."""
        return tuple(self._blocks[b].kind for b in self._seg_block)

    @property
    def blocks(self) -> tuple[SegmentBlock, ...]:
        """The segment blocks (immutable), see :mod:`splinetraj.segments`."""
        return self._blocks

    @property
    def segment_block(self) -> NDArray[np.intp]:
        """Segment ``i`` lives in ``blocks[segment_block[i]]``, read-only."""
        return self._seg_block

    @property
    def segment_index(self) -> NDArray[np.intp]:
        """Segment ``i`` is row ``segment_index[i]`` of its block, read-only."""
        return self._seg_index

    def __repr__(self) -> str:
        return (
            f"Trajectory(method={self._method!r}, n_joints={self._n_joints}, "
            f"n_segments={self.n_segments}, t=[{self.t_start:g}, {self.t_end:g}] s)"
        )

    # ------------------------------------------------------------ evaluation
    def _times(self, t: ArrayLike, outside: str) -> tuple[FloatArray, bool]:
        arr = np.asarray(t, dtype=np.float64)
        scalar = arr.ndim == 0
        if arr.ndim > 1:
            raise InputError(f"`t` must be a scalar or 1-D; got shape {arr.shape}")
        arr = arr.reshape(-1)
        if arr.size == 0:
            return arr, scalar
        lo, hi = arr.min(), arr.max()
        if np.isnan(lo) or np.isnan(hi):
            i = int(np.argmax(np.isnan(arr)))
            raise InputError(f"`t` must not contain NaN; t[{i}]=nan")
        t0, tn = self._breaks[0], self._breaks[-1]
        if lo < t0 or hi > tn:
            if outside == "hold":
                return np.clip(arr, t0, tn), scalar
            i = int(np.argmax((arr < t0) | (arr > tn)))
            where = f"t[{i}]={fmt(arr[i])}" if not scalar else f"t={fmt(arr[i])}"
            raise TimeDomainError(
                f"`t` must lie in the trajectory's domain [{fmt(t0)}, {fmt(tn)}] s; {where} "
                "(use outside='hold' to hold the end states)"
            )
        return arr, scalar

    def _locate(self, t: FloatArray) -> NDArray[np.intp]:
        """Segment index of each time: half-open ``[t_i, t_{i+1})``, last closed."""
        n_seg = self.n_segments
        if n_seg == 1:
            return np.zeros(t.shape[0], dtype=np.intp)
        idx = np.empty(t.shape[0], dtype=np.intp)
        _kernels.locate(self._breaks, np.ascontiguousarray(t), idx)  # domain checked by _times
        return idx

    def _eval_located(
        self, t: FloatArray, idx: NDArray[np.intp], derivatives: Sequence[int]
    ) -> list[FloatArray]:
        x = t - self._breaks[idx]
        if self._single:
            return self._blocks[0].evaluate(idx, x, derivatives)
        out = [np.empty((t.shape[0], self._n_joints)) for _ in derivatives]
        if t.shape[0] == 0:
            return out
        blk = self._seg_block[idx]
        local = self._seg_index[idx]
        cuts = np.flatnonzero(blk[1:] != blk[:-1]) + 1
        if cuts.size < _MAX_RUNS:
            # Few runs of consecutive samples in one block (sorted times: a replanned
            # trajectory has a handful): evaluate each run as a slice, no gathering.
            starts = np.concatenate(([0], cuts))
            ends = np.concatenate((cuts, [t.shape[0]]))
            for a, b in zip(starts.tolist(), ends.tolist(), strict=True):
                block = self._blocks[int(blk[a])]
                vals = block.evaluate(local[a:b], x[a:b], derivatives)
                for o, v in zip(out, vals, strict=True):
                    o[a:b] = v
            return out
        for k, block in enumerate(self._blocks):
            mask = blk == k
            if not mask.any():
                continue
            vals = block.evaluate(local[mask], x[mask], derivatives)
            for o, v in zip(out, vals, strict=True):
                o[mask] = v
        return out

    def _shape(self, arr: FloatArray, scalar_t: bool) -> FloatArray:
        if self._scalar_joint:
            arr = arr[:, 0]
        return arr[0] if scalar_t else arr

    def evaluate(self, t: ArrayLike, derivative: int = 0, *, outside: str = "raise") -> FloatArray:
        """Position (``derivative=0``) or a time derivative at times `t`.

        Parameters
        ----------
        t : float or (n_samples,) array
            Times in seconds, inside ``[t_0, t_n]``.
        derivative : int
            0 position, 1 velocity, 2 acceleration, 3 jerk, 4 snap, ... (any order;
            polynomial segments give 0 above their degree).
        outside : {'raise', 'hold'}
            What to do with times outside the domain: raise
            :class:`~splinetraj.exceptions.TimeDomainError` (default: a robot must
            not extrapolate), or hold the end state (the position at the nearest end,
            every derivative zero; note that this is discontinuous if the end
            velocity is not zero).

        Returns
        -------
        ndarray
            ``(n_samples, n_joints)``; the joint axis is dropped for 1-D knots and the
            sample axis for a scalar `t`. Units: position unit / s**derivative.

        Raises
        ------
        TimeDomainError
            A time outside ``[t_0, t_n]`` with ``outside='raise'``.
        InputError
            NaN times, a negative or non-integer `derivative`.
        """
        d = as_derivative_order(derivative)
        if outside == "raise":
            (val,), scalar = self._evaluate(t, (d,))
            return self._shape(val, scalar)
        outside = as_choice(outside, "outside", ("raise", "hold"))
        tt, scalar = self._times(t, outside)
        t_raw = np.asarray(t, dtype=np.float64).reshape(-1)
        (val,) = self._eval_located(tt, self._locate(tt), (d,))
        if d > 0:
            val[(t_raw < self._breaks[0]) | (t_raw > self._breaks[-1])] = 0.0
        return self._shape(val, scalar)

    def _evaluate(self, t: ArrayLike, derivatives: Sequence[int]) -> tuple[list[FloatArray], bool]:
        """Evaluate `derivatives` at `t` (domain enforced); fast path for one block."""
        if self._single:
            arr = np.asarray(t, dtype=np.float64)
            if arr.ndim <= 1:
                scalar = arr.ndim == 0
                flat = np.ascontiguousarray(arr.reshape(-1))
                res = self._blocks[0].evaluate_times(self._breaks, flat, derivatives)
                if res is not None:
                    vals, bad = res
                    if bad >= 0:
                        self._times(flat, "raise")  # raises with the full message
                    return vals, scalar
        tt, scalar = self._times(t, "raise")
        return self._eval_located(tt, self._locate(tt), derivatives), scalar

    def evaluate_all(
        self, t: ArrayLike, max_derivative: int = 3
    ) -> tuple[FloatArray, ...]:
        """Derivatives ``0..max_derivative`` at `t` in one fused pass.

        Returns a tuple of arrays shaped as :meth:`evaluate` returns them. Cheaper
        than separate calls: the segments are located once and their data gathered
        once.

        Examples
        --------
        >>> from splinetraj import cubic_spline
        >>> q, qd, qdd, qddd = cubic_spline([0, 1, 2], [0, 1, 0]).evaluate_all([0.5, 1.5])
        >>> q.shape, qddd.shape
        ((2,), (2,))
        """
        m = as_derivative_order(max_derivative, "max_derivative")
        vals, scalar = self._evaluate(t, tuple(range(m + 1)))
        return tuple(self._shape(v, scalar) for v in vals)

    def state(self, t: float, max_derivative: int = 3) -> FloatArray:
        """Position and derivatives at one time: the control-loop call.

        Parameters
        ----------
        t : float
            Time in seconds, inside the domain.
        max_derivative : int
            Highest derivative returned (3 = up to jerk).

        Returns
        -------
        (max_derivative + 1, n_joints) array (``(max_derivative + 1,)`` for 1-D knots).
        Row ``r`` is derivative ``r``. A new writable array.

        Examples
        --------
        >>> from splinetraj import cubic_spline
        >>> cubic_spline([0, 1, 2], [0, 1, 0]).state(1.0).round(6).tolist()
        [1.0, 0.0, -6.0, 12.0]
        """
        tf = float(t)
        if self._single:
            out = self._blocks[0].state_at(self._breaks, tf, max_derivative)
            if out is not None and out.shape[0]:
                return out[:, 0] if self._scalar_joint else out
        b = self._breaks
        i = _kernels.locate_one(b, tf)
        if i < 0:
            raise TimeDomainError(
                f"`t` must lie in the trajectory's domain [{fmt(b[0])}, {fmt(b[-1])}] s; "
                f"t={fmt(tf)}"
            )
        out = self._blocks[self._seg_block[i]].state(
            int(self._seg_index[i]), tf - float(b[i]), max_derivative
        )
        return out[:, 0] if self._scalar_joint else out

    def one_sided(self, t: ArrayLike, derivative: int = 0, side: str = "right") -> FloatArray:
        """One-sided limits of a derivative at times `t` (e.g. at knots).

        ``side='left'`` evaluates the segment that ends at a breakpoint,
        ``side='right'`` the one that starts there (the default of
        :meth:`evaluate`). At ``t_0`` only the right limit and at ``t_n`` only the
        left limit exist; asking for the other raises.

        Examples
        --------
        >>> from splinetraj import cubic_spline
        >>> traj = cubic_spline([0, 1, 2], [0, 1, 0])
        >>> float(traj.one_sided(2.0, 3, side="left"))  # the jerk just before the end
        12.0
        """
        d = as_derivative_order(derivative)
        side = as_choice(side, "side", ("left", "right"))
        tt, scalar = self._times(t, "raise")
        n_seg = self.n_segments
        if side == "left":
            idx = np.searchsorted(self._breaks, tt, side="left") - 1
            if np.any(idx < 0):
                raise TimeDomainError(f"no left limit at t_0={fmt(self._breaks[0])}")
        else:
            idx = np.searchsorted(self._breaks, tt, side="right") - 1
            if np.any(idx >= n_seg):
                raise TimeDomainError(f"no right limit at t_n={fmt(self._breaks[-1])}")
        (val,) = self._eval_located(tt, idx, (d,))
        return self._shape(val, scalar)

    def evaluate_segment(
        self, segment: ArrayLike, local_time: ArrayLike, derivative: int = 0
    ) -> FloatArray:
        """Evaluate segments by their own formula on their closed intervals.

        Unlike :meth:`evaluate` (half-open segments), this gives segment ``i``'s
        values at both of its ends, i.e. one-sided limits at breakpoints: what
        exact extremum searches and figures of merit need.

        Parameters
        ----------
        segment : int or (n,) int array
            Segment indices, ``0 .. n_segments - 1``.
        local_time : float or (n,) array
            Time since each segment's start, seconds, in ``[0, h_i]``.
        derivative : int

        Returns
        -------
        (n, n_joints) array (joint axis kept; ``(n_joints,)`` for scalar inputs).

        Examples
        --------
        >>> from splinetraj import cubic_spline
        >>> traj = cubic_spline([0, 1, 2], [0, 1, 0])
        >>> traj.evaluate_segment([0, 1], [1.0, 0.0], 3)[:, 0].tolist()  # jerk both sides of t=1
        [-12.0, 12.0]
        """
        d = as_derivative_order(derivative)
        seg = np.asarray(segment)
        x = np.asarray(local_time, dtype=np.float64)
        scalar = seg.ndim == 0 and x.ndim == 0
        seg, x = np.atleast_1d(seg), np.atleast_1d(x)
        if seg.shape != x.shape:
            seg, x = np.broadcast_arrays(seg, x)
        if seg.ndim != 1 or seg.dtype.kind not in "iu":
            raise InputError(f"`segment` must be integer indices; got {segment!r}")
        n = self.n_segments
        bad_seg = (seg < 0) | (seg >= n)
        if bad_seg.any():
            i = int(np.argmax(bad_seg))
            raise InputError(f"`segment` must be in 0..{n - 1}; segment[{i}]={int(seg[i])}")
        seg = seg.astype(np.intp, copy=False)
        h = self._breaks[seg + 1] - self._breaks[seg]
        bad = ~((x >= 0.0) & (x <= h))
        if bad.any():
            i = int(np.argmax(bad))
            raise TimeDomainError(
                f"`local_time` must lie in [0, h] of its segment; local_time[{i}]="
                f"{fmt(x[i])} for segment {int(seg[i])} with h={fmt(h[i])}"
            )
        x = np.ascontiguousarray(x)
        if self._single:
            (out,) = self._blocks[0].evaluate(seg, x, (d,))
        else:
            out = np.empty((seg.shape[0], self._n_joints))
            for k, block in enumerate(self._blocks):
                sel = np.flatnonzero(self._seg_block[seg] == k)
                if sel.size:
                    (out[sel],) = block.evaluate(self._seg_index[seg[sel]], x[sel], (d,))
        return out[0] if scalar else out

    def knot_state(self, index: int, side: str, max_derivative: int = 3) -> FloatArray:
        """Derivatives ``0..max_derivative`` at breakpoint `index`, one-sided.

        Returns ``(max_derivative + 1, n_joints)`` (joint axis kept).
        """
        n = self.n_segments
        if side == "left":
            if not 1 <= index <= n:
                raise InputError(f"`index` must be in 1..{n} for side='left'; got {index}")
            seg, x = index - 1, float(self._breaks[index] - self._breaks[index - 1])
        elif side == "right":
            if not 0 <= index <= n - 1:
                raise InputError(f"`index` must be in 0..{n - 1} for side='right'; got {index}")
            seg, x = index, 0.0
        else:
            raise InputError(f"`side` must be 'left' or 'right'; got {side!r}")
        return self._blocks[self._seg_block[seg]].state(
            int(self._seg_index[seg]), x, max_derivative
        )

    def sample(
        self,
        rate: float | None = None,
        *,
        period: float | None = None,
        include_end: bool = True,
    ) -> Samples:
        """Sample position, velocity, acceleration and jerk at a fixed period.

        Parameters
        ----------
        rate : float, optional
            Control rate in Hz (e.g. 1000). Give `rate` or `period`.
        period : float, optional
            Sampling period in seconds.
        include_end : bool
            Append ``t_n`` when the duration is not a whole number of periods.

        Returns
        -------
        Samples
            ``time`` is ``t_0 + k * period`` (computed by multiplication, not
            accumulation, so there is no drift).

        Examples
        --------
        >>> from splinetraj import cubic_spline
        >>> s = cubic_spline([0, 1, 2], [0, 1, 0]).sample(rate=10)
        >>> s.time.shape, s.position.shape, float(s.time[-1])
        ((21,), (21,), 2.0)
        """
        if (rate is None) == (period is None):
            raise InputError("give exactly one of `rate` (Hz) and `period` (s)")
        if rate is not None:
            dt = 1.0 / as_finite_scalar(rate, "rate", positive=True)
        else:
            dt = as_finite_scalar(period, "period", positive=True)
        times = self._sample_grid(dt, include_end)
        q, qd, qdd, qddd = self.evaluate_all(times, 3)
        return Samples(times, q, qd, qdd, qddd)

    def _sample_grid(self, dt: float, include_end: bool) -> FloatArray:
        """``t_0 + k dt`` up to ``t_n`` (by multiplication: no drift), plus ``t_n``
        itself when `include_end` and the grid misses it (the times of :meth:`sample`)."""
        t0, tn = self._breaks[0], self._breaks[-1]
        n = int(np.floor((tn - t0) / dt * (1.0 + 1e-12))) + 1
        times = t0 + dt * np.arange(n)
        times[-1] = min(times[-1], tn)
        if include_end and tn - times[-1] > 1e-9 * dt:
            times = np.append(times, tn)
        return times

    # ------------------------------------------------------------ conversion
    def to_ppoly(self) -> Any:
        """This trajectory as a :class:`scipy.interpolate.PPoly` (polynomial segments only).

        The PPoly's values have shape ``(n_joints,)`` (or scalars for 1-D knots).

        Raises
        ------
        InputError
            If any segment is not a polynomial.
        """
        from scipy.interpolate import PPoly

        if any(not isinstance(b, PolynomialBlock) for b in self._blocks):
            raise InputError(
                f"to_ppoly() needs polynomial segments only; this trajectory has "
                f"{sorted(set(self.segment_kinds))}"
            )
        blocks = [b for b in self._blocks if isinstance(b, PolynomialBlock)]
        merged = PolynomialBlock.concatenate(blocks)
        offsets = np.cumsum([0] + [b.n_segments for b in blocks[:-1]])
        rows = offsets[self._seg_block] + self._seg_index
        c = merged.coefficients[rows]  # (n, deg+1, nj) ascending
        c = np.moveaxis(c[:, ::-1, :], 1, 0)  # (deg+1, n, nj) descending
        if self._scalar_joint:
            c = c[:, :, 0]
        return PPoly(np.ascontiguousarray(c), self._breaks.copy(), extrapolate=False)

    def time_scaled(self, factor: float) -> Trajectory:
        """The same path traversed `factor` times slower (``factor > 1``: slower).

        Breakpoints become ``t_0 + factor * (t_i - t_0)``; derivative ``r`` is
        divided by ``factor**r`` (velocity 1/k, acceleration 1/k**2, jerk 1/k**3).
        ``info`` keeps only ``'producer'`` and ``'options'`` (they describe the
        original plan) and records the cumulative factor as ``'time_stretch'``;
        values derived from the old timing are dropped rather than left stale.

        Examples
        --------
        >>> from splinetraj import cubic_spline
        >>> traj = cubic_spline([0, 1, 2], [0, 1, 0])
        >>> slow = traj.time_scaled(2.0)
        >>> slow.duration, float(slow.evaluate(2.0))
        (4.0, 1.0)
        >>> float(slow.evaluate(0.0, 2) / traj.evaluate(0.0, 2))
        0.25
        """
        k = as_finite_scalar(factor, "factor", positive=True)
        t0 = self._breaks[0]
        return Trajectory(
            t0 + k * (self._breaks - t0),
            [b.scale_time(k) for b in self._blocks],
            self._seg_block,
            self._seg_index,
            via=self._via,
            method=self._method,
            info=self._stretched_info(k),
            scalar_joint=self._scalar_joint,
        )

    def _stretched_info(self, k: float) -> dict[str, Any]:
        """`info` of a `time_scaled` copy: values derived from the old timing (knot
        derivatives, costs, time scales) would be stale, so only the producer and its
        options are kept, with the cumulative stretch factor."""
        info: dict[str, Any] = {
            key: self._info[key] for key in ("producer", "options") if key in self._info
        }
        info["time_stretch"] = k * float(self._info.get("time_stretch", 1.0))
        return info

    # ------------------------------------------------------------ splice
    def splice(
        self,
        block: SegmentBlock,
        times: Sequence[float],
        *,
        method: str = "replanned",
        info: Mapping[str, Any] | None = None,
    ) -> Trajectory:
        """This trajectory with the segments over ``[times[0], times[-1]]`` replaced by
        the segments of `block`: the one way to replace a run of segments.

        Parameters
        ----------
        block : SegmentBlock
            The new segments, ``len(times) - 1`` of them, in local time of their own
            starts ``times[i]``, with this trajectory's number of joints.
        times : sequence of float
            Strictly increasing breakpoints of the new segments, seconds. ``times[0]``
            lies in ``[t_0, t_n)``: if it is not a breakpoint, the segment containing it
            is kept up to it (cut short: it evaluates bit for bit as before) and it
            becomes a breakpoint that is not a via point. ``times[-1]`` must be a
            breakpoint. The interior times are via points.
        method, info
            Of the new trajectory.

        Returns
        -------
        Trajectory
            Shares the blocks of this one (no coefficient data copied) and appends
            `block`; blocks no segment uses any more are dropped, and beyond
            ``MAX_BLOCKS`` blocks those of one family and layout are merged holding only
            the rows in use (:func:`~splinetraj.segments.compact_blocks`), so successive
            splices stay O(1) amortised per block and evaluation stays cheap. Every kept
            segment evaluates bit for bit as before.

        Raises
        ------
        InputError
            `times` not increasing, outside the domain, not ending at a breakpoint, or
            not one more than the block's segments; a block with other joints.

        Examples
        --------
        >>> from splinetraj import cubic_spline
        >>> from splinetraj.segments import PolynomialBlock
        >>> traj = cubic_spline([0.0, 1.0, 2.0], [0.0, 1.0, 0.0])
        >>> hold = PolynomialBlock([[[0.5], [0.0]]])  # q = 0.5 on one segment
        >>> new = traj.splice(hold, [0.5, 2.0])
        >>> new.breakpoints.tolist(), new.via_mask.tolist()
        ([0.0, 0.5, 2.0], [True, False, True])
        >>> float(new.evaluate(1.5)), bool(new.evaluate(0.25) == traj.evaluate(0.25))
        (0.5, True)
        """
        bl = self._breaks.tolist()
        t_new = [float(x) for x in times]
        n_new = block.n_segments
        if len(t_new) != n_new + 1:
            raise InputError(
                f"`times` must hold block.n_segments + 1 = {n_new + 1} breakpoints; "
                f"got {len(t_new)}"
            )
        if block.n_joints != self._n_joints:
            raise InputError(
                f"`block` has {block.n_joints} joints but the trajectory has {self._n_joints}"
            )
        for i in range(n_new):
            if not t_new[i] < t_new[i + 1]:
                raise InputError(
                    f"`times` must be strictly increasing; times[{i + 1}]={fmt(t_new[i + 1])} "
                    f"<= times[{i}]={fmt(t_new[i])}"
                )
        t0, t1 = t_new[0], t_new[-1]
        if not bl[0] <= t0 < bl[-1]:
            raise TimeDomainError(
                f"`times[0]` must lie in [{fmt(bl[0])}, {fmt(bl[-1])}) s; got {fmt(t0)}"
            )
        c = bisect.bisect_left(bl, t1)
        if c == len(bl) or bl[c] != t1:
            raise InputError(f"`times[-1]`={fmt(t1)} s must be a breakpoint of the trajectory")
        via = self._via.tolist()
        keep = bisect.bisect_left(bl, t0)  # old segments 0..keep-1 stay (the last cut at t0)
        if bl[keep] == t0:
            head, head_via = bl[: keep + 1], via[: keep + 1]
        else:
            head, head_via = bl[:keep] + [t0], via[:keep] + [False]
        blocks = list(self._blocks)
        pos = len(blocks)
        blocks.append(block)
        sb = self._seg_block.tolist()
        si = self._seg_index.tolist()
        seg_block = sb[:keep] + [pos] * n_new + sb[c:]
        seg_index = si[:keep] + list(range(n_new)) + si[c:]
        present = set(seg_block)
        if len(present) < len(blocks):  # drop blocks that no segment uses any more
            remap: dict[int, int] = {}
            kept: list[SegmentBlock] = []
            for i, b in enumerate(blocks):
                if i in present:
                    remap[i] = len(kept)
                    kept.append(b)
            blocks = kept
            seg_block = [remap[b] for b in seg_block]
        if len(blocks) > MAX_BLOCKS:
            blocks, seg_block, seg_index = compact_blocks(blocks, seg_block, seg_index)
        return Trajectory._from_parts(
            np.array(head + t_new[1:-1] + bl[c:]),
            tuple(blocks),
            np.array(seg_block, dtype=np.intp),
            np.array(seg_index, dtype=np.intp),
            via=np.array(head_via + [True] * (n_new - 1) + via[c:], dtype=bool),
            method=method,
            info=info or {},
            scalar_joint=self._scalar_joint,
        )

    @classmethod
    def _from_parts(
        cls,
        breakpoints: FloatArray,
        blocks: tuple[SegmentBlock, ...],
        segment_block: NDArray[np.intp],
        segment_index: NDArray[np.intp],
        *,
        via: NDArray[np.bool_],
        method: str,
        info: Mapping[str, Any],
        scalar_joint: bool,
    ) -> Trajectory:
        """Unchecked constructor of :meth:`splice` (a hot path of online replanning):
        the arrays must be new, consistent and not shared with the caller; they are
        flagged read-only, not copied or validated."""
        self = object.__new__(cls)
        self._set(
            readonly(np.asarray(breakpoints, dtype=np.float64)),
            blocks,
            readonly(np.asarray(segment_block, dtype=np.intp)),
            readonly(np.asarray(segment_index, dtype=np.intp)),
            readonly(np.asarray(via, dtype=bool)),
            method,
            info,
            scalar_joint,
        )
        return self

    # ------------------------------------------------------------ save/load
    def to_dict(self) -> dict[str, Any]:
        """Plain data (JSON-ready) from which :meth:`from_dict` rebuilds this
        trajectory exactly: evaluation of the rebuilt one is bit-for-bit identical."""
        return {
            "format": _FORMAT_NAME,
            "version": _FORMAT_VERSION,
            "method": self._method,
            "scalar_joint": self._scalar_joint,
            "breakpoints": self._breaks.tolist(),
            "via": self._via.tolist(),
            "segment_block": self._seg_block.tolist(),
            "segment_index": self._seg_index.tolist(),
            "blocks": [b.to_dict() for b in self._blocks],
            "info": _jsonable(dict(self._info)),
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Trajectory:
        """Rebuild a trajectory saved by :meth:`to_dict`.

        Raises
        ------
        FileFormatError
            If the data is not a saved splinetraj trajectory (naming the field).
        """
        if not isinstance(data, Mapping) or data.get("format") != _FORMAT_NAME:
            raise FileFormatError(f"field `format` must be {_FORMAT_NAME!r}")
        if data.get("version") != _FORMAT_VERSION:
            raise FileFormatError(
                f"field `version` must be {_FORMAT_VERSION}; got {data.get('version')!r}"
            )
        for key in ("breakpoints", "via", "segment_block", "segment_index", "blocks"):
            if key not in data:
                raise FileFormatError(f"field `{key}` is missing")
        blocks = []
        for k, bd in enumerate(data["blocks"]):
            kind = bd.get("kind") if isinstance(bd, Mapping) else None
            if kind not in BLOCK_TYPES:
                raise FileFormatError(f"field `blocks[{k}].kind` is unknown: {kind!r}")
            try:
                blocks.append(BLOCK_TYPES[kind].from_dict(dict(bd)))
            except (KeyError, TypeError, ValueError) as exc:
                raise FileFormatError(f"field `blocks[{k}]` is malformed: {exc}") from None
        try:
            return cls(
                np.array(data["breakpoints"], dtype=np.float64),
                blocks,
                data["segment_block"],
                data["segment_index"],
                via=data["via"],
                method=str(data.get("method", "custom")),
                info=data.get("info") or {},
                scalar_joint=bool(data.get("scalar_joint", False)),
            )
        except (TypeError, ValueError) as exc:
            raise FileFormatError(f"saved trajectory is inconsistent: {exc}") from None

    def to_json(self) -> str:
        """:meth:`to_dict` as a JSON string (floats round-trip exactly)."""
        return json.dumps(self.to_dict())

    @classmethod
    def from_json(cls, text: str) -> Trajectory:
        """Inverse of :meth:`to_json`."""
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise FileFormatError(f"not valid JSON: {exc}") from None
        return cls.from_dict(data)


def _jsonable(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (np.floating, np.integer, np.bool_)):
        return value.item()
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    return value
