"""The :class:`Limits` of a robot's actuators: what is limited, per joint."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validation import as_choice, as_float_array, as_unit
from ..exceptions import InputError, LimitsError
from ..units import conversion_factor

__all__ = ["Limits", "QUANTITIES"]

FloatArray = NDArray[np.float64]

#: The checked quantities, indexed by derivative order.
QUANTITIES = ("position", "velocity", "acceleration", "jerk")

_FIELDS = ("max_velocity", "max_acceleration", "max_jerk", "min_velocity", "min_acceleration",
           "min_jerk", "min_position", "max_position")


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
        if sign == 0 and not np.isfinite(x) and x != (-np.inf if name == "min_position"
                                                      else np.inf):
            raise LimitsError(
                f"`{name}` must be finite ({'-inf' if name == 'min_position' else 'inf'}: no "
                f"range, a continuous joint); {where}={float(x)!r}"
            )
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
        Joint range, position unit; give both or neither, ``min < max``. A joint
        without a range (a continuous joint) has ``-inf`` and ``inf``.
    joint_names : sequence of str, optional
        One distinct name per joint (fixes the number of joints); limits read from
        a URDF (:meth:`from_urdf`) or of a known robot carry them, and
        :meth:`for_joints` selects joints by name. When the limits and a trajectory
        both declare names, checks match the trajectory's joints by name
        (:meth:`for_trajectory`).
    unit : {'rad', 'deg', 'm'}, optional
        The position unit of every field (derivative r: unit/s**r). Checked against a
        trajectory's declared unit: rad <-> deg converted exactly, any other pair
        refused (:meth:`in_unit`); undeclared on either side: taken as the same.
        :mod:`splinetraj.robots` and :meth:`from_urdf` declare ``'rad'``.

    Raises
    ------
    LimitsError
        A limit that is NaN, not > 0 (maxima) or not < 0 (minima), a position
        bound that is infinite on one side only, a limit that
        has the wrong shape, per-joint limits of different lengths, a minimum
        without its maximum, one position bound without the other,
        ``min_position >= max_position``, or joint names that are not distinct
        strings, one per joint. The message names the argument, the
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
    joint_names: Sequence[str] | None = None
    unit: str | None = None
    _joint_count: int | None = field(default=None, init=False, repr=False)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        try:
            set_(self, "unit", as_unit(self.unit))
        except InputError as exc:
            raise LimitsError(str(exc)) from None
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
        for name in _FIELDS:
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
        if self.joint_names is not None:
            names = self.joint_names
            if isinstance(names, str) or not all(isinstance(n, str) and n for n in names):
                raise LimitsError(
                    f"`joint_names` must be a sequence of non-empty strings; got {names!r}"
                )
            names = tuple(names)
            if len(set(names)) != len(names):
                raise LimitsError(f"`joint_names` must be distinct; got {list(names)}")
            if n_joints is not None and len(names) != n_joints:
                raise LimitsError(
                    f"`joint_names` has {len(names)} names but `{first}` has {n_joints} entries"
                )
            n_joints = len(names)
            set_(self, "joint_names", names)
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
            half = np.flatnonzero(np.atleast_1d(np.isinf(lo_b) != np.isinf(hi_b)))
            if half.size:
                j = int(half[0])
                raise LimitsError(
                    f"a joint without a range has `min_position`=-inf and `max_position`=inf; "
                    f"joint {j} has min_position={float(np.atleast_1d(lo_b)[j])!r}, "
                    f"max_position={float(np.atleast_1d(hi_b)[j])!r}"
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

    def in_unit(self, unit: str | None) -> Limits:
        """These limits expressed in `unit`: the same object if the units agree or one is
        undeclared; converted exactly (every field x 180/pi or pi/180) between rad and
        deg; :class:`~splinetraj.exceptions.UnitError` for any other pair, naming both.

        Examples
        --------
        >>> Limits(max_velocity=3.141592653589793, unit="rad").in_unit("deg").max_velocity
        array(180.)
        """
        factor = conversion_factor(self.unit, as_unit(unit), "limits")
        if factor == 1.0:
            return self
        fields: dict[str, Any] = {f: getattr(self, f) for f in _FIELDS}
        for f, val in fields.items():
            if val is not None:
                fields[f] = val * factor
        return Limits(**fields, unit=unit, joint_names=self.joint_names)

    def for_trajectory(self, trajectory: Any) -> Limits:
        """These limits for `trajectory`'s joints, in its unit: joints matched by name
        when both declare names (selected and ordered as the trajectory's,
        :meth:`for_joints`), else by count; rad <-> deg converted exactly (:meth:`in_unit`).

        Raises
        ------
        LimitsError
            Per-joint limits for another number of joints, or a trajectory joint name
            the limits do not have.
        UnitError
            Declared units that differ and are not rad/deg.

        Examples
        --------
        >>> from splinetraj import cubic_spline
        >>> traj = cubic_spline([0, 1], [0.0, 90.0], unit="deg", joint_names=["b"])
        >>> lim = Limits(max_velocity=[1.0, 3.141592653589793], joint_names=["a", "b"],
        ...              unit="rad")
        >>> lim.for_trajectory(traj).max_velocity.tolist(), lim.for_trajectory(traj).unit
        ([180.0], 'deg')
        """
        return self._matched(trajectory.n_joints, trajectory.unit, trajectory.joint_names)

    def _matched(
        self, n_joints: int, unit: str | None, joint_names: Sequence[str] | None
    ) -> Limits:
        """:meth:`for_trajectory` for a trajectory still to be planned."""
        lim = self
        names = None if joint_names is None else tuple(joint_names)
        if names is not None and lim.joint_names is not None and lim.joint_names != names:
            lim = lim.for_joints(names)
        lim._check_joints(n_joints)
        return lim.in_unit(unit)

    def joint_label(self, j: int, names: Sequence[str] | None = None) -> str:
        """How messages name joint `j`: by `names` or else this set's ``joint_names``."""
        names = names or self.joint_names
        return f"joint {j} ({names[j]})" if names else f"joint {j}"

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

    @classmethod
    def from_urdf(
        cls,
        path: Any,
        joints: Sequence[str] | None = None,
        *,
        unit: str = "rad",
        max_acceleration: ArrayLike | None = None,
        max_jerk: ArrayLike | None = None,
    ) -> Limits:
        """Position range and velocity limit of each joint of a URDF file.

        Parameters
        ----------
        path : path-like
            The URDF file (read by :func:`splinetraj.urdf.read_urdf_limits`, which
            checks it as untrusted input and names file and joint in every error).
        joints : sequence of str, optional
            Joint names in the trajectory's order. Default: every revolute,
            continuous and prismatic joint that does not mimic another, in file order.
        unit : {'rad', 'deg'}
            URDF is in radians (and metres); ``'deg'`` converts the angular limits
            (x 180/pi, :meth:`to_degrees`) and refuses prismatic joints.
        max_acceleration, max_jerk : float or (n_joints,) array_like, optional
            URDF has none: add them here or with :meth:`with_limits` (in `unit`/s**2,
            `unit`/s**3); without them the checks report them as not checked.

        Returns
        -------
        Limits
            With ``joint_names``; continuous joints have no range (``-inf``, ``inf``)
            and, without a ``<limit velocity>``, no velocity limit (``inf``).

        Examples
        --------
        >>> import pathlib, tempfile
        >>> p = pathlib.Path(tempfile.mkdtemp()) / "arm.urdf"
        >>> _ = p.write_text('''<robot name="arm">
        ...   <joint name="shoulder" type="revolute"><limit lower="-3.1" upper="3.1" velocity="2"
        ...     effort="50"/></joint>
        ...   <joint name="wrist" type="continuous"><limit velocity="4" effort="5"/></joint>
        ... </robot>''')
        >>> lim = Limits.from_urdf(p, ["wrist", "shoulder"], max_acceleration=10.0)
        >>> lim.joint_names, lim.max_velocity.tolist(), lim.max_position.tolist()
        (('wrist', 'shoulder'), [4.0, 2.0], [inf, 3.1])
        """
        from ..urdf import read_urdf_limits

        lim = cls(**read_urdf_limits(path, joints, unit=unit))
        lim = lim.to_degrees() if unit == "deg" else lim
        if max_acceleration is None and max_jerk is None:
            return lim
        return lim.with_limits(max_acceleration=max_acceleration, max_jerk=max_jerk)

    def with_limits(self, **changes: Any) -> Limits:
        """A copy with some fields replaced (``None`` removes a limit); names are kept.

        Examples
        --------
        >>> lim = Limits(max_velocity=[1.0, 2.0], joint_names=["a", "b"])
        >>> lim.with_limits(max_acceleration=5.0).upper("acceleration", 2).tolist()
        [5.0, 5.0]
        """
        unknown = sorted(set(changes) - {f for f in self.__dataclass_fields__ if f[0] != "_"})
        if unknown:
            raise LimitsError(f"unknown limit field(s) {unknown}")
        fields = {f: getattr(self, f) for f in self.__dataclass_fields__ if f[0] != "_"}
        return Limits(**{**fields, **changes})

    def for_joints(self, names: Sequence[str]) -> Limits:
        """The limits of the joints `names`, in that order (needs ``joint_names``).

        Raises
        ------
        LimitsError
            No joint names recorded, or a name that is not among them.

        Examples
        --------
        >>> lim = Limits(max_velocity=[1.0, 2.0, 3.0], joint_names=["a", "b", "c"])
        >>> lim.for_joints(["c", "a"]).max_velocity.tolist()
        [3.0, 1.0]
        """
        if self.joint_names is None:
            raise LimitsError("these limits record no `joint_names`; select joints by index")
        known = list(self.joint_names)
        missing = [n for n in names if n not in known]
        if missing:
            raise LimitsError(
                f"no limits for joint(s) {', '.join(map(repr, missing))}; the limits have "
                f"{', '.join(known)}"
            )
        idx = [known.index(n) for n in names]
        fields: dict[str, Any] = {"joint_names": list(names), "unit": self.unit}
        for f in self.__dataclass_fields__:
            val = getattr(self, f)
            if f in _FIELDS and val is not None:
                fields[f] = val if val.ndim == 0 else val[idx]
        return Limits(**fields)

    def to_degrees(self) -> Limits:
        """These limits, in radians (angular joints; declared ``'rad'`` or undeclared),
        in degrees: every bound times 180/pi (positions and their rates alike; time
        stays in seconds), declared ``'deg'``. Limits declared in ``'m'`` are refused
        (:class:`~splinetraj.exceptions.UnitError`)."""
        return (self if self.unit else self.with_limits(unit="rad")).in_unit("deg")


