"""ROS 2 export: a trajectory as a ``trajectory_msgs/msg/JointTrajectory``, as plain data.

No ROS installation is needed: the message is built as nested dicts and lists
with the field names and types of the ROS 2 interface, and written as YAML
(the syntax ``ros2 topic pub`` and ``rosidl_runtime_py.set_message_fields``
accept) or JSON::

    header: {stamp: {sec: 0, nanosec: 0}, frame_id: ''}
    joint_names: [shoulder, elbow]
    points:
    - positions: [...]        # float64[], rad
      velocities: [...]       # float64[], rad/s
      accelerations: [...]    # float64[], rad/s^2
      effort: []
      time_from_start: {sec: 0, nanosec: 0}   # builtin_interfaces/Duration (int32, uint32)

Units: ROS joint positions are radians (REP 103), so a trajectory in degrees
is converted explicitly (multiplied by pi/180, likewise its derivatives); the
caller is told (``info['converted']``). This is the only conversion splinetraj
makes.

Jerk: the message has no jerk field, so jerk is not exported. The
``joint_trajectory_controller`` of ``ros2_controllers`` interpolates between two
consecutive points that carry positions, velocities and accelerations with the
unique quintic polynomial matching all six values (its ``splines``
interpolation); the jerk the robot sees is that quintic's jerk.
:func:`joint_trajectory_state` reproduces that interpolation, and
:func:`reconstruction_error` compares it with the original trajectory.

The exported points are a uniform grid at the export rate plus every
breakpoint of the trajectory (where a cubic's jerk jumps). Between two
breakpoints a cubic or quintic segment is a polynomial of degree <= 5, which
the controller's quintic reproduces exactly (up to rounding); trigonometric
segments are reproduced with the error of quintic Hermite interpolation,
O(period**6) (e.g. 8e-14 rad for ``examples/two_joints.yaml`` planned as trig4, exported
at 100 Hz: docs/cli.md).
``time_from_start`` has nanosecond resolution: a breakpoint that is not a
whole number of nanoseconds lies up to 0.5 ns inside one quintic interval,
which adds about ``|jerk jump| * 0.5e-9 s * T**2 / 8`` (T: interval length) to
the position error, ~1e-10 rad at most for ordinary trajectories.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._validation import as_time_in_domain
from .exceptions import FileFormatError, InputError
from .io import UNITS, atomic_open, read_structured, sample_times
from .trajectory import Trajectory

__all__ = [
    "DEFAULT_TOLERANCE",
    "to_joint_trajectory",
    "joint_trajectory_state",
    "reconstruction_error",
    "reconstruction_report",
    "off_grid_breakpoints",
    "QUANTITIES",
    "write_joint_trajectory",
    "read_joint_trajectory",
    "check_joint_trajectory",
]

FloatArray = NDArray[np.float64]

#: Default bound on the position error of the controller-style reconstruction, rad
#: (a 20-bit encoder resolves 2*pi / 2**20 = 6e-6 rad).
DEFAULT_TOLERANCE = 1e-6

_NS = 1_000_000_000


def _duration(ns: int) -> dict[str, int]:
    sec, nanosec = divmod(int(ns), _NS)
    return {"sec": int(sec), "nanosec": int(nanosec)}


def _point_times_ns(
    trajectory: Trajectory, rate: float, include_breakpoints: bool, t0: float
) -> NDArray:
    """Point times as integer nanoseconds from `t0` (the start, or the time the
    remaining part starts), strictly increasing."""
    grid = sample_times(trajectory, rate, t0) - t0
    if include_breakpoints:
        later = trajectory.breakpoints[trajectory.breakpoints > t0]
        breaks = np.concatenate(([0.0], later - t0))
        # Drop grid times within 1 % of a period of a breakpoint (the breakpoint stays).
        j = np.clip(np.searchsorted(breaks, grid), 1, breaks.size - 1)
        gap = np.minimum(np.abs(grid - breaks[j - 1]), np.abs(breaks[j] - grid))
        near = gap < 0.01 / rate
        grid = np.union1d(grid[~near], breaks)
    ns = np.unique(np.rint(grid * 1e9).astype(np.int64))
    ns[-1] = min(ns[-1], int(math.floor((trajectory.t_end - t0) * 1e9)))
    return ns


def to_joint_trajectory(
    trajectory: Trajectory,
    rate: float,
    joint_names: Sequence[str],
    unit: str,
    *,
    include_breakpoints: bool = True,
    frame_id: str = "",
    from_time: float | None = None,
) -> dict[str, Any]:
    """A ``trajectory_msgs/msg/JointTrajectory`` (plain data, radians) sampling `trajectory`.

    Parameters
    ----------
    trajectory : Trajectory
    rate : float
        Export rate, Hz: points every ``1 / rate`` s from the start (plus the end).
    joint_names : sequence of str
        One per joint, as the controller knows them.
    unit : {'rad', 'deg'}
        The trajectory's position unit. ``'deg'`` is converted to radians
        (positions, velocities and accelerations times pi/180).
    include_breakpoints : bool
        Also put a point at every breakpoint, so that the controller's quintic
        never spans a breakpoint (exact for polynomial segments). Default True.
    frame_id : str
        ``header.frame_id``. The stamp is zero ("start now" for the controller).
    from_time : float, optional
        Export only the remaining part, from this time of the trajectory (s, in
        ``[t_0, t_n)``): points at ``from_time + k / rate`` (plus the later
        breakpoints and the end), ``time_from_start`` measured from `from_time`,
        the first point being the trajectory's state at `from_time`. For a
        controller that is already running the trajectory: the replacement
        starts where the robot is now. Default: the whole trajectory (from ``t_0``).

    Returns
    -------
    dict
        The message: ``header``, ``joint_names`` (list of str), ``points`` (list of
        dicts with ``positions``, ``velocities``, ``accelerations`` (lists of float,
        rad, rad/s, rad/s**2), ``effort`` (empty) and ``time_from_start``
        (``{'sec': int, 'nanosec': int}``, from the trajectory's start or from
        `from_time`)).

    Raises
    ------
    InputError
        Unknown unit, wrong number of joint names, non-positive rate, a
        `from_time` that is not finite.
    TimeDomainError
        `from_time` outside ``[t_0, t_n)``.

    Notes
    -----
    Times are rounded to whole nanoseconds and the trajectory is evaluated at
    the rounded times, so the message is self-consistent. Jerk is not exported
    (the message has no field for it); see the module docstring.

    Examples
    --------
    >>> from splinetraj import cubic_spline
    >>> traj = cubic_spline([0, 1], [[0.0], [90.0]])
    >>> msg = to_joint_trajectory(traj, 2, ["j1"], "deg")
    >>> [p["time_from_start"] for p in msg["points"]]
    [{'sec': 0, 'nanosec': 0}, {'sec': 0, 'nanosec': 500000000}, {'sec': 1, 'nanosec': 0}]
    >>> round(msg["points"][-1]["positions"][0], 12)  # 90 deg in rad
    1.570796326795
    >>> rest = to_joint_trajectory(traj, 2, ["j1"], "deg", from_time=0.25)  # the rest from 0.25 s
    >>> [p["time_from_start"]["nanosec"] for p in rest["points"]]
    [0, 500000000, 750000000]
    >>> rest["points"][0]["positions"][0] == math.radians(float(traj.evaluate(0.25)[0]))
    True
    """
    if unit not in UNITS:
        raise InputError(f"`unit` must be one of {UNITS}; got {unit!r}")
    if not (isinstance(rate, (int, float)) and math.isfinite(rate) and rate > 0):
        raise InputError(f"`rate` must be a finite number > 0 Hz; got {rate!r}")
    names = [str(n) for n in joint_names]
    if len(names) != trajectory.n_joints:
        raise InputError(
            f"`joint_names` must have one name per joint ({trajectory.n_joints}); got "
            f"{len(names)}: {names}"
        )
    if len(set(names)) != len(names):
        raise InputError(f"`joint_names` must be distinct; got {names}")
    t0 = trajectory.t_start if from_time is None else as_time_in_domain(
        from_time, "from_time", trajectory.t_start, trajectory.t_end
    )
    ns = _point_times_ns(trajectory, float(rate), include_breakpoints, t0)
    t = np.minimum(t0 + ns * 1e-9, trajectory.t_end)
    q, qd, qdd = trajectory.evaluate_all(t, 2)
    scale = math.pi / 180.0 if unit == "deg" else 1.0
    arrays = [np.asarray(a).reshape(t.size, -1) * scale for a in (q, qd, qdd)]
    pos, vel, acc = (a.tolist() for a in arrays)
    points = [
        {
            "positions": pos[k],
            "velocities": vel[k],
            "accelerations": acc[k],
            "effort": [],
            "time_from_start": _duration(ns[k]),
        }
        for k in range(t.size)
    ]
    return {
        "header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": str(frame_id)},
        "joint_names": names,
        "points": points,
    }


def _message_arrays(message: Mapping[str, Any]) -> tuple[FloatArray, FloatArray, FloatArray,
                                                         FloatArray]:
    points = message["points"]
    ns = np.array(
        [int(p["time_from_start"]["sec"]) * _NS + int(p["time_from_start"]["nanosec"])
         for p in points],
        dtype=np.int64,
    )
    t = ns.astype(np.float64) * 1e-9
    pos = np.array([p["positions"] for p in points], dtype=np.float64)
    vel = np.array([p["velocities"] for p in points], dtype=np.float64)
    acc = np.array([p["accelerations"] for p in points], dtype=np.float64)
    return t, pos, vel, acc


def joint_trajectory_state(
    message: Mapping[str, Any], t: ArrayLike
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Interpolate a JointTrajectory message as ROS 2's joint_trajectory_controller does.

    Between consecutive points ``a`` and ``b`` (``T = t_b - t_a``) each joint
    follows the quintic ``p(x) = sum_k c_k x**k``, ``x = t - t_a``, with

    * ``c0 = p_a``, ``c1 = v_a``, ``c2 = a_a / 2``,
    * ``c3 = (20 (p_b - p_a) - (8 v_b + 12 v_a) T - (3 a_a - a_b) T**2) / (2 T**3)``,
    * ``c4 = (30 (p_a - p_b) + (14 v_b + 16 v_a) T + (3 a_a - 2 a_b) T**2) / (2 T**4)``,
    * ``c5 = (12 (p_b - p_a) - 6 (v_b + v_a) T - (a_a - a_b) T**2) / (2 T**5)``,

    the polynomial matching position, velocity and acceleration at both
    points. After the last point the controller outputs the last point as
    given (position, velocity, acceleration; jerk 0 here). Before the first
    point the controller would interpolate from the robot's state when the
    message arrived; that state is unknown here, so the first point is
    returned (an export starts at ``time_from_start = 0``, so this is never
    reached).

    Parameters
    ----------
    message : mapping
        A JointTrajectory as plain data (see :func:`to_joint_trajectory`).
    t : float or (n_samples,) array
        Seconds from the start (``time_from_start`` scale).

    Returns
    -------
    (position, velocity, acceleration, jerk)
        Each ``(n_samples, n_joints)`` in the message's units (rad, rad/s, ...).

    Examples
    --------
    >>> msg = {"points": [
    ...     {"positions": [0.0], "velocities": [0.0], "accelerations": [0.0],
    ...      "time_from_start": {"sec": 0, "nanosec": 0}},
    ...     {"positions": [1.0], "velocities": [0.0], "accelerations": [0.0],
    ...      "time_from_start": {"sec": 1, "nanosec": 0}}]}
    >>> p, v, a, j = joint_trajectory_state(msg, [0.5])
    >>> float(p[0, 0]), float(v[0, 0])  # the minimum-jerk quintic 10s^3-15s^4+6s^5
    (0.5, 1.875)
    """
    tp, pos, vel, acc = _message_arrays(message)
    tt = np.atleast_1d(np.asarray(t, dtype=np.float64))
    n_pts = tp.size
    if n_pts == 1:
        zero = np.zeros((tt.size, pos.shape[1]))
        return np.repeat(pos, tt.size, axis=0), zero, zero.copy(), zero.copy()
    seg = np.clip(np.searchsorted(tp, tt, side="right") - 1, 0, n_pts - 2)
    ta, tb = tp[seg], tp[seg + 1]
    T = (tb - ta)[:, None]
    x = np.clip(tt - ta, 0.0, None)[:, None]
    pa, pb, va, vb, aa, ab = pos[seg], pos[seg + 1], vel[seg], vel[seg + 1], acc[seg], acc[seg + 1]
    T2, T3 = T * T, T * T * T
    c0, c1, c2 = pa, va, 0.5 * aa
    c3 = (20.0 * (pb - pa) - (8.0 * vb + 12.0 * va) * T - (3.0 * aa - ab) * T2) / (2.0 * T3)
    c4 = (30.0 * (pa - pb) + (14.0 * vb + 16.0 * va) * T + (3.0 * aa - 2.0 * ab) * T2) / (
        2.0 * T3 * T
    )
    c5 = (12.0 * (pb - pa) - 6.0 * (vb + va) * T - (aa - ab) * T2) / (2.0 * T3 * T2)
    p = c0 + x * (c1 + x * (c2 + x * (c3 + x * (c4 + x * c5))))
    v = c1 + x * (2.0 * c2 + x * (3.0 * c3 + x * (4.0 * c4 + x * 5.0 * c5)))
    a = 2.0 * c2 + x * (6.0 * c3 + x * (12.0 * c4 + x * 20.0 * c5))
    j = 6.0 * c3 + x * (24.0 * c4 + x * 60.0 * c5)
    after = (tt > tp[-1])[:, None]
    before = (tt < tp[0])[:, None]
    if after.any() or before.any():
        out = []
        for arr, first, last in ((p, pos[0], pos[-1]), (v, vel[0], vel[-1]),
                                 (a, acc[0], acc[-1])):
            out.append(np.where(after, last, np.where(before, first, arr)))
        p, v, a = out
        j = np.where(after | before, 0.0, j)
    return p, v, a, j


