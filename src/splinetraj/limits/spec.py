"""The :class:`Limits` of a robot's actuators: what is limited, per joint."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validation import as_choice, as_float_array
from ..exceptions import InputError, LimitsError

__all__ = ["Limits", "QUANTITIES"]

FloatArray = NDArray[np.float64]

#: The checked quantities, indexed by derivative order.
QUANTITIES = ("position", "velocity", "acceleration", "jerk")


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
    _joint_count: int | None = field(default=None, init=False, repr=False)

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
        set_(self, "_joint_count", n_joints)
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
        return self._joint_count

    @property
    def derivative_orders(self) -> tuple[int, ...]:
        """Derivative orders that have limits (1 velocity, 2 acceleration, 3 jerk)."""
        return tuple(r for r, q in enumerate(QUANTITIES)
                     if r >= 1 and getattr(self, f"max_{q}") is not None)

    def _check_joints(self, n_joints: int) -> None:
        if self._joint_count is not None and self._joint_count != n_joints:
            raise LimitsError(
                f"`limits` are given for {self._joint_count} joints but the trajectory has "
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
