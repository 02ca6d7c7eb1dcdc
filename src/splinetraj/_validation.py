"""The single gate for user input: times, knots, boundary values, options, labels
(unit, joint names) and the fields of saved data.

Every public producer calls these functions before any arithmetic, so that a
bad argument is reported with its name, its index and its value, and nothing
downstream ever sees a NaN, a repeated time or a mismatched shape. Data parsed
from files goes through :func:`field_array`, which raises
:class:`~splinetraj.exceptions.FileFormatError` naming the field.
"""

from __future__ import annotations

import contextlib
import re
import reprlib
from collections.abc import Iterable, Mapping
from typing import Any, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._frozen import MAX_INFO_DEPTH, FrozenDict, FrozenList, frozen  # noqa: F401 (pickles)
from .exceptions import FileFormatError, IllConditionedError, InputError, TimeDomainError, UnitError
from .units import UNITS

_EPS = float(np.finfo(np.float64).eps)

__all__ = [
    "as_times",
    "as_knots",
    "as_boundary",
    "as_choice",
    "as_finite_scalar",
    "as_time_in_domain",
    "as_ros_topic",
    "as_bool",
    "as_unit",
    "as_joint_names",
    "frozen",
    "overflow_guard",
    "field_array",
]


_short = reprlib.Repr()
_short.maxstring = _short.maxother = 60
_short.maxlist = _short.maxtuple = 6
_short.maxlevel = 3


def short_repr(value: Any) -> str:
    """``repr`` cut to a readable length (safe for huge or deeply nested values)."""
    return _short.repr(value)


def _first_bad(mask: NDArray[np.bool_]) -> tuple[int, ...]:
    return tuple(int(i) for i in np.argwhere(mask)[0])


def fmt(value: Any, digits: int | None = None) -> str:
    """A number as a user reads it, the one number formatter of messages and reports.

    ``digits=None``: exactly (``1.0``, ``nan``, ``-inf``; not ``np.float64(1.0)``), for
    error messages; ``digits=k``: ``k`` significant digits (``%.kg``), for summaries.
    A list, tuple or array gives ``[a, b, ...]`` (flattened).

    Examples
    --------
    >>> fmt(np.float64(0.1)), fmt(float("nan")), fmt([1.0, 2.5e-7], 3)
    ('0.1', 'nan', '[1, 2.5e-07]')
    """
    if isinstance(value, (list, tuple, np.ndarray)):
        return "[" + ", ".join(fmt(v, digits) for v in np.ravel(np.asarray(value))) + "]"
    try:
        x = float(value)
    except (TypeError, ValueError):
        return repr(value)
    return repr(x) if digits is None else f"{x:.{digits}g}"


def _index_str(index: tuple[int, ...]) -> str:
    return "[" + ", ".join(str(i) for i in index) + "]"


def as_float_array(value: ArrayLike, name: str) -> NDArray[np.float64]:
    """Convert real numbers (a scalar or a rectangular array) to float64, naming `name`
    if that is impossible: strings, booleans, complex numbers and ragged lists are
    refused rather than coerced (numpy would parse ``"1.5"``, take ``True`` as 1 and
    drop imaginary parts)."""
    if value is None or isinstance(value, (str, bytes, bool, np.bool_)):
        raise InputError(f"`{name}` must be numeric (real numbers); got {value!r}")
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError, OverflowError, RecursionError) as exc:
        raise InputError(
            f"`{name}` must be numeric (a real number or a rectangular array); got "
            f"{_short.repr(value)} ({exc})"
        ) from None
    kind = arr.dtype.kind
    if kind == "f" and arr.dtype == np.float64:
        return arr
    if kind in "fiu":
        return arr.astype(np.float64)
    if kind == "O":
        try:
            return arr.astype(np.float64)
        except (TypeError, ValueError, OverflowError) as exc:
            raise InputError(
                f"`{name}` must be numeric (real numbers); got {_short.repr(value)} ({exc})"
            ) from None
    what = {"c": "complex", "b": "boolean", "U": "text", "S": "bytes"}.get(kind, str(arr.dtype))
    raise InputError(
        f"`{name}` must be numeric (real numbers); got {what} data {_short.repr(value)}"
    )