#: Quantities compared by `reconstruction_error`, with their units (rad/s**k).
QUANTITIES = (("position", "rad"), ("velocity", "rad/s"), ("acceleration", "rad/s^2"),
              ("jerk", "rad/s^3"))


def off_grid_breakpoints(trajectory: Trajectory, origin: float | None = None) -> FloatArray:
    """Interior breakpoints after `origin` (default the start; an export's `from_time`) that
    are not whole nanoseconds from it (s, absolute).

    ``time_from_start`` cannot hold them: the exported point lies up to 0.5 ns away,
    on one side of the knot, and the controller's quintic starting at a point placed
    just before the knot follows the next segment already (see
    :func:`reconstruction_error`).

    Examples
    --------
    >>> from splinetraj import cubic_spline
    >>> off_grid_breakpoints(cubic_spline([0.0, 0.5, 0.7123456784, 1.0], [0, 1, 0, 1])).tolist()
    [0.7123456784]
    """
    t0 = trajectory.t_start if origin is None else origin
    br = trajectory.breakpoints[1:-1]
    br = br[br > t0]
    rel = (br - t0) * 1e9
    return np.asarray(br[np.abs(rel - np.rint(rel)) > 1e-3])


def reconstruction_error(
    trajectory: Trajectory,
    message: Mapping[str, Any],
    unit: str,
    *,
    oversample: int = 8,
    from_time: float | None = None,
) -> dict[str, float]:
    """Largest difference between `trajectory` and the controller-style interpolation.

    Both are evaluated at `oversample` points inside every interval between
    consecutive message points (and at the points), in radians.

    Parameters
    ----------
    trajectory : Trajectory
    message : mapping
        From :func:`to_joint_trajectory` for this trajectory.
    unit : {'rad', 'deg'}
        The trajectory's unit (converted to rad for the comparison).
    oversample : int
        Evaluation points per interval (>= 1).
    from_time : float, optional
        The `from_time` the message was made with (its ``time_from_start`` counts
        from there); default: the trajectory's start.

    Returns
    -------
    dict
        ``'position'`` (rad), ``'velocity'`` (rad/s), ``'acceleration'`` (rad/s**2),
        ``'jerk'`` (rad/s**3): maximum absolute errors over all joints and times;
        ``'<quantity>_at_points'``: the same at the message points only (position,
        velocity and acceleration are the trajectory's own values there, so these are
        0; jerk is implied by the quintics); ``'<quantity>_off_grid'``: the largest
        error within 1 ns of a knot that is not a whole nanosecond
        (:func:`off_grid_breakpoints`; 0 if there is none) and
        ``'<quantity>_elsewhere'`` everywhere else; ``'off_grid_knots'``: how many such
        knots; ``'n_points'``: number of message points, ``'n_checked'``: evaluation
        times.

    Notes
    -----
    At a knot that falls between two nanoseconds the exported point is the rounded
    time. When that is up to 0.5 ns *before* the knot, the quintic from that point
    on is fitted to the next segment's data, so within those 0.5 ns the controller's
    jerk is the next segment's: the error there is the jump of the jerk at the knot
    (e.g. a cubic's). Position, velocity and acceleration stay continuous, so their
    errors there are ~``jump * 0.5 ns`` and below.

    Examples
    --------
    >>> from splinetraj import cubic_spline
    >>> traj = cubic_spline([0.0, 1.0, 2.5], [[0.0], [30.0], [10.0]])  # degrees
    >>> err = reconstruction_error(traj, to_joint_trajectory(traj, 50, ["j1"], "deg"), "deg")
    >>> err["position"] < 1e-12, int(err["n_points"]), err["position_at_points"]
    (True, 126, 0.0)
    """
    if unit not in UNITS:
        raise InputError(f"`unit` must be one of {UNITS}; got {unit!r}")
    if not isinstance(oversample, int) or oversample < 1:
        raise InputError(f"`oversample` must be an integer >= 1; got {oversample!r}")
    t0 = trajectory.t_start if from_time is None else as_time_in_domain(
        from_time, "from_time", trajectory.t_start, trajectory.t_end
    )
    tp = _message_arrays(message)[0]
    frac = np.arange(oversample) / oversample
    t_rel = np.append((tp[:-1, None] + np.diff(tp)[:, None] * frac[None, :]).ravel(), tp[-1])
    t_abs = np.minimum(t0 + t_rel, trajectory.t_end)
    scale = math.pi / 180.0 if unit == "deg" else 1.0
    ref = [np.asarray(a).reshape(t_abs.size, -1) * scale
           for a in trajectory.evaluate_all(t_abs, 3)]
    rec = joint_trajectory_state(message, t_rel)
    at_point = np.zeros(t_rel.size, dtype=bool)
    at_point[::oversample] = True
    off_abs = off_grid_breakpoints(trajectory, t0)
    off = off_abs - t0
    near = np.zeros(t_rel.size, dtype=bool)
    if off.size:  # within 1 ns of the nearest off-grid knot
        k = np.searchsorted(off, t_rel)
        below, above = off[np.maximum(k - 1, 0)], off[np.minimum(k, off.size - 1)]
        near = np.minimum(np.abs(t_rel - below), np.abs(t_rel - above)) <= 1e-9
    out: dict[str, float] = {}
    for (name, _), r, e in zip(QUANTITIES, ref, rec, strict=True):
        err = np.max(np.abs(r - e), axis=1)
        out[name] = float(err.max())
        out[f"{name}_at_points"] = float(err[at_point].max())
        out[f"{name}_off_grid"] = float(err[near].max()) if near.any() else 0.0
        out[f"{name}_elsewhere"] = float(err[~near].max())
    out["off_grid_knots"] = float(off.size)
    out["first_off_grid_knot"] = float(off_abs[0]) if off.size else math.nan
    out["n_points"] = float(tp.size)
    out["n_checked"] = float(t_rel.size)
    return out