def limits_argument(value: Any, n_joints: int, unit: str | None = None,
                    joint_names: Any = None) -> Limits:
    """Validate a `limits` argument for `n_joints` joints in `unit` named `joint_names`:
    a :class:`Limits`, or the plain mapping :func:`limits_fields` writes into
    ``info['options']`` (so that re-planning from saved options works); returned
    matched to the joints and unit (:meth:`Limits.for_trajectory`)."""
    if isinstance(value, Mapping):
        try:
            value = Limits(**{k: v for k, v in value.items() if v is not None})
        except TypeError as exc:
            raise LimitsError(f"`limits` mapping has an unknown field: {exc}") from None
    if not isinstance(value, Limits):
        raise LimitsError(f"`limits` must be a splinetraj.Limits; got {type(value).__name__}")
    value = value._matched(n_joints, unit, joint_names)
    if joint_names is not None and value.joint_names is None:  # errors name the joints
        value = value.with_limits(joint_names=joint_names)
    return value


def limits_fields(lim: Limits) -> dict[str, Any]:
    """The fields of a Limits as plain (JSON-able) values."""
    out = {}
    for name in ("max_velocity", "max_acceleration", "max_jerk", "min_velocity",
                 "min_acceleration", "min_jerk", "min_position", "max_position"):
        val = getattr(lim, name)
        out[name] = None if val is None else np.asarray(val).tolist()
    out["unit"] = lim.unit
    out["joint_names"] = None if lim.joint_names is None else list(lim.joint_names)
    return out
