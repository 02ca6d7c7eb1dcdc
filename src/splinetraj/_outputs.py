"""What a :class:`~splinetraj.Trajectory` gives out besides evaluation: fixed-rate
:class:`Samples`, a :class:`scipy.interpolate.PPoly`, re-timed and relabelled copies,
and its saved format.

These are methods of :class:`~splinetraj.Trajectory` (through the base class
:class:`TrajectoryOutputs`), written against its public read-only API only. The saved
format (``to_dict``) holds the breakpoints, the via flags, the block tables, every
block's own ``to_dict``, the producer's info and the declared unit and joint names;
``from_dict`` treats the data as untrusted input (every field's type, shape, index
range and finiteness, the consistency of ``scalar_joint``, ``unit`` and
``joint_names`` with the blocks, and finite position..jerk on every segment) and
rebuilds the blocks by their ``kind`` (:data:`~splinetraj.segments.BLOCK_TYPES`), so
that the rebuilt trajectory evaluates bit for bit as the saved one.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping, Sequence
from typing import Any, NamedTuple, Protocol, TypeVar, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._validation import (
    as_bool,
    as_finite_scalar,
    as_joint_names,
    as_unit,
    field_array,
    fmt,
    short_repr,
)
from .exceptions import FileFormatError, IllConditionedError, InputError
from .segments import PolynomialBlock, SegmentBlock, block_type

__all__ = ["Samples", "TrajectoryOutputs", "FORMAT_NAME", "FORMAT_VERSION",
           "check_segments_finite"]

FloatArray = NDArray[np.float64]
_T = TypeVar("_T", bound="TrajectoryOutputs")


class _Core(Protocol):
    """The part of Trajectory's public API the outputs are written against."""

    @property
    def breakpoints(self) -> FloatArray: ...
    @property
    def blocks(self) -> tuple[SegmentBlock, ...]: ...
    @property
    def segment_block(self) -> NDArray[np.intp]: ...
    @property
    def segment_index(self) -> NDArray[np.intp]: ...
    @property
    def via_mask(self) -> NDArray[np.bool_]: ...
    @property
    def segment_kinds(self) -> tuple[str, ...]: ...
    @property
    def scalar_joint(self) -> bool: ...
    @property
    def method(self) -> str: ...
    @property
    def info(self) -> Mapping[str, Any]: ...
    @property
    def unit(self) -> str | None: ...
    @property
    def joint_names(self) -> tuple[str, ...] | None: ...
    @property
    def n_joints(self) -> int: ...
    def joint_label(self, j: int) -> str: ...
    def _stretched_info(self, k: float) -> dict[str, Any]: ...
    def evaluate_all(self, t: ArrayLike, max_derivative: int = 3) -> tuple[FloatArray, ...]: ...
    def to_dict(self) -> dict[str, Any]: ...
    def _sample_grid(
        self, dt: float, include_end: bool, start: float | None = None
    ) -> FloatArray: ...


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