def reconstruction_report(
    trajectory: Trajectory, err: Mapping[str, float], tolerance: float
) -> list[str]:
    """The lines ``splinetraj export-ros`` prints about `err` (:func:`reconstruction_error`):
    the largest errors (away from knots between two nanoseconds), that the points are
    exact, and what such a knot does (a jerk step up to 0.5 ns early: not an error of
    the export, so that it does not read as one).
    """
    n_off = int(err["off_grid_knots"])
    key = "_elsewhere" if n_off else ""
    where = f"{int(err['n_checked'])} times" + (
        f" (away from the {n_off} knot{'s' if n_off > 1 else ''} below)" if n_off else "")
    worst = ", ".join(f"{name} {err[name + key]:.3g} {unit}" for name, unit in QUANTITIES)
    at_points = ", ".join(f"{err[name + '_at_points']:.2g} {unit}" for name, unit in QUANTITIES[:3])
    lines = [
        f"controller-style quintic reconstruction, max error over {where}: {worst} "
        f"(tolerance {tolerance:g} rad, on position)",
        f"exact at the {int(err['n_points'])} points: positions, velocities and accelerations are "
        f"the trajectory's own values (to rounding: {at_points}); between them the quintics "
        "approximate it",
    ]
    if n_off:
        first = err["first_off_grid_knot"]
        lines.append(
            f"{n_off} knot{'s lie' if n_off > 1 else ' lies'} between two nanoseconds "
            f"(e.g. t = {first!r} s; time_from_start counts whole ns): from the rounded point "
            "to the knot (< 0.5 ns) the controller already follows the next segment, so its "
            f"jerk differs by up to {err['jerk_off_grid']:.3g} rad/s^3 there (position "
            f"{err['position_off_grid']:.2g} rad): a jerk step up to 0.5 ns early, not an error "
            "of the export"
        )
    return lines


