"""Closed-loop simulation of a trajectory on a MuJoCo arm model.

The loop runs at a fixed control rate (1 kHz by default). At every control tick
``t_k = t_0 + k / rate`` the controller reads the measured motor-side position and
velocity and applies, until the next tick (zero-order hold),

``tau = tau_ff(t_k) + Kp (q_ref(t_k) - q_m) + Kd (qd_ref(t_k) - qd_m)``,

saturated at the actuator's torque limit. ``tau_ff`` is the computed torque
(``mujoco.mj_inverse``) of the planned position, velocity and acceleration: the
model's inverse dynamics, including gravity, Coriolis terms, joint damping and
rotor inertia. On a compliant model the feed-forward is that of the rigid arm
(springs undeflected) and, optionally, the motor reference is shifted by the
quasi-static spring deflection ``tau_link / k``; what is *tracked* (and reported
as the tracking error) is always the link angle.

The simulation itself is MuJoCo's (``mj_step``, the model's own time step and
integrator); the shipped models use RK4 with a 1 ms step, so one control period is
one physics step and the integration error (about 1e-6 rad on the tests' moves) is
well below every tracking error reported. With the semi-implicit Euler integrator
at 1 ms the simulated arm itself would lead the plan by half a step (a few 1e-4 rad
at 1 rad/s), which would drown the differences between the methods.
"""

from __future__ import annotations

import time as _time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validation import as_finite_scalar, as_float_array, check_finite
from ..exceptions import InputError
from ..segments import readonly
from .arm import ArmModel, load_model

if TYPE_CHECKING:
    from ..trajectory import Trajectory

__all__ = [
    "PDController",
    "Replacement",
    "SimulationResult",
    "FiguresOfMerit",
    "figures_of_merit",
    "simulate",
]

FloatArray = NDArray[np.float64]


# --------------------------------------------------------------------------- controller
@dataclass(frozen=True)
class PDController:
    """Joint PD feedback plus computed-torque feed-forward, per axis.

    Parameters
    ----------
    kp, kd : float or (n_axes,) array, optional
        Gains in Nm/rad and Nm s/rad. Default: from `bandwidth` and
        `damping_ratio` and the diagonal of the joint-space inertia matrix at the
        home pose, ``kp = M_ii w**2``, ``kd = 2 zeta M_ii w``, ``w = 2 pi bandwidth``.
    bandwidth : float
        Closed-loop bandwidth used for the default gains, Hz.
    damping_ratio : float
        Damping ratio used for the default gains.
    feedforward : bool
        Add the computed torque of the planned motion (``mj_inverse``).
    feedforward_mass_scale : float
        The feed-forward uses a copy of the model whose link masses and inertias are
        multiplied by this factor (1 = exact model; 0.9 = the controller
        underestimates the masses by 10 %): a knob for model mismatch.
    compensate_deflection : bool
        Compliant models only: shift the motor reference by the quasi-static spring
        deflection ``tau_link / k`` needed to carry the planned motion (and its time
        derivative in the velocity reference).

    Examples
    --------
    >>> PDController(bandwidth=8.0).feedforward
    True
    """

    kp: ArrayLike | None = None
    kd: ArrayLike | None = None
    bandwidth: float = 5.0
    damping_ratio: float = 1.0
    feedforward: bool = True
    feedforward_mass_scale: float = 1.0
    compensate_deflection: bool = True

    def gains(self, arm: ArmModel) -> tuple[FloatArray, FloatArray]:
        """The gains ``(kp, kd)`` for `arm`, each ``(n_axes,)``."""
        n = arm.n_axes
        w = 2.0 * np.pi * as_finite_scalar(self.bandwidth, "bandwidth", positive=True)
        zeta = as_finite_scalar(self.damping_ratio, "damping_ratio", positive=True)
        m_ii = arm.motor_inertia_diagonal()
        out = []
        for name, value, default in (
            ("kp", self.kp, m_ii * w * w),
            ("kd", self.kd, 2.0 * zeta * m_ii * w),
        ):
            if value is None:
                out.append(default)
                continue
            g = as_float_array(value, name)
            if g.ndim == 0:
                g = np.full(n, float(g))
            if g.shape != (n,):
                raise InputError(f"`{name}` must be a scalar or have shape ({n},); got {g.shape}")
            check_finite(g, name)
            if np.any(g < 0):
                i = int(np.argmax(g < 0))
                raise InputError(f"`{name}` must be >= 0; {name}[{i}]={g[i]!r}")
            out.append(g.astype(np.float64))
        return out[0], out[1]


