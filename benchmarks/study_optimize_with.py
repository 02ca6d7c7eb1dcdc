"""Which default for ``trig_spline(optimize_with=...)``: "equal" or "actual"? (issue 17)

Run: ``python benchmarks/study_optimize_with.py [--cases N] [--seed S] [--warning-only]``

Both choices build the spline on the real intervals; they differ in the intervals the
minimum-jerk choice of the knot derivatives assumes: ``"equal"`` takes every interval as
``T_tot / n`` (the paper's recommendation), ``"actual"`` optimises the spline that is
built (the true minimum of the jerk integral). Figures of merit are those of
``splinetraj reproduce`` (:mod:`splinetraj.metrics`: overshoot beyond each interval's
two knots, peak |acceleration|, peak |jerk|, the integral of the squared jerk), per joint.

1. The paper's knots q = [120, 60, 80, 120, 0] deg with the intervals of its Examples
   I-IV and V (the intervals of the replacement examples' original trajectory), trig4,
   with the clamped cubic as a reference.
2. A UR5e-style pick-and-place (6 joints, short approach/retreat moves between long
   transfers): the case that looked wrong to a new user.
3. Random cases: one joint, 3-8 intervals, positions a random walk (steps uniform in
   +-90 deg), intervals drawn two ways: (a) unrelated to the motion, log-uniform with a
   spread max(h)/min(h) up to 10; (b) proportional to the step lengths (a time-optimal
   planner's choice) plus 20 % noise. Per case the ratio "equal" / "actual" of each
   figure; the table gives, by spread of the intervals, the median ratio, how often
   "equal" is the worse of the two, and each choice's worst overshoot and peak
   acceleration relative to the cubic's.
4. The evidence for trig_spline's OvershootWarning: per case and choice the overshoot
   relative to the span of the via points (max - min), its quantiles and how often it
   exceeds ``OVERSHOOT_WARNING_RATIO``, and how often trig_spline warned.
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np

from splinetraj import cubic_spline, trig_spline
from splinetraj.exceptions import OvershootWarning
from splinetraj.metrics import jerk_integral, overshoot, peak_acceleration, peak_jerk
from splinetraj.trig.spline import OVERSHOOT_WARNING_RATIO

PAPER_Q = np.array([120.0, 60.0, 80.0, 120.0, 0.0])
PAPER_H = {
    "I": (2.0, 2.0, 2.0, 2.0),
    "II/III": (1.0, 3.0, 5.0, 1.0),
    "IV": (3.0, 1.0, 2.0, 6.0),
    "V (original)": (2.0, 1.0, 2.0, 3.0),
}
FIGS = ("overshoot", "peak_acc", "peak_jerk", "jerk_int")


def figures(traj) -> dict[str, np.ndarray]:
    return {
        "overshoot": np.atleast_1d(overshoot(traj)),
        "peak_acc": np.atleast_1d(peak_acceleration(traj)),
        "peak_jerk": np.atleast_1d(peak_jerk(traj)),
        "jerk_int": np.atleast_1d(jerk_integral(traj)),
    }


def plan_all(t: np.ndarray, q: np.ndarray) -> dict[str, dict[str, np.ndarray]]:
    with warnings.catch_warnings():  # section 4 counts the warnings
        warnings.simplefilter("ignore", OvershootWarning)
        return {
            "cubic": figures(cubic_spline(t, q)),
            "equal": figures(trig_spline(t, q, order=4, optimize_with="equal")),
            "actual": figures(trig_spline(t, q, order=4, optimize_with="actual")),
        }


def spread(h: np.ndarray) -> float:
    return float(h.max() / h.min())


def paper_table() -> None:
    print("## 1. The paper's knots (q = [120, 60, 80, 120, 0] deg), trig4\n")
    print("| intervals h [s] | spread | method | overshoot [deg] | peak acc [deg/s^2] | "
          "peak jerk [deg/s^3] | int jerk^2 [deg^2/s^5] |")
    print("|---|---:|---|---:|---:|---:|---:|")
    for name, h in PAPER_H.items():
        t = np.concatenate([[0.0], np.cumsum(h)])
        res = plan_all(t, PAPER_Q)
        for k, (method, f) in enumerate(res.items()):
            lead = f"| {name} {list(h)} | {spread(np.array(h)):.1f}" if k == 0 else "| |"
            print(f"{lead} | {method} | {f['overshoot'][0]:.3g} | {f['peak_acc'][0]:.3g} | "
                  f"{f['peak_jerk'][0]:.3g} | {f['jerk_int'][0]:.3g} |")
    print()


#: UR5e pick-and-place, degrees: home, above pick, pick, above pick, above place, place,
#: above place, home. The approach and retreat moves are short (0.5-0.6 s), the transfers long.
UR5E_NAMES = ("shoulder_pan", "shoulder_lift", "elbow", "wrist_1", "wrist_2", "wrist_3")
UR5E_TIMES = np.array([0.0, 2.5, 3.1, 3.6, 6.6, 7.2, 7.7, 10.0])
UR5E_Q = np.array([
    [0.0, -90.0, 90.0, -90.0, -90.0, 0.0],
    [60.0, -70.0, 100.0, -120.0, -90.0, 60.0],
    [60.0, -60.0, 110.0, -140.0, -90.0, 60.0],
    [60.0, -70.0, 100.0, -120.0, -90.0, 60.0],
    [-45.0, -75.0, 95.0, -110.0, -90.0, -45.0],
    [-45.0, -62.0, 108.0, -136.0, -90.0, -45.0],
    [-45.0, -75.0, 95.0, -110.0, -90.0, -45.0],
    [0.0, -90.0, 90.0, -90.0, -90.0, 0.0],
])


def ur5e_table() -> None:
    h = np.diff(UR5E_TIMES)
    print(f"## 2. UR5e-style pick-and-place: h = {np.round(h, 2).tolist()} s "
          f"(spread {spread(h):.1f}), 6 joints, trig4\n")
    res = plan_all(UR5E_TIMES, UR5E_Q)
    print("| method | worst overshoot [deg] (joint) | peak acc [deg/s^2] (joint) | "
          "peak jerk [deg/s^3] | sum int jerk^2 |")
    print("|---|---:|---:|---:|---:|")
    for method, f in res.items():
        jo, ja = int(np.argmax(f["overshoot"])), int(np.argmax(f["peak_acc"]))
        print(f"| {method} | {f['overshoot'][jo]:.3g} ({UR5E_NAMES[jo]}) | "
              f"{f['peak_acc'][ja]:.3g} ({UR5E_NAMES[ja]}) | {f['peak_jerk'].max():.3g} | "
              f"{f['jerk_int'].sum():.3g} |")
    print()


def random_case(rng: np.random.Generator, model: str) -> tuple[np.ndarray, np.ndarray]:
    n = int(rng.integers(3, 9))
    steps = rng.uniform(-90.0, 90.0, n)
    q = np.concatenate([[0.0], np.cumsum(steps)])
    if model == "unrelated":
        h = np.exp(rng.uniform(0.0, rng.uniform(0.0, np.log(10.0)), n))  # spread <= 10
    else:
        h = (np.abs(steps) / 45.0 + 0.1) * rng.uniform(0.8, 1.2, n)
    h = np.maximum(h, 1e-3)
    return np.concatenate([[0.0], np.cumsum(h)]), q


BUCKETS = ((1.0, 1.5), (1.5, 3.0), (3.0, 6.0), (6.0, np.inf))


def _share(mask: np.ndarray) -> str:
    return f"{100 * float(np.mean(mask)):.0f} %"


def random_table(cases: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    print(f"## 3. Random cases ({cases} per model, seed {seed}), one joint, trig4\n")
    print("Per bucket of the intervals' spread max(h)/min(h), each choice against the clamped "
          "cubic of the same knots: the share of cases that overshoot the cubic by more than "
          "10 deg, the share whose peak |acceleration| exceeds twice the cubic's, the median "
          "ratio of peak |jerk| and of the jerk integral to the cubic's, and the worst "
          "overshoot (deg) and peak acceleration (x cubic's) of the bucket; then how often "
          "'equal' beats 'actual' on each figure.\n")
    print("| intervals | spread | cases | choice | overshoot > cubic + 10 deg | peak acc > 2x "
          "cubic | peak jerk / cubic (median) | int jerk^2 / cubic (median) | worst overshoot "
          "[deg] (cubic) | worst peak acc / cubic |")
    print("|---|---|---:|---|---:|---:|---:|---:|---:|---:|")
    wins = []
    for model in ("unrelated", "proportional"):
        rows = []
        for _ in range(cases):
            t, q = random_case(rng, model)
            rows.append((spread(np.diff(t)), plan_all(t, q)))
        for lo, hi in BUCKETS:
            sel = [r for s, r in rows if lo <= s < hi]
            if not sel:
                continue
            c = {f: np.array([r["cubic"][f][0] for r in sel]) for f in FIGS}
            hi_s = "inf" if hi == np.inf else f"{hi:g}"
            for k, choice in enumerate(("equal", "actual")):
                v = {f: np.array([r[choice][f][0] for r in sel]) for f in FIGS}
                lead = f"| {model} | [{lo:g}, {hi_s}) | {len(sel)}" if k == 0 else "| | |"
                print(f"{lead} | {choice} | {_share(v['overshoot'] > c['overshoot'] + 10.0)} | "
                      f"{_share(v['peak_acc'] > 2.0 * c['peak_acc'])} | "
                      f"{np.median(v['peak_jerk'] / c['peak_jerk']):.2f} | "
                      f"{np.median(v['jerk_int'] / c['jerk_int']):.2f} | "
                      f"{v['overshoot'].max():.3g} ({c['overshoot'].max():.3g}) | "
                      f"{(v['peak_acc'] / c['peak_acc']).max():.2f} |")
            e = {f: np.array([r["equal"][f][0] for r in sel]) for f in FIGS}
            a = {f: np.array([r["actual"][f][0] for r in sel]) for f in FIGS}
            wins.append((model, f"[{lo:g}, {hi_s})", len(sel),
                         [_share(e[f] < a[f]) for f in FIGS]))
    print("\n'equal' smaller than 'actual' (share of cases):\n")
    print("| intervals | spread | cases | overshoot | peak acc | peak jerk | int jerk^2 |")
    print("|---|---|---:|---:|---:|---:|---:|")
    for model, bucket, n, cells in wins:
        print(f"| {model} | {bucket} | {n} | " + " | ".join(cells) + " |")
    print()


def _relative(traj, q: np.ndarray) -> float:
    span = float(np.ptp(q))
    return float(np.max(overshoot(traj))) / span if span > 0 else 0.0


def _warned(t: np.ndarray, q: np.ndarray, mode: str) -> tuple[object, bool]:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", OvershootWarning)
        traj = trig_spline(t, q, order=4, optimize_with=mode)
    return traj, any(issubclass(w.category, OvershootWarning) for w in caught)


def warning_table(cases: int, seed: int) -> None:
    print(f"## 4. Overshoot relative to the via points' span ({cases} random cases per model, "
          f"seed {seed}; warning above {OVERSHOOT_WARNING_RATIO:g})\n")
    print("| case | choice | median | 90 % | 99 % | max | share > threshold | warned |")
    print("|---|---|---:|---:|---:|---:|---:|---:|")
    rows: list[tuple[str, str, list[float], list[bool]]] = []
    for name, h in PAPER_H.items():
        t = np.concatenate([[0.0], np.cumsum(h)])
        rows.append((f"paper {name}", "cubic", [_relative(cubic_spline(t, PAPER_Q), PAPER_Q)],
                     [False]))
        for mode in ("equal", "actual"):
            traj, warned = _warned(t, PAPER_Q, mode)
            rows.append((f"paper {name}", mode, [_relative(traj, PAPER_Q)], [warned]))
    rng = np.random.default_rng(seed)
    for model in ("unrelated", "proportional"):
        got: dict[str, tuple[list[float], list[bool]]] = {
            c: ([], []) for c in ("cubic", "equal", "actual")}
        for _ in range(cases):
            t, q = random_case(rng, model)
            got["cubic"][0].append(_relative(cubic_spline(t, q), q))
            got["cubic"][1].append(False)
            for mode in ("equal", "actual"):
                traj, warned = _warned(t, q, mode)
                got[mode][0].append(_relative(traj, q))
                got[mode][1].append(warned)
        rows += [(f"random, {model}", c, v, w) for c, (v, w) in got.items()]
    for case, choice, values, warned in rows:
        v = np.array(values)
        qs = " | ".join(f"{x:.3g}" for x in np.quantile(v, [0.5, 0.9, 0.99, 1.0]))
        w = "-" if choice == "cubic" else _share(np.array(warned))
        print(f"| {case} | {choice} | {qs} | {_share(v > OVERSHOOT_WARNING_RATIO)} | {w} |")
    print()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=300, help="random cases per model [300]")
    ap.add_argument("--seed", type=int, default=17)
    ap.add_argument("--warning-only", action="store_true", help="only section 4")
    args = ap.parse_args()
    t0 = time.perf_counter()
    if not args.warning_only:
        paper_table()
        ur5e_table()
        random_table(args.cases, args.seed)
    warning_table(args.cases, args.seed)
    print(f"({time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