def _yaml_float(x: float) -> str:
    """A float as YAML 1.1 reads it back exactly (PyYAML's rule: exponent needs a dot)."""
    r = repr(float(x))
    if "e" in r and "." not in r:
        r = r.replace("e", ".0e")
    return r


def _yaml_point(p: Mapping[str, Any]) -> str:
    def seq(vals: Sequence[float]) -> str:
        return "[" + ", ".join(_yaml_float(v) for v in vals) + "]"

    tfs = p["time_from_start"]
    return (
        f"- positions: {seq(p['positions'])}\n"
        f"  velocities: {seq(p['velocities'])}\n"
        f"  accelerations: {seq(p['accelerations'])}\n"
        f"  effort: {seq(p.get('effort', []))}\n"
        f"  time_from_start: {{sec: {int(tfs['sec'])}, nanosec: {int(tfs['nanosec'])}}}\n"
    )


def write_joint_trajectory(
    path: str | os.PathLike[str], message: Mapping[str, Any], *, progress: bool = False
) -> None:
    """Write a JointTrajectory (plain data) as YAML (``.yaml``/``.yml``) or JSON, atomically.

    Points are written in chunks (a tqdm bar on stderr with `progress` when it
    takes over a second). Floats are written with :func:`repr`, so reading the
    file back gives the same doubles.

    Raises
    ------
    FileFormatError
        Another extension.
    """
    from .io import _progress

    p = Path(path)
    ext = p.suffix.lower()
    if ext not in (".json", ".yaml", ".yml"):
        raise FileFormatError(
            f"{p}: a ROS trajectory is written as .yaml or .json; got {p.suffix!r}"
        )
    points = message["points"]
    head = {k: v for k, v in message.items() if k != "points"}
    chunk = 5000
    with atomic_open(p, "w") as f, _progress(len(points), f"writing {p.name}", progress) as bar:
        if ext == ".json":
            f.write(json.dumps(head)[:-1] + (', "points": [' if head else '{"points": ['))
            for k in range(0, len(points), chunk):
                part = json.dumps(points[k : k + chunk])[1:-1]
                f.write(("," if k else "") + "\n" + part)
                bar.update(len(points[k : k + chunk]))
            f.write("\n]}\n")
        else:
            import yaml

            f.write(
                yaml.dump(head, Dumper=getattr(yaml, "CSafeDumper", yaml.SafeDumper),
                          sort_keys=False, default_flow_style=None, width=100)
            )
            f.write("points:\n" if points else "points: []\n")
            for k in range(0, len(points), chunk):
                f.write("".join(_yaml_point(q) for q in points[k : k + chunk]))
                bar.update(len(points[k : k + chunk]))