def as_time(value: Any, name: str = "t") -> float:
    """One time in seconds: a real scalar, not NaN (infinite times are left to the
    domain check). The control-loop path: a float or int costs one type test."""
    if type(value) is float or type(value) is int:
        x = float(value)
    else:
        arr = as_float_array(value, name)
        if arr.ndim != 0:
            raise InputError(f"`{name}` must be one time (a scalar); got shape {arr.shape}")
        x = float(arr)
    if x != x:
        raise InputError(f"`{name}` must not be NaN; got {name}=nan")
    return x


def as_integer(value: Any, name: str, lo: int | None = None, hi: int | None = None) -> int:
    """An integer (not a bool, not a float) in ``lo..hi`` (inclusive, where given)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise InputError(f"`{name}` must be an integer; got {value!r}")
    k = int(value)
    if (lo is not None and k < lo) or (hi is not None and k > hi):
        rng = f"{'' if lo is None else lo}..{'' if hi is None else hi}"
        raise InputError(f"`{name}` must be in {rng}; got {k}")
    return k


def as_bool(value: Any, name: str) -> bool:
    """A bool (``True``/``False``, numpy's included); 0, 1, None and strings are refused."""
    if not isinstance(value, (bool, np.bool_)):
        raise InputError(f"`{name}` must be True or False; got {_short.repr(value)}")
    return bool(value)


def as_unit(value: Any, name: str = "unit") -> str | None:
    """A declared position unit (:data:`splinetraj.units.UNITS`) or None."""
    if value is None:
        return None
    if not isinstance(value, str) or value not in UNITS:
        allowed = ", ".join(repr(u) for u in UNITS)
        raise UnitError(f"`{name}` must be one of {allowed} or None; got {_short.repr(value)}")
    return value


def as_joint_names(value: Any, n_joints: int, name: str = "joint_names") -> tuple[str, ...] | None:
    """Joint names: None, or `n_joints` distinct non-empty strings."""
    if value is None:
        return None
    if isinstance(value, (str, bytes, Mapping)) or not isinstance(value, Iterable):
        raise InputError(f"`{name}` must be a sequence of strings; got {_short.repr(value)}")
    names = tuple(value)
    for i, n in enumerate(names):
        if not isinstance(n, str) or not n.strip():
            raise InputError(f"`{name}[{i}]` must be a non-empty string; got {_short.repr(n)}")
    if len(names) != n_joints:
        raise InputError(
            f"`{name}` must have one name per joint ({n_joints}); got {len(names)}: "
            f"{_short.repr(list(names))}"
        )
    if len(set(names)) != len(names):
        dup = next(n for n in names if names.count(n) > 1)
        raise InputError(f"`{name}` must be distinct; {dup!r} appears twice")
    return names


class _OverflowGuard:
    """`overflow_guard`'s context (a class: cheaper to enter than a generator's)."""

    __slots__ = ("_what", "_state")

    def __init__(self, what: str) -> None:
        self._what = what
        self._state = np.errstate(over="ignore", invalid="ignore", divide="ignore",
                                  under="ignore")

    def __enter__(self) -> None:
        self._state.__enter__()

    def __exit__(self, kind: Any, exc: Any, tb: Any) -> None:
        self._state.__exit__(kind, exc, tb)
        if kind is not None and issubclass(kind, (OverflowError, ZeroDivisionError,
                                                  FloatingPointError)):
            raise IllConditionedError(
                f"{self._what} overflow double precision ({exc}); rescale `times` or "
                "`positions`"
            ) from None


def overflow_guard(what: str = "the knot data") -> contextlib.AbstractContextManager[None]:
    """For a producer's arithmetic on validated input: numpy's floating-point warnings
    are silenced and Python's overflow errors become :class:`IllConditionedError`,
    because the producer then checks its result (``Trajectory._require_finite``:
    position..jerk finite on every segment), which is where an overflow that matters
    shows (e.g. intervals of 1e-103 s, whose derivatives exceed 1e308)."""
    return _OverflowGuard(what)


def check_finite(arr: NDArray[np.float64], name: str) -> None:
    """Raise if `arr` holds a NaN or an infinity, naming the first one."""
    bad = ~np.isfinite(arr)
    if bad.any():
        idx = _first_bad(bad) if arr.ndim else ()
        where = f"{name}{_index_str(idx)}" if idx else name
        raise InputError(f"`{name}` must be finite; {where}={fmt(arr[idx] if idx else arr)}")


def as_times(times: ArrayLike, name: str = "times", min_knots: int = 2) -> NDArray[np.float64]:
    """Validate knot times: 1-D, finite, strictly increasing, at least `min_knots`.

    Returns a new read-only float64 array (seconds).
    """
    t = as_float_array(times, name)
    if t.ndim != 1:
        raise InputError(f"`{name}` must be 1-D (n_knots,); got shape {t.shape}")
    if t.size < min_knots:
        raise InputError(f"`{name}` must hold at least {min_knots} knots; got {t.size}")
    t = np.ascontiguousarray(t)
    from . import _kernels  # compiled; loaded on first use, not by `fmt` users (the CLI)

    code = _kernels.first_bad_time(t)
    if code == 1:
        check_finite(t, name)
    if code == 2:
        bad = np.diff(t) <= 0
        i = int(np.argmax(bad)) + 1
        raise InputError(
            f"`{name}` must be strictly increasing; {name}[{i}]={fmt(t[i])} <= "
            f"{name}[{i - 1}]={fmt(t[i - 1])}"
        )
    t = t.copy()
    t.setflags(write=False)
    return t


def as_knots(
    positions: ArrayLike, n_knots: int, name: str = "positions", *, copy: bool = True
) -> tuple[NDArray[np.float64], bool]:
    """Validate knot positions against `n_knots` times.

    Returns ``(array of shape (n_knots, n_joints), scalar_joint)`` where
    `scalar_joint` is True when the input was 1-D (one joint, results are
    squeezed back to 1-D by the trajectory). With ``copy=False`` the array may
    be a view of the caller's data (for producers that only read it once).
    """
    q = as_float_array(positions, name)
    if q.ndim not in (1, 2):
        raise InputError(
            f"`{name}` must have shape (n_knots,) or (n_knots, n_joints); got shape {q.shape}"
        )
    if q.shape[0] != n_knots:
        raise InputError(
            f"`{name}` must have one row per knot time: expected {n_knots} rows, got "
            f"shape {q.shape}"
        )
    if q.ndim == 2 and q.shape[1] == 0:
        raise InputError(f"`{name}` must have at least one joint; got shape {q.shape}")
    scalar = q.ndim == 1
    q2 = np.ascontiguousarray(q.reshape(n_knots, -1))
    from . import _kernels

    if not _kernels.all_finite(q2.reshape(-1)):
        check_finite(q, name)
    if copy:
        q2 = q2.copy()
        q2.setflags(write=False)
    return q2, scalar


def as_boundary(value: ArrayLike, n_joints: int, name: str) -> NDArray[np.float64]:
    """Validate a boundary value (scalar, or one per joint) -> shape (n_joints,)."""
    if type(value) in _FAST_SCALARS and -1e300 < cast(float, value) < 1e300:  # finite
        out = np.empty(n_joints)
        out.fill(cast(float, value))
        return out
    v = as_float_array(value, name)
    if v.ndim == 0:
        v = np.full(n_joints, float(v))
    elif v.shape != (n_joints,):
        raise InputError(
            f"`{name}` must be a scalar or have shape ({n_joints},) (one per joint); "
            f"got shape {v.shape}"
        )
    check_finite(v, name)
    return v.astype(np.float64, copy=True)


#: Scalar types whose finite values `as_boundary` takes without numpy's conversion
#: (bool is not among them: it is refused).
_FAST_SCALARS = frozenset({float, int, np.float64})


def as_choice(value: Any, name: str, choices: Iterable[str]) -> str:
    """Validate a string option against the allowed `choices`."""
    options = tuple(choices)
    if not isinstance(value, str) or value not in options:
        allowed = ", ".join(repr(c) for c in options)
        raise InputError(f"`{name}` must be one of {allowed}; got {value!r}")
    return value


def as_finite_scalar(value: Any, name: str, *, positive: bool = False) -> float:
    """Validate a finite (optionally strictly positive) real scalar."""
    arr = as_float_array(value, name)
    if arr.ndim != 0:
        raise InputError(f"`{name}` must be a scalar; got shape {arr.shape}")
    x = float(arr)
    if not np.isfinite(x):
        raise InputError(f"`{name}` must be finite; got {x!r}")
    if positive and x <= 0:
        raise InputError(f"`{name}` must be > 0; got {x!r}")
    return x


def as_derivative_order(value: Any, name: str = "derivative") -> int:
    """Validate a derivative order: a non-negative integer."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
        raise InputError(f"`{name}` must be a non-negative integer; got {value!r}")
    return int(value)


def as_order(value: Any, name: str, lo: int, hi: int) -> int:
    """Validate an order: an integer (not a bool) in ``lo..hi``."""
    if (isinstance(value, bool) or not isinstance(value, (int, np.integer))
            or not lo <= int(value) <= hi):
        raise InputError(f"`{name}` must be an integer in {lo}..{hi}; got {value!r}")
    return int(value)


def as_time_scale(value: Any) -> float | None:
    """Validate an optional time scale ``s`` (rad/s): None, or a finite scalar > 0."""
    if value is None:
        return None
    arr = as_float_array(value, "time_scale")
    if arr.ndim != 0 or not np.isfinite(arr) or float(arr) <= 0:
        raise InputError(f"`time_scale` must be a finite scalar > 0 (rad/s); got {value!r}")
    return float(arr)


def as_segment_tables(
    breakpoints: ArrayLike,
    blocks: Any,
    segment_block: ArrayLike,
    segment_index: ArrayLike,
    via: ArrayLike | None,
    block_type: type,
) -> tuple[NDArray[np.float64], tuple[Any, ...], NDArray[np.intp], NDArray[np.intp],
           NDArray[np.bool_]]:
    """Validate a trajectory's tables (the :class:`~splinetraj.Trajectory` constructor):
    returns read-only copies ``(breaks, blocks, segment_block, segment_index, via)``."""
    breaks = as_times(breakpoints, "breakpoints")
    n_seg = breaks.shape[0] - 1
    if isinstance(blocks, (str, bytes, Mapping)) or not isinstance(blocks, Iterable):
        raise InputError(
            f"`blocks` must be a sequence of segment blocks; got {_short.repr(blocks)}"
        )
    blocks = tuple(blocks)
    if not blocks or not all(isinstance(b, block_type) for b in blocks):
        raise InputError("`blocks` must be a non-empty sequence of segment blocks")
    if len({b.n_joints for b in blocks}) != 1:
        raise InputError(
            f"`blocks` must agree on the number of joints; got {[b.n_joints for b in blocks]}"
        )
    seg_block = _index_array(segment_block, "segment_block", n_seg, len(blocks))
    seg_index = _index_array(segment_index, "segment_index", n_seg, None)
    for k, b in enumerate(blocks):
        over = (seg_block == k) & (seg_index >= b.n_segments)
        if over.any():
            i = int(np.argmax(over))
            raise InputError(
                f"`segment_index[{i}]`={int(seg_index[i])} is out of range for block {k} "
                f"({b.n_segments} segments)"
            )
    for k, b in enumerate(blocks):
        segs = np.flatnonzero(seg_block == k)
        top = b.longest(seg_index[segs]) if segs.size else None
        if top is None:
            continue
        # forgiven: 1e-9 relative and the rounding of the breakpoints (ulps of the times)
        ends = np.maximum(np.abs(breaks[segs]), np.abs(breaks[segs + 1]))
        over = breaks[segs + 1] - breaks[segs] > top * (1.0 + 1e-9) + 16.0 * _EPS * ends
        if over.any():
            i = int(segs[np.argmax(over)])
            raise InputError(
                f"`breakpoints`: segment {i} ([{fmt(breaks[i])}, {fmt(breaks[i + 1])}] s) is "
                f"longer than the {fmt(float(top[np.argmax(over)]))} s on which block {k}'s "
                f"segment {int(seg_index[i])} is defined"
            )
    if via is None:
        via_arr = np.ones(n_seg + 1, dtype=bool)
    else:
        via_arr = np.asarray(via)
        if via_arr.dtype != np.bool_ or via_arr.shape != (n_seg + 1,):
            raise InputError(
                f"`via` must be {n_seg + 1} booleans (one per breakpoint); got "
                f"{via_arr.dtype} data of shape {via_arr.shape}"
            )
    out = [breaks.copy(), seg_block.copy(), seg_index.copy(), via_arr.copy()]
    for arr in out:
        arr.setflags(write=False)
    return out[0], blocks, out[1], out[2], out[3]


def as_labels(
    method: Any, info: Any, scalar_joint: Any, unit: Any, joint_names: Any, n_joints: int
) -> tuple[str, Any, bool, str | None, tuple[str, ...] | None]:
    """Validate a trajectory's `method` (a string), `info` (a mapping or None),
    `scalar_joint` (a bool, True for one joint only), `unit` and `joint_names`."""
    if not isinstance(method, str):
        raise InputError(f"`method` must be a string; got {_short.repr(method)}")
    if info is not None and not isinstance(info, Mapping):
        raise InputError(f"`info` must be a mapping; got {type(info).__name__}")
    scalar = as_bool(scalar_joint, "scalar_joint")
    if scalar and n_joints != 1:
        raise InputError(
            f"`scalar_joint` is True but the blocks have {n_joints} joints (results drop "
            "the joint axis only for one joint)"
        )
    return method, info, scalar, as_unit(unit), as_joint_names(joint_names, n_joints)


def _index_array(value: Any, name: str, n: int, upper: int | None) -> NDArray[np.intp]:
    """`n` integer indices in ``0..upper-1`` (``upper`` None: no upper bound)."""
    arr = np.asarray(value)
    if arr.dtype.kind not in "iu" or arr.shape != (n,):
        raise InputError(
            f"`{name}` must be {n} integers (one per segment); got {arr.dtype} data of "
            f"shape {arr.shape}"
        )
    bad = arr < 0 if upper is None else (arr < 0) | (arr >= upper)
    if bad.any():
        i = int(np.argmax(bad))
        rng = "must be >= 0" if upper is None else f"must be in 0..{upper - 1}"
        raise InputError(f"`{name}[{i}]` {rng}; got {int(arr[i])}")
    return arr.astype(np.intp)


def as_sample_times(
    t: ArrayLike, t0: float, tn: float, outside: str
) -> tuple[NDArray[np.float64], bool]:
    """Validate evaluation times against the domain ``[t0, tn]``: returns the flat
    float array (clipped with ``outside='hold'``) and whether `t` was a scalar."""
    arr = as_float_array(t, "t")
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


def as_segment_times(
    segment: ArrayLike, local_time: ArrayLike, breaks: NDArray[np.float64]
) -> tuple[NDArray[np.intp], NDArray[np.float64], bool]:
    """Validate segment indices and local times in ``[0, h_i]`` against `breaks`
    (``Trajectory.evaluate_segment``): returns ``(segment, local_time, scalar)``, 1-D,
    broadcast against each other, the times C-contiguous."""
    seg = np.asarray(segment)
    if seg.dtype.kind not in "iu" or seg.ndim > 1:
        raise InputError(
            f"`segment` must be an integer or a 1-D array of integers; got {segment!r}"
        )
    x = as_float_array(local_time, "local_time")
    if x.ndim > 1:
        raise InputError(f"`local_time` must be a scalar or 1-D; got shape {x.shape}")
    scalar = seg.ndim == 0 and x.ndim == 0
    seg, x = np.atleast_1d(seg), np.atleast_1d(x)
    if seg.shape != x.shape:
        if seg.size != 1 and x.size != 1:
            raise InputError(
                f"`segment` and `local_time` must have the same length (or one be a "
                f"scalar); got {seg.size} and {x.size}"
            )
        seg, x = np.broadcast_arrays(seg, x)
    n = breaks.shape[0] - 1
    bad_seg = (seg < 0) | (seg >= n)
    if bad_seg.any():
        i = int(np.argmax(bad_seg))
        raise InputError(f"`segment` must be in 0..{n - 1}; segment[{i}]={int(seg[i])}")
    seg = seg.astype(np.intp, copy=False)
    h = breaks[seg + 1] - breaks[seg]
    bad = ~((x >= 0.0) & (x <= h))
    if bad.any():
        i = int(np.argmax(bad))
        raise TimeDomainError(
            f"`local_time` must lie in [0, h] of its segment; local_time[{i}]="
            f"{fmt(x[i])} for segment {int(seg[i])} with h={fmt(h[i])}"
        )
    return seg, np.ascontiguousarray(x), scalar


def as_splice_times(times: Any, n_new: int, t_start: float, t_end: float) -> list[float]:
    """Validate the breakpoints of ``Trajectory.splice``: `n_new` + 1 strictly increasing
    times, the first in ``[t_start, t_end)`` (the trajectory's domain); returns them as
    floats (the caller checks that the last one is a, possibly shifted, breakpoint)."""
    t_new = [float(x) for x in times]
    if len(t_new) != n_new + 1:
        raise InputError(
            f"`times` must hold block.n_segments + 1 = {n_new + 1} breakpoints; "
            f"got {len(t_new)}"
        )
    for i in range(n_new):
        if not t_new[i] < t_new[i + 1]:
            raise InputError(
                f"`times` must be strictly increasing; times[{i + 1}]={fmt(t_new[i + 1])} "
                f"<= times[{i}]={fmt(t_new[i])}"
            )
    if not t_start <= t_new[0] < t_end:
        raise TimeDomainError(
            f"`times[0]` must lie in [{fmt(t_start)}, {fmt(t_end)}) s; got {fmt(t_new[0])}"
        )
    return t_new


def as_state_out(out: Any, max_derivative: int, n_joints: int) -> None:
    """Check the `out` array of ``Trajectory.state``: C-contiguous, writable, float64,
    ``(max_derivative + 1, n_joints)``."""
    shape = (max_derivative + 1, n_joints)
    if not (
        isinstance(out, np.ndarray) and out.shape == shape and out.dtype == np.float64
        and out.flags.c_contiguous and out.flags.writeable
    ):
        got = (out.shape, str(out.dtype)) if isinstance(out, np.ndarray) else type(out).__name__
        raise InputError(
            f"`out` must be a writable C-contiguous float64 array of shape {shape}; got {got}"
        )


def as_time_in_domain(value: Any, name: str, t_start: float, t_end: float) -> float:
    """A finite time in ``[t_start, t_end)`` s (the start of a remaining part).

    Raises
    ------
    InputError
        Not a finite real scalar.
    TimeDomainError
        Outside ``[t_start, t_end)`` (naming the domain).
    """
    x = as_finite_scalar(value, name)
    if not t_start <= x < t_end:
        raise TimeDomainError(
            f"`{name}` must lie in [{fmt(t_start)}, {fmt(t_end)}) s (the trajectory's domain, "
            f"end excluded: something must remain); got {fmt(x)}"
        )
    return x


#: A fully qualified ROS 2 topic name: ``/`` then tokens of letters, digits and
#: underscores (not starting with a digit), separated by single slashes.
_ROS_TOPIC = re.compile(r"(/[A-Za-z_][A-Za-z0-9_]*)+")


def as_ros_topic(value: Any, name: str = "topic") -> str:
    """Validate a fully qualified ROS 2 topic name (e.g. ``/controller/joint_trajectory``)."""
    if not isinstance(value, str) or _ROS_TOPIC.fullmatch(value) is None:
        raise InputError(
            f"`{name}` must be a fully qualified ROS 2 topic name ('/' then tokens of letters, "
            f"digits and underscores, not starting with a digit, separated by '/'); "
            f"got {value!r}"
        )
    return value


# ============================================================ file fields
_KINDS = {"float": "fiu", "int": "iu", "bool": "b"}
_WORDS = {"float": "numbers", "int": "integers", "bool": "true/false values"}


def _problem(value: Any, name: str, kind: str, depth: int = 0) -> str | None:
    """The first element of nested lists `value` that is not of `kind`, or a ragged
    row, as a message naming its index; None if there is none (error path only)."""
    if depth > MAX_INFO_DEPTH:
        return f"field `{name.split('[')[0]}`: nested deeper than {MAX_INFO_DEPTH} levels"
    if isinstance(value, (list, tuple)):
        if len({isinstance(v, (list, tuple)) for v in value}) > 1:
            return f"field `{name}`: mixes lists and single values"
        lengths = {len(v) for v in value if isinstance(v, (list, tuple))}
        if len(lengths) > 1:
            return f"field `{name}`: rows of different lengths {sorted(lengths)[:4]}"
        for i, v in enumerate(value):
            msg = _problem(v, f"{name}[{i}]", kind, depth + 1)
            if msg:
                return msg
        return None
    if kind == "bool":
        ok = isinstance(value, bool)
    elif isinstance(value, bool):
        ok = False
    elif kind == "int":
        ok = isinstance(value, int) and abs(value) < 2**62
    else:
        ok = isinstance(value, float) or (isinstance(value, int) and abs(value) < 2**1023)
    if ok:
        return None
    if kind != "bool" and isinstance(value, int) and not isinstance(value, bool):
        return f"field `{name}`: a {len(str(abs(value)))}-digit integer is out of range"
    want = {"float": "a number", "int": "an integer", "bool": "true or false"}[kind]
    return f"field `{name}`: expected {want}; got {_short.repr(value)}"


def field_array(
    value: Any, name: str, *, kind: str = "float", ndim: int | None = None,
    nonempty: bool = False,
) -> NDArray[Any]:
    """A rectangular array of `kind` (``'float'``: finite numbers; ``'int'``;
    ``'bool'``) from parsed file data, or :class:`FileFormatError` naming the field
    and the first bad element (a string, null, a huge integer, NaN or infinity, a
    ragged row, too deep nesting; with `nonempty`, an empty axis)."""
    if not isinstance(value, (list, tuple)):
        raise FileFormatError(
            f"field `{name}`: expected a list of {_WORDS[kind]}; got {_short.repr(value)}"
        )
    try:
        arr: NDArray[Any] | None = np.asarray(value)
    except (TypeError, ValueError, OverflowError, RecursionError):
        arr = None
    if arr is None or arr.dtype.kind not in _KINDS[kind] or (arr.size == 0 and kind != "float"):
        if arr is not None and arr.size == 0:
            arr = arr.astype(np.intp if kind == "int" else bool)
        else:
            raise FileFormatError(
                _problem(value, name, kind)
                or f"field `{name}`: expected a rectangular list of {_WORDS[kind]}"
            )
    if ndim is not None and arr.ndim != ndim:
        raise FileFormatError(
            f"field `{name}`: expected {ndim} nested level(s) of lists; got shape {arr.shape}"
        )
    if nonempty and 0 in arr.shape:
        raise FileFormatError(f"field `{name}`: expected no empty list; got shape {arr.shape}")
    if kind == "int" and arr.size and np.abs(arr).max() >= 2**62:
        raise FileFormatError(_problem(value, name, kind) or f"field `{name}`: out of range")
    if kind == "float":
        arr = arr.astype(np.float64)
        bad = ~np.isfinite(arr)
        if bad.any():
            idx = "".join(f"[{int(i)}]" for i in np.argwhere(bad)[0])
            raise FileFormatError(f"field `{name}{idx}`: non-finite value {fmt(arr[bad][0])}")
    return arr
