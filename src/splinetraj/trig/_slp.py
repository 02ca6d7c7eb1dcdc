"""The search of :func:`~splinetraj.min_time_spline`: sequential linear programming.

The unknowns are the segment lengths ``h`` and the free knot data ``d`` of a
trigonometric spline whose segments all have ``theta = pi / m`` (see
:mod:`splinetraj.trig.min_time`): derivative ``r`` at unit local time ``u`` is
``h_i**-r sum_c U_c^(r)(u) h_i**c d_c``, smooth in ``(h, d)``.

The search (sequential linear programming in the intervals and the knot data, measured
against alternatives in docs/limits.md):

1. start: per interval the slowest joint's rest-to-rest time for its displacement,
   split equally among its segments, knot velocities the harmonic mean of the adjacent
   chord velocities (0 where a joint turns; all 0 if that leaves the joint range),
   then one uniform time scaling to the limits (exact: derivative ``r`` scales as
   ``k**-r``);
2. linearise every limit at sample points (``_SAMPLES`` per segment) and at each
   segment's current extremes in ``(dh/h, d)`` and solve the LP "shortest total
   duration" inside a trust region (HiGHS dual simplex through ``highspy``, rows by
   row generation: :class:`RowGenerationLP`); rows that cannot reach their limit
   inside the trust region are left out;
3. the step is made feasible without the linearisation: positions by an LP in the
   knot data at the new intervals (exact there), velocity, acceleration and jerk by
   one uniform time scaling; it is kept if the total duration fell;
4. stop when two steps in a row gain less than `tolerance` of the duration, or the
   trust region has shrunk below ``_TRUST_MIN``, or after `max_iterations`.

Measured (``python benchmarks/bench_limits.py --only-min-time``; docs/limits.md):
the LP solves and the assembly of their rows take most of the time.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Any

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from ..limits.spec import QUANTITIES, Limits
from .limited import per_segment_block

__all__ = ["Search", "MARGIN", "rest_to_rest"]

FloatArray = NDArray[np.float64]

#: Samples per segment in the linearised problem (the extremes are added to them).
_SAMPLES = 13

#: Points whose extremes are kept (a step evaluates a few points several times).
_CACHED_POINTS = 6

#: Newton steps refining each segment's extremes in the search.
_NEWTON = 3

#: LP solves per step: the new point's violated extremes are added and the LP re-solved.
_EXCHANGE = 3

#: HiGHS options besides presolve off, measured on the search's own LPs (5 and 10 via
#: points, captured from the benchmark): Devex pricing and no scaling (the rows are
#: normalised by their limit already) solve them 1.3-1.9x faster than the defaults.
_HIGHS_OPTIONS = {"simplex_dual_edge_weight_strategy": 1, "simplex_scale_strategy": 0}

#: Rows of the LP given to HiGHS first (the smallest slacks; at least one per
#: variable): the others are added when the solution violates them (the optimum is the
#: full LP's, at about half the time on the benchmark sets).
_LP_FIRST_ROWS = 0.1

#: Relative margin of the limits in the search (the exact finish restores them).
MARGIN = 2e-4

#: Steps in a row that gain less than the tolerance before the search stops.
_SMALL_STEPS = 2

#: Trust region: initial and largest relative interval change; knot data may move by
#: `_DATA_BOX` times the trust region, in units of the limit of their derivative.
_TRUST0, _TRUST_MAX, _TRUST_MIN = 0.2, 0.5, 0.01
_DATA_BOX = 1.0

@lru_cache(maxsize=8)
def _unit_block(m: int) -> Any:
    """One segment of length 1 s (``s = theta = pi / m``) whose 2m "joints" are the unit
    Hermite data: evaluating it gives the basis ``U^(r)(u)``."""
    theta = math.pi / m
    kd = np.zeros((2, m, 2 * m))
    for e in (0, 1):
        kd[e, np.arange(m), e * m + np.arange(m)] = 1.0
    return per_segment_block(np.array([theta]), np.array([theta]), kd, m)


def _unit_basis(m: int, samples: FloatArray, derivatives: tuple[int, ...]) -> list[FloatArray]:
    """``U^(r)(u)`` at unit local times `samples` for each `derivatives` r: (K, 2m)."""
    return _unit_block(m).evaluate(np.zeros(samples.size, dtype=np.intp),
                                   np.ascontiguousarray(samples, dtype=np.float64), derivatives)


def rest_to_rest(dq: FloatArray, v: FloatArray, a: FloatArray, j: FloatArray) -> FloatArray:
    """Time-optimal rest-to-rest time of a double integrator (velocity, acceleration
    limits) or, without them, of a triple one (jerk), per entry; 0 where dq = 0."""
    dq = np.abs(dq)
    with np.errstate(divide="ignore", invalid="ignore"):
        t_va = np.where(dq >= v * v / a, dq / v + v / a, 2.0 * np.sqrt(dq / a))
        t_va = np.where(np.isfinite(v) & np.isfinite(a), t_va,
                        np.where(np.isfinite(v), dq / v, np.where(np.isfinite(a),
                                                                  2.0 * np.sqrt(dq / a), 0.0)))
        t_j = np.where(np.isfinite(j), np.cbrt(32.0 * dq / j), 0.0)
    return np.nan_to_num(np.maximum(t_va, t_j), nan=0.0)


class Search:
    """State and steps of the sequential LP (module docstring, steps 1-4)."""

    def __init__(self, q: FloatArray, lim: Limits, m: int, extra: int, h_via: FloatArray):
        self.m = m
        n_int, nj = q.shape[0] - 1, q.shape[1]
        self.nj = nj
        per = extra + 1
        self.n_seg = n_seg = n_int * per
        self.via = np.zeros(n_seg + 1, dtype=bool)
        self.via[::per] = True
        self.interval = np.repeat(np.arange(n_int), per)
        # limits per derivative order: (lower, upper, scale) each (nj,), inf = none
        self.lims: dict[int, tuple[FloatArray, FloatArray, FloatArray]] = {}
        if lim.max_position is not None:
            lo, hi = lim.lower("position", nj), lim.upper("position", nj)
            assert lo is not None and hi is not None
            self.lims[0] = (lo, hi, hi - lo)
        for r in lim.derivative_orders:
            lo, hi = lim.lower(QUANTITIES[r], nj), lim.upper(QUANTITIES[r], nj)
            assert lo is not None and hi is not None
            self.lims[r] = (lo, hi, np.maximum(np.abs(lo), np.abs(hi)))
        self.orders = tuple(sorted(self.lims))
        spread = np.ptp(q, axis=0)
        # scale of knot data: the largest derivative c that the limits of the lower
        # derivatives allow over one segment (e.g. acceleration / t for the jerk data:
        # the jerk limit itself is far larger on an arm, and a trust region in its units
        # lets a step wiggle the velocity between the samples)
        t_ref = float(h_via.sum()) / max(n_seg, 1)
        self.sigma = np.empty((m, nj))
        self.sigma[0] = np.where(spread > 0, spread, 1.0)
        for c in range(1, m):
            cand = [self.sigma[0] / t_ref**c]
            for k in range(1, c + 1):
                if k in self.lims:
                    cand.append(self.lims[k][2] / t_ref ** (c - k))
            self.sigma[c] = np.min(np.stack(cand), axis=0)
        self.h = np.repeat(h_via / per, per)
        self.h_min = 1e-6 * float(self.h.sum()) / n_seg
        d = np.zeros((n_seg + 1, m, nj))
        for i in range(n_int):
            for e in range(per):
                d[i * per + e, 0] = q[i] + (q[i + 1] - q[i]) * (e / per)
        d[-1, 0] = q[-1]
        self.d = d
        free = np.ones((n_seg + 1, m), dtype=bool)
        free[self.via, 0] = False
        free[0, 1:] = free[-1, 1:] = False
        self.free = free
        self.fk, self.fc = np.nonzero(free)
        self.nf = self.fk.size
        self.fidx = -np.ones((n_seg + 1, m), dtype=np.intp)
        self.fidx[free] = np.arange(self.nf)
        self.u = np.linspace(0.0, 1.0, _SAMPLES)
        self.rho = np.concatenate([np.arange(m), np.arange(m)]).astype(float)
        self._c_of = np.concatenate([np.arange(m), np.arange(m)])  # derivative of data column
        self._end_of = np.repeat([0, 1], m)  # knot (0: left, 1: right) of data column
        self.basis = dict(zip(range(4), _unit_basis(m, self.u, (0, 1, 2, 3)), strict=True))
        # every sample of every segment and joint, and the basis there (rows reuse it)
        s_i, k_i, j_i = (a.ravel() for a in np.indices((n_seg, self.u.size, nj)))
        self._samples = (s_i, self.u[k_i], j_i)
        self._sample_basis = {r: b[k_i] for r, b in self.basis.items()}
        self.lp_solves = 0
        self._ext_cache: dict[tuple[bytes, bytes], Any] = {}

    # ------------------------------------------------------------ evaluation
    def _y(self, h: FloatArray, d: FloatArray) -> FloatArray:
        p = h[:, None] ** np.arange(self.m)[None, :]
        return np.concatenate([d[:-1] * p[:, :, None], d[1:] * p[:, :, None]], axis=1)

    def values(self, h: FloatArray, d: FloatArray, r: int, basis: FloatArray | None = None
               ) -> FloatArray:
        """Derivative `r` at the samples, (S, K, J)."""
        b = self.basis[r] if basis is None else basis
        return np.einsum("kc,scj->skj", b, self._y(h, d)) * (h**-r)[:, None, None]

    def extremes(self, h: FloatArray, d: FloatArray
                 ) -> dict[int, tuple[FloatArray, FloatArray, FloatArray, FloatArray]]:
        """Per limited order r: each segment's largest and smallest value per joint and
        where (unit local time): ``(u_max, v_max, u_min, v_min)``, each (S, J). From the
        best sample, refined by `_NEWTON` Newton steps on derivative r + 1 (a step
        that goes the wrong way is not taken; the result never falls below the best
        sample). Cached for the last `_CACHED_POINTS` points."""
        key = (h.tobytes(), d.tobytes())
        got = self._ext_cache.get(key)
        if got is not None:
            return got
        y = self._y(h, d)
        n_seg, nj = self.n_seg, self.nj
        orders = self.orders
        n_o = len(orders)
        # points: (order, sign, segment, joint) flattened
        o_i, g_i, s_i, j_i = (a.ravel() for a in np.indices((n_o, 2, n_seg, nj)))
        r_p = np.asarray(orders)[o_i]
        sign = np.where(g_i == 0, 1.0, -1.0)
        vals = np.stack([self.values(h, d, r) for r in orders])  # (O, S, K, J)
        signed = vals[o_i, s_i, :, j_i] * sign[:, None]  # (P, K)
        k = np.argmax(signed, axis=1)
        best = signed[np.arange(k.size), k]
        u = self.u[k].copy()
        yp = y[s_i, :, j_i]  # (P, 2m)
        derivs = tuple(range(int(r_p.max()) + 3))
        pts = np.arange(u.size)
        for _ in range(_NEWTON):
            basis = np.stack(_unit_basis(self.m, u, derivs))  # (R, P, 2m)
            f1 = np.einsum("pc,pc->p", basis[r_p + 1, pts], yp)
            f2 = np.einsum("pc,pc->p", basis[r_p + 2, pts], yp)
            ok = sign * f2 < 0
            step = np.zeros_like(u)
            np.divide(f1, f2, out=step, where=ok)
            u = np.clip(u - step, 0.0, 1.0)
        basis = np.stack(_unit_basis(self.m, u, derivs))
        val = np.einsum("pc,pc->p", basis[r_p, pts], yp) * h[s_i] ** (-r_p.astype(float))
        better = sign * val > best
        u_out = np.where(better, u, self.u[k]).reshape(n_o, 2, n_seg, nj)
        v_out = np.where(better, val, sign * best).reshape(n_o, 2, n_seg, nj)
        out = {r: (u_out[a, 0], v_out[a, 0], u_out[a, 1], v_out[a, 1])
               for a, r in enumerate(orders)}
        if len(self._ext_cache) >= _CACHED_POINTS:
            self._ext_cache.pop(next(iter(self._ext_cache)))
        self._ext_cache[key] = out
        return out

    def needed(self, h: FloatArray, d: FloatArray) -> float:
        """Uniform time factor that brings velocity..jerk to (1 - margin) of the limits
        (at the refined extremes)."""
        g = 0.0
        for r, (_, v_max, _, v_min) in self.extremes(h, d).items():
            if r == 0:
                continue
            lo, hi, _ = self.lims[r]
            with np.errstate(invalid="ignore", divide="ignore"):
                ratio = np.maximum(np.where(np.isfinite(hi), v_max / hi, 0.0),
                                   np.where(np.isfinite(lo), v_min / lo, 0.0))
            g = max(g, (float(ratio.max()) / (1.0 - MARGIN)) ** (1.0 / r))
        return g

    def positions_ok(self, h: FloatArray, d: FloatArray) -> bool:
        if 0 not in self.lims:
            return True
        lo, hi, span = self.lims[0]
        _, p_max, _, p_min = self.extremes_of(h, d, 0)
        tight = 0.5 * MARGIN * span
        return bool(np.all(p_max <= hi - tight) and np.all(p_min >= lo + tight))

    def extremes_of(self, h: FloatArray, d: FloatArray, r: int
                    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        return self.extremes(h, d)[r]

    def scaled(self, h: FloatArray, d: FloatArray, g: float) -> tuple[FloatArray, FloatArray]:
        d = d.copy()
        d[:, 1:] /= (g ** np.arange(1, self.m))[None, :, None]
        return h * g, d

    # ----------------------------------------------------------------- rows
    def base_points(self, h: FloatArray, d: FloatArray
                    ) -> dict[int, list[tuple[NDArray[np.intp], FloatArray, NDArray[np.intp]]]]:
        """Points where the limits are linearised: every sample of every segment and
        joint, and each segment's current extremes; per order r a list of
        ``(segment, unit time, joint)`` arrays."""
        n_seg, nj = self.n_seg, self.nj
        pts: dict[int, list[tuple[NDArray[np.intp], FloatArray, NDArray[np.intp]]]] = {}
        s_e, j_e = (a.ravel() for a in np.indices((n_seg, nj)))
        for r, (umax, _, umin, _) in self.extremes(h, d).items():
            pts[r] = [self._samples,
                      (np.concatenate([s_e, s_e]), np.concatenate([umax.ravel(), umin.ravel()]),
                       np.concatenate([j_e, j_e]))]
        return pts

    def violated_points(self, h: FloatArray, d: FloatArray
                        ) -> dict[int, tuple[NDArray[np.intp], FloatArray, NDArray[np.intp]]]:
        """The extremes of (h, d) beyond their (tightened) limit, per order."""
        out = {}
        for r, (umax, vmax, umin, vmin) in self.extremes(h, d).items():
            lo, hi, scl = self.lims[r]
            if r == 0:
                up = vmax > hi - 0.5 * MARGIN * scl
                down = vmin < lo + 0.5 * MARGIN * scl
            else:
                up = np.isfinite(hi) & (vmax > hi * (1.0 - 0.5 * MARGIN))
                down = np.isfinite(lo) & (vmin < lo * (1.0 - 0.5 * MARGIN))
            s1, j1 = np.nonzero(up)
            s2, j2 = np.nonzero(down)
            if s1.size + s2.size:
                out[r] = (np.concatenate([s1, s2]), np.concatenate([umax[s1, j1], umin[s2, j2]]),
                          np.concatenate([j1, j2]))
        return out

    def _rows(self, h: FloatArray, d: FloatArray,
              pts: dict[int, list[tuple[NDArray[np.intp], FloatArray, NDArray[np.intp]]]],
              trust: float, data_box: float, with_h: bool, soft: bool
              ) -> tuple[list[FloatArray], list[NDArray[np.intp]], list[NDArray[np.intp]],
                         list[FloatArray], int]:
        """Linearised rows (normalised by their limit) at the points `pts`: COO parts and
        right-hand sides; columns ``[dh/h (S), data (J nf), slack (J)]``. A row that
        cannot reach its limit inside the trust region is left out."""
        m, n_seg, nj, nf = self.m, self.n_seg, self.nj, self.nf
        y = self._y(h, d)
        data_rows, data_cols, data_vals, rhs = [], [], [], []
        n_rows = 0
        for r, groups in pts.items():
            lo, hi, scl = self.lims[r]
            for s_i, u_flat, j_i in groups:
                if u_flat is self._samples[1]:
                    basis_rows = self._sample_basis[r]
                else:
                    (basis_rows,) = _unit_basis(m, u_flat, (r,))
                yp = y[s_i, :, j_i]
                hr = h[s_i] ** -r
                val = np.einsum("pc,pc->p", basis_rows, yp) * hr
                gd = np.einsum("pc,pc->p", basis_rows * (self.rho - r)[None, :], yp) * hr
                # knot data of both ends: global column (or -1 where pinned) and coefficient
                knot = s_i[:, None] + self._end_of[None, :]  # (P, 2m)
                fcol = self.fidx[knot, self._c_of[None, :]]
                col = np.where(fcol >= 0, n_seg + j_i[:, None] * nf + fcol, -1)
                coef = np.where(fcol >= 0, basis_rows * h[s_i, None] ** (self._c_of - r)[None, :]
                                * self.sigma[self._c_of[None, :], j_i[:, None]], 0.0)
                reach = (np.abs(gd) * trust * with_h + np.abs(coef).sum(axis=1) * data_box
                         ) / scl[j_i]
                for side in (1.0, -1.0):
                    bound = hi[j_i] if side > 0 else lo[j_i]
                    finite = np.isfinite(bound)
                    if r == 0:
                        tight = bound - side * MARGIN * scl[j_i]
                    else:
                        tight = bound * (1.0 - MARGIN)
                    slack = side * (np.where(finite, tight, 0.0) - val) / scl[j_i]
                    keep = np.flatnonzero(finite & (slack <= reach))
                    if keep.size == 0:
                        continue
                    idx = np.arange(n_rows, n_rows + keep.size)
                    inv = side / scl[j_i[keep]]
                    if with_h:
                        data_rows.append(idx)
                        data_cols.append(s_i[keep])
                        data_vals.append(gd[keep] * inv)
                    ck = col[keep]
                    used = ck >= 0
                    data_rows.append(np.broadcast_to(idx[:, None], ck.shape)[used])
                    data_cols.append(ck[used])
                    data_vals.append((coef[keep] * inv[:, None])[used])
                    if soft and r > 0:  # one slack: the largest excess, in limit units
                        data_rows.append(idx)
                        data_cols.append(np.full(keep.size, n_seg + nj * nf))
                        data_vals.append(-np.ones(keep.size))
                    rhs.append(slack[keep])
                    n_rows += keep.size
        return data_vals, data_rows, data_cols, rhs, n_rows

    def _lp(self, h: FloatArray, d: FloatArray, trust: float, with_h: bool
            ) -> tuple[FloatArray, FloatArray] | None:
        """One step of the search (`with_h`), or a restoration of the positions at fixed
        intervals (velocity..jerk elastic): the LP at the base points, re-solved with the
        new point's violated extremes added (linearised at the base point) until there
        are none or `_EXCHANGE` rounds have passed. Returns the new (h, d) or None."""
        n_seg, nj, nf = self.n_seg, self.nj, self.nf
        soft = not with_h
        box = _DATA_BOX * trust
        pts = self.base_points(h, d)
        n_var = n_seg + nj * nf + (1 if soft else 0)
        c = np.zeros(n_var)
        lb = np.full(n_var, -box)
        ub = np.full(n_var, box)
        if with_h:
            c[:n_seg] = h / float(h.sum())
            lb[:n_seg] = np.maximum(-trust, self.h_min / h - 1.0)
            ub[:n_seg] = trust
        else:
            lb[:n_seg] = ub[:n_seg] = 0.0
            c[n_seg + nj * nf:] = 1.0
            lb[n_seg + nj * nf:] = 0.0
            ub[n_seg + nj * nf:] = np.inf
        out = None
        lp = RowGenerationLP(c, lb, ub)
        for _ in range(_EXCHANGE):
            vals, rows, cols, rhs, n_rows = self._rows(h, d, pts, trust, box, with_h, soft)
            lp.add_candidates(sp.csr_matrix(
                (np.concatenate(vals) if vals else np.zeros(0),
                 (np.concatenate(rows) if rows else np.zeros(0, dtype=np.intp),
                  np.concatenate(cols) if cols else np.zeros(0, dtype=np.intp))),
                shape=(n_rows, n_var),
            ), np.concatenate(rhs) if n_rows else np.zeros(0))
            self.lp_solves += 1
            x = lp.solve()
            if x is None:
                return out
            h_new = h * (1.0 + x[:n_seg])
            d_new = d.copy()
            step = x[n_seg: n_seg + nj * nf].reshape(nj, nf)
            d_new[self.fk, self.fc, :] += (step * self.sigma[self.fc, :].T).T
            out = (h_new, d_new)
            new = self.violated_points(h_new, d_new)
            if not with_h:
                new.pop(1, None), new.pop(2, None), new.pop(3, None)  # elastic there
            if not new:
                break
            pts = {r: [p] for r, p in new.items()}  # only the new points' rows next round
        return out

    # ------------------------------------------------------------------ run
    def start(self) -> None:
        # knot velocities: the harmonic mean of the adjacent chord velocities where a
        # joint keeps its direction (0 where it turns); zero data if that leaves the range
        d = self.d.copy()
        chord = np.diff(d[:, 0], axis=0) / self.h[:, None]
        left, right = chord[:-1], chord[1:]
        with np.errstate(divide="ignore", invalid="ignore"):
            v = np.where(left * right > 0, 2.0 * left * right / (left + right), 0.0)
        d[1:-1, 1] = np.where(self.free[1:-1, 1, None], v, 0.0)
        cand = self.scaled(self.h, d, self.needed(self.h, d))
        if self.positions_ok(*cand):
            self.h, self.d = cand
            return
        g = self.needed(self.h, self.d)
        if g > 0:
            self.h, self.d = self.scaled(self.h, self.d, g)

    def run(self, tolerance: float, max_iterations: int) -> dict[str, Any]:
        trust = _TRUST0
        iterations = accepted = 0
        start_total = float(self.h.sum())
        small = 0
        for iterations in range(1, max_iterations + 1):  # noqa: B007 (reported)
            total = float(self.h.sum())
            step = self._lp(self.h, self.d, trust, True)
            ok = False
            if step is not None:
                h_new, d_new = step
                # the best knot data at the new intervals (exact there: the constraints
                # are linear in the data), positions hard, the largest excess minimised
                fixed = self._lp(h_new, d_new, trust, False)
                if fixed is not None and self.positions_ok(*fixed) and (
                        self.needed(*fixed) <= self.needed(h_new, d_new)
                        or not self.positions_ok(h_new, d_new)):
                    h_new, d_new = fixed
                elif not self.positions_ok(h_new, d_new):
                    h_new = None  # type: ignore[assignment]
                if h_new is not None:
                    g = self.needed(h_new, d_new)
                    h_new, d_new = self.scaled(h_new, d_new, g)
                    ok = float(h_new.sum()) < total and self.positions_ok(h_new, d_new)
            if ok:
                gain = total - float(h_new.sum())
                self.h, self.d = h_new, d_new
                accepted += 1
                trust = min(_TRUST_MAX, 2.0 * trust)
                small = small + 1 if gain < tolerance * total else 0
                if small >= _SMALL_STEPS:
                    break
            else:
                trust *= 0.3
                if trust < _TRUST_MIN:
                    break
        return {"iterations": iterations, "accepted_steps": accepted,
                "lp_solves": self.lp_solves, "start_duration": start_total,
                "search_duration": float(self.h.sum())}


class RowGenerationLP:
    """``argmin c x`` subject to candidate rows ``a x <= b`` and ``lb <= x <= ub``
    (HiGHS dual simplex through ``highspy``, no presolve), by row generation: the
    candidates of smallest slack first, then every candidate the solution violates,
    until none is, so the optimum is the full LP's. Candidates added later (the
    search's exchange rounds) re-solve from the last basis."""

    def __init__(self, c: FloatArray, lb: FloatArray, ub: FloatArray):
        import highspy

        self._inf = highspy.kHighsInf
        self._optimal = highspy.HighsModelStatus.kOptimal
        self.hs = hs = highspy.Highs()
        hs.setOptionValue("output_flag", False)
        hs.setOptionValue("presolve", "off")
        for key, value in _HIGHS_OPTIONS.items():
            hs.setOptionValue(key, value)
        hs.addCols(c.size, c, lb, ub, 0, np.zeros(1, dtype=np.int32),
                   np.zeros(0, dtype=np.int32), np.zeros(0))
        self.n = c.size
        self.pending: list[tuple[sp.csr_matrix, FloatArray]] = []

    def _add(self, a: sp.csr_matrix, b: FloatArray) -> None:
        self.hs.addRows(b.size, np.full(b.size, -self._inf), b, a.nnz,
                        a.indptr[:-1].astype(np.int32), a.indices.astype(np.int32), a.data)

    def add_candidates(self, a: sp.csr_matrix, b: FloatArray) -> None:
        first = np.zeros(b.size, dtype=bool)
        first[np.argsort(b, kind="stable")[:max(self.n, int(_LP_FIRST_ROWS * b.size))]] = True
        if first.any():
            self._add(a[first], b[first])
        if not first.all():
            self.pending.append((a[~first], b[~first]))

    def solve(self) -> FloatArray | None:
        """The optimum over every candidate, or None if infeasible."""
        while True:
            self.hs.run()
            if self.hs.getModelStatus() != self._optimal:
                return None
            x = np.asarray(self.hs.getSolution().col_value, dtype=np.float64)
            rest = []
            for a, b in self.pending:
                bad = a @ x > b + 1e-9 * np.maximum(1.0, np.abs(b))
                if bad.any():
                    self._add(a[bad], b[bad])
                    if not bad.all():
                        rest.append((a[~bad], b[~bad]))
                else:
                    rest.append((a, b))
            if len(rest) == len(self.pending) and all(
                    r[1].size == p[1].size for r, p in zip(rest, self.pending, strict=True)):
                return x
            self.pending = rest