@dataclass(frozen=True)
class Replacement:
    """A via-point replacement requested while the arm moves.

    At the first control tick ``t_k >= time`` the loop calls
    ``replace_via_point(current, index, position, now=t_k, **options)`` (issue 5's
    online method) and follows the result from then on.

    Parameters
    ----------
    time : float
        Request time, seconds.
    index : int
        Knot to replace (index into the trajectory's knots).
    position : float or (n_joints,) array
        The new knot, in the trajectory's unit (radians for the simulator).
    options : mapping
        Extra keyword arguments of ``replace_via_point`` (``order``, ``equalize``,
        ``method``).
    """

    time: float
    index: int
    position: Any
    options: Mapping[str, Any] = field(default_factory=dict)

    def apply(self, trajectory: Trajectory, now: float) -> Trajectory:
        from ..online import replace_via_point  # issue 5

        return replace_via_point(
            trajectory, self.index, self.position, now=now, **dict(self.options)
        )


# --------------------------------------------------------------------- figures of merit
@dataclass(frozen=True)
class FiguresOfMerit:
    """Figures of merit of one run, one entry per axis.

    Attributes
    ----------
    rms_error, peak_error : (n_axes,) arrays
        RMS and peak absolute link tracking error during the motion ``[t_0, t_n]``, rad.
    peak_torque : (n_axes,) array
        Peak absolute applied torque over the whole run, Nm.
    peak_torque_rate : (n_axes,) array
        Peak absolute change of the applied torque between control ticks divided by
        the period, Nm/s.
    residual_vibration : (n_axes,) array
        Peak absolute link error after the motion ends (``t > t_n``), rad; on a
        compliant model, the amplitude of the residual oscillation.
    saturation_time : (n_axes,) array
        Time the controller asked for more than the torque limit, s.
    """

    rms_error: FloatArray
    peak_error: FloatArray
    peak_torque: FloatArray
    peak_torque_rate: FloatArray
    residual_vibration: FloatArray
    saturation_time: FloatArray

    def as_dict(self) -> dict[str, list[float]]:
        return {k: getattr(self, k).tolist() for k in self.__dataclass_fields__}


