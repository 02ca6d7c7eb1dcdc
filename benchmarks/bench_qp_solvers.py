"""QP solvers on the knot-derivative QPs of ``trig_spline(..., limits=...)``, side by side.

The problems are the project's own: random 7-joint Panda via points (5, 10 and 20
points, uniform in the inner 90 % of the joint ranges), times too short for the
minimum-jerk trig4 spline (per interval the slowest joint's displacement over 60 % of
its velocity limit, plus 0.3 s), the Panda's limits. ``trig_spline(..., limits=...)`` is
solved once with DAQP; each joint's final working set (the sample and extreme rows the
exactness loop imposed) is then handed to every solver that is installed: DAQP,
quadprog, proxsuite (dense), PIQP (dense), OSQP, Clarabel, HiGHS (through highspy). Per
solver: the median and largest time per joint QP, the largest relative difference of
the optimal cost from DAQP's, and the largest constraint violation relative to the
limit (the exactness loop needs the QP solved to rounding). Joints whose working set
is empty (no limit active: an unconstrained solve) are left out.

Run: ``python benchmarks/bench_qp_solvers.py [--sets N]``.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import numpy as np

from splinetraj.robots import FRANKA_PANDA
from splinetraj.trig.limited import (
    _MARGIN,
    _assemble,
    _joint_problems,
    _limit_arrays,
    for_trig,
    solve_within_limits,
)

QMIN = np.asarray(FRANKA_PANDA.min_position)
QMAX = np.asarray(FRANKA_PANDA.max_position)
VMAX = np.asarray(FRANKA_PANDA.max_velocity)

Solver = Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray], np.ndarray]


def _daqp(h, g, a, lo, hi):
    import daqp

    x, _, flag, _ = daqp.solve(2 * h, 2 * g, a, hi, lo, np.zeros(hi.size, dtype=np.int32),
                               primal_tol=1e-12)
    if flag < 1:
        raise RuntimeError(f"daqp exit flag {flag}")
    return np.asarray(x)


def _quadprog(h, g, a, lo, hi):
    import quadprog

    c = np.vstack([-a, a]).T
    b = np.concatenate([-hi, lo])
    return quadprog.solve_qp(2 * h, -2 * g, c, b, 0)[0]


def _proxsuite(h, g, a, lo, hi):
    import proxsuite

    qp = proxsuite.proxqp.dense.QP(h.shape[0], 0, a.shape[0])
    qp.settings.eps_abs = 1e-12
    qp.init(2 * h, 2 * g, None, None, a, lo, hi)
    qp.solve()
    return np.asarray(qp.results.x)


def _piqp(h, g, a, lo, hi):
    import piqp

    s = piqp.DenseSolver()
    s.settings.verbose = False
    s.settings.eps_abs = s.settings.eps_rel = 1e-12
    s.setup(2 * h, 2 * g, None, None, a, lo, hi)
    s.solve()
    return np.asarray(s.result.x)


def _osqp(h, g, a, lo, hi):
    import osqp
    import scipy.sparse as sp

    o = osqp.OSQP()
    o.setup(P=sp.csc_matrix(np.triu(2 * h)), q=2 * g, A=sp.csc_matrix(a), l=lo, u=hi,
            verbose=False, eps_abs=1e-10, eps_rel=1e-10, max_iter=200000, polishing=True)
    return np.asarray(o.solve().x)


def _clarabel(h, g, a, lo, hi):
    import clarabel
    import scipy.sparse as sp

    ac = sp.csc_matrix(np.vstack([a, -a]))
    b = np.concatenate([hi, -lo])
    st = clarabel.DefaultSettings()
    st.verbose = False
    st.tol_gap_abs = st.tol_gap_rel = st.tol_feas = 1e-10
    sol = clarabel.DefaultSolver(sp.csc_matrix(np.triu(2 * h)), 2 * g, ac, b,
                                 [clarabel.NonnegativeConeT(ac.shape[0])], st).solve()
    return np.asarray(sol.x)


def _highs(h, g, a, lo, hi):
    import highspy
    import scipy.sparse as sp

    n = h.shape[0]
    hs = highspy.Highs()
    hs.setOptionValue("output_flag", False)
    lp = highspy.HighsLp()
    lp.num_col_, lp.num_row_ = n, a.shape[0]
    lp.col_cost_ = 2 * g
    lp.col_lower_ = np.full(n, -highspy.kHighsInf)
    lp.col_upper_ = np.full(n, highspy.kHighsInf)
    lp.row_lower_, lp.row_upper_ = lo, hi
    ac = sp.csc_matrix(a)
    lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
    lp.a_matrix_.start_, lp.a_matrix_.index_, lp.a_matrix_.value_ = ac.indptr, ac.indices, ac.data
    hs.passModel(lp)
    hl = sp.csc_matrix(np.tril(2 * h))
    hm = highspy.HighsHessian()
    hm.dim_, hm.format_ = n, highspy.HessianFormat.kTriangular
    hm.start_, hm.index_, hm.value_ = hl.indptr, hl.indices, hl.data
    hs.passHessian(hm)
    hs.run()
    return np.asarray(hs.getSolution().col_value)


SOLVERS: dict[str, tuple[str, Solver]] = {
    "DAQP": ("daqp", _daqp),
    "quadprog": ("quadprog", _quadprog),
    "proxsuite (dense)": ("proxsuite", _proxsuite),
    "PIQP (dense)": ("piqp", _piqp),
    "OSQP": ("osqp", _osqp),
    "Clarabel": ("clarabel", _clarabel),
    "HiGHS": ("highspy", _highs),
}


def problems(n_points: int, sets: int, seed: int) -> list[tuple[np.ndarray, ...]]:
    """Each joint's final QP (H, g, A, lo, hi) for `sets` random Panda sets."""
    rng = np.random.default_rng(seed)
    lo = QMIN + 0.05 * (QMAX - QMIN)
    hi = QMAX - 0.05 * (QMAX - QMIN)
    out = []
    for _ in range(50 * sets):
        if len(out) >= sets * 7:
            break
        q = rng.uniform(lo, hi, (n_points, 7))
        d = (np.abs(np.diff(q, axis=0)) / (0.6 * VMAX)).max(axis=1) + 0.3
        t = np.concatenate([[0.0], np.cumsum(d)])
        ft = for_trig(t, q, 4, 3, "equal", None, np.zeros((2, 4, 7)), None, 4)
        try:
            _, _, report = solve_within_limits(ft, FRANKA_PANDA, keep_rows=True)
        except Exception:  # infeasible times: draw another set
            continue
        limits = _limit_arrays(FRANKA_PANDA, 7)
        for jp in _joint_problems(ft):
            jp.rows = list(report["working_sets"][jp.j])
            a, lo_b, hi_b, _ = _assemble(ft, jp, limits, _MARGIN)
            if a.shape[0]:
                out.append((jp.H, jp.g, a, lo_b, hi_b))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sets", type=int, default=6)
    ap.add_argument("--seed", type=int, default=7)
    args = ap.parse_args()
    available: dict[str, Solver] = {}
    for name, (module, fn) in SOLVERS.items():
        try:
            __import__(module)
        except ImportError:
            print(f"{name}: not installed, skipped (pip install {module})")
            continue
        available[name] = fn
    print("columns: median / max ms per joint QP; cost = largest |cost - DAQP's| / |DAQP's|; "
          "viol = largest constraint violation (rows normalised by their limit)")
    for n_points in (5, 10, 20):
        probs = problems(n_points, args.sets, args.seed + n_points)
        sizes = [p[2].shape for p in probs]
        n_var = int(np.median([s[1] for s in sizes]))
        rows = [s[0] for s in sizes]
        print(f"\n## {n_points} via points: {len(probs)} joint QPs, {n_var} unknowns, "
              f"{min(rows)}-{max(rows)} rows (median {int(np.median(rows))})")
        ref = []
        for h, g, a, lo, hi in probs:
            x = _daqp(h, g, a, lo, hi)
            ref.append(float(x @ h @ x + 2 * g @ x))
        print(f"{'solver':<20}{'median ms':>10}{'max ms':>9}{'cost':>10}{'viol':>10}")
        for name, fn in available.items():
            times, costs, viol = [], [], []
            for (h, g, a, lo, hi), f_ref in zip(probs, ref, strict=True):
                t0 = time.perf_counter()
                try:
                    x = fn(h, g, a, lo, hi)
                except Exception:  # noqa: BLE001 - a solver failure is reported, not raised
                    x = np.full(h.shape[0], np.nan)
                times.append(time.perf_counter() - t0)
                f = float(x @ h @ x + 2 * g @ x)
                costs.append(abs(f - f_ref) / max(abs(f_ref), 1e-300))
                v = a @ x
                viol.append(float(max(np.max(v - hi, initial=0.0), np.max(lo - v, initial=0.0))))
            fail = int(np.sum(~np.isfinite(costs)))
            print(f"{name:<20}{np.median(times) * 1e3:>10.3f}{max(times) * 1e3:>9.2f}"
                  f"{np.nanmax(costs):>10.1e}{np.nanmax(viol):>10.1e}"
                  + (f"  ({fail} failed)" if fail else ""))


if __name__ == "__main__":
    main()
