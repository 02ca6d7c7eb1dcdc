"""Benchmark and accuracy table of the trigonometric splines (issue 3).

Run: ``python benchmarks/bench_trig.py [--quick] [--accuracy-only|--timing-only]``

1. Accuracy: knot constraints of one segment reproduced, relative to the data's
   scale (derivative r times ``(h/2)**r``, divided by the largest such datum),
   worst of 20 random Hermite data sets, for m = 2..6 and theta from 0.05 to 6.2
   (built directly, bypassing the producers' accuracy limit). A second line per
   order gives the growth: max |y| inside the segment over the data's scale. Then
   the worst of 300 cases at each order's limit ``theta_limits(m)[1]``, and how many
   knots the block-Toeplitz factor of the equal-interval optimum takes to freeze.
2. Construction: ``trig_spline`` (min-jerk, order 4) vs ``cubic_spline`` at
   n = 10 .. 1e5 knots, equal and random intervals, one joint; ratios printed.
3. The compiled banded solver against LAPACK ``dpbsv`` (copies of the band included).
4. Evaluation: ns per sample (7 joints and 1 joint, 1e5 sorted samples) of position and of
   ``evaluate_all(t, 3)``, vs the cubic; ``state()`` in microseconds; the
   two-segment replanning window (min_jerk_derivatives + trig_segments, 3 knots).

Timings are medians of repeated runs (minimum also shown for construction);
the machine may be shared, so ratios are more meaningful than absolute times.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from splinetraj import cubic_spline, min_jerk_derivatives, trig_segments, trig_spline
from splinetraj.trig import TrigonometricBlock, theta_limits
from splinetraj.trig.block import _segment_coefficients, _unit_gram

THETAS = [0.05, 0.1, 0.3, math.pi / 4, 1.0, 2.0, 3.0, math.pi, 4.0, 5.0, 5.5, 1.8 * math.pi,
          1.9 * math.pi, 6.1, 6.2]


def accuracy_table(trials: int = 20) -> None:
    rng = np.random.default_rng(12345)
    print("Accuracy: worst knot-constraint error relative to the data's scale")
    print("theta  " + " ".join(f"{th:8.3f}" for th in THETAS))
    for m in range(2, 7):
        errs, growth = [], []
        for th in THETAS:
            s = 1.0
            h = th / s
            sc = (h / 2) ** np.arange(m)
            worst = grow = 0.0
            for _ in range(trials):
                kd = rng.standard_normal((2, m, 1)) / sc[None, :, None]
                coef = _segment_coefficients(m, np.array([th]), np.array([s]), kd)
                blk = TrigonometricBlock([th], [s], [m], coef)
                scale = np.abs(kd[..., 0] * sc).max()
                for end, x in ((0, 0.0), (1, h)):
                    st = blk.state(0, x, m - 1)[:, 0]
                    worst = max(worst, float((np.abs(st - kd[end, :, 0]) * sc).max() / scale))
                xs = np.linspace(0.0, h, 101)
                (y,) = blk.evaluate(np.zeros(101, dtype=np.intp), xs, [0])
                grow = max(grow, float(np.abs(y).max() / scale))
            errs.append(worst)
            growth.append(grow)
        print(f"m={m}   " + " ".join(f"{e:8.1e}" for e in errs))
        print("growth " + " ".join(f"{g:8.0e}" for g in growth))


def limit_cases(trials: int = 300) -> None:
    """Worst knot-constraint error of `trials` random cases at each order's accuracy
    limit ``theta_limits(m)[1]`` (where producers start raising IllConditionedError)."""
    rng = np.random.default_rng(2024)
    print(f"\nAt the limit: worst of {trials} cases")
    for m in range(2, 7):
        th = float(theta_limits(m)[1])
        sc = (th / 2) ** np.arange(m)
        worst = 0.0
        for _ in range(trials):
            kd = rng.standard_normal((2, m, 1)) / sc[None, :, None]
            coef = _segment_coefficients(m, np.array([th]), np.array([1.0]), kd)
            blk = TrigonometricBlock([th], [1.0], [m], coef)
            scale = np.abs(kd[..., 0] * sc).max()
            for end, x in ((0, 0.0), (1, th)):
                st = blk.state(0, x, m - 1)[:, 0]
                worst = max(worst, float((np.abs(st - kd[end, :, 0]) * sc).max() / scale))
        print(f"m={m} theta={th:.4f}  {worst:.1e}")


def toeplitz_convergence() -> None:
    """Knots the block-Toeplitz factor of the equal-interval optimum takes to freeze
    (`trig._knot_kernels._toeplitz_solve`; "cap" when it gives up and the banded path solves)."""
    from splinetraj.trig._knot_kernels import _toeplitz_solve

    thetas = [0.1, 0.5, 1.0, 2.0, 3.0, 4.0, 5.0]
    print("\nToeplitz factor: knots until frozen (n = 600, per theta); p = 3 jerk, 2 acceleration")
    print("theta      " + " ".join(f"{th:6.2f}" for th in thetas))
    for p in (3, 2):
        for m in range(2, 7):
            cells = []
            for th in thetas:
                if th > float(theta_limits(m)[1]):
                    cells.append("     -")
                    continue
                qh = np.asarray(_unit_gram(m, p, th))
                pos = np.zeros((601, 1))
                frozen = _toeplitz_solve(qh, pos, np.zeros((2, m, 1)), 0.5,
                                               np.empty((601, m, 1)), np.empty(1))
                cells.append("   cap" if frozen == -2 else f"{frozen:6d}")
            print(f"m={m} p={p}   " + " ".join(cells))


def _median_time(fn, repeat: int) -> tuple[float, float]:
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts)), float(np.min(ts))


def construction(quick: bool) -> None:
    rng = np.random.default_rng(0)
    sizes = [10, 100, 1000, 10000] + ([] if quick else [100000])
    print("\nConstruction (min-jerk order 4, one joint): median [min] ms, ratio to cubic_spline")
    print("(equal h: arange(n+1.0); near-equal h: arange(n+1)*0.1, intervals differing in the")
    print(" last bits, a handful of distinct floats; random h: uniform in [0.5, 1.5])")
    print(f"{'n':>7} {'cubic':>15} {'trig equal h':>22} {'trig near-equal h':>22} "
          f"{'trig random h':>22}")
    for n in sizes:
        rep = 5 if n >= 100000 else 15
        q = rng.uniform(-1, 1, n + 1)
        t_eq = np.arange(n + 1.0)
        t_near = np.arange(n + 1) * 0.1
        t_rand = np.r_[0.0, np.cumsum(rng.uniform(0.5, 1.5, n))]
        trig_spline(t_eq, q, optimize_with="equal")  # warm caches / compiled kernels
        trig_spline(t_near, q, optimize_with="equal")
        cub, cub_min = _median_time(lambda: cubic_spline(t_eq, q), rep)
        teq, teq_min = _median_time(lambda: trig_spline(t_eq, q, optimize_with="equal"), rep)
        tne, tne_min = _median_time(lambda: trig_spline(t_near, q, optimize_with="equal"), rep)
        trd, trd_min = _median_time(lambda: trig_spline(t_rand, q, optimize_with="equal"), rep)
        print(
            f"{n:>7} {cub * 1e3:8.3f} [{cub_min * 1e3:6.3f}] "
            f"{teq * 1e3:8.3f} [{teq_min * 1e3:6.3f}] {teq / cub:5.1f}x "
            f"{tne * 1e3:8.3f} [{tne_min * 1e3:6.3f}] {tne / cub:5.1f}x "
            f"{trd * 1e3:8.3f} [{trd_min * 1e3:6.3f}] {trd / cub:5.1f}x"
        )


def banded_solver() -> None:
    """The compiled banded LDL^T (knots' general path) against LAPACK dpbsv, the routine
    behind scipy.linalg.solveh_banded, on the same SPD band: ns per row."""
    from scipy.linalg.lapack import dpbsv

    from splinetraj._banded import spd_band_solve

    rng = np.random.default_rng(2)
    rows = 30000
    print(f"\nBanded SPD solve, {rows} rows, one right-hand side: best ns per row")
    print(f"{'bw':>4} {'spd_band_solve':>15} {'dpbsv':>8} {'ratio':>7}")
    for bw in (1, 3, 5, 9):  # half-bandwidth
        ab = np.zeros((rows, bw + 1))
        ab[:, 0] = 2.0 * bw + 2.0  # diagonally dominant: SPD
        ab[:, 1:] = rng.uniform(-1.0, 1.0, (rows, bw))
        rhs = rng.standard_normal((rows, 1))
        spd_band_solve(ab.copy(), rhs.copy())
        ours = min(_median_time(lambda: spd_band_solve(ab.copy(), rhs.copy()), 30)[1:])
        ref = min(_median_time(lambda: dpbsv(ab.T.copy(), rhs.copy(), lower=1,
                                             overwrite_ab=1, overwrite_b=1), 30)[1:])
        print(f"{bw:>4} {ours / rows * 1e9:>15.1f} {ref / rows * 1e9:>8.1f} {ours / ref:>7.2f}")


def evaluation() -> None:
    rng = np.random.default_rng(1)
    t = np.arange(11.0)
    x = np.linspace(0.0, 10.0, 100000)
    for nj in (7, 1):
        q = rng.uniform(-1, 1, (11, nj))
        cub = cubic_spline(t, q)
        tri = trig_spline(t, q, optimize_with="equal")
        print(f"\nEvaluation ({nj} joint{'s' if nj > 1 else ''}, 1e5 sorted samples): "
              "median ns/sample; state() us")
        res = {}
        for name, traj in (("cubic", cub), ("trig4", tri)):
            traj.evaluate(x)
            traj.evaluate_all(x, 3)
            pos, _ = _median_time(lambda traj=traj: traj.evaluate(x), 15)
            allv, _ = _median_time(lambda traj=traj: traj.evaluate_all(x, 3), 15)
            st, _ = _median_time(lambda traj=traj: [traj.state(3.3) for _ in range(2000)], 7)
            res[name] = (pos / x.size * 1e9, allv / x.size * 1e9, st / 2000 * 1e6)
            print(f"{name:6s} position {res[name][0]:7.1f}  evaluate_all(3) {res[name][1]:7.1f}  "
                  f"state {res[name][2]:5.2f} us")
        c, g = res["cubic"], res["trig4"]
        print(f"ratio  position {g[0] / c[0]:5.2f}x  evaluate_all(3) {g[1] / c[1]:5.2f}x  "
              f"state {g[2] / c[2]:5.2f}x")
    # The two-segment replanning window of the online module.
    tw = np.array([0.0, 1.5, 3.0])
    qw = rng.uniform(-1, 1, (3, 7))
    mask = np.zeros((3, 4, 7), dtype=bool)
    mask[0] = mask[2] = True
    vals = rng.standard_normal((3, 4, 7))

    def window() -> None:
        kd, _ = min_jerk_derivatives(tw, qw, 4, fixed=(mask, vals), time_scale=0.5)
        trig_segments(tw, kd, 4, time_scale=0.5)

    window()
    wt, _ = _median_time(window, 200)
    print(f"window (3 knots, 7 joints): min_jerk_derivatives + trig_segments {wt * 1e6:.0f} us")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="skip n = 1e5")
    ap.add_argument("--accuracy-only", action="store_true")
    ap.add_argument("--timing-only", action="store_true")
    args = ap.parse_args()
    if not args.timing_only:
        accuracy_table()
        limit_cases()
        toeplitz_convergence()
    if not args.accuracy_only:
        construction(args.quick)
        banded_solver()
        evaluation()


if __name__ == "__main__":
    main()