def figures_of_merit(
    time: ArrayLike,
    error: ArrayLike,
    torque: ArrayLike,
    *,
    t_end: float,
    saturated: ArrayLike | None = None,
    t_start: float | None = None,
) -> FiguresOfMerit:
    """Figures of merit from time-major signals of a run on a fixed grid.

    Parameters
    ----------
    time : (n_samples,) array
        Control ticks, seconds, evenly spaced.
    error : (n_samples, n_axes) array
        Link tracking error (commanded minus actual), rad.
    torque : (n_samples, n_axes) array
        Applied torque, held from each tick to the next, Nm.
    t_end : float
        End of the planned motion, seconds.
    saturated : (n_samples, n_axes) bool array, optional
        Ticks at which the demanded torque exceeded the limit.
    t_start : float, optional
        Start of the planned motion, seconds (default: the first sample).

    Returns
    -------
    FiguresOfMerit

    Notes
    -----
    RMS and peak error cover the ticks ``t_start <= t <= t_end``, residual vibration
    the ticks ``t > t_end``; peak torque and torque rate cover every tick (the
    lead-in too); saturation time is the number of saturated ticks times the period
    (each tick's torque is held for one period).

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(5) * 0.5
    >>> e = np.array([[0.0], [1.0], [-1.0], [1.0], [0.2]])
    >>> tau = np.array([[0.0], [2.0], [2.0], [-1.0], [0.0]])
    >>> f = figures_of_merit(t, e, tau, t_end=1.5, saturated=[[0], [1], [1], [0], [0]])
    >>> f.rms_error.tolist(), f.peak_error.tolist(), f.residual_vibration.tolist()
    ([0.8660254037844386], [1.0], [0.2])
    >>> f.peak_torque.tolist(), f.peak_torque_rate.tolist(), f.saturation_time.tolist()
    ([2.0], [6.0], [1.0])
    """
    t = as_float_array(time, "time")
    e = as_float_array(error, "error")
    tau = as_float_array(torque, "torque")
    if t.ndim != 1 or t.size < 2:
        raise InputError(f"`time` must be 1-D with >= 2 samples; got shape {t.shape}")
    for name, arr in (("error", e), ("torque", tau)):
        if arr.ndim != 2 or arr.shape[0] != t.size:
            raise InputError(
                f"`{name}` must have shape ({t.size}, n_axes) (time-major); got {arr.shape}"
            )
    if e.shape != tau.shape:
        raise InputError(f"`error` and `torque` shapes differ: {e.shape} vs {tau.shape}")
    t_end = as_finite_scalar(t_end, "t_end")
    dt = float(t[1] - t[0])
    n_axes = e.shape[1]
    t_start = float(t[0]) if t_start is None else as_finite_scalar(t_start, "t_start")
    tol = 1e-9 * dt
    during = (t >= t_start - tol) & (t <= t_end + tol)
    after = t > t_end + tol
    abs_e = np.abs(e)
    if during.any():
        rms = np.sqrt(np.mean(e[during] ** 2, axis=0))
        peak = abs_e[during].max(axis=0)
    else:
        rms = peak = np.zeros(n_axes)
    residual = abs_e[after].max(axis=0) if after.any() else np.zeros(n_axes)
    rate = np.abs(np.diff(tau, axis=0)).max(axis=0) / dt
    if saturated is None:
        sat_time = np.zeros(n_axes)
    else:
        s = np.asarray(saturated, dtype=bool)
        if s.shape != e.shape:
            raise InputError(f"`saturated` must have shape {e.shape}; got {s.shape}")
        sat_time = s.sum(axis=0) * dt
    return FiguresOfMerit(
        readonly(rms),
        readonly(peak),
        readonly(np.abs(tau).max(axis=0)),
        readonly(rate),
        readonly(residual),
        readonly(sat_time.astype(np.float64)),
    )