def read_joint_trajectory(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Read a JointTrajectory written by :func:`write_joint_trajectory` and check its fields.

    Raises
    ------
    FileFormatError
        Missing fields, wrong types or lengths, non-finite values, non-increasing
        ``time_from_start`` (see :func:`check_joint_trajectory`).
    """
    p = Path(path)
    msg = read_structured(p)
    check_joint_trajectory(msg, str(p))
    return msg


def check_joint_trajectory(message: Any, source: str = "message") -> None:
    """Check that `message` is a JointTrajectory as plain data that ROS would accept.

    ``joint_names``: distinct strings; every point: ``positions``, ``velocities``,
    ``accelerations``, one finite float per joint, ``effort`` empty or one per
    joint; ``time_from_start``: integer ``sec`` (int32, >= 0) and ``nanosec`` in
    ``[0, 1e9)``, strictly increasing.

    Raises
    ------
    FileFormatError
        The first field that breaks a rule, naming `source` and the field.
    """
    where = f"{source}: field"
    if not isinstance(message, Mapping) or "joint_names" not in message or (
        "points" not in message
    ):
        raise FileFormatError(f"{source}: expected a mapping with `joint_names` and `points`")
    names = message["joint_names"]
    if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
        raise FileFormatError(f"{where} `joint_names`: need a list of strings; got {names!r}")
    if len(set(names)) != len(names):
        raise FileFormatError(f"{where} `joint_names`: names must be distinct; got {names}")
    points = message["points"]
    if not isinstance(points, list):
        raise FileFormatError(f"{where} `points`: need a list; got {type(points).__name__}")
    n = len(names)
    last = -1
    for k, pt in enumerate(points):
        if not isinstance(pt, Mapping):
            raise FileFormatError(f"{where} `points[{k}]`: need a mapping")
        for key in ("positions", "velocities", "accelerations", "effort"):
            vals = pt.get(key, [] if key == "effort" else None)
            if key == "effort" and vals == []:
                continue
            if not isinstance(vals, list) or len(vals) != n or not all(
                isinstance(v, float) and math.isfinite(v) for v in vals
            ):
                raise FileFormatError(f"{where} `points[{k}].{key}`: need {n} finite floats")
        tfs = pt.get("time_from_start")
        sec = tfs.get("sec") if isinstance(tfs, Mapping) else None
        nsec = tfs.get("nanosec") if isinstance(tfs, Mapping) else None
        if not (type(sec) is int and type(nsec) is int and 0 <= sec < 2**31
                and 0 <= nsec < _NS):
            raise FileFormatError(f"{where} `points[{k}].time_from_start` is malformed")
        now = sec * _NS + nsec
        if now <= last:
            raise FileFormatError(
                f"{where} `points[{k}].time_from_start`: not after the previous point"
            )
        last = now
