"""Limit-respecting splines vs TOPP-RA's time-optimal parametrisation, side by side.

Random 7-joint via-point sets (5 and 10 points, uniform in the inner 90 % of the
Franka Panda's joint ranges) with the Panda's published velocity and acceleration
limits (and, for splinetraj, its jerk limits too):

* TOPP-RA (``toppra``): ``SplineInterpolator`` path through the points
  (``bc_type='clamped'``, path parameter = normalised cumulative max-joint chord),
  ``JointVelocityConstraint`` + ``JointAccelerationConstraint``, algorithm
  ``TOPPRA`` with ``ParametrizeConstAccel``, from rest to rest. Its acceleration
  is piecewise constant, so its jerk is unbounded (reported as finite
  differences at 1 kHz); TOPP-RA meets its constraints on its grid, so its
  result is also sampled at 1 kHz and the worst ratio reported.
* TOPP-RA on *our* path: the same, with the path parameter at our knot times, so
  that the geometric path is the one of our cubic (a clamped cubic in s through
  the same points at the same parameter values): the time-optimal reference for
  exactly the path we follow.
* splinetraj: ``scale_to_limits(..., method='per_interval', shrink=True)`` from a
  rough initial timing (max joint displacement / max velocity per interval), for
  the clamped cubic (v=0 at both ends), the cubic with zero end accelerations by
  quintic ends or by the paper's two extra knots (acceleration continuous from
  rest: the jerk is bounded everywhere, including the start and the stop), and -
  when ``trig_spline`` is available - trigonometric splines: order 4 (jerk
  continuous) with minimum-jerk knot derivatives (``optimize_with`` 'equal', the
  default, and 'actual') and minimum-acceleration ones ('actual'), and order 3
  with minimum-acceleration ones (jerk bounded, not continuous). The default
  (polished) search and ``polish=False`` (the fixed-point iteration alone) run
  side by side. Every result is checked exactly (``check_limits``) and at 1 kHz.

Ratios are durations ours / TOPP-RA's (chord path); < 1 would beat the
time-optimal reference. Planning times are wall-clock medians per trajectory.

Planning within the limits (``--min-time``, or ``--only-min-time``), on the same sets:

* ``min_time_spline`` (trig4, one free knot per interval, rest to rest, velocity,
  acceleration, jerk limits and the joint range) against TOPP-RA (as above) and, when
  ``pydrake`` is importable, Drake's ``KinematicTrajectoryOptimization`` (B-spline of
  order 6 with 32 control points, position, velocity, acceleration and jerk bounds,
  via points at chord-proportional path parameters, rest to rest, minimum duration,
  solved by Drake's default solver for the program); per set: the duration ratio to
  TOPP-RA, the planning time, the exact check, the largest 10 kHz sampled ratio and
  the samples outside the joint range; then, from a second pass over the same sets with
  timers, where ``min_time_spline``'s time goes (LP solves, the assembly of the rows,
  the extremes, the rest) and its steps and LPs per plan.

``--only-check``: the cost of ``check_limits`` itself (process time per call, median of
repeated calls) on typical trajectories (``min_time_spline`` results of the first 5- and
10-point sets, trigonometric splines of 10 and 20 segments and a cubic of 100 segments,
each scaled to the limits, and that cubic unscaled, with its many violations), with the
compiled extremes and, in the same run, with the numpy code they replaced (the protocol's
sampled search ``SegmentBlock.extremes`` for trigonometric blocks, ``_polynomial_extremes``
for cubics; the same bits).

Run: ``python benchmarks/bench_limits.py [--trials N] [--quick] [--min-time | --only-min-time
| --only-check] [--tolerance T]``.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from splinetraj import cubic_spline
from splinetraj.limits import Limits, check_limits, scale_to_limits
from splinetraj.robots import FRANKA_PANDA

QMIN = np.asarray(FRANKA_PANDA.min_position)
QMAX = np.asarray(FRANKA_PANDA.max_position)
VMAX = np.asarray(FRANKA_PANDA.max_velocity)
AMAX = np.asarray(FRANKA_PANDA.max_acceleration)
JMAX = np.asarray(FRANKA_PANDA.max_jerk)
LIM_VA = Limits(max_velocity=VMAX, max_acceleration=AMAX)
LIM_VAJ = Limits(max_velocity=VMAX, max_acceleration=AMAX, max_jerk=JMAX)


def toppra_plan(ss: np.ndarray, q: np.ndarray) -> tuple[float, float, dict[str, float]]:
    """TOPP-RA duration, planning time (s) and its worst sampled ratios at 1 kHz."""
    import toppra as ta
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    t0 = time.perf_counter()
    path = ta.SplineInterpolator(ss, q, bc_type="clamped")
    cons = [
        constraint.JointVelocityConstraint(np.stack([-VMAX, VMAX], axis=1)),
        constraint.JointAccelerationConstraint(np.stack([-AMAX, AMAX], axis=1)),
    ]
    inst = algo.TOPPRA(cons, path, parametrizer="ParametrizeConstAccel")
    traj = inst.compute_trajectory(0.0, 0.0)
    elapsed = time.perf_counter() - t0
    if traj is None:
        return float("nan"), elapsed, {}
    ts = np.arange(0.0, traj.duration, 1e-3)
    ts = np.append(ts, traj.duration)
    qd, qdd = traj(ts, 1), traj(ts, 2)
    jerk = np.diff(qdd, axis=0) / np.diff(ts)[:, None]
    pos = traj(ts, 0)
    return float(traj.duration), elapsed, {
        "v": float((np.abs(qd) / VMAX).max()),
        "a": float((np.abs(qdd) / AMAX).max()),
        "j_fd": float((np.abs(jerk) / JMAX).max()),
        "out_of_range": float(np.any((pos < QMIN) | (pos > QMAX))),
    }


def chord_parameter(q: np.ndarray) -> np.ndarray:
    d = np.abs(np.diff(q, axis=0)).max(axis=1)
    ss = np.concatenate([[0.0], np.cumsum(d)])
    return ss / ss[-1]


def initial_times(q: np.ndarray) -> np.ndarray:
    h = (np.abs(np.diff(q, axis=0)) / VMAX).max(axis=1)
    return np.concatenate([[0.0], np.cumsum(h)])


def variants() -> dict[str, tuple[Callable[[np.ndarray, np.ndarray], Any], Limits]]:
    out: dict[str, tuple[Callable[[np.ndarray, np.ndarray], Any], Limits]] = {
        "cubic v,a": (lambda t, q: cubic_spline(t, q), LIM_VA),
        "cubic v,a,j": (lambda t, q: cubic_spline(t, q), LIM_VAJ),
        "cubic quintic-ends a0=0 v,a,j": (
            lambda t, q: cubic_spline(t, q, start_acceleration=0.0, end_acceleration=0.0),
            LIM_VAJ,
        ),
    }
    out["cubic extra-knots a0=0 v,a,j"] = (
        lambda t, q: cubic_spline(t, q, start_acceleration=0.0, end_acceleration=0.0,
                                  acceleration_method="extra_knots"),
        LIM_VAJ,
    )
    try:
        from splinetraj.trig import trig_spline

        out["trig4 min-jerk v,a,j"] = (
            lambda t, q: trig_spline(t, q, order=4, optimize_with="equal"), LIM_VAJ)
        out["trig4 min-jerk actual v,a,j"] = (
            lambda t, q: trig_spline(t, q, order=4, optimize_with="actual"),
            LIM_VAJ,
        )
        out["trig4 min-acc actual v,a,j"] = (
            lambda t, q: trig_spline(t, q, order=4, objective="min_acceleration",
                                     optimize_with="actual"),
            LIM_VAJ,
        )
        out["trig3 min-acc v,a,j"] = (
            lambda t, q: trig_spline(t, q, order=3, objective="min_acceleration",
                                     optimize_with="equal"),
            LIM_VAJ,
        )
    except ImportError:
        pass
    return out


def sampled_ratio(traj: Any, lim: Limits) -> float:
    s = traj.sample(rate=1000.0)
    worst = max(float((np.abs(s.velocity) / VMAX).max()),
                float((np.abs(s.acceleration) / AMAX).max()))
    if lim.max_jerk is not None:
        worst = max(worst, float((np.abs(s.jerk) / JMAX).max()))
    return worst


def run(n_points: int, trials: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    lo = QMIN + 0.05 * (QMAX - QMIN)
    hi = QMAX - 0.05 * (QMAX - QMIN)
    names = list(variants())
    rows: dict[str, dict[str, list[float]]] = {
        k: {"ratio": [], "ratio_same": [], "time": [], "check": [], "kHz": [], "range": [],
            "uniform_ratio": [], "jerk_use": [], "step_jerk": [], "fixed_ratio": [],
            "fixed_time": []}
        for k in names
    }
    ref_time: list[float] = []
    ref_dur: list[float] = []
    ref_stats: list[dict[str, float]] = []
    for _ in range(trials):
        q = rng.uniform(lo, hi, (n_points, 7))
        dur_ref, t_ref, stats = toppra_plan(chord_parameter(q), q)
        ref_time.append(t_ref)
        ref_dur.append(dur_ref)
        ref_stats.append(stats)
        t_init = initial_times(q)
        for name, (make, lim) in variants().items():
            t0 = time.perf_counter()
            traj = scale_to_limits(make(t_init, q), lim, method="per_interval", shrink=True)
            elapsed = time.perf_counter() - t0
            rep = check_limits(traj, lim)
            t0 = time.perf_counter()
            fixed = scale_to_limits(make(t_init, q), lim, method="per_interval", shrink=True,
                                    polish=False)
            elapsed_fixed = time.perf_counter() - t0
            same, _, _ = toppra_plan(traj.knot_times / traj.duration, q)
            uni = scale_to_limits(make(t_init, q), lim, shrink=True)
            r = rows[name]
            r["ratio"].append(traj.duration / dur_ref)
            r["ratio_same"].append(traj.duration / same)
            r["uniform_ratio"].append(uni.duration / dur_ref)
            r["time"].append(elapsed)
            r["fixed_ratio"].append(fixed.duration / dur_ref)
            r["fixed_time"].append(elapsed_fixed)
            r["check"].append(rep.max_ratio())
            r["kHz"].append(sampled_ratio(traj, lim))
            pos = traj.sample(rate=1000.0).position
            r["range"].append(float(np.any((pos < QMIN) | (pos > QMAX))))
            r["jerk_use"].append(check_limits(traj, LIM_VAJ).max_ratio("jerk"))
            # what a 1 kHz controller sees at the start and stop from and to rest: an
            # acceleration step a(t_0) within one period (finite-difference jerk)
            ends = np.abs(np.stack([traj.evaluate(traj.t_start, 2), traj.evaluate(traj.t_end, 2)]))
            r["step_jerk"].append(float((ends / 1e-3 / JMAX).max()))
    print(f"\n## {n_points} via points, {trials} random sets (7 joints, Panda limits)")
    print(f"TOPP-RA: median duration {np.median(ref_dur):.3f} s, median planning "
          f"{np.median(ref_time) * 1e3:.1f} ms; worst 1 kHz ratio v "
          f"{max(s['v'] for s in ref_stats):.4f}, a {max(s['a'] for s in ref_stats):.4f}; "
          f"finite-difference jerk / Panda jerk limit: median "
          f"{np.median([s['j_fd'] for s in ref_stats]):.1f}x; leaves joint range in "
          f"{int(sum(s['out_of_range'] for s in ref_stats))}/{trials}")
    head = (f"{'splinetraj variant':<32}{'ratio med':>10}{'p90':>7}{'max':>7}{'<=1.3':>7}"
            f"{'no-polish':>10}{'p90':>7}{'max':>7}{'gain':>7}"
            f"{'same-path':>10}{'uniform':>9}{'plan ms':>9}{'p90':>6}{'np ms':>7}"
            f"{'check':>8}{'1kHz':>8}{'j-use':>7}{'step-j':>8}{'range':>7}")
    print(head)
    for name in names:
        r = rows[name]
        ratio = np.array(r["ratio"])
        fixed = np.array(r["fixed_ratio"])
        print(f"{name:<32}{np.median(ratio):>10.3f}{np.percentile(ratio, 90):>7.3f}"
              f"{ratio.max():>7.3f}{np.mean(ratio <= 1.3) * 100:>6.0f}%"
              f"{np.median(fixed):>10.3f}{np.percentile(fixed, 90):>7.3f}{fixed.max():>7.3f}"
              f"{np.median(ratio / fixed):>7.3f}"
              f"{np.median(r['ratio_same']):>10.3f}{np.median(r['uniform_ratio']):>9.3f}"
              f"{np.median(r['time']) * 1e3:>9.1f}{np.percentile(r['time'], 90) * 1e3:>6.0f}"
              f"{np.median(r['fixed_time']) * 1e3:>7.1f}{max(r['check']):>8.4f}"
              f"{max(r['kHz']):>8.4f}{max(r['jerk_use']):>7.3f}{np.median(r['step_jerk']):>8.2f}"
              f"{int(sum(r['range'])):>4}/{trials}")


LIM_ALL = Limits(min_position=QMIN, max_position=QMAX, max_velocity=VMAX,
                 max_acceleration=AMAX, max_jerk=JMAX)


def drake_plan(q: np.ndarray, control_points: int = 32) -> tuple[float, float, dict[str, float]]:
    """Drake KinematicTrajectoryOptimization: duration, planning time, sampled checks."""
    from pydrake.planning import KinematicTrajectoryOptimization
    from pydrake.solvers import Solve
    from pydrake.trajectories import BsplineTrajectory

    t0 = time.perf_counter()
    n_j = q.shape[1]
    ss = chord_parameter(q)
    opt = KinematicTrajectoryOptimization(n_j, control_points, spline_order=6)
    prog = opt.get_mutable_prog()
    opt.AddDurationCost(1.0)
    opt.AddPositionBounds(QMIN, QMAX)
    opt.AddVelocityBounds(-VMAX, VMAX)
    opt.AddAccelerationBounds(-AMAX, AMAX)
    opt.AddJerkBounds(-JMAX, JMAX)
    opt.AddDurationConstraint(0.05, 100.0)
    zero = np.zeros(n_j)
    for s_k, q_k in zip(ss, q, strict=True):
        opt.AddPathPositionConstraint(q_k, q_k, float(s_k))
    for s_k in (0.0, 1.0):
        opt.AddPathVelocityConstraint(zero, zero, s_k)
        opt.AddPathAccelerationConstraint(zero, zero, s_k)
    # initial guess: control points along the chord path, duration from the velocity limits
    guess_cp = np.stack([np.interp(np.linspace(0, 1, control_points), ss, q[:, j])
                         for j in range(n_j)])
    guess = BsplineTrajectory(opt.basis(), [guess_cp[:, [k]] for k in range(control_points)])
    opt.SetInitialGuess(guess)
    prog.SetInitialGuess(opt.duration(), float(initial_times(q)[-1]) * 2.0)
    result = Solve(prog)
    elapsed = time.perf_counter() - t0
    if not result.is_success():
        return float("nan"), elapsed, {}
    traj = opt.ReconstructTrajectory(result)
    dur = traj.end_time() - traj.start_time()
    ts = np.linspace(traj.start_time(), traj.end_time(), max(int(dur * 1e4), 2))
    pos = np.stack([traj.value(t).ravel() for t in ts[::10]])
    d1 = traj.MakeDerivative(1)
    d2 = traj.MakeDerivative(2)
    d3 = traj.MakeDerivative(3)
    sub = ts[::10]
    v = np.stack([d1.value(t).ravel() for t in sub])
    a = np.stack([d2.value(t).ravel() for t in sub])
    j = np.stack([d3.value(t).ravel() for t in sub])
    return float(dur), elapsed, {
        "v": float((np.abs(v) / VMAX).max()), "a": float((np.abs(a) / AMAX).max()),
        "j": float((np.abs(j) / JMAX).max()),
        "out_of_range": float(np.any((pos < QMIN) | (pos > QMAX))),
    }


def sampled_all(traj: Any, rate: float = 1e4) -> tuple[float, int]:
    """Largest sampled ratio of velocity..jerk to the Panda limits at `rate` Hz, and the
    number of samples outside the joint range."""
    s = traj.sample(rate=rate)
    worst = max(float((np.abs(s.velocity) / VMAX).max()),
                float((np.abs(s.acceleration) / AMAX).max()),
                float((np.abs(s.jerk) / JMAX).max()))
    outside = int(np.count_nonzero((s.position < QMIN) | (s.position > QMAX)))
    return worst, outside


def run_min_time(n_points: int, trials: int, seed: int, with_drake: bool,
                 options: dict[str, Any]) -> None:
    from splinetraj import min_time_spline

    rng = np.random.default_rng(seed)
    lo = QMIN + 0.05 * (QMAX - QMIN)
    hi = QMAX - 0.05 * (QMAX - QMIN)
    rows: dict[str, list[float]] = {k: [] for k in (
        "ratio", "time", "ref_time", "check", "ok", "kHz", "outside", "drake_ratio",
        "drake_time", "drake_fail", "drake_j", "drake_range", "ref_dur")}
    sets = []
    for _ in range(trials):
        q = rng.uniform(lo, hi, (n_points, 7))
        sets.append(q)
        dur_ref, t_ref, _ = toppra_plan(chord_parameter(q), q)
        t0 = time.perf_counter()
        traj = min_time_spline(q, LIM_ALL, **options)
        elapsed = time.perf_counter() - t0
        rep = check_limits(traj, LIM_ALL)
        worst, outside = sampled_all(traj)
        rows["ratio"].append(traj.duration / dur_ref)
        rows["ref_dur"].append(dur_ref)
        rows["time"].append(elapsed)
        rows["ref_time"].append(t_ref)
        rows["check"].append(rep.max_ratio())
        rows["ok"].append(float(rep.ok))
        rows["kHz"].append(worst)
        rows["outside"].append(outside)
        if with_drake:
            dur_d, t_d, st = drake_plan(q)
            rows["drake_ratio"].append(dur_d / dur_ref)
            rows["drake_time"].append(t_d)
            rows["drake_fail"].append(float(not np.isfinite(dur_d)))
            rows["drake_j"].append(st.get("j", float("nan")))
            rows["drake_range"].append(st.get("out_of_range", float("nan")))
    r = rows
    ratio = np.array(r["ratio"])
    print(f"\n## planning within the limits: {n_points} via points, {trials} sets "
          f"(TOPP-RA median duration {np.median(r['ref_dur']):.3f} s)")
    print(f"{'planner':<34}{'ratio med':>10}{'p90':>7}{'min':>7}{'max':>7}{'plan ms':>9}"
          f"{'p90':>7}{'exact ok':>9}{'10kHz max':>11}{'outside':>9}")
    print(f"{'TOPP-RA (v, a; jerk unbounded)':<34}{1.0:>10.3f}{1.0:>7.3f}{1.0:>7.3f}{1.0:>7.3f}"
          f"{np.median(r['ref_time']) * 1e3:>9.1f}{np.percentile(r['ref_time'], 90) * 1e3:>7.0f}"
          f"{'-':>9}{'-':>11}{'-':>9}")
    print(f"{'min_time_spline trig4 (v,a,j,range)':<34}{np.median(ratio):>10.3f}"
          f"{np.percentile(ratio, 90):>7.3f}{ratio.min():>7.3f}{ratio.max():>7.3f}"
          f"{np.median(r['time']) * 1e3:>9.1f}{np.percentile(r['time'], 90) * 1e3:>7.0f}"
          f"{int(sum(r['ok'])):>6}/{trials}{max(r['kHz']):>13.9f}{int(sum(r['outside'])):>9}")
    if with_drake:
        dr = np.array(r["drake_ratio"])
        good = np.isfinite(dr)
        if good.any():
            print(f"{'Drake KTO 32 cp (v,a,j,range)':<34}{np.median(dr[good]):>10.3f}"
                  f"{np.percentile(dr[good], 90):>7.3f}{dr[good].min():>7.3f}"
                  f"{dr[good].max():>7.3f}{np.median(r['drake_time']) * 1e3:>9.1f}"
                  f"{np.percentile(r['drake_time'], 90) * 1e3:>7.0f}"
                  f"{'-':>9}{np.nanmax(r['drake_j']):>11.4f}"
                  f"{int(np.nansum(r['drake_range'])):>9}")
        print(f"Drake: {int(sum(r['drake_fail']))}/{trials} solves failed; its 10kHz column is "
              "the largest sampled jerk ratio only (1 kHz grid for v, a), outside = sets")
    search_breakdown(sets, options)
    print("goals: ratio median <= 1.05, p90 <= 1.10; planning median <= TOPP-RA's: "
          f"{'met' if np.median(ratio) <= 1.05 else 'NOT met'} / "
          f"{'met' if np.percentile(ratio, 90) <= 1.10 else 'NOT met'} / "
          f"{'met' if np.median(r['time']) <= np.median(r['ref_time']) else 'NOT met'}")


def search_breakdown(sets: list[np.ndarray], options: dict[str, Any]) -> None:
    """Where min_time_spline's time goes: a second pass over the same sets with timers
    around the LPs (building the HiGHS model, its solves, the row generation's checks),
    the assembly of the rows and the extremes of the search (the
    rest: the start, the exact finish but its check_limits, bookkeeping); and the steps and
    LPs per plan."""
    from splinetraj import min_time_spline
    from splinetraj.trig import _row_lp, _slp
    from splinetraj.trig import min_time as _min_time

    lp = _row_lp.RowGenerationLP
    parts: dict[tuple[Any, str], str] = {
        (lp, "__init__"): "LPs", (lp, "add_candidates"): "LPs", (lp, "solve"): "LPs",
        (_slp.Search, "_rows"): "row assembly",
        (_slp.Search, "extremes"): "extremes",
        (_min_time, "check_limits"): "exact check",
    }
    spent = dict.fromkeys(parts.values(), 0.0)

    def timed(name: str, fn: Callable[..., Any]) -> Callable[..., Any]:
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            t0 = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                spent[name] += time.perf_counter() - t0
        return wrapper

    originals = {key: getattr(*key) for key in parts}
    steps, lps = [], []
    total = 0.0
    try:
        for (owner, attr), name in parts.items():
            setattr(owner, attr, timed(name, originals[owner, attr]))
        for q in sets:
            t0 = time.perf_counter()
            info = min_time_spline(q, LIM_ALL, **options).info["min_time"]
            total += time.perf_counter() - t0
            steps.append(info["iterations"])
            lps.append(info["lp_solves"])
    finally:
        for (owner, attr), fn in originals.items():
            setattr(owner, attr, fn)
    shares = ", ".join(f"{name} {100 * t / total:.0f} %" for name, t in spent.items())
    rest = 100 * (1 - sum(spent.values()) / total)
    print(f"min_time_spline per plan (median): {np.median(steps):.0f} steps, "
          f"{np.median(lps):.0f} LPs; time (second pass with timers, "
          f"{1e3 * total / len(sets):.0f} ms per plan): {shares}, rest {rest:.0f} %")


def check_cost(seed: int, repeats: int = 30) -> None:
    """check_limits per call on typical trajectories: the compiled extremes against the
    numpy code they replaced, in one run."""
    from unittest.mock import patch

    from splinetraj import min_time_spline, segments, trig_spline
    from splinetraj.segments import SegmentBlock
    from splinetraj.trig.block import TrigonometricBlock

    rng = np.random.default_rng(seed)
    lo, hi = QMIN + 0.05 * (QMAX - QMIN), QMAX - 0.05 * (QMAX - QMIN)
    cases = {}
    for n in (5, 10):
        traj = min_time_spline(rng.uniform(lo, hi, (n, 7)), LIM_ALL)
        cases[f"min_time_spline, {n} via points"] = traj
    for n in (10, 20):
        q = rng.uniform(lo, hi, (n + 1, 7))
        cases[f"trig4, {n} segments, scaled"] = scale_to_limits(
            trig_spline(np.arange(n + 1.0), q, order=4), LIM_VAJ, shrink=True)
    q = rng.uniform(lo, hi, (101, 7))
    cubic = cubic_spline(np.cumsum(np.r_[0.0, rng.uniform(0.5, 1.5, 100)]), q)
    cases["cubic, 100 segments, scaled"] = scale_to_limits(cubic, LIM_VAJ, shrink=True)
    cases["cubic, 100 segments, unscaled"] = cubic

    def per_call(traj: Any) -> tuple[float, int]:
        rep = check_limits(traj, LIM_ALL)
        times = []
        for _ in range(repeats):
            t0 = time.process_time()
            check_limits(traj, LIM_ALL)
            times.append(time.process_time() - t0)
        return 1e3 * float(np.median(times)), len(rep.violations)

    print(f"\n## check_limits per call (process time, median of {repeats}; Panda limits "
          "with the joint range)")
    print(f"{'trajectory':<34}{'segments':>9}{'violations':>11}{'ms':>9}{'numpy ms':>10}")
    for name, traj in cases.items():
        fast, n_viol = per_call(traj)
        with patch.object(TrigonometricBlock, "extremes", SegmentBlock.extremes), \
                patch.object(segments, "_cubic_extremes", lambda *args: None):
            slow, _ = per_call(traj)
        print(f"{name:<34}{traj.n_segments:>9}{n_viol:>11}{fast:>9.2f}{slow:>10.2f}")
    print("numpy ms: the same check with the numpy extremes the compiled kernels replace "
          "(trigonometric: the protocol's sampled search; cubic: _polynomial_extremes)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=20)
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--quick", action="store_true", help="5 trials")
    ap.add_argument("--min-time", action="store_true",
                    help="also plan within the limits (min_time_spline vs TOPP-RA, Drake)")
    ap.add_argument("--only-min-time", action="store_true",
                    help="only the planning-within-limits comparison")
    ap.add_argument("--tolerance", type=float, default=None,
                    help="min_time_spline's tolerance (default: the library's)")
    ap.add_argument("--only-check", action="store_true",
                    help="only the cost of check_limits itself")
    args = ap.parse_args()
    if args.only_check:
        check_cost(args.seed)
        return
    import toppra as ta

    ta.setup_logging("WARNING")
    trials = 5 if args.quick else args.trials
    if args.min_time or args.only_min_time:
        try:
            import pydrake  # noqa: F401

            with_drake = True
        except ImportError:
            with_drake = False
            print("pydrake is not importable: Drake's KinematicTrajectoryOptimization skipped")
        for n in (5, 10):
            run_min_time(n, trials, args.seed + n, with_drake,
                         {} if args.tolerance is None else {"tolerance": args.tolerance})
        if args.only_min_time:
            return
    print("columns: ratio = duration ours / TOPP-RA (chord path): median, 90th percentile, "
          "max, share <= 1.3; no-polish = the same with polish=False (the fixed-point "
          "iteration alone; median, p90, max); gain = median of ours / no-polish; "
          "same-path = ours / TOPP-RA on our own path; uniform = "
          "uniform scaling of the initial timing / TOPP-RA; plan ms = median and p90 "
          "planning time of ours, np ms = median with polish=False; check = largest "
          "exact limit ratio of ours; 1kHz = largest sampled "
          "ratio; j-use = largest jerk / Panda jerk limit; step-j = median over sets of the "
          "acceleration step at start/stop seen by a 1 kHz controller, |a(t_0)| / 1 ms / "
          "jerk limit (0 when the acceleration starts at 0); range = sets leaving the joint "
          "range")
    for n in (5, 10):
        run(n, trials, args.seed + n)


if __name__ == "__main__":
    main()
