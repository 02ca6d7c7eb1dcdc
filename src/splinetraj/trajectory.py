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

from collections.abc import Mapping, Sequence
from types import MappingProxyType
from typing import Any, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _kernels
from ._outputs import Samples, TrajectoryOutputs, check_segments_finite
from ._pieces import Flat, Pieces, flatten, knot_window, single_tables, splice_end
from ._pieces import splice as splice_pieces
from ._validation import (
    as_choice,
    as_derivative_order,
    as_finite_scalar,
    as_float_array,
    as_integer,
    as_labels,
    as_sample_times,
    as_segment_tables,
    as_segment_times,
    as_splice_times,
    as_state_out,
    as_time,
    fmt,
    frozen,
)
from .exceptions import InputError, TimeDomainError
from .segments import PolynomialBlock, SegmentBlock, evaluate_blocks, readonly

__all__ = ["Trajectory", "Samples"]

FloatArray = NDArray[np.float64]

class Trajectory(TrajectoryOutputs):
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
        The segment blocks (:mod:`splinetraj.segments`); segments of one family may be
        spread over several blocks (replanning appends one per request).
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
    unit : {'rad', 'deg', 'm'}, optional
        The position unit, if declared (:mod:`splinetraj.units`); derivatives are in
        unit/s**r. Checks and scalings against limits in another declared unit convert
        rad <-> deg exactly and refuse any other pair.
    joint_names : sequence of str, optional
        One distinct name per joint, if declared (reports, errors and files use them).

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

    __slots__ = ("_flat_", "_pieces_", "_method", "_info", "_scalar_joint", "_n_joints",
                 "_unit", "_joint_names", "__weakref__")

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
        unit: str | None = None,
        joint_names: Sequence[str] | None = None,
    ) -> None:
        tables = as_segment_tables(breakpoints, blocks, segment_block, segment_index, via,
                                   SegmentBlock)
        n_joints = tables[1][0].n_joints
        self._set(*tables, *as_labels(method, info, scalar_joint, unit, joint_names, n_joints))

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
        unit: str | None = None,
        joint_names: tuple[str, ...] | None = None,
        single: bool | None = None,
    ) -> None:
        self._flat_: Flat | None = Flat(breaks, blocks, seg_block, seg_index, via, single)
        self._pieces_: Pieces | None = None
        self._method = str(method)
        self._info = frozen(info or {})  # deeply read-only, options included
        self._scalar_joint = bool(scalar_joint)
        self._n_joints = blocks[0].n_joints
        self._unit = unit
        self._joint_names = joint_names

    # A flat segment table, or (made by `splice`) pieces of the tables of others,
    # flattened on first use by evaluation (see `_pieces`).
    def _flat(self) -> Flat:
        flat = self._flat_
        if flat is None:  # then pieces are set; two threads may both flatten: same table
            flat = self._flat_ = flatten(cast(Pieces, self._pieces_))
        return flat

    def _pieces(self) -> Pieces:
        pieces = self._pieces_
        if pieces is None:
            pieces = self._pieces_ = Pieces.whole(self._flat())
        return pieces

    _breaks = property(lambda self: self._flat().breaks)
    _blocks = property(lambda self: self._flat().blocks)
    _seg_block = property(lambda self: self._flat().seg_block)
    _seg_index = property(lambda self: self._flat().seg_index)
    _via = property(lambda self: self._flat().via)
    _single = property(lambda self: self._flat().single)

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
        unit: str | None = None,
        joint_names: tuple[str, ...] | None = None,
    ) -> Trajectory:
        """Producers' constructor: one block holding every segment in order, inputs
        already validated by the producer (no checks, no copies: `breaks` and the arrays
        in `info` must be fresh arrays that nobody else holds; they are flagged
        read-only; `unit` and `joint_names` validated)."""
        for val in (info or {}).values():
            if isinstance(val, np.ndarray):
                val.setflags(write=False)
        n_seg = breaks.shape[0] - 1
        self = object.__new__(cls)
        self._set(
            readonly(breaks),
            (block,),
            *single_tables(n_seg, via),
            method,
            info,
            scalar_joint,
            unit,
            joint_names,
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
        unit: str | None = None,
        joint_names: Sequence[str] | None = None,
    ) -> Trajectory:
        """A trajectory from polynomial coefficients in local time.

        Parameters
        ----------
        breakpoints : (n_segments + 1,) array, seconds.
        coefficients : (n_segments, degree + 1) or (n_segments, degree + 1, n_joints) array
            ``coefficients[i, k]`` multiplies ``(t - t_i)**k`` on segment ``i``.
        unit, joint_names : optional
            As in the class parameters.

        Raises
        ------
        InputError
            Bad breakpoints, shapes, non-finite coefficients, labels.
        IllConditionedError
            Coefficients whose position..jerk overflow on their segments.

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
        name, _, _, u, names = as_labels(method, None, scalar, unit, joint_names, c.shape[2])
        traj = cls._trusted(breaks, PolynomialBlock(c.copy()), method=name, info=None,
                            scalar_joint=scalar, unit=u, joint_names=names)
        traj._require_finite("`coefficients`")
        return traj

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
        return self._pieces().t0

    @property
    def t_end(self) -> float:
        return self._pieces().tn

    @property
    def duration(self) -> float:
        """``t_n - t_0`` in seconds."""
        pieces = self._pieces()
        return pieces.tn - pieces.t0

    @property
    def n_joints(self) -> int:
        return self._n_joints

    @property
    def n_segments(self) -> int:
        return self._pieces().n_seg

    @property
    def n_knots(self) -> int:
        """Number of via points (``knot_times.size``)."""
        return self._pieces().n_knots

    def knot_breakpoint(self, index: int) -> int:
        """Breakpoint index of via point `index` (negative: from the end), O(log n)."""
        n = self._pieces().n_knots
        k = as_integer(index, "index", -n, n - 1)
        return self._pieces().knot_breakpoint(k + n if k < 0 else k)

    def breakpoint_time(self, index: int) -> float:
        """Time of breakpoint `index` (``0 .. n_segments``), seconds, O(log n)."""
        pieces = self._pieces()
        return pieces.breakpoint_time(as_integer(index, "index", 0, pieces.n_seg))

    def segment(self, index: int) -> tuple[SegmentBlock, int, float]:
        """Block, row and start time (s) of segment `index`, O(log n): its derivatives
        at time ``t`` are ``block.state(row, t - start, r)``."""
        pieces = self._pieces()
        return pieces.segment(as_integer(index, "index", 0, pieces.n_seg - 1))

    @property
    def scalar_joint(self) -> bool:
        """True when results drop the joint axis (one joint given as 1-D knots)."""
        return self._scalar_joint

    @property
    def unit(self) -> str | None:
        """The declared position unit (``'rad'``, ``'deg'``, ``'m'``) or None."""
        return self._unit

    @property
    def joint_names(self) -> tuple[str, ...] | None:
        """The declared joint names (one per joint) or None."""
        return self._joint_names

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
        unit = f", unit={self._unit!r}" if self._unit is not None else ""
        return (
            f"Trajectory(method={self._method!r}, n_joints={self._n_joints}, "
            f"n_segments={self.n_segments}, t=[{self.t_start:g}, {self.t_end:g}] s{unit})"
        )

    # ------------------------------------------------------------ evaluation
    def _times(self, t: ArrayLike, outside: str) -> tuple[FloatArray, bool]:
        return as_sample_times(t, self._breaks[0], self._breaks[-1], outside)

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
        return evaluate_blocks(
            self._blocks, self._seg_block[idx], self._seg_index[idx], x, derivatives,
            self._n_joints,
        )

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
        t_raw = as_float_array(t, "t").reshape(-1)
        (val,) = self._eval_located(tt, self._locate(tt), (d,))
        if d > 0:
            val[(t_raw < self._breaks[0]) | (t_raw > self._breaks[-1])] = 0.0
        return self._shape(val, scalar)

    def _evaluate(self, t: ArrayLike, derivatives: Sequence[int]) -> tuple[list[FloatArray], bool]:
        """Evaluate `derivatives` at `t` (domain enforced); fast path for one block."""
        if self._single:
            arr = as_float_array(t, "t")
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

    def state(
        self, t: float, max_derivative: int = 3, *, side: str = "right",
        out: FloatArray | None = None,
    ) -> FloatArray:
        """Position and derivatives at one time: the control-loop call.

        Returns derivatives ``0..max_derivative`` at time `t` (s, in the domain) as
        rows of a new ``(max_derivative + 1, n_joints)`` array (``(max_derivative + 1,)``
        for 1-D knots), or in `out` (a C-contiguous writable float64 array of that shape,
        joint axis kept). At a breakpoint ``side='right'`` (default, as :meth:`evaluate`)
        takes the segment starting there, ``'left'`` the one ending there.

        Examples
        --------
        >>> from splinetraj import cubic_spline
        >>> traj = cubic_spline([0, 1, 2], [0, 1, 0])
        >>> traj.state(1.0).round(6).tolist()
        [1.0, 0.0, -6.0, 12.0]
        >>> float(traj.state(1.0, side="left")[3])  # the jerk just before t = 1
        -12.0
        """
        tf = as_time(t)
        if type(max_derivative) is not int or max_derivative < 0:
            max_derivative = as_derivative_order(max_derivative, "max_derivative")
        if out is not None:
            as_state_out(out, max_derivative, self._n_joints)
        flat = self._flat_
        if side == "right" and flat is not None:
            if flat.single:
                got = flat.blocks[0].state_at(flat.breaks, tf, max_derivative, out)
                if got is not None and got.shape[0]:
                    return got[:, 0] if self._scalar_joint else got
            else:
                i = _kernels.locate_one(flat.breaks, tf)
                if i >= 0:
                    block, row = flat.row(i)
                    got = block.state(row, tf - flat.bl[i], max_derivative, out)
                    return got[:, 0] if self._scalar_joint else got
        pieces = self._pieces()
        if not pieces.t0 <= tf <= pieces.tn:
            raise TimeDomainError(
                f"`t` must lie in the trajectory's domain [{fmt(pieces.t0)}, {fmt(pieces.tn)}] "
                f"s; t={fmt(tf)}"
            )
        side = as_choice(side, "side", ("left", "right"))
        got = pieces.state(tf, max_derivative, out, side == "left")
        return got[:, 0] if self._scalar_joint else got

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
        seg, x, scalar = as_segment_times(segment, local_time, self._breaks)
        if self._single:
            (out,) = self._blocks[0].evaluate(seg, x, (d,))
        else:
            (out,) = evaluate_blocks(
                self._blocks, self._seg_block[seg], self._seg_index[seg], x, (d,),
                self._n_joints,
            )
        return out[0] if scalar else out

    def knot_state(self, index: int, side: str, max_derivative: int = 3) -> FloatArray:
        """Derivatives ``0..max_derivative`` at breakpoint `index`, one-sided.

        Returns ``(max_derivative + 1, n_joints)`` (joint axis kept).
        """
        pieces = self._pieces()
        n = pieces.n_seg
        side = as_choice(side, "side", ("left", "right"))
        m = as_derivative_order(max_derivative, "max_derivative")
        if side == "left":
            return pieces.segment_state(as_integer(index, "index", 1, n) - 1, None, m)
        return pieces.segment_state(as_integer(index, "index", 0, n - 1), 0.0, m)

    # ------------------------------------------------------------ splice
    def splice(
        self,
        block: SegmentBlock,
        times: Sequence[float],
        *,
        shift: float = 0.0,
        method: str = "replanned",
        info: Mapping[str, Any] | None = None,
    ) -> Trajectory:
        """This trajectory with the segments over ``[times[0], times[-1] - shift]``
        replaced by the segments of `block`: the one way to replace a run of segments.

        `block` holds ``len(times) - 1`` new segments (this trajectory's joints) in
        local time of their starts `times` (strictly increasing, seconds). ``times[0]``
        lies in ``[t_0, t_n)``; if it is not a breakpoint, the segment containing it is
        kept up to it (cut short: bit for bit as before) and it becomes a breakpoint
        that is not a via point. ``times[-1]`` is ``t_c + shift`` (so computed) for a
        breakpoint ``t_c``: the segments from ``t_c`` on follow unchanged, `shift` >= 0
        s later. The interior times are via points. The result is a few pieces of this
        one's tables and the new block (`_pieces`): O(pieces), not O(segments);
        evaluation flattens it once, dropping unused blocks and, beyond ``MAX_BLOCKS``,
        keeping one per family and layout (:func:`~splinetraj.segments.compact_blocks`).
        Raises InputError for `times` not increasing, outside the domain, not ending at
        a (shifted) breakpoint or not one more than the block's segments, a block with
        other joints, a negative or non-finite `shift`.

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
        if block.n_joints != self._n_joints:
            raise InputError(
                f"`block` has {block.n_joints} joints but the trajectory has {self._n_joints}"
            )
        pieces = self._pieces()
        t_new = as_splice_times(times, block.n_segments, pieces.t0, pieces.tn)
        sh = as_finite_scalar(shift, "shift")
        if sh < 0.0:
            raise InputError(f"`shift` must be >= 0 s; got {shift!r}")
        start, start_via, end = splice_end(pieces, t_new, sh)
        check_segments_finite(block, np.diff(t_new), "the new segments", self.joint_label)
        return self._splice_window(
            block, readonly(np.array(t_new)), t_new, start, start_via, end, sh,
            as_labels(method, info, False, None, None, block.n_joints)[0],
            dict(frozen(info or {})))

    def _splice_window(
        self, block: SegmentBlock, breaks: FloatArray, times: list[float], start: int,
        start_via: bool, end: int, shift: float, method: str, info: Mapping[str, Any],
        cells: list[Any] | None = None, cell: int = -1, k_head: int = -1,
    ) -> Trajectory:
        """`splice` with the window located (the online replanner's path, which found it
        once per via point): old segments ``0..start-1`` (the last cut at ``times[0]``
        unless that is breakpoint `start`, whose via flag is `start_via`), the block over
        `times` (also the read-only array `breaks`, kept), the old segments from `end`
        on, `shift` s later. Unchecked; `info` is kept, not copied (its values must be
        immutable; a dict is wrapped read-only, another mapping must be read-only); unit
        and joint names are this one's; ``cells[cell]`` and `k_head`: `_pieces.splice`'s
        cache and via-point count."""
        new, flat = splice_pieces(self._pieces_ or self._pieces(), block, breaks, times, start,
                                  start_via, end, shift, cells, k_head, cell)
        obj = object.__new__(Trajectory)
        obj._flat_ = flat
        obj._pieces_ = new
        obj._method = method
        obj._info = MappingProxyType(info) if info.__class__ is dict else info
        obj._scalar_joint = self._scalar_joint
        obj._n_joints = self._n_joints
        obj._unit = self._unit
        obj._joint_names = self._joint_names
        return obj

    def _knot_window(self, k: int, m: int) -> tuple[Any, ...]:
        """What replacing via point `k` (1..n_knots-1) needs: `_pieces.knot_window`."""
        return knot_window(self._pieces(), k, m)
