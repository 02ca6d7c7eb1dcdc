"""A setpoint stream at a fixed control period that accepts via-point replacements
from another thread (the paper's combined method, Sections 4-5, in a control loop).

The control thread calls :meth:`SetpointStream.tick` (or iterates the stream) once
per period and sends each :class:`Setpoint` to the drives. A planning thread calls
:meth:`SetpointStream.request_replace` whenever a via point must move; the new
trajectory is computed *in the calling thread* by a
:class:`~splinetraj.online.Replanner` (within the stream's limits, if given) with
``now`` = the time of the next tick, and then published by swapping one reference to
an immutable :class:`~splinetraj.Trajectory`. The control thread never waits for a
computation, only (for well under a microsecond) for the lock that guards that
reference and the tick counter, so every setpoint comes from exactly one complete
trajectory.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validation import as_finite_scalar
from ..exceptions import InputError, ReplanError, SplinetrajError
from ..limits.spec import Limits
from ..trajectory import Trajectory
from .replanner import Replanner

__all__ = ["SetpointStream", "Setpoint", "ReplaceResult", "warm_up"]

FloatArray = NDArray[np.float64]


def warm_up(trajectory: Trajectory, max_derivative: int = 3) -> None:
    """Build every block's lazily computed evaluation tables now (e.g. a new
    trigonometric block's derivative tables), so that the first control-loop
    :meth:`~splinetraj.Trajectory.state` call after a swap is as cheap as the others.
    """
    for block in trajectory.blocks:
        block.state(0, 0.0, max_derivative)


class Setpoint(NamedTuple):
    """One command of the stream.

    Attributes
    ----------
    t : float
        Time of the setpoint, seconds (``t_0 + k * period``, by multiplication: no drift).
    q, qd, qdd, qddd : (n_joints,) arrays (floats for a one-joint trajectory)
        Position, velocity, acceleration and jerk (position unit / s**k). Jerk is
        the trajectory's third derivative (a cubic's is piecewise constant).
    revision : int
        How many replacements the trajectory that produced this setpoint has had
        (0: the original). Setpoints with the same revision come from one trajectory.
    tick : int
        Index ``k`` of the tick.
    """

    t: float
    q: FloatArray
    qd: FloatArray
    qdd: FloatArray
    qddd: FloatArray
    revision: int
    tick: int


@dataclass(frozen=True)
class ReplaceResult:
    """The outcome of :meth:`SetpointStream.request_replace` (like a resolved future).

    Attributes
    ----------
    accepted : bool
        True if the stream now follows the new trajectory.
    trajectory : Trajectory
        The stream's trajectory after the request: the new one if accepted, the
        unchanged current one otherwise.
    revision : int
        The stream's revision after the request.
    effective_tick, effective_time : int, float
        The first tick (and its time, s) computed from the new trajectory: the next
        tick after the swap. ``-1`` and NaN when rejected.
    reason : str
        Empty when accepted; otherwise why not (the error's message).
    error : SplinetrajError or None
        The exception behind a rejection (e.g. :class:`~splinetraj.exceptions.ReplanError`
        for a knot already passed, :class:`~splinetraj.exceptions.InputError` for a
        malformed request, :class:`~splinetraj.exceptions.InfeasibleLimitsError` when no
        window meets the stream's limits); :meth:`unwrap` raises it.
    added_time : float
        Seconds the stream's limits added (the window was stretched; everything after
        it follows that much later); 0 otherwise and when rejected.
    knot_time : float
        The new knot's time (it moves with ``equalize`` or a stretch); NaN when rejected.
    """

    accepted: bool
    trajectory: Trajectory
    revision: int
    effective_tick: int = -1
    effective_time: float = float("nan")
    reason: str = ""
    error: SplinetrajError | None = None
    added_time: float = 0.0
    knot_time: float = float("nan")

    def unwrap(self) -> Trajectory:
        """The new trajectory if accepted; otherwise raise the rejection's error."""
        if self.error is not None:
            raise self.error
        return self.trajectory

    def __bool__(self) -> bool:
        return self.accepted


class SetpointStream:
    """Setpoints of a trajectory at a fixed period; thread-safe via-point replacement.

    Parameters
    ----------
    trajectory : Trajectory
        What to stream (any trajectory of this library).
    period : float, optional
        Control period in seconds (e.g. 0.001). Give `period` or `rate`.
    rate : float, optional
        Control rate in Hz (e.g. 1000).
    start_time : float, optional
        Time of tick 0 (default ``trajectory.t_start``); ticks are at
        ``start_time + k * period`` up to ``trajectory.t_end``.
    max_retries : int
        How often :meth:`request_replace` re-plans when a tick (or another request)
        overtook it while it was computing (then ``now`` is stale). Default 3.
    warm_planner : bool
        Run one throw-away replacement per method and order at construction, so that
        the first real request does not pay for loading compiled kernels and filling
        caches (milliseconds once per process). Default True.
    limits : Limits, optional
        Actuator limits every replacement must meet (as
        :class:`~splinetraj.online.Replanner` meets them: the window is stretched by
        the least factor that works, or the request is rejected). They are not checked
        against the given trajectory itself (use :func:`~splinetraj.check_limits`).

    Notes
    -----
    Consistency: :meth:`tick` reads the trajectory reference and reserves its tick
    index under one lock, and :meth:`request_replace` swaps the reference under the
    same lock only if no tick at or after the window's start (``now``, or
    ``t_{i-1}`` when that is later) has been reserved; otherwise it plans again from
    the new state. Requests are planned one at a time (a second lock, which the
    control thread never takes: each replanner serves one thread). A stretch for the
    limits moves the end of the stream (`n_ticks`) with the trajectory. Because
    :func:`~splinetraj.replace_via_point` keeps everything before the window bit for
    bit, every setpoint, before or after a swap, is exactly a sample of the
    trajectory of its ``revision``, and consecutive revisions join with continuous
    derivatives ``0..m-1``.

    Examples
    --------
    >>> from splinetraj import SetpointStream, cubic_spline
    >>> stream = SetpointStream(cubic_spline([0, 1, 2], [0.0, 1.0, 0.0]), period=0.5)
    >>> [round(float(sp.q), 4) for sp in stream]
    [0.0, 0.5, 1.0, 0.5, 0.0]
    >>> stream = SetpointStream(cubic_spline([0, 1, 2, 3], [0.0, 1.0, 0.0, 0.0]), rate=10)
    >>> _ = stream.tick()
    >>> res = stream.request_replace(1, 0.5, method="quintic")
    >>> res.accepted, res.effective_tick, res.revision
    (True, 1, 1)
    >>> stream.request_replace(1, 0.7, method="quintic").accepted  # fine: t_1 = 1 s not passed
    True
    >>> for _ in range(15):
    ...     sp = stream.tick()
    >>> bad = stream.request_replace(1, 0.0, method="quintic")  # now = 1.6 s > t_1
    >>> bad.accepted, type(bad.error).__name__
    (False, 'ReplanError')
    """

    def __init__(
        self,
        trajectory: Trajectory,
        period: float | None = None,
        *,
        rate: float | None = None,
        start_time: float | None = None,
        max_retries: int = 3,
        warm_planner: bool = True,
        limits: Limits | None = None,
    ) -> None:
        if not isinstance(trajectory, Trajectory):
            raise InputError(
                f"`trajectory` must be a splinetraj Trajectory; got {type(trajectory)!r}"
            )
        if (rate is None) == (period is None):
            raise InputError("give exactly one of `period` (s) and `rate` (Hz)")
        if rate is not None:
            dt = 1.0 / as_finite_scalar(rate, "rate", positive=True)
        else:
            dt = as_finite_scalar(period, "period", positive=True)
        t0 = (
            trajectory.t_start if start_time is None
            else as_finite_scalar(start_time, "start_time")
        )
        if not trajectory.t_start <= t0 <= trajectory.t_end:
            raise InputError(
                f"`start_time`={t0!r} must lie in the trajectory's domain "
                f"[{trajectory.t_start!r}, {trajectory.t_end!r}] s"
            )
        if isinstance(max_retries, bool) or not isinstance(max_retries, int) or max_retries < 0:
            raise InputError(f"`max_retries` must be a non-negative integer; got {max_retries!r}")
        self._limits = limits
        self._planners: dict[tuple[str, int, bool], Replanner] = {}
        if limits is not None:  # validated (type, joints) once, here
            self._planner(trajectory, "trig", 4, False)
        self._lock = threading.Lock()
        self._plan_lock = threading.Lock()
        self._traj = trajectory
        self._revision = 0
        self._k = 0
        self._t0 = t0
        self._dt = dt
        self._set_end(trajectory.t_end)
        self._max_retries = max_retries
        warm_up(trajectory)  # compile/build evaluation tables off the control loop
        trajectory.state(t0, 3)
        if warm_planner:
            knot = trajectory.knot_positions[1]
            for method in ("quintic", "trig"):
                for order in (3, 4):
                    try:
                        warm_up(self._planner(trajectory, method, order, False).replace(
                            1, knot, now=trajectory.t_start))
                    except SplinetrajError:  # pragma: no cover - nothing to warm then
                        pass

    def _set_end(self, t_end: float) -> None:
        self._t_end = t_end
        # Last tick: the largest k with t0 + k dt <= t_end (tolerant to rounding).
        self._n_ticks = int(np.floor((t_end - self._t0) / self._dt * (1.0 + 1e-12) + 1e-9)) + 1

    def _planner(self, base: Trajectory, method: str, order: int, equalize: bool) -> Replanner:
        """The replanner of these options for `base` (made once, then moved on to each
        published trajectory; only under the planning lock or at construction)."""
        key = (method, order, equalize)
        planner = self._planners.get(key)
        if planner is None:
            planner = Replanner(
                base, order=order, equalize=equalize, method=method, limits=self._limits
            )
            self._planners[key] = planner
        elif planner.trajectory is not base:
            planner = self._planners[key] = planner.with_trajectory(base)
        return planner

    # ------------------------------------------------------------ properties
    @property
    def trajectory(self) -> Trajectory:
        """The trajectory the next tick will use (an immutable object)."""
        return self._traj

    @property
    def revision(self) -> int:
        """Number of replacements published so far."""
        return self._revision

    @property
    def period(self) -> float:
        """Control period, seconds."""
        return self._dt

    @property
    def next_tick(self) -> int:
        """Index of the next tick."""
        return self._k

    @property
    def next_time(self) -> float:
        """Time of the next tick, seconds."""
        return self._t0 + self._k * self._dt

    @property
    def n_ticks(self) -> int:
        """Total number of ticks, ``start_time .. t_end``."""
        return self._n_ticks

    @property
    def finished(self) -> bool:
        """True once every tick has been produced."""
        return self._k >= self._n_ticks

    def __repr__(self) -> str:
        return (
            f"SetpointStream(period={self._dt:g} s, tick {self._k}/{self._n_ticks}, "
            f"revision {self._revision}, {self._traj!r})"
        )

    # ------------------------------------------------------------ control loop
    def tick(self) -> Setpoint:
        """The next setpoint (the control-loop call).

        Raises
        ------
        StopIteration
            After the last tick (``t_end``).
        """
        with self._lock:
            k = self._k
            if k >= self._n_ticks:
                raise StopIteration
            self._k = k + 1
            traj = self._traj
            rev = self._revision
            t_end = self._t_end
        t = self._t0 + k * self._dt
        s = traj.state(t if t <= t_end else t_end, 3)
        return Setpoint(t, s[0], s[1], s[2], s[3], rev, k)

    def __iter__(self) -> SetpointStream:
        return self

    def __next__(self) -> Setpoint:
        return self.tick()

    # ------------------------------------------------------------ planning side
    def request_replace(
        self,
        index: int,
        position: ArrayLike,
        *,
        order: int = 4,
        equalize: bool = False,
        method: str = "trig",
        derivatives: ArrayLike | None = None,
    ) -> ReplaceResult:
        """Replace via point `index` of the streamed trajectory from the next tick on.

        Safe to call from any thread at any time; call it from a planning thread, not
        the control thread (it computes the new trajectory, a few microseconds).
        Arguments are those of :func:`~splinetraj.replace_via_point`; ``now`` is the
        time of the next tick; the stream's `limits` apply.

        Returns
        -------
        ReplaceResult
            Accepted: the stream follows the new trajectory from
            ``effective_tick`` on. Rejected (the knot is passed, bad input, no window
            meets the limits, the stream is finished, or ticks kept overtaking the
            planning): the stream is unchanged, ``reason``/``error`` say why;
            :meth:`ReplaceResult.unwrap` raises the error. Errors other than
            splinetraj's own propagate.
        """
        error: SplinetrajError = ReplanError("no attempt was made (max_retries < 0)")
        with self._plan_lock:
            for _ in range(self._max_retries + 1):
                with self._lock:
                    base = self._traj
                    k = self._k
                    rev = self._revision
                if k >= self._n_ticks:
                    error = ReplanError("the stream is finished; nothing left to replan")
                    break
                now = self._t0 + k * self._dt
                try:
                    key = (method, order, equalize)
                    planner = self._planners.get(key)
                    if planner is None or planner.trajectory is not base:
                        planner = self._planner(base, method, order, equalize)
                    new = planner.replace(index, position, now=now, derivatives=derivatives)
                except SplinetrajError as exc:
                    error = exc
                    break
                info = new.info
                start = info["window"][0]
                new.state(start, 3)  # build the new tables here, not in the control loop
                with self._lock:
                    k_now = self._k
                    if k_now == 0 or self._t0 + (k_now - 1) * self._dt < start:
                        if info["added_time"]:
                            self._set_end(new.t_end)
                        self._traj = new
                        self._revision = rev + 1
                        return ReplaceResult(
                            True, new, rev + 1, k_now, self._t0 + k_now * self._dt,
                            added_time=info["added_time"], knot_time=info["knot_time"],
                        )
                error = ReplanError(
                    f"the stream advanced past `now`={now!r} s while planning, "
                    f"{self._max_retries + 1} times"
                )
        with self._lock:
            traj, rev = self._traj, self._revision
        return ReplaceResult(False, traj, rev, reason=str(error), error=error)