class TrajectoryOutputs:
    """Base class of :class:`~splinetraj.Trajectory`: its outputs (module docstring)."""

    __slots__ = ()

    def sample(
        self: _Core,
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

    def _sample_grid(
        self: _Core, dt: float, include_end: bool, start: float | None = None
    ) -> FloatArray:
        """``t_0 + k dt`` up to ``t_n`` (by multiplication: no drift), plus ``t_n``
        itself when `include_end` and the grid misses it (the times of :meth:`sample`);
        from `start` instead of ``t_0`` when given (a time checked to lie in the domain)."""
        t0 = float(self.breakpoints[0] if start is None else start)
        tn = float(self.breakpoints[-1])
        n = int(np.floor((tn - t0) / dt * (1.0 + 1e-12))) + 1
        times = t0 + dt * np.arange(n, dtype=np.float64)
        times[-1] = min(times[-1], tn)
        if include_end and tn - times[-1] > 1e-9 * dt:
            times = np.append(times, tn)
        return times

    def to_ppoly(self: _Core) -> Any:
        """This trajectory as a :class:`scipy.interpolate.PPoly` (polynomial segments only).

        The PPoly's values have shape ``(n_joints,)`` (or scalars for 1-D knots).

        Raises
        ------
        InputError
            If any segment is not a polynomial.
        """
        from scipy.interpolate import PPoly

        if any(not isinstance(b, PolynomialBlock) for b in self.blocks):
            raise InputError(
                f"to_ppoly() needs polynomial segments only; this trajectory has "
                f"{sorted(set(self.segment_kinds))}"
            )
        blocks = [b for b in self.blocks if isinstance(b, PolynomialBlock)]
        merged = PolynomialBlock.concatenate(blocks)
        offsets = np.cumsum([0] + [b.n_segments for b in blocks[:-1]])
        rows = offsets[self.segment_block] + self.segment_index
        c = merged.coefficients[rows]  # (n, deg+1, nj) ascending
        c = np.moveaxis(c[:, ::-1, :], 1, 0)  # (deg+1, n, nj) descending
        if self.scalar_joint:
            c = c[:, :, 0]
        return PPoly(np.ascontiguousarray(c), self.breakpoints.copy(), extrapolate=False)

    # ------------------------------------------------------------ copies
    def joint_label(self: _Core, j: int) -> str:
        """How messages name joint `j`: ``"joint 1 (elbow)"`` or ``"joint 1"``."""
        names = self.joint_names
        return f"joint {j} ({names[j]})" if names else f"joint {j}"

    def labelled(
        self: _Core, *, unit: str | None = None, joint_names: Sequence[str] | None = None
    ) -> Any:
        """The same trajectory with a declared `unit` and/or `joint_names`. Joint names
        may be replaced; a declared unit may not (nothing is converted: a trajectory in
        ``'deg'`` does not become one in ``'rad'``).

        Raises
        ------
        UnitError
            An unknown unit, or one that differs from the declared unit.
        InputError
            Joint names that are not distinct strings, one per joint.

        Examples
        --------
        >>> from splinetraj import cubic_spline
        >>> traj = cubic_spline([0, 1], [[0.0, 10.0], [1.0, 20.0]]).labelled(
        ...     unit="deg", joint_names=["shoulder", "elbow"])
        >>> traj.unit, traj.joint_names
        ('deg', ('shoulder', 'elbow'))
        """
        from .exceptions import UnitError

        new_unit = as_unit(unit)
        if new_unit is not None and self.unit is not None and new_unit != self.unit:
            raise UnitError(
                f"`unit`={new_unit!r}: this trajectory is in {self.unit!r} and nothing is "
                "converted; plan it again in the unit you need"
            )
        names = as_joint_names(joint_names, self.n_joints)
        return _rebuilt(self, unit=new_unit or self.unit,
                        joint_names=names if names is not None else self.joint_names)

    def time_scaled(self: _Core, factor: float) -> Any:
        """The same path traversed `factor` times slower (``factor > 1``: slower).

        Breakpoints become ``t_0 + factor * (t_i - t_0)``; derivative ``r`` is
        divided by ``factor**r`` (velocity 1/k, acceleration 1/k**2, jerk 1/k**3).
        ``info`` keeps only ``'producer'`` and ``'options'`` (they describe the
        original plan) and records the cumulative factor as ``'time_stretch'``;
        values derived from the old timing are dropped rather than left stale. The
        unit and joint names are kept.

        Raises
        ------
        InputError
            `factor` not a finite number > 0.
        IllConditionedError
            A factor that makes breakpoints overflow or intervals vanish, or derivatives
            overflow, in double precision (e.g. ``1e-300``).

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
        old = self.breakpoints
        with np.errstate(over="ignore", under="ignore", invalid="ignore"):
            breaks = old[0] + k * (old - old[0])
            ok = bool(np.all(np.isfinite(breaks)) and np.all(np.diff(breaks) > 0))
            blocks = [b.scale_time(k) for b in self.blocks] if ok else []
        if not ok:
            raise IllConditionedError(
                f"`factor`={k!r} makes the breakpoints overflow or the shortest interval "
                f"({fmt(float(np.diff(old).min()))} s) vanish in double precision"
            )
        out = _rebuilt(self, breaks=breaks, blocks=blocks, info=self._stretched_info(k))
        out._require_finite(f"`factor`={k!r}")
        return out

    def _stretched_info(self: _Core, k: float) -> dict[str, Any]:
        """`info` of a `time_scaled` copy: values derived from the old timing (knot
        derivatives, costs, time scales) would be stale, so only the producer and its
        options are kept, with the cumulative stretch factor."""
        old = self.info
        info: dict[str, Any] = {key: old[key] for key in ("producer", "options") if key in old}
        info["time_stretch"] = k * float(old.get("time_stretch", 1.0))
        return info

    def _require_finite(self: _Core, source: str) -> None:
        """Raise :class:`IllConditionedError` unless position..jerk are finite at both
        ends of every segment; `source` names what caused it (see
        :func:`check_segments_finite`)."""
        breaks, seg_block, seg_index = self.breakpoints, self.segment_block, self.segment_index
        h = breaks[1:] - breaks[:-1]
        blocks = self.blocks
        if len(blocks) == 1:  # every segment in the one block (the producers' case)
            check_segments_finite(blocks[0], h, source, self.joint_label, rows=seg_index,
                                  breaks=breaks)
            return
        for k, block in enumerate(blocks):
            segs = np.flatnonzero(seg_block == k)
            if segs.size:
                check_segments_finite(block, h[segs], source, self.joint_label,
                                      rows=seg_index[segs], segments=segs, breaks=breaks)

    # ------------------------------------------------------------ saved format
    def to_dict(self: _Core) -> dict[str, Any]:
        """Plain data (JSON-ready) from which :meth:`from_dict` rebuilds this
        trajectory exactly: evaluation of the rebuilt one is bit-for-bit identical.
        ``unit`` and ``joint_names`` are included when declared."""
        return saved_dict(self)

    @classmethod
    def from_dict(cls: type[_T], data: Mapping[str, Any]) -> _T:
        """Rebuild a trajectory saved by :meth:`to_dict`, treating `data` as untrusted.

        Every field is checked (types, shapes, index ranges, finiteness, the consistency
        of ``scalar_joint``, ``unit`` and ``joint_names`` with the data, unknown fields),
        and so is the result: position..jerk must be finite on every segment.

        Raises
        ------
        FileFormatError
            If the data is not a valid saved splinetraj trajectory, naming the field.
        """
        args, kwargs = saved_parts(data)
        try:
            traj = cls(*args, **kwargs)
            cast(Any, traj)._require_finite("field `blocks`")
        except InputError as exc:  # the messages name the argument, i.e. the field
            raise FileFormatError(f"saved trajectory is inconsistent: {exc}") from None
        return traj

    def to_json(self: _Core) -> str:
        """:meth:`to_dict` as a JSON string (floats round-trip exactly)."""
        return json.dumps(self.to_dict())

    @classmethod
    def from_json(cls: type[_T], text: str) -> _T:
        """Inverse of :meth:`to_json` (untrusted text: see :meth:`from_dict`)."""
        if not isinstance(text, (str, bytes, bytearray)):
            raise InputError(f"`text` must be a JSON string; got {type(text).__name__}")
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise FileFormatError(f"not valid JSON: {exc}") from None
        except RecursionError:
            raise FileFormatError("not valid JSON: nested too deeply") from None
        except ValueError as exc:  # e.g. an integer literal over Python's 4300-digit limit
            raise FileFormatError(f"not valid JSON: {str(exc).split(';')[0]}") from None
        return cls.from_dict(data)


FORMAT_NAME = "splinetraj.trajectory"
FORMAT_VERSION = 1


def saved_dict(traj: _Core) -> dict[str, Any]:
    """`traj` (a Trajectory) as the saved format's plain data."""
    out = {
        "format": FORMAT_NAME,
        "version": FORMAT_VERSION,
        "method": traj.method,
        "scalar_joint": traj.scalar_joint,
        "breakpoints": traj.breakpoints.tolist(),
        "via": traj.via_mask.tolist(),
        "segment_block": traj.segment_block.tolist(),
        "segment_index": traj.segment_index.tolist(),
        "blocks": [b.to_dict() for b in traj.blocks],
        "info": _jsonable(traj.info),
    }
    if traj.unit is not None:
        out["unit"] = traj.unit
    if traj.joint_names is not None:
        out["joint_names"] = list(traj.joint_names)
    return out


#: Fields of the saved format (``to_dict``).
_FIELDS = ("format", "version", "method", "scalar_joint", "breakpoints", "via",
           "segment_block", "segment_index", "blocks", "info", "unit", "joint_names")


def _field(what: str, value: Any, want: str) -> str:
    return f"field `{what}`: expected {want}; got {short_repr(value)}"


def saved_parts(data: Any) -> tuple[tuple[Any, ...], dict[str, Any]]:
    """The Trajectory constructor's arguments ``(args, kwargs)`` from saved data,
    every field checked as untrusted input.

    Raises
    ------
    FileFormatError
        Naming the field that is missing, unknown or malformed.
    """
    if not isinstance(data, Mapping) or data.get("format") != FORMAT_NAME:
        raise FileFormatError(f"field `format` must be {FORMAT_NAME!r}")
    version = data.get("version")
    if type(version) is not int or version != FORMAT_VERSION:
        raise FileFormatError(f"field `version` must be {FORMAT_VERSION}; got {version!r:.60}")
    unknown = sorted(str(k) for k in data if k not in _FIELDS)
    if unknown:
        raise FileFormatError(f"field `{unknown[0]:.60}` is unknown (fields: {', '.join(_FIELDS)})")
    for key in ("breakpoints", "via", "segment_block", "segment_index", "blocks"):
        if key not in data:
            raise FileFormatError(f"field `{key}` is missing")
    raw = data["blocks"]
    if not isinstance(raw, list) or not raw:
        raise FileFormatError(_field("blocks", raw, "a non-empty list of blocks"))
    blocks = []
    for k, bd in enumerate(raw):
        kind = bd.get("kind") if isinstance(bd, Mapping) else None
        family = block_type(kind)
        if family is None:
            raise FileFormatError(f"field `blocks[{k}].kind` is unknown: {kind!r:.60}")
        try:
            blocks.append(family.from_dict(dict(bd)))
        except FileFormatError as exc:
            raise FileFormatError(f"in `blocks[{k}]`: {exc}") from None
        except (KeyError, TypeError, ValueError, OverflowError) as exc:
            raise FileFormatError(f"field `blocks[{k}]` is malformed: {exc}") from None
    fields = {key: field_array(data[key], key, kind=kind, ndim=1)
              for key, kind in (("breakpoints", "float"), ("via", "bool"),
                                ("segment_block", "int"), ("segment_index", "int"))}
    for key, want in (("method", str), ("scalar_joint", bool), ("info", Mapping)):
        if key in data and not isinstance(data[key], want):
            raise FileFormatError(_field(key, data[key], want.__name__))
    n_joints = blocks[0].n_joints
    for key, check in (("unit", as_unit),
                       ("joint_names", lambda v: as_joint_names(v, n_joints)),
                       ("scalar_joint", lambda v: v is None or as_bool(v, "scalar_joint"))):
        try:
            check(data.get(key))
        except InputError as exc:
            raise FileFormatError(f"field `{key}`: {exc}") from None
    args = (fields["breakpoints"], blocks, fields["segment_block"], fields["segment_index"])
    kwargs = {
        "via": fields["via"],
        "method": data.get("method", "custom"),
        "info": data.get("info") or {},
        "scalar_joint": data.get("scalar_joint", False),
        "unit": data.get("unit"),
        "joint_names": data.get("joint_names"),
    }
    return args, kwargs


def _rebuilt(traj: _Core, **changes: Any) -> Any:
    """A trajectory like `traj` (through the validating constructor) with `changes`."""
    parts: dict[str, Any] = {
        "breaks": traj.breakpoints, "blocks": traj.blocks, "info": traj.info,
        "unit": traj.unit, "joint_names": traj.joint_names, **changes,
    }
    return cast(Callable[..., Any], type(traj))(
        parts["breaks"], parts["blocks"], traj.segment_block, traj.segment_index,
        via=traj.via_mask, method=traj.method, info=parts["info"],
        scalar_joint=traj.scalar_joint, unit=parts["unit"], joint_names=parts["joint_names"],
    )


def check_segments_finite(
    block: SegmentBlock,
    lengths: NDArray[np.float64],
    source: str,
    label: Callable[[int], str],
    *,
    rows: NDArray[np.intp] | None = None,
    segments: NDArray[np.intp] | None = None,
    breaks: NDArray[np.float64] | None = None,
) -> None:
    """Raise :class:`IllConditionedError` unless position..jerk of `block`'s segments
    `rows` (default all, of local `lengths` s) are finite at both ends.

    Overflow shows there: a polynomial with finite coefficients needs an overflowing
    term to be infinite, largest at a segment's far end for these degrees; a
    trigonometric segment's derivatives stay within a factor of their end values.
    `source` names the cause in the message; `label(j)` names joint ``j``; `segments`
    and `breaks` give the segments' indices and times in the trajectory.
    """
    if block.proves_finite(rows, lengths):  # a bound from the coefficients (the blocks')
        return
    idx = np.arange(lengths.size, dtype=np.intp) if rows is None else rows
    two = np.repeat(idx, 2)
    x = np.zeros(two.size)
    x[1::2] = lengths
    with np.errstate(all="ignore"):
        vals = block.evaluate(two, x, (0, 1, 2, 3))
    for r, v in enumerate(vals):
        bad = ~np.isfinite(v)
        if bad.any():
            at, j = (int(i) for i in np.argwhere(bad)[0])
            i = at // 2 if segments is None else int(segments[at // 2])
            where = f"on segment {i}"
            if breaks is not None:
                where += f" ([{fmt(breaks[i])}, {fmt(breaks[i + 1])}] s)"
            name = ("position", "velocity", "acceleration", "jerk")[r]
            raise IllConditionedError(
                f"{source}: a non-finite {name} ({fmt(v[at, j])}) of {label(j)} "
                f"{where}: the numbers overflow double precision"
            )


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
