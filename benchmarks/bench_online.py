"""Online replanning against ruckig, in one run: ``Replanner.replace``, the convenient
``replace_via_point``, ``SetpointStream.request_replace`` and ``tick()``, each timed
interleaved with ``ruckig.Ruckig(7).calculate`` on the same state and target.

* The same problem: for every replacement request (random via point, random new
  position, ``now`` before the window or inside it), ruckig gets the trajectory's state
  at the window's start (position, velocity, acceleration) and, as its target, the new
  knot's position, velocity and acceleration from our result, with velocity,
  acceleration and jerk limits at twice the trajectory's peaks (so that its problems
  are solvable; doubled until ruckig accepts the problem). Each request is timed right
  after ruckig's call on it, so both see the same machine load; ratios are of medians
  and of 99th percentiles (ours / ruckig; > 1: slower than ruckig).
* ``Replanner.replace``: 7 joints, orders 3 and 4, methods trig and quintic, ``now``
  before ``t_{i-1}`` and inside ``(t_{i-1}, t_i)``, one replanner made per case (ruckig's
  ``Ruckig(dofs)`` pattern), on a 10-knot and a 500-knot cubic (length scaling, also
  with the two lengths' calls alternating in one loop). Each result is dropped before
  the next request, as a control loop replaces its trajectory (a replanner then
  refills the buffers of results nobody holds any more); a variant keeps every
  result (new buffers per request);
  then the same plus the first ``state()`` in the new window (what a control loop pays
  before its first setpoint from it: a trigonometric block builds its derivative
  tables on first use), and with limits that the window meets (the exact bound search
  of every request, no stretch) and limits that force a stretch (the search).
* ``replace_via_point``: the convenient call (a replanner made per call).
* ``replace_via_point`` on a trajectory it has not seen (nothing kept) and on its own
  last result (successive calls: the look-ups carried).
* ``SetpointStream.request_replace`` end to end (plan, warm the new tables, publish;
  successive replacements while the stream ticks), against bare ``Replanner.replace``
  on the same requests and trajectories (by a replanner moved on to each of its
  results, as the stream's is).
* ``SetpointStream.tick()`` at 1 kHz over a 7-joint trajectory, plain and replanned.
* Evaluation of a replanned trajectory at sorted times, against the cubic it came from.

BLAS pools are pinned to one thread; the garbage collector is off in timed loops (as a
real-time loop would do). Run: ``python benchmarks/bench_online.py [--quick]``.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import gc  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable  # noqa: E402
from contextlib import nullcontext  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402

from splinetraj import (  # noqa: E402
    Limits,
    Replanner,
    SetpointStream,
    cubic_spline,
    replace_via_point,
)

try:  # optional: limit BLAS pools at run time too
    from threadpoolctl import threadpool_limits  # type: ignore[import-not-found]
except ImportError:  # pragma: no cover - optional
    threadpool_limits = None

NJ = 7
CLOCK = time.perf_counter_ns


def trajectory(n_knots: int, seed: int) -> Any:
    rng = np.random.default_rng(seed)
    times = np.cumsum(np.r_[0.0, rng.uniform(0.5, 1.5, n_knots - 1)])
    return cubic_spline(times, rng.normal(size=(n_knots, NJ)))


def requests(traj: Any, n: int, inside: bool, seed: int) -> list[tuple[int, Any, float]]:
    """Random replacements: knot, new position, `now` before or inside the window (of
    `traj`'s knots, or of the knot times `traj`)."""
    rng = np.random.default_rng(seed)
    times = traj if isinstance(traj, np.ndarray) else traj.knot_times
    out = []
    for _ in range(n):
        i = int(rng.integers(1, times.size))
        if inside:
            now = times[i - 1] + rng.uniform(0.05, 0.9) * (times[i] - times[i - 1])
        else:
            now = times[i - 1] - rng.uniform(0.0, 0.2)
        out.append((i, rng.normal(size=NJ), float(now)))
    return out


class Ruckig:
    """``Ruckig(7).calculate`` on the problem of each of our replacements."""

    def __init__(self, traj: Any) -> None:
        import ruckig

        self._mod = ruckig
        self.version = ruckig.__version__
        self.otg = ruckig.Ruckig(NJ)
        self.out = ruckig.Trajectory(NJ)
        t = np.linspace(traj.t_start, traj.t_end, 4001)
        self.peaks = [np.abs(traj.evaluate(t, r)).max(axis=0) for r in (1, 2, 3)]
        self.working = 0
        self.total = 0
        self.refused = 0

    def problem(self, old: Any, new: Any) -> Any:
        start = new.info["window"][0]
        state = old.state(start, 2)
        kd = new.info["knot_derivatives"]
        inp = self._mod.InputParameter(NJ)
        inp.current_position = state[0].tolist()
        inp.current_velocity = state[1].tolist()
        inp.current_acceleration = state[2].tolist()
        inp.target_position = kd[0].tolist()
        inp.target_velocity = kd[1].tolist()
        inp.target_acceleration = kd[2].tolist()
        vmax = 2.0 * np.maximum(self.peaks[0], np.maximum(np.abs(state[1]), np.abs(kd[1])))
        amax = 2.0 * np.maximum(self.peaks[1], np.maximum(np.abs(state[2]), np.abs(kd[2])))
        jmax = 2.0 * self.peaks[2]
        for _ in range(20):  # widen the limits until ruckig accepts the problem
            inp.max_velocity = vmax.tolist()
            inp.max_acceleration = amax.tolist()
            inp.max_jerk = jmax.tolist()
            try:
                self.otg.calculate(inp, self.out)
                return inp
            except self._mod.RuckigError:
                vmax, amax, jmax = 2.0 * vmax, 2.0 * amax, 2.0 * jmax
        # Successive random replacements can reach states (e.g. accelerations of 1e6
        # next to limits of 1e11) that ruckig refuses at any limits: no peer time for
        # this request (counted, and left out of ruckig's statistics).
        self.refused += 1
        return None

    def calculate(self, inp: Any) -> int:
        return self.otg.calculate(inp, self.out)


def paired(ours: Callable[[Any], Any], args: list[Any], rk: Ruckig, problems: list[Any]
           ) -> tuple[np.ndarray, np.ndarray]:
    """Each call of ours right after ruckig's on the same problem: (ours, ruckig) us."""
    a = np.empty(len(args))
    b = np.empty(len(args))
    ok = rk._mod.Result.Working
    gc.disable()
    try:
        for k, (arg, inp) in enumerate(zip(args, problems, strict=True)):
            t0 = CLOCK()
            res = rk.calculate(inp) if inp is not None else None
            t1 = CLOCK()
            ours(arg)
            t2 = CLOCK()
            b[k] = (t1 - t0) / 1e3 if inp is not None else np.nan
            a[k] = (t2 - t1) / 1e3
            rk.working += res == ok
            rk.total += 1
    finally:
        gc.enable()
    return a, b


def ratios(a: np.ndarray, b: np.ndarray) -> tuple[float, float, float, float, float, float]:
    ma, pa = float(np.median(a)), float(np.percentile(a, 99))
    mb, pb = float(np.nanmedian(b)), float(np.nanpercentile(b, 99))  # NaN: ruckig refused
    return ma, pa, mb, pb, ma / mb, pa / pb


def row(label: str, a: np.ndarray, b: np.ndarray) -> str:
    ma, pa, mb, pb, rm, rp = ratios(a, b)
    return (f"{label:<44} {ma:>8.2f} {pa:>8.2f} {mb:>8.2f} {pb:>8.2f} {rm:>7.2f} {rp:>7.2f}")


HEAD = (f"{'':<44} {'median':>8} {'p99':>8} {'ruckig':>8} {'r. p99':>8} {'med/r':>7} "
        f"{'p99/r':>7}")


def bench_replace(n_req: int) -> None:
    print("\n# Replanner.replace, 7 joints (us; ruckig: its calculate on the same problems)")
    print(HEAD)
    medians: dict[tuple[Any, ...], float] = {}
    for n_knots in (10, 500):
        base = trajectory(n_knots, seed=n_knots)
        rk = Ruckig(base)
        for method in ("trig", "quintic"):
            for order in (3, 4):
                for inside in (False, True):
                    planner = Replanner(base, order=order, method=method)
                    reqs = requests(base, n_req, inside, seed=order + 10 * inside)
                    # warm; each result is dropped once ruckig's problem is made from it
                    problems = [rk.problem(base, planner.replace(i, p, now=t))
                                for i, p, t in reqs]
                    a, b = paired(lambda r, pl=planner: pl.replace(r[0], r[1], now=r[2]), reqs,
                                  rk, problems)
                    where = "inside" if inside else "before"
                    print(row(f"{n_knots:>3} knots {method:>7} m={order} now {where}", a, b))
                    medians[(n_knots, method, order, inside)] = float(np.median(a))
        print(f"  (ruckig {rk.version}: {rk.working}/{rk.total} Working"
              + (f"; {rk.refused} problems refused at any limits)" if rk.refused else ")"))
    print("\n# Length scaling, Replanner.replace: 500 knots / 10 knots (ratio of medians in the "
          "rows above; then paired: the two calls alternate in one loop, each after a ruckig "
          "calculate, so both see the same load)")
    for method in ("trig", "quintic"):
        for order in (3, 4):
            for inside in (False, True):
                r = medians[(500, method, order, inside)] / medians[(10, method, order, inside)]
                ma, pa, mb, pb = _length_pair(method, order, inside, n_req)
                where = "inside" if inside else "before"
                print(f"  {method:>7} m={order} now {where}: rows {r:.2f}; paired {mb / ma:.2f} "
                      f"(median {ma:.2f} -> {mb:.2f} us), p99 {pb / pa:.2f}")
    print("  the same, paired, with the 500-knot requests on its first 10 knots only (what a "
          "request touches of that trajectory then fits in the caches as a 10-knot one's):")
    for method in ("trig", "quintic"):
        ma, pa, mb, pb = _length_pair(method, 4, True, n_req, spread=10)
        print(f"  {method:>7} m=4 now inside: paired {mb / ma:.2f} (median {ma:.2f} -> "
              f"{mb:.2f} us), p99 {pb / pa:.2f}")


def _length_pair(method: str, order: int, inside: bool, n_req: int, spread: int | None = None
                 ) -> tuple[float, float, float, float]:
    """Medians and p99s (us) of a 10-knot and a 500-knot replanner's calls, alternating
    (which goes first alternates too), each call right after a ruckig calculate; the
    500-knot requests on its first `spread` knots only, if given."""
    planners, reqs = [], []
    for n_knots in (10, 500):
        base = trajectory(n_knots, seed=n_knots)
        planner = Replanner(base, order=order, method=method)
        rq = requests(base if spread is None else base.knot_times[:spread], n_req, inside,
                      seed=order + 10 * inside)
        for i, p, t in rq:  # warm
            planner.replace(i, p, now=t)
        planners.append(planner)
        reqs.append(rq)
    rk = Ruckig(base)
    problem = rk.problem(base, planners[1].replace(*reqs[1][0][:2], now=reqs[1][0][2]))
    times = np.empty((2, n_req))
    gc.disable()
    try:
        for k in range(n_req):
            for which in ((0, 1) if k % 2 else (1, 0)):
                i, p, t = reqs[which][k]
                rk.calculate(problem)
                t0 = CLOCK()
                planners[which].replace(i, p, now=t)
                times[which, k] = (CLOCK() - t0) / 1e3
    finally:
        gc.enable()
    med = np.median(times, axis=1)
    p99 = np.percentile(times, 99, axis=1)
    return float(med[0]), float(p99[0]), float(med[1]), float(p99[1])


def bench_variants(n_req: int) -> None:
    base = trajectory(10, seed=3)
    rk = Ruckig(base)
    print("\n# Variants, 7 joints, order 4, now inside the window (us)")
    print(HEAD)
    peaks = rk.peaks
    loose = Limits(max_velocity=20.0 * peaks[0], max_acceleration=20.0 * peaks[1],
                   max_jerk=20.0 * peaks[2])
    for method in ("trig", "quintic"):
        reqs = requests(base, n_req, True, seed=21)
        planner = Replanner(base, method=method)
        problems = [rk.problem(base, planner.replace(i, p, now=t)) for i, p, t in reqs]
        kept: list[Any] = []

        def keep(r: Any, pl: Replanner = planner, kept: list[Any] = kept) -> None:
            kept.append(pl.replace(r[0], r[1], now=r[2]))

        a, b = paired(lambda r, pl=planner: pl.replace(r[0], r[1], now=r[2]), reqs, rk,
                      problems)
        print(row(f"{method:>7}: replace (each result dropped)", a, b))
        a, b = paired(keep, reqs, rk, problems)
        kept.clear()
        print(row(f"{method:>7}: replace, every result kept", a, b))

        def first_state(r: Any, pl: Replanner = planner) -> None:
            new = pl.replace(r[0], r[1], now=r[2])
            new.state(r[2], 3)

        a, b = paired(first_state, reqs, rk, problems)
        print(row(f"{method:>7}: replace + first state() in the window", a, b))
        a, b = paired(lambda r, m=method: replace_via_point(base, r[0], r[1], now=r[2], method=m),
                      reqs, rk, problems)
        print(row(f"{method:>7}: replace_via_point (convenient call)", a, b))
        fresh = [trajectory(10, seed=3) for _ in range(min(len(reqs), 300))]  # equal, new
        a, b = paired(lambda k, m=method, tr=fresh: replace_via_point(
            tr[k], reqs[k][0], reqs[k][1], now=reqs[k][2], method=m), list(range(len(fresh))),
            rk, problems[: len(fresh)])
        print(row(f"{method:>7}: replace_via_point, first call on a traj.", a, b))
        chain_reqs = requests(base, len(reqs), False, seed=22)
        chain, chain_problems = [base], []
        for i, p, _ in chain_reqs:  # successive: each on the previous result
            chain.append(replace_via_point(chain[-1], i, p, now=0.0, method=method))
            chain_problems.append(rk.problem(chain[-2], chain[-1]))
        cur = [base]

        def successive(r: Any, m: str = method, cur: list[Any] = cur) -> None:
            cur[0] = replace_via_point(cur[0], r[0], r[1], now=0.0, method=m)

        a, b = paired(successive, chain_reqs, rk, chain_problems)
        assert cur[0].t_end == chain[-1].t_end
        print(row(f"{method:>7}: replace_via_point on its last result", a, b))
        lim_planner = Replanner(base, method=method, limits=loose)
        keep = [k for k, r in enumerate(reqs) if _fits(lim_planner, r)
                and lim_planner.replace(r[0], r[1], now=r[2]).info["added_time"] == 0]
        a, b = paired(lambda r, pl=lim_planner: pl.replace(r[0], r[1], now=r[2]),
                      [reqs[k] for k in keep], rk, [problems[k] for k in keep])
        print(row(f"{method:>7}: limits met, no stretch ({len(keep)} req.)", a, b))
    tight = Limits(max_velocity=0.5 * peaks[0], max_acceleration=0.3 * peaks[1],
                   max_jerk=0.3 * peaks[2])
    slow = trajectory(10, seed=3).time_scaled(4.0)  # within `tight` before the request
    rk_slow = Ruckig(slow)
    for method in ("trig", "quintic"):
        planner = Replanner(slow, method=method, limits=tight)
        reqs = [r for r in requests(slow, max(n_req // 10, 30), True, seed=5)
                if _fits(planner, r)]
        results = [planner.replace(i, p, now=t) for i, p, t in reqs]
        problems = [rk_slow.problem(slow, new) for new in results]
        stretched = sum(new.info["added_time"] > 0 for new in results)
        a, b = paired(lambda r, pl=planner: pl.replace(r[0], r[1], now=r[2]), reqs, rk_slow,
                      problems)
        print(row(f"{method:>7}: tight limits ({stretched}/{len(reqs)} stretched)", a, b))


def _fits(planner: Replanner, r: Any) -> bool:
    try:
        planner.replace(r[0], r[1], now=r[2])
    except ValueError:
        return False
    except RuntimeError:  # InfeasibleLimitsError
        return False
    return True


def bench_stream(n_req: int) -> None:
    """Successive requests while the stream ticks (10 ticks between requests)."""
    base = trajectory(10, seed=5)
    rk = Ruckig(base)
    print("\n# SetpointStream.request_replace end to end vs bare Replanner.replace "
          "(successive, 7 joints, order 4, us)")
    print(HEAD)
    for method in ("trig", "quintic"):
        rng = np.random.default_rng(9)
        stream = SetpointStream(base, rate=1000)
        log = []
        stream_t = []
        gc.disable()
        try:
            while len(log) < n_req and not stream.finished:
                for _ in range(10):
                    stream.tick()
                    if stream.finished:
                        break
                before = stream.trajectory
                i = int(rng.integers(1, 10))
                pos = rng.normal(size=NJ)
                now = stream.next_time
                t0 = CLOCK()
                res = stream.request_replace(i, pos, method=method)
                stream_t.append((CLOCK() - t0) / 1e3)
                if res.accepted:
                    log.append((before, i, pos, now, res.trajectory, stream_t[-1]))
                else:
                    stream_t.pop()
        finally:
            gc.enable()
        a = np.array([entry[5] for entry in log])
        rk.refused = 0
        problems = [rk.problem(entry[0], entry[4]) for entry in log]
        if rk.refused:
            print(f"  ({rk.refused} of {len(log)} problems refused by ruckig at any limits)")
        # As the stream's replanner: made once, moved on to each of its own results (the
        # same trajectories as the stream's: the same requests on the same numbers).
        state = [Replanner(base, method=method), base]

        def bare_replace(k: int, st: list[Any] = state, lg: list[Any] = log) -> None:
            planner = st[0] if st[1] is base else st[0].with_trajectory(st[1])
            st[0], st[1] = planner, planner.replace(lg[k][1], lg[k][2], now=lg[k][3])

        bare, rb = paired(bare_replace, list(range(len(log))), rk, problems)
        assert state[1].t_end == log[-1][4].t_end
        ma, mb = float(np.median(a)), float(np.median(bare))
        print(row(f"{method:>7}: request_replace ({len(log)} accepted)", a, rb))
        print(row(f"{method:>7}: bare replace, same requests", bare, rb))
        print(f"  {method:>7}: end to end / bare = {ma / mb:.2f} (median), "
              f"{np.percentile(a, 99) / np.percentile(bare, 99):.2f} (p99)")


def bench_ticks() -> None:
    print("\n# SetpointStream.tick() at 1 kHz, 7 joints, each tick after a ruckig calculate "
          "(us)")
    print(HEAD)
    base = trajectory(8, seed=7)
    rk = Ruckig(base)
    planner = Replanner(base, method="trig")
    replanned = planner.replace(3, np.zeros(NJ), now=0.0)
    replanned = Replanner(replanned, method="quintic").replace(5, np.ones(NJ), now=0.0)
    new = planner.replace(4, np.ones(NJ), now=2.0)
    inp = rk.problem(base, new)
    for name, traj in (("cubic", base), ("cubic + trig + quintic windows", replanned)):
        stream = SetpointStream(traj, rate=1000)
        n = stream.n_ticks
        a, b = paired(lambda _, st=stream: st.tick(), list(range(n)), rk, [inp] * n)
        print(row(f"{name} ({n} ticks)", a, b))


def bench_evaluation() -> None:
    """ns per sample of ``evaluate`` and ``evaluate_all(t, 3)`` at 1e5 sorted times."""
    rng = np.random.default_rng(0)
    cubic = cubic_spline(np.linspace(0.0, 7.0, 8), rng.normal(size=(8, NJ)))
    once = replace_via_point(cubic, 3, rng.normal(size=NJ), now=1.0, method="trig", order=4)
    twice = replace_via_point(once, 5, rng.normal(size=NJ), now=3.5, method="quintic", order=4)
    t = np.linspace(0.0, 7.0, 100000)
    print("\n# Evaluating a replanned trajectory, 7 joints, 1e5 sorted samples (ns/sample)")
    for name, traj in (("cubic", cubic), ("replanned twice", twice)):
        per = []
        for fn in (lambda tr=traj: tr.evaluate(t), lambda tr=traj: tr.evaluate_all(t, 3)):
            fn()
            ts = []
            for _ in range(15):
                t0 = time.perf_counter()
                fn()
                ts.append(time.perf_counter() - t0)
            per.append(float(np.median(ts)) / t.size * 1e9)
        print(f"{name:>16}: position {per[0]:.1f}, evaluate_all(3) {per[1]:.1f}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer requests (smoke run)")
    args = parser.parse_args(argv)
    n_req = 300 if args.quick else 3000
    limits = threadpool_limits(1) if threadpool_limits is not None else nullcontext()
    with limits:
        bench_replace(n_req)
        bench_variants(n_req // 3)
        bench_stream(60 if args.quick else 300)
        bench_ticks()
        bench_evaluation()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
