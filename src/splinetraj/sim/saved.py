"""Closed-loop check of one's own trajectory: ``splinetraj simulate TRAJ --model NAME``.

The same loop and figures of merit as the paper's comparison (:mod:`.report`), for one
trajectory on one model, under the report's two controllers (exact feed-forward, and
feed-forward masses 10 % low): tracking error, torque, torque rate, saturation,
residual vibration, and whether the command leaves the model's joint range.

Every axis of the model is driven, one trajectory joint per axis: by name when the
trajectory's joint names are the model's axis names, else in order (and the result
says which mapping was used). A trajectory in degrees is converted to radians by
evaluating it and multiplying by pi/180 (as the ROS export does), never read as
radians.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..exceptions import InputError
from .arm import ArmModel, load_model
from .report import CONTROLLERS, _figure
from .simulate import SimulationResult, simulate

if TYPE_CHECKING:
    from ..trajectory import Trajectory

__all__ = ["AxisFigures", "SavedRun", "run_saved"]

FloatArray = NDArray[np.float64]


class _InRadians:
    """`trajectory` in degrees seen in radians: every evaluation times pi/180 (the
    part of the Trajectory interface the simulator uses)."""

    _SCALE = math.pi / 180.0

    def __init__(self, trajectory: Trajectory) -> None:
        self._traj = trajectory
        self.t_start = trajectory.t_start
        self.t_end = trajectory.t_end
        self.n_joints = trajectory.n_joints

    def evaluate(self, t: ArrayLike, derivative: int = 0, **kw: Any) -> FloatArray:
        return np.asarray(self._traj.evaluate(t, derivative, **kw)) * self._SCALE

    def evaluate_all(self, t: ArrayLike, max_derivative: int = 3) -> tuple[FloatArray, ...]:
        return tuple(np.asarray(v) * self._SCALE
                     for v in self._traj.evaluate_all(t, max_derivative))


@dataclass(frozen=True)
class AxisFigures:
    """Figures of merit of one axis under both controllers (SI units; errors in rad)."""

    axis: str
    joint: str
    rms_error: float
    peak_error: float
    rms_error_mismatch: float
    residual_vibration: float
    peak_torque: float
    torque_limit: float
    peak_torque_rate: float
    torque_rate_limit: float | None
    saturation_time: float
    leaves_range: bool

    def as_dict(self) -> dict[str, Any]:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


@dataclass(frozen=True)
class SavedRun:
    """What :func:`run_saved` produced."""

    model: str
    mapping: str
    axes: tuple[AxisFigures, ...]
    results: Mapping[str, SimulationResult]
    files: tuple[Path, ...]

    def table(self) -> str:
        """One line per axis: errors (mrad), peak torque and torque rate against the
        model's limits (``!``: above the published torque-rate limit), saturation, and
        whether the command leaves the joint range."""
        lines = [
            f"{'joint':<20}{'axis':<10}{'RMS err':>9}{'peak err':>10}{'FF-10%':>9}"
            f"{'residual':>10}{'peak |tau|':>17}{'peak |dtau/dt|':>22} {'sat.':>8}  range"
        ]
        for a in self.axes:
            rate_lim = "" if a.torque_rate_limit is None else f"/{a.torque_rate_limit:g}"
            over = "!" if rate_lim and a.peak_torque_rate > (a.torque_rate_limit or 0.0) else " "
            lines.append(
                f"{a.joint:<20}{a.axis:<10}{1e3 * a.rms_error:>9.3g}{1e3 * a.peak_error:>10.3g}"
                f"{1e3 * a.rms_error_mismatch:>9.3g}{1e3 * a.residual_vibration:>10.3g}"
                f"{f'{a.peak_torque:.3g}/{a.torque_limit:g} Nm':>17}"
                f"{f'{a.peak_torque_rate:.3g}{rate_lim} Nm/s':>22}{over}"
                f"{f'{1e3 * a.saturation_time:g} ms':>8}  {'LEAVES' if a.leaves_range else 'ok'}"
            )
        return "\n".join(lines)


def _axes_for(arm: ArmModel, names: Sequence[str]) -> tuple[list[str], str]:
    axes = list(arm.axis_names)
    if len(names) != len(axes):
        raise InputError(
            f"the trajectory has {len(names)} joint(s) ({', '.join(names)}) but model "
            f"{arm.name!r} has {len(axes)} axes ({', '.join(axes)}); `simulate TRAJ` drives "
            "every axis, one trajectory joint per axis"
        )
    if set(names) == set(axes):
        return list(names), "by name"
    return axes, "in order: " + ", ".join(f"{n} -> {a}" for n, a in zip(names, axes, strict=True))


def run_saved(
    trajectory: Trajectory,
    model: str | ArmModel,
    out_dir: str | Path | None = None,
    *,
    joint_names: Sequence[str] | None = None,
    unit: str = "rad",
    rate: float = 1000.0,
    settle: float = 1.5,
    figures: bool = True,
    name: str = "trajectory",
) -> SavedRun:
    """Simulate `trajectory` on every axis of `model` under the report's two controllers.

    Parameters
    ----------
    trajectory : Trajectory
        One joint per axis of the model, positions in `unit`, absolute link angles.
    model : str or ArmModel
        ``'planar2'``, ``'planar2_compliant'``, ``'panda'`` (or a loaded model).
    out_dir : path, optional
        Where to write ``results.csv`` and (with `figures`) ``figures/<name>_<model>_<axis>.png``
        (tracking error and torque over time, both controllers); nothing is written
        without it. Created if missing.
    joint_names : sequence of str, optional
        The trajectory's joint names (default ``joint1, joint2, ...``), matched to the
        model's axis names when they are the same set, else taken in order.
    unit : {'rad', 'deg'}
        The trajectory's position unit (degrees are converted, see the module docstring).
    rate, settle : float
        Control rate (Hz) and time simulated after the motion (s), as in :func:`simulate`.
    figures : bool
        Write the figures (needs `out_dir`).
    name : str
        Prefix of the figure files.

    Returns
    -------
    SavedRun
        ``mapping`` (how joints were matched to axes), one :class:`AxisFigures` per
        axis, the two :class:`SimulationResult` (``'exact'``, ``'mismatch'``) and the
        files written.

    Raises
    ------
    InputError
        A joint count that differs from the model's axis count, an unknown unit or
        model, a bad rate or settle time.

    Examples
    --------
    >>> import numpy as np
    >>> from splinetraj import cubic_spline
    >>> traj = cubic_spline([0.0, 0.5], [[0.0, 0.0], [20.0, -10.0]])      # degrees
    >>> run = run_saved(traj, "planar2", joint_names=["shoulder", "elbow"], unit="deg",
    ...                 settle=0.1)
    >>> run.mapping, [a.axis for a in run.axes]
    ('by name', ['shoulder', 'elbow'])
    >>> bool(run.axes[0].peak_error < 1e-5)   # rad, exact feed-forward
    True
    """
    if unit not in ("rad", "deg"):
        raise InputError(f"`unit` must be 'rad' or 'deg'; got {unit!r}")
    arm = model if isinstance(model, ArmModel) else load_model(model)
    names = [str(n) for n in joint_names] if joint_names is not None else [
        f"joint{k + 1}" for k in range(trajectory.n_joints)
    ]
    if len(names) != trajectory.n_joints:
        raise InputError(
            f"`joint_names` must have one name per joint ({trajectory.n_joints}); got {names}"
        )
    axes, mapping = _axes_for(arm, names)
    plan = trajectory if unit == "rad" else cast("Trajectory", _InRadians(trajectory))
    results = {
        cname: simulate(plan, arm, ctrl, joints=axes, rate=rate, settle=settle)
        for cname, ctrl in CONTROLLERS.items()
    }
    exact, mismatch = results["exact"], results["mismatch"]
    fe, fm = exact.merit, mismatch.merit
    q = exact.commanded_position
    rows = []
    for j, axis in enumerate(exact.joints):
        lo, hi = arm.position_range[axis]
        rate_limit = None if arm.max_torque_rate is None else float(arm.max_torque_rate[axis])
        rows.append(AxisFigures(
            axis=arm.axis_names[axis], joint=names[j],
            rms_error=float(fe.rms_error[axis]), peak_error=float(fe.peak_error[axis]),
            rms_error_mismatch=float(fm.rms_error[axis]),
            residual_vibration=float(fe.residual_vibration[axis]),
            peak_torque=float(fe.peak_torque[axis]), torque_limit=float(arm.torque_limit[axis]),
            peak_torque_rate=float(fe.peak_torque_rate[axis]), torque_rate_limit=rate_limit,
            saturation_time=float(fe.saturation_time[axis]),
            leaves_range=bool(np.any(q[:, axis] < lo) or np.any(q[:, axis] > hi)),
        ))
    files: list[Path] = []
    if out_dir is not None:
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        path = out / "results.csv"
        with path.open("w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=["model", *AxisFigures.__dataclass_fields__])
            w.writeheader()
            for r in rows:
                w.writerow({"model": arm.name, **r.as_dict()})
        files.append(path)
        if figures:
            (out / "figures").mkdir(exist_ok=True)
            runs = {"exact feed-forward": exact, "feed-forward masses -10 %": mismatch}
            for j, axis in enumerate(exact.joints):
                fig = out / "figures" / f"{name}_{arm.name}_{arm.axis_names[axis]}.png"
                _figure(fig, f"{name} on {arm.name}: joint {names[j]} -> axis "
                        f"{arm.axis_names[axis]}", runs, axis)
                files.append(fig)
    return SavedRun(arm.name, mapping, tuple(rows), results, tuple(files))