# ------------------------------------------------------------------------------ result
@dataclass(frozen=True)
class SimulationResult:
    """Time-major record of one closed-loop run (all arrays read-only).

    Attributes
    ----------
    time : (n_samples,) array
        Control ticks, seconds.
    commanded_position, commanded_velocity : (n_samples, n_axes) arrays
        The plan (link side) at each tick, rad and rad/s; axes the trajectory does not
        drive hold the model's home pose.
    actual_position, actual_velocity : (n_samples, n_axes) arrays
        Measured link angle and rate at each tick (before that tick's torque is
        applied).
    tracking_error : (n_samples, n_axes) array
        ``commanded_position - actual_position``, rad.
    torque : (n_samples, n_axes) array
        Applied (saturated) motor torque, held until the next tick, Nm.
    demanded_torque : (n_samples, n_axes) array
        The controller's torque before saturation, Nm.
    feedforward_torque : (n_samples, n_axes) array
        The computed-torque part, Nm.
    motor_position : (n_samples, n_axes) array
        Motor-side angle (equal to `actual_position` on a rigid model), rad.
    saturated : (n_samples, n_axes) bool array
        Ticks at which the demand exceeded the torque limit.
    t_start, t_end : float
        Start and end of the planned motion (of the final trajectory), seconds; the
        record starts `lead_in` before `t_start` and ends `settle` after `t_end`.
    rate : float
        Control rate, Hz.
    joints : tuple of int
        The model axes driven by the trajectory's joints, in order.
    trajectory : Trajectory
        The trajectory actually followed (after any replacement).
    events : tuple of dict
        One entry per replacement: request time, tick time, wall-clock time of the
        replanning call (seconds; informative only).
    model_name : str
    """

    time: FloatArray
    commanded_position: FloatArray
    commanded_velocity: FloatArray
    actual_position: FloatArray
    actual_velocity: FloatArray
    tracking_error: FloatArray
    torque: FloatArray
    demanded_torque: FloatArray
    feedforward_torque: FloatArray
    motor_position: FloatArray
    saturated: NDArray[np.bool_]
    t_start: float
    t_end: float
    rate: float
    joints: tuple[int, ...]
    trajectory: Any
    events: tuple[Mapping[str, Any], ...]
    model_name: str

    @property
    def merit(self) -> FiguresOfMerit:
        """Figures of merit of this run (see :func:`figures_of_merit`)."""
        return figures_of_merit(
            self.time, self.tracking_error, self.torque, t_end=self.t_end,
            saturated=self.saturated, t_start=self.t_start,
        )


# ----------------------------------------------------------------------------- simulate
def _axes_of(
    joints: Sequence[int | str] | int | str | None, arm: ArmModel, n_traj: int
) -> tuple[int, ...]:
    if joints is None:
        if n_traj != arm.n_axes:
            raise InputError(
                f"`trajectory` has {n_traj} joints but model {arm.name!r} has {arm.n_axes} "
                "axes; pass `joints` to say which axes it drives"
            )
        return tuple(range(arm.n_axes))
    if isinstance(joints, (int, str)):
        joints = [joints]
    out = []
    for k, j in enumerate(joints):
        if isinstance(j, str):
            if j not in arm.axis_names:
                raise InputError(
                    f"`joints[{k}]`={j!r} is not an axis of {arm.name!r}; axes: {arm.axis_names}"
                )
            out.append(arm.axis_names.index(j))
        elif isinstance(j, (int, np.integer)) and not isinstance(j, bool):
            if not 0 <= int(j) < arm.n_axes:
                raise InputError(
                    f"`joints[{k}]`={j!r} out of range for {arm.n_axes} axes of {arm.name!r}"
                )
            out.append(int(j))
        else:
            raise InputError(f"`joints[{k}]` must be an axis index or name; got {j!r}")
    if len(out) != n_traj:
        raise InputError(
            f"`joints` must name one axis per trajectory joint ({n_traj}); got {len(out)}"
        )
    if len(set(out)) != len(out):
        raise InputError(f"`joints` must not repeat an axis; got {list(joints)}")
    return tuple(out)


