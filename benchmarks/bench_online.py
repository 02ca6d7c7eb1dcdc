"""Online replanning: latency of ``replace_via_point``, per-tick cost of the stream, and
ruckig's ``Ruckig.calculate`` on a comparable 7-joint state-to-state problem, in one run.

* Latency: many random requests on a random 8-knot cubic trajectory (random via
  point, random new position, ``now`` either before ``t_{i-1}`` or between
  ``t_{i-1}`` and ``t_i``), for 1 and 7 joints, orders 3 and 4, methods ``trig`` and
  ``quintic``, ``equalize`` off and on. Every request starts from the same base
  trajectory. Median and 99th percentile of single-call wall times.
* End to end: ``SetpointStream.request_replace`` (plan, build the new blocks'
  evaluation tables, publish), each request applied to the previous result.
* Evaluation of a replanned trajectory (several blocks) at sorted times, against the
  cubic it came from.
* Per tick: ``SetpointStream.tick()`` at 1 kHz over a whole 7-joint trajectory,
  before and after a replacement (the latter has polynomial and trigonometric blocks).
* ruckig: ``Ruckig(7).calculate(input, trajectory)`` for random current states
  (position, velocity, acceleration) to random target states with velocity,
  acceleration and jerk limits, i.e. the state-to-state problem a replanner
  solves when an obstacle appears.

BLAS threads are pinned to 1 (env vars before numpy is imported, and threadpoolctl
if present) so that no call on the measured path can wait for a thread pool. The
garbage collector is disabled during timed loops (as a real-time loop would do).

Run: ``python benchmarks/bench_online.py [--quick]``. Ratios are ours / ruckig
(> 1: slower than ruckig).
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import gc  # noqa: E402
import time  # noqa: E402
from contextlib import nullcontext  # noqa: E402

import numpy as np  # noqa: E402

from splinetraj import SetpointStream, cubic_spline, replace_via_point  # noqa: E402

try:  # optional: limit BLAS pools at run time too
    from threadpoolctl import threadpool_limits  # type: ignore[import-not-found]
except ImportError:  # pragma: no cover - optional
    threadpool_limits = None


def percentiles(samples_ns: list[int]) -> tuple[float, float]:
    a = np.asarray(samples_ns, dtype=float) / 1e3
    return float(np.median(a)), float(np.percentile(a, 99))


def random_requests(n: int, nj: int, seed: int) -> tuple[object, list[tuple]]:
    rng = np.random.default_rng(seed)
    times = np.cumsum(np.r_[0.0, rng.uniform(0.5, 1.5, 7)])
    traj = cubic_spline(times, rng.normal(size=(8, nj)))
    reqs = []
    for _ in range(n):
        i = int(rng.integers(1, 8))
        t_prev, t_i = times[i - 1], times[i]
        if rng.random() < 0.5:
            now = t_prev - 0.1
        else:
            now = t_prev + rng.uniform(0.0, 0.9) * (t_i - t_prev)
        pos = rng.normal(size=nj) if nj > 1 else float(rng.normal())
        reqs.append((i, pos, float(now)))
    return traj, reqs


def time_replace(nj: int, order: int, method: str, equalize: bool, n: int) -> tuple[float, float]:
    traj, reqs = random_requests(n, nj, seed=nj * 100 + order)
    for i, pos, now in reqs[:20]:  # warm caches and compiled kernels
        replace_via_point(traj, i, pos, now=now, order=order, method=method, equalize=equalize)
    out = []
    clock = time.perf_counter_ns
    gc.disable()
    try:
        for i, pos, now in reqs:
            t0 = clock()
            replace_via_point(traj, i, pos, now=now, order=order, method=method, equalize=equalize)
            out.append(clock() - t0)
    finally:
        gc.enable()
    return percentiles(out)


def time_requests(method: str, equalize: bool, n: int) -> tuple[float, float, int]:
    """End-to-end ``SetpointStream.request_replace`` (plan + build evaluation tables +
    publish), each request on the previous result (successive replacements), 7
    joints, order 4; the stream is not ticking so every valid request is accepted."""
    rng = np.random.default_rng(5)
    times = np.cumsum(np.r_[0.0, rng.uniform(0.5, 1.5, 7)])
    traj = cubic_spline(times, rng.normal(size=(8, 7)))
    stream = SetpointStream(traj, rate=1000)
    reqs = [(int(rng.integers(1, 8)), rng.normal(size=7)) for _ in range(n)]
    for i, pos in reqs[:20]:
        stream.request_replace(i, pos, method=method, equalize=equalize)
    out = []
    accepted = 0
    clock = time.perf_counter_ns
    gc.disable()
    try:
        for i, pos in reqs:
            t0 = clock()
            res = stream.request_replace(i, pos, method=method, equalize=equalize)
            out.append(clock() - t0)
            accepted += res.accepted
    finally:
        gc.enable()
    med, p99 = percentiles(out)
    return med, p99, accepted


def time_ticks(replanned: bool) -> tuple[float, float, int]:
    rng = np.random.default_rng(7)
    times = np.cumsum(np.r_[0.0, rng.uniform(0.5, 1.5, 7)])
    traj = cubic_spline(times, rng.normal(size=(8, 7)))
    if replanned:
        traj = replace_via_point(traj, 3, np.zeros(7), now=0.0, method="trig")
        traj = replace_via_point(traj, 5, np.ones(7), now=0.0, method="quintic")
    stream = SetpointStream(traj, rate=1000)
    out = []
    clock = time.perf_counter_ns
    tick = stream.tick
    gc.disable()
    try:
        for _ in range(stream.n_ticks):
            t0 = clock()
            tick()
            out.append(clock() - t0)
    finally:
        gc.enable()
    med, p99 = percentiles(out)
    return med, p99, len(out)


def time_ruckig(n: int) -> tuple[float, float, int]:
    from ruckig import InputParameter, Result, Ruckig, Trajectory

    dofs = 7
    rng = np.random.default_rng(11)
    otg = Ruckig(dofs)
    out_traj = Trajectory(dofs)
    vmax, amax, jmax = np.full(dofs, 2.0), np.full(dofs, 5.0), np.full(dofs, 50.0)
    problems = []
    for _ in range(n):
        inp = InputParameter(dofs)
        inp.current_position = rng.uniform(-1, 1, dofs).tolist()
        inp.current_velocity = rng.uniform(-1, 1, dofs).tolist()
        inp.current_acceleration = rng.uniform(-2, 2, dofs).tolist()
        inp.target_position = rng.uniform(-1, 1, dofs).tolist()
        inp.target_velocity = rng.uniform(-0.5, 0.5, dofs).tolist()
        inp.target_acceleration = rng.uniform(-1, 1, dofs).tolist()
        inp.max_velocity = vmax.tolist()
        inp.max_acceleration = amax.tolist()
        inp.max_jerk = jmax.tolist()
        problems.append(inp)
    for inp in problems[:20]:
        otg.calculate(inp, out_traj)
    out = []
    ok = 0
    clock = time.perf_counter_ns
    gc.disable()
    try:
        for inp in problems:
            t0 = clock()
            res = otg.calculate(inp, out_traj)
            out.append(clock() - t0)
            ok += res == Result.Working
    finally:
        gc.enable()
    med, p99 = percentiles(out)
    return med, p99, ok


def time_replanned_evaluation() -> list[tuple[str, float, float]]:
    """ns per sample of ``evaluate`` and ``evaluate_all(t, 3)`` at 1e5 sorted times: an
    8-knot 7-joint cubic, and the same replanned twice (a trig and a quintic window)."""
    rng = np.random.default_rng(0)
    cubic = cubic_spline(np.linspace(0.0, 7.0, 8), rng.normal(size=(8, 7)))
    once = replace_via_point(cubic, 3, rng.normal(size=7), now=1.0, method="trig", order=4)
    twice = replace_via_point(once, 5, rng.normal(size=7), now=3.5, method="quintic", order=4)
    t = np.linspace(0.0, 7.0, 100000)
    rows = []
    for name, traj in (("cubic", cubic), ("replanned twice", twice)):
        per = []
        for fn in (lambda traj=traj: traj.evaluate(t), lambda traj=traj: traj.evaluate_all(t, 3)):
            fn()
            ts = []
            for _ in range(15):
                t0 = time.perf_counter()
                fn()
                ts.append(time.perf_counter() - t0)
            per.append(float(np.median(ts)) / t.size * 1e9)
        rows.append((name, per[0], per[1]))
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer requests (smoke run)")
    args = parser.parse_args(argv)
    n_fast = 300 if args.quick else 3000
    n_slow = 60 if args.quick else 400  # the trig method without equalize (see below)
    limits = threadpool_limits(1) if threadpool_limits is not None else nullcontext()
    with limits:
        rk_med, rk_p99, rk_ok = time_ruckig(n_fast)
        print(f"# ruckig {__import__('ruckig').__version__}: Ruckig(7).calculate, "
              f"{n_fast} random state-to-state problems ({rk_ok} Working): "
              f"median {rk_med:.1f} us, p99 {rk_p99:.1f} us")
        print("\n# replace_via_point latency (us), random requests")
        head = (f"{'joints':>6} {'order':>5} {'method':>8} {'equalize':>8} {'n':>5} "
                f"{'median':>9} {'p99':>9} {'med/ruckig':>10} {'p99/ruckig':>10}")
        print(head)
        for nj in (1, 7):
            for order in (3, 4):
                for method in ("quintic", "trig"):
                    for equalize in (False, True):
                        n = n_slow if (method == "trig" and not equalize) else n_fast
                        med, p99 = time_replace(nj, order, method, equalize, n)
                        print(f"{nj:>6} {order:>5} {method:>8} {str(equalize):>8} {n:>5} "
                              f"{med:>9.1f} {p99:>9.1f} {med / rk_med:>10.2f} "
                              f"{p99 / rk_p99:>10.2f}")
        print("\n# SetpointStream.request_replace end to end, successive, 7 joints, order 4 (us)")
        for method in ("quintic", "trig"):
            for equalize in (False, True):
                n = n_slow if (method == "trig" and not equalize) else n_fast // 3
                med, p99, acc = time_requests(method, equalize, n)
                print(f"{method:>8} equalize={str(equalize):<5}: {n} requests ({acc} accepted), "
                      f"median {med:.1f} us, p99 {p99:.1f} us, median/ruckig {med / rk_med:.2f}")
        print("\n# Evaluating a replanned trajectory, 7 joints, 1e5 sorted samples (ns/sample)")
        for name, pos, allv in time_replanned_evaluation():
            print(f"{name:>16}: position {pos:.1f}, evaluate_all(3) {allv:.1f}")
        print("\n# SetpointStream.tick() at 1 kHz, 7 joints (us)")
        for replanned in (False, True):
            med, p99, n = time_ticks(replanned)
            what = "cubic + trig + quintic windows" if replanned else "cubic"
            print(f"{what:>32}: {n} ticks, median {med:.2f} us, p99 {p99:.2f} us, "
                  f"median/ruckig-calculate {med / rk_med:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
