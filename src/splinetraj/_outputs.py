"""What a :class:`~splinetraj.Trajectory` gives out besides evaluation: fixed-rate
:class:`Samples`, a :class:`scipy.interpolate.PPoly`, and its saved format.

These are methods of :class:`~splinetraj.Trajectory` (through the base class
:class:`TrajectoryOutputs`), written against its public read-only API only. The saved
format (``to_dict``) holds the breakpoints, the via flags, the block tables, every
block's own ``to_dict`` and the producer's info; ``from_dict`` checks each field and
rebuilds the blocks by their ``kind`` (:data:`~splinetraj.segments.BLOCK_TYPES`), so
that the rebuilt trajectory evaluates bit for bit as the saved one.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any, NamedTuple, Protocol, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._validation import as_finite_scalar
from .exceptions import FileFormatError, InputError
from .segments import PolynomialBlock, SegmentBlock, block_type

__all__ = ["Samples", "TrajectoryOutputs", "FORMAT_NAME", "FORMAT_VERSION"]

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

    def to_dict(self: _Core) -> dict[str, Any]:
        """Plain data (JSON-ready) from which :meth:`from_dict` rebuilds this
        trajectory exactly: evaluation of the rebuilt one is bit-for-bit identical."""
        return saved_dict(self)

    @classmethod
    def from_dict(cls: type[_T], data: Mapping[str, Any]) -> _T:
        """Rebuild a trajectory saved by :meth:`to_dict`.

        Raises
        ------
        FileFormatError
            If the data is not a saved splinetraj trajectory (naming the field).
        """
        args, kwargs = saved_parts(data)
        try:
            return cls(*args, **kwargs)
        except (TypeError, ValueError) as exc:
            raise FileFormatError(f"saved trajectory is inconsistent: {exc}") from None

    def to_json(self: _Core) -> str:
        """:meth:`to_dict` as a JSON string (floats round-trip exactly)."""
        return json.dumps(self.to_dict())

    @classmethod
    def from_json(cls: type[_T], text: str) -> _T:
        """Inverse of :meth:`to_json`."""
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
    return {
        "format": FORMAT_NAME,
        "version": FORMAT_VERSION,
        "method": traj.method,
        "scalar_joint": traj.scalar_joint,
        "breakpoints": traj.breakpoints.tolist(),
        "via": traj.via_mask.tolist(),
        "segment_block": traj.segment_block.tolist(),
        "segment_index": traj.segment_index.tolist(),
        "blocks": [b.to_dict() for b in traj.blocks],
        "info": _jsonable(dict(traj.info)),
    }


def saved_parts(data: Any) -> tuple[tuple[Any, ...], dict[str, Any]]:
    """The Trajectory constructor's arguments ``(args, kwargs)`` from saved data.

    Raises
    ------
    FileFormatError
        Naming the field that is missing, unknown or malformed.
    """
    if not isinstance(data, Mapping) or data.get("format") != FORMAT_NAME:
        raise FileFormatError(f"field `format` must be {FORMAT_NAME!r}")
    if data.get("version") != FORMAT_VERSION:
        raise FileFormatError(
            f"field `version` must be {FORMAT_VERSION}; got {data.get('version')!r}"
        )
    for key in ("breakpoints", "via", "segment_block", "segment_index", "blocks"):
        if key not in data:
            raise FileFormatError(f"field `{key}` is missing")
    blocks = []
    for k, bd in enumerate(data["blocks"]):
        kind = bd.get("kind") if isinstance(bd, Mapping) else None
        family = block_type(kind)
        if family is None:
            raise FileFormatError(f"field `blocks[{k}].kind` is unknown: {kind!r}")
        try:
            blocks.append(family.from_dict(dict(bd)))
        except (KeyError, TypeError, ValueError) as exc:
            raise FileFormatError(f"field `blocks[{k}]` is malformed: {exc}") from None
    args = (
        np.array(data["breakpoints"], dtype=np.float64),
        blocks,
        data["segment_block"],
        data["segment_index"],
    )
    kwargs = {
        "via": data["via"],
        "method": str(data.get("method", "custom")),
        "info": data.get("info") or {},
        "scalar_joint": bool(data.get("scalar_joint", False)),
    }
    return args, kwargs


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