class _Reference:
    """Planned link motion, feed-forward torque and motor reference on the ticks."""

    def __init__(self, arm: ArmModel, ff_model: Any, axes: tuple[int, ...],
                 hold: FloatArray, controller: PDController, dt: float) -> None:
        import mujoco

        self._mj = mujoco
        self.arm = arm
        self.ff_model = ff_model
        self.ff_data = mujoco.MjData(ff_model)
        self.axes = np.asarray(axes, dtype=np.intp)
        self.hold = hold
        self.controller = controller
        self.dt = dt

    def _plan(self, trajectory: Trajectory, ticks: FloatArray) -> tuple[FloatArray, ...]:
        """Planned q, qd, qdd of every axis on `ticks`, at rest outside the motion."""
        arm, n = self.arm, ticks.size
        t_start, t_end = trajectory.t_start, trajectory.t_end
        before, after = ticks < t_start, ticks > t_end
        inside = ~(before | after)
        q_t = np.empty((n, trajectory.n_joints))
        qd_t = np.zeros_like(q_t)
        qdd_t = np.zeros_like(q_t)
        if inside.any():
            vals = trajectory.evaluate_all(ticks[inside], 2)
            q_t[inside], qd_t[inside], qdd_t[inside] = (
                np.asarray(v).reshape(-1, trajectory.n_joints) for v in vals
            )
        # at rest before the start and after the end (hold the end poses)
        q_t[before] = np.asarray(trajectory.evaluate(t_start)).reshape(-1)
        q_t[after] = np.asarray(trajectory.evaluate(t_end)).reshape(-1)
        q = np.tile(self.hold, (n, 1))
        qd = np.zeros((n, arm.n_axes))
        qdd = np.zeros((n, arm.n_axes))
        q[:, self.axes], qd[:, self.axes], qdd[:, self.axes] = q_t, qd_t, qdd_t
        return q, qd, qdd

    def _inverse(self, q: FloatArray, qd: FloatArray, qdd: FloatArray) -> tuple[FloatArray, ...]:
        """Motor torque and (compliant) link-joint torque of the rigid motion, per tick."""
        arm, n = self.arm, q.shape[0]
        tau = np.zeros((n, arm.n_axes))
        tau_link = np.zeros((n, arm.n_axes))
        m, d, mj = self.ff_model, self.ff_data, self._mj
        mq, md = arm.motor_qpos, arm.motor_dof
        d.qpos[:] = 0.0
        d.qvel[:] = 0.0
        d.qacc[:] = 0.0
        for k in range(n):
            d.qpos[mq] = q[k]
            d.qvel[md] = qd[k]
            d.qacc[md] = qdd[k]
            mj.mj_inverse(m, d)
            tau[k] = d.qfrc_inverse[md]
            if arm.compliant:
                tau_link[k] = d.qfrc_inverse[arm.spring_dof]
        return tau, tau_link

    def compute(self, trajectory: Trajectory, ticks: FloatArray) -> tuple[FloatArray, ...]:
        """q, qd (link), q_motor_ref, qd_motor_ref, tau_ff on `ticks`, each (n, n_axes)."""
        arm, n = self.arm, ticks.size
        q, qd, qdd = self._plan(trajectory, ticks)
        tau_ff = np.zeros((n, arm.n_axes))
        if self.controller.feedforward:
            # the torque is held over [t_k, t_k + dt): use the plan at the middle
            tau_ff, _ = self._inverse(*self._plan(trajectory, ticks + 0.5 * self.dt))
        q_ref, qd_ref = q, qd
        if arm.compliant and self.controller.compensate_deflection:
            if arm.stiffness is None:  # load_model gives every compliant model a stiffness
                raise InputError(f"compliant `model` {arm.name!r} has no `stiffness`")
            _, tau_link = self._inverse(q, qd, qdd)
            shift = tau_link / arm.stiffness
            q_ref = q + shift
            qd_ref = qd + np.gradient(shift, self.dt, axis=0) if n > 1 else qd
        return q, qd, q_ref, qd_ref, tau_ff


