"""The single gate for user input: times, knots, boundary values and options.

Every public producer calls these functions before any arithmetic, so that a
bad argument is reported with its name, its index and its value, and nothing
downstream ever sees a NaN, a repeated time or a mismatched shape.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _kernels
from .exceptions import InputError

__all__ = [
    "as_times",
    "as_knots",
    "as_boundary",
    "as_choice",
    "as_finite_scalar",
]


def _first_bad(mask: NDArray[np.bool_]) -> tuple[int, ...]:
    return tuple(int(i) for i in np.argwhere(mask)[0])


def fmt(value: Any) -> str:
    """A number as a user reads it: ``1.0``, ``nan``, ``-inf`` (not ``np.float64(1.0)``)."""
    try:
        return repr(float(value))
    except (TypeError, ValueError):
        return repr(value)


def _index_str(index: tuple[int, ...]) -> str:
    return "[" + ", ".join(str(i) for i in index) + "]"


def as_float_array(value: ArrayLike, name: str) -> NDArray[np.float64]:
    """Convert to a float64 array, naming `name` if that is impossible."""
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError(f"`{name}` must be numeric; got {value!r} ({exc})") from None
    return arr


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
    if not _kernels.all_finite(q2.reshape(-1)):
        check_finite(q, name)
    if copy:
        q2 = q2.copy()
        q2.setflags(write=False)
    return q2, scalar


def as_boundary(value: ArrayLike, n_joints: int, name: str) -> NDArray[np.float64]:
    """Validate a boundary value (scalar, or one per joint) -> shape (n_joints,)."""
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