def simulate(
    trajectory: Trajectory,
    model: ArmModel | str = "planar2",
    controller: PDController | None = None,
    *,
    joints: Sequence[int | str] | int | str | None = None,
    rate: float = 1000.0,
    settle: float = 1.0,
    lead_in: float = 0.1,
    replacements: Sequence[Replacement] = (),
) -> SimulationResult:
    """Run `trajectory` in closed loop on an arm model and record what happens.

    Parameters
    ----------
    trajectory : Trajectory
        Planned link positions in **radians** (seconds for time), one column per
        driven axis.
    model : ArmModel or str
        An :class:`~splinetraj.sim.models.ArmModel`, a shipped model name
        (``'planar2'``, ``'planar2_compliant'``, ``'panda'``) or an MJCF path.
    controller : PDController, optional
        Default ``PDController()``: 5 Hz critically damped PD plus exact feed-forward.
    joints : sequence of int or str, optional
        The model axes that the trajectory's joints drive (indices or names); the
        other axes hold the model's home pose. Default: all axes, in order.
    rate : float
        Control rate, Hz (default 1000); must be a whole number of physics steps.
    settle : float
        Time simulated after the end of the motion (holding the end pose), seconds.
    lead_in : float
        Time simulated before the start, at rest on the start pose, seconds (so that a
        jump of the planned acceleration at ``t_0`` shows in the torque rate).
    replacements : sequence of Replacement
        Via-point replacements requested during the run, applied in the loop.

    Returns
    -------
    SimulationResult
        Time-major arrays; ``result.merit`` gives the figures of merit.

    Raises
    ------
    InputError
        A non-positive `rate` or negative `settle`, a rate that is not a whole
        number of physics steps, `joints` that do not match the trajectory, a
        replacement requested outside the motion.

    Notes
    -----
    The arm starts exactly on the plan (position and velocity at ``t_0``; on a
    compliant model, with the springs at their static deflection). Feed-forward is
    ``mj_inverse`` at the planned ``q, qd, qdd`` (the paper's splines are at least
    C2, so ``qdd`` exists everywhere), evaluated at the middle of each control
    period ``t_k + dt/2`` because the torque is held over the period (evaluating it
    at ``t_k`` would lag the plan by half a period). A replacement recomputes the reference of the
    remaining ticks from the new trajectory; the commanded signals stay as
    continuous as the replanned trajectory is (C2 for the paper's method, eq 5).

    Examples
    --------
    >>> import numpy as np
    >>> from splinetraj import cubic_spline
    >>> traj = cubic_spline([0.0, 0.5], np.deg2rad([0.0, 20.0]))
    >>> res = simulate(traj, "planar2", joints=["shoulder"], settle=0.1)
    >>> res.tracking_error.shape
    (701, 2)
    >>> bool(res.merit.peak_error.max() < 1e-3)  # rad
    True
    """
    import mujoco

    arm = model if isinstance(model, ArmModel) else load_model(model)
    controller = controller or PDController()
    rate = as_finite_scalar(rate, "rate", positive=True)
    settle = as_finite_scalar(settle, "settle")
    if settle < 0:
        raise InputError(f"`settle` must be >= 0 s; got {settle!r}")
    lead_in = as_finite_scalar(lead_in, "lead_in")
    if lead_in < 0:
        raise InputError(f"`lead_in` must be >= 0 s; got {lead_in!r}")
    dt = 1.0 / rate
    n_sub = int(round(dt / arm.model.opt.timestep))
    if n_sub < 1 or abs(n_sub * arm.model.opt.timestep - dt) > 1e-9 * dt:
        raise InputError(
            f"`rate`={rate!r} Hz is not a whole number of physics steps of "
            f"{arm.model.opt.timestep!r} s"
        )
    axes = _axes_of(joints, arm, trajectory.n_joints)
    kp, kd = controller.gains(arm)
    limit = arm.torque_limit
    mass_scale = as_finite_scalar(
        controller.feedforward_mass_scale, "feedforward_mass_scale", positive=True
    )
    ff_model = arm.model if mass_scale == 1.0 else arm.scaled_copy(mass_scale)
    ref = _Reference(arm, ff_model, axes, arm.home.copy(), controller, dt)
    t0 = trajectory.t_start
    reqs = sorted(replacements, key=lambda r: float(r.time))
    for k, r in enumerate(reqs):
        rt = as_finite_scalar(r.time, f"replacements[{k}].time")
        if not t0 <= rt < trajectory.t_end:
            raise InputError(
                f"`replacements[{k}].time`={rt!r} must lie in the motion "
                f"[{t0!r}, {trajectory.t_end!r}) s"
            )

    n_lead = int(round(lead_in * rate))

    def n_ticks(traj: Trajectory) -> int:
        return n_lead + int(np.floor((traj.t_end + settle - t0) * rate + 1e-9)) + 1

    n = n_ticks(trajectory)
    ticks = t0 + dt * (np.arange(n, dtype=np.float64) - n_lead)
    q_c, qd_c, q_r, qd_r, tau_ff = ref.compute(trajectory, ticks)

    data = mujoco.MjData(arm.model)
    mq, md = arm.motor_qpos, arm.motor_dof
    data.qpos[mq] = q_r[0]
    data.qvel[md] = qd_r[0]
    if arm.compliant:
        # start at the static deflection that carries the initial load
        data.qpos[arm.spring_qpos] = q_c[0] - q_r[0]
        data.qvel[arm.spring_dof] = qd_c[0] - qd_r[0]
    mujoco.mj_forward(arm.model, data)

    rec = {k: np.zeros((n, arm.n_axes)) for k in ("qa", "qda", "qm", "tau", "dem")}
    sat = np.zeros((n, arm.n_axes), dtype=bool)
    events: list[Mapping[str, Any]] = []
    pending = list(reqs)
    qpos, qvel, ctrl = data.qpos, data.qvel, data.ctrl
    spring_q, spring_d = arm.spring_qpos, arm.spring_dof
    lo, hi = -limit, limit
    k = 0
    while k < n:
        if pending and ticks[k] >= float(pending[0].time) - 1e-12:
            r = pending.pop(0)
            w0 = _time.perf_counter()
            trajectory = r.apply(trajectory, float(ticks[k]))
            wall = _time.perf_counter() - w0
            events.append(MappingProxyType({
                "requested": float(r.time), "applied": float(ticks[k]),
                "index": int(r.index), "wall_time": wall,
            }))
            n_new = n_ticks(trajectory)
            if n_new != n:
                for key, arr in rec.items():
                    grown = np.zeros((n_new, arm.n_axes))
                    m_ = min(n, n_new)
                    grown[:m_] = arr[:m_]
                    rec[key] = grown
                sat = np.concatenate([sat, np.zeros((max(0, n_new - n), arm.n_axes), bool)])[
                    :n_new
                ]
                n = n_new
                ticks = t0 + dt * (np.arange(n, dtype=np.float64) - n_lead)
            new = ref.compute(trajectory, ticks[k:])
            q_c, qd_c, q_r, qd_r, tau_ff = (
                np.concatenate([old[:k], part]) for old, part in
                zip((q_c, qd_c, q_r, qd_r, tau_ff), new, strict=True)
            )
        qm = qpos[mq]
        qdm = qvel[md]
        if spring_q is None:
            qa, qda = qm, qdm
        else:
            qa, qda = qm + qpos[spring_q], qdm + qvel[spring_d]
        demand = tau_ff[k] + kp * (q_r[k] - qm) + kd * (qd_r[k] - qdm)
        tau = np.clip(demand, lo, hi)
        rec["qa"][k] = qa
        rec["qda"][k] = qda
        rec["qm"][k] = qm
        rec["tau"][k] = tau
        rec["dem"][k] = demand
        sat[k] = (demand > hi) | (demand < lo)
        ctrl[:] = tau
        mujoco.mj_step(arm.model, data, nstep=n_sub)
        k += 1

    err = q_c - rec["qa"]
    return SimulationResult(
        time=readonly(ticks),
        commanded_position=readonly(q_c),
        commanded_velocity=readonly(qd_c),
        actual_position=readonly(rec["qa"]),
        actual_velocity=readonly(rec["qda"]),
        tracking_error=readonly(err),
        torque=readonly(rec["tau"]),
        demanded_torque=readonly(rec["dem"]),
        feedforward_torque=readonly(tau_ff),
        motor_position=readonly(rec["qm"]),
        saturated=readonly(sat),
        t_start=t0,
        t_end=trajectory.t_end,
        rate=rate,
        joints=axes,
        trajectory=trajectory,
        events=tuple(events),
        model_name=arm.name,
    )
