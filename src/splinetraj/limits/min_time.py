"""The shortest trigonometric spline through via points within every limit.

:func:`min_time_spline` times a rest-to-rest trigonometric spline of order ``m``
through the via points, in order, so that the motion is as short as it can find while
every limit holds: joint range, velocity, acceleration and jerk. Interval lengths and
knot derivatives are both free, and free knots (``via_mask`` False) inside the
intervals add segments whose positions are free too.

The family: every segment has the normalised length ``theta = pi / m`` (eq (7) applied
per segment: ``s_i = pi / (m h_i)``), so a segment's shape in unit local time
``u = x / h_i`` does not depend on its length; derivative ``r`` at ``u`` is
``h_i**-r sum_c U_c^(r)(u) h_i**c d_c`` over the Hermite data ``d_c`` of its two knots,
with one fixed basis ``U`` (measured: the choice of ``theta`` in 0.3..2.5 changes the
durations by < 1 %; ``theta <= pi`` keeps every segment at rest monotone).

The search (sequential linear programming in the intervals and the knot data, measured
against alternatives in docs/limits.md):

1. start: per interval the slowest joint's rest-to-rest time for its displacement,
   split equally among its segments, zero knot derivatives, then one uniform time
   scaling to the limits (exact: derivative ``r`` scales as ``k**-r``);
2. linearise every limit at sample points (``_SAMPLES`` per segment) and at each
   segment's current extremes in ``(dh/h, d)`` and solve the LP "shortest total
   duration" inside a trust region (HiGHS, :func:`scipy.optimize.linprog`); rows that
   cannot reach their limit inside the trust region are left out;
3. the step is made feasible without the linearisation: positions by an LP in the
   knot data at the new intervals (exact there), velocity, acceleration and jerk by
   one uniform time scaling; it is kept if the total duration fell;
4. stop when a step gains less than `tolerance` of the duration, or the trust region
   has shrunk to nothing, or after `max_iterations`;
5. finish exactly: at the final intervals (stretched by ``1 + _MARGIN``) the knot
   derivatives are chosen by the fixed-time QP of :mod:`splinetraj.limits.planning`
   (minimum jerk within the limits, ``check_limits`` as the arbiter); if it is
   infeasible there, the intervals are stretched further until it is not.

The result is a local optimum of the discretised problem (an LP step from the
converged point gains less than `tolerance`), not a proven global one.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from functools import lru_cache
from typing import Any

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike, NDArray

from .._validation import as_float_array, as_joint_names, as_knots, as_order, as_times, as_unit
from ..exceptions import InfeasibleLimitsError, InputError, LimitsError
from ..trajectory import Trajectory
from .check import check_limits
from .planning import FixedTimes, per_segment_block, solve_within_limits
from .spec import QUANTITIES, Limits

__all__ = ["min_time_spline"]

FloatArray = NDArray[np.float64]

#: Orders accepted (rest to rest needs derivatives 1..m-1 at the ends; m = 2 cannot
#: bound the jerk at knots).
_ORDERS = (3, 4, 5, 6)

#: Largest number of free knots per interval.
_MAX_EXTRA = 8

#: Samples per segment in the linearised problem (the extremes are added to them).
_SAMPLES = 13

#: Newton steps refining each segment's extremes in the search.
_NEWTON = 3

#: LP solves per step: the new point's violated extremes are added and the LP re-solved.
_EXCHANGE = 3

#: Relative margin of the limits in the search (the exact finish restores them).
_MARGIN = 2e-4

#: Trust region: initial and largest relative interval change; knot data may move by
#: `_DATA_BOX` times the trust region, in units of the limit of their derivative.
_TRUST0, _TRUST_MAX, _TRUST_MIN = 0.2, 0.5, 1e-4
_DATA_BOX = 1.0

#: Exact checks of the search's point, each followed by its exact uniform stretch.
_FINISH_ROUNDS = 4

#: Stretch factors tried, in turn, when the fixed-time QP is infeasible at the found timing.
_FINISH_STRETCH = (1.0, 1.001, 1.01, 1.05, 1.2, 1.5, 2.0, 4.0)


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


def _rest_to_rest(dq: FloatArray, v: FloatArray, a: FloatArray, j: FloatArray) -> FloatArray:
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


class _Search:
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
        self.lp_solves = 0
        self._ext_cache: tuple[tuple[bytes, bytes], Any] | None = None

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
        sample). Cached for the last point."""
        key = (h.tobytes(), d.tobytes())
        if self._ext_cache is not None and self._ext_cache[0] == key:
            return self._ext_cache[1]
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
        self._ext_cache = (key, out)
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
            g = max(g, (float(ratio.max()) / (1.0 - _MARGIN)) ** (1.0 / r))
        return g

    def positions_ok(self, h: FloatArray, d: FloatArray) -> bool:
        if 0 not in self.lims:
            return True
        lo, hi, span = self.lims[0]
        _, p_max, _, p_min = self.extremes_of(h, d, 0)
        tight = 0.5 * _MARGIN * span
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
        n_seg, nj, k_n = self.n_seg, self.nj, self.u.size
        s_i, k_i, j_i = (a.ravel() for a in np.indices((n_seg, k_n, nj)))
        pts: dict[int, list[tuple[NDArray[np.intp], FloatArray, NDArray[np.intp]]]] = {}
        s_e, j_e = (a.ravel() for a in np.indices((n_seg, nj)))
        for r, (umax, _, umin, _) in self.extremes(h, d).items():
            pts[r] = [(s_i, self.u[k_i], j_i),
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
                up = vmax > hi - 0.5 * _MARGIN * scl
                down = vmin < lo + 0.5 * _MARGIN * scl
            else:
                up = np.isfinite(hi) & (vmax > hi * (1.0 - 0.5 * _MARGIN))
                down = np.isfinite(lo) & (vmin < lo * (1.0 - 0.5 * _MARGIN))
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
                        tight = bound - side * _MARGIN * scl[j_i]
                    else:
                        tight = bound * (1.0 - _MARGIN)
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
        from scipy.optimize import linprog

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
        for _ in range(_EXCHANGE):
            vals, rows, cols, rhs, n_rows = self._rows(h, d, pts, trust, box, with_h, soft)
            a = sp.csr_matrix(
                (np.concatenate(vals) if vals else np.zeros(0),
                 (np.concatenate(rows) if rows else np.zeros(0, dtype=np.intp),
                  np.concatenate(cols) if cols else np.zeros(0, dtype=np.intp))),
                shape=(n_rows, n_var),
            )
            self.lp_solves += 1
            res = linprog(c, A_ub=a if n_rows else None,
                          b_ub=np.concatenate(rhs) if n_rows else None,
                          bounds=np.stack([lb, ub], axis=1), method="highs")
            if res.status != 0 or res.x is None:
                return out
            x = res.x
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
            for r, p in new.items():
                pts.setdefault(r, []).append(p)
        return out

    # ------------------------------------------------------------------ run
    def start(self) -> None:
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
                if small >= 2:
                    break
            else:
                trust *= 0.3
                if trust < _TRUST_MIN:
                    break
        return {"iterations": iterations, "accepted_steps": accepted,
                "lp_solves": self.lp_solves, "start_duration": start_total,
                "search_duration": float(self.h.sum())}


def min_time_spline(
    positions: ArrayLike,
    limits: Limits,
    *,
    order: int = 4,
    extra_knots: int = 1,
    times: ArrayLike | None = None,
    tolerance: float = 1e-3,
    max_iterations: int = 40,
    unit: str | None = None,
    joint_names: Sequence[str] | None = None,
) -> Trajectory:
    """The shortest rest-to-rest trigonometric spline through `positions` within `limits`.

    Parameters
    ----------
    positions : (n_knots,) or (n_knots, n_joints) array_like
        Via points, passed in this order (n_knots >= 2), inside the joint range of
        `limits` if it has one. Unit: that of `limits` (radians for
        :mod:`splinetraj.robots`).
    limits : Limits
        Every limit is met exactly (``check_limits`` passes): joint range, velocity,
        acceleration and jerk; at least one of velocity, acceleration and jerk must be
        finite for a moving joint, or nothing bounds the speed.
    order : int
        Order ``m`` of the segments, 3..6 (4: jerk continuous). Derivatives
        ``1..m-1`` are zero at both ends.
    extra_knots : int
        Free knots inside every interval (0..8): their positions and derivatives are
        chosen by the search, ``via_mask`` is False there. Default 1 (measured in
        docs/limits.md: 5-15 % shorter than none on the benchmark sets).
    times : (n_knots,) array_like, optional
        Initial knot times (a starting timing for the search; the result starts at
        ``times[0]``). Default: per interval the slowest joint's rest-to-rest time.
    tolerance : float
        Stop when a step shortens the motion by less than this fraction (twice in a
        row). In (0, 0.1).
    max_iterations : int
        Largest number of LP steps of the search (>= 1).
    unit, joint_names : optional
        The unit of `positions` and the joint names (as in
        :func:`~splinetraj.cubic_spline`); `limits` are matched to them
        (:meth:`~splinetraj.Limits.for_trajectory`: rad <-> deg converted, joints by
        name). Default: those of `limits`. The result declares them.

    Returns
    -------
    Trajectory
        ``method`` ``f"trig{order}"``, via points at ``knot_times``, free knots in
        between (``via_mask`` False). ``info``: ``'producer'`` (``'min_time_spline'``),
        ``'options'`` (re-plan at other times: ``scale_to_limits(method=
        'per_interval')``), ``'knot_derivatives'`` (every breakpoint), ``'min_time'``
        (iterations, LP solves, the durations of the start, the search and the
        result, and the stretch the exact finish needed) and ``'limits_plan'``.

    Raises
    ------
    InputError
        Bad positions, order, extra_knots, times, tolerance or max_iterations;
        positions that do not move.
    LimitsError
        `limits` malformed, for another number of joints, or without a velocity,
        acceleration or jerk limit that bounds a moving joint.
    InfeasibleLimitsError
        A via point outside the joint range.

    Notes
    -----
    The search and its measured quality are in the module docstring of
    :mod:`splinetraj.limits.min_time` and in docs/limits.md (durations against TOPP-RA and
    Drake on random Panda via points). Each segment is Definition 1's eq (5) with
    ``theta = pi / m``, i.e. its own eq (7) time scale ``s_i = pi / (m h_i)``.

    Examples
    --------
    >>> from splinetraj import Limits, check_limits
    >>> lim = Limits(max_velocity=1.0, max_acceleration=2.0, max_jerk=20.0,
    ...              min_position=-1.0, max_position=2.0)
    >>> traj = min_time_spline([0.0, 1.0, 0.5], lim)
    >>> check_limits(traj, lim).ok, traj.n_segments, traj.knot_positions.tolist()
    (True, 4, [0.0, 1.0, 0.5])
    """
    q_in = as_float_array(positions, "positions")
    if q_in.ndim not in (1, 2) or q_in.shape[0] < 2:
        raise InputError(
            f"`positions` must have shape (n_knots,) or (n_knots, n_joints) with n_knots >= 2; "
            f"got shape {q_in.shape}"
        )
    q, scalar = as_knots(q_in, q_in.shape[0], "positions")
    nj = q.shape[1]
    if not isinstance(limits, Limits):
        raise LimitsError(f"`limits` must be a splinetraj.Limits; got {type(limits).__name__}")
    lim = limits._matched(nj, as_unit(unit), as_joint_names(joint_names, nj))
    names = as_joint_names(joint_names, nj) or lim.joint_names
    m = as_order(order, "order", _ORDERS[0], _ORDERS[-1])
    extra = as_order(extra_knots, "extra_knots", 0, _MAX_EXTRA)
    iters = as_order(max_iterations, "max_iterations", 1, 10_000)
    tol_arr = as_float_array(tolerance, "tolerance")
    if tol_arr.ndim != 0 or not (0.0 < float(tol_arr) < 0.1):
        raise InputError(f"`tolerance` must be a scalar in (0, 0.1); got {tolerance!r}")
    tol = float(tol_arr)
    t0 = 0.0
    dq = np.diff(q, axis=0)
    moving = np.any(dq != 0.0, axis=0)
    if not moving.any():
        raise InputError("`positions` do not move: every via point is the same, nothing to time")
    v, a, j = (np.full(nj, np.inf) if getattr(lim, f"max_{n}") is None
               else np.broadcast_to(getattr(lim, f"max_{n}"), (nj,)).astype(float)
               for n in ("velocity", "acceleration", "jerk"))
    # asymmetric limits: the tighter side bounds the rest-to-rest estimate
    for arr, name in ((v, "velocity"), (a, "acceleration"), (j, "jerk")):
        lo_q = lim.lower(name, nj)
        if lo_q is not None:
            np.minimum(arr, np.abs(lo_q), out=arr)
    bounded = np.isfinite(v) | np.isfinite(a) | np.isfinite(j)
    if np.any(moving & ~bounded):
        jj = int(np.flatnonzero(moving & ~bounded)[0])
        raise LimitsError(
            f"{lim.joint_label(jj, names)} moves but has no finite velocity, acceleration or "
            "jerk limit: nothing bounds how fast it may go, so there is no shortest motion"
        )
    if lim.max_position is not None:
        lo_p, hi_p = lim.lower("position", nj), lim.upper("position", nj)
        assert lo_p is not None and hi_p is not None
        bad = (q < lo_p) | (q > hi_p)
        if bad.any():
            k, jj = (int(x) for x in np.argwhere(bad)[0])
            raise InfeasibleLimitsError(
                f"via point {k} of {lim.joint_label(jj, names)} is {float(q[k, jj])!r}, outside "
                f"the joint range [{float(lo_p[jj])!r}, {float(hi_p[jj])!r}]"
            )
    if times is not None:
        t_in = as_times(times, "times")
        if t_in.size != q.shape[0]:
            raise InputError(
                f"`times` must hold one time per via point ({q.shape[0]}); got {t_in.size}"
            )
        h_via = np.diff(t_in)
        t0 = float(t_in[0])
    else:
        h_via = _rest_to_rest(dq, v[None, :], a[None, :], j[None, :]).max(axis=1)
        floor = 1e-3 * float(h_via.max())
        h_via = np.maximum(h_via, floor)
    search = _Search(q, lim, m, extra, h_via)
    search.start()
    stats = search.run(tol, iters)
    options = _options(m, extra, lim)
    g = 1.0 + _MARGIN
    for _ in range(_FINISH_ROUNDS):
        h, d = search.scaled(search.h, search.d, g)
        breaks = t0 + np.concatenate([[0.0], np.cumsum(h)])
        traj = _trajectory(breaks, search.via, d, m, scalar, options, {})
        report = check_limits(traj, lim)
        stats.update(finish_stretch=g, duration=float(breaks[-1] - breaks[0]),
                     finish="search point")
        if report.ok:
            return _trajectory(breaks, search.via, d, m, scalar, options,
                               {"min_time": stats, "limits_plan": {"check_rounds": 1}}
                               ).labelled(unit=lim.unit, joint_names=names)
        if any(v.quantity == "position" for v in report.violations):
            break
        # velocity..jerk only: the exact uniform factor (derivative r scales as k**-r)
        f = max(v.ratio ** (1.0 / QUANTITIES.index(v.quantity)) for v in report.violations)
        g *= f * (1.0 + 1e-12)
    # the joint range is crossed between the search's points: choose the knot data at
    # these times by the exact fixed-time QP (minimum jerk within the limits)
    last: InfeasibleLimitsError | None = None
    for stretch in _FINISH_STRETCH:
        h, d = search.scaled(search.h, search.d, g * stretch)
        breaks = t0 + np.concatenate([[0.0], np.cumsum(h)])
        stats.update(finish_stretch=g * stretch, duration=float(breaks[-1] - breaks[0]),
                     finish="fixed-time QP")
        try:
            return _plan_at(breaks, search.via, d, ~search.free, m, lim, scalar,
                            options=options, start=d, extra_info={"min_time": stats}
                            ).labelled(unit=lim.unit, joint_names=names)
        except InfeasibleLimitsError as exc:
            last = exc
    raise InfeasibleLimitsError(  # pragma: no cover - not reached on the benchmark sets
        f"min_time_spline: the exact finish failed even with the found timing stretched "
        f"{_FINISH_STRETCH[-1]}x: {last}"
    )


def _trajectory(breaks: FloatArray, via: NDArray[np.bool_], d: FloatArray, m: int,
                scalar: bool, options: dict[str, Any], extra_info: dict[str, Any]
                ) -> Trajectory:
    h = np.diff(breaks)
    theta = np.full(h.size, math.pi / m)
    block = per_segment_block(theta, theta / h, d, m)
    info = {"producer": "min_time_spline", "options": options,
            "knot_derivatives": np.array(d), **extra_info}
    return Trajectory._trusted(np.array(breaks, dtype=np.float64), block, via=via.copy(),
                               method=f"trig{m}", info=info, scalar_joint=scalar)


def _options(m: int, extra: int, lim: Limits) -> dict[str, Any]:
    """What was asked (a record: no re-planner reproduces a searched timing)."""
    from .planning import limits_fields as _limits_fields

    return {"order": m, "extra_knots": extra, "limits": _limits_fields(lim)}


def _plan_at(breaks: FloatArray, via: NDArray[np.bool_], d: FloatArray,
             pinned: NDArray[np.bool_], m: int, lim: Limits, scalar: bool,
             options: dict[str, Any], start: FloatArray | None,
             extra_info: dict[str, Any] | None = None) -> Trajectory:
    """Minimum-jerk knot data of the family at `breaks` within `lim` (exact), with the
    entries `pinned` (S+1, m) of `d` fixed."""
    h = np.diff(breaks)
    n_seg = h.size
    theta = np.full(n_seg, math.pi / m)
    scale = theta / h
    nj = d.shape[2]
    mask = np.repeat(pinned[:, :, None], nj, axis=2)
    ft = FixedTimes(breaks=breaks, theta=theta, scale=scale, order=m, cost_theta=theta,
                    cost_scale=scale, cost_order=m, power=3, mask=mask,
                    values=np.where(mask, d, 0.0))
    kd, block, report = solve_within_limits(ft, lim, start=start)
    info = {"producer": "min_time_spline", "options": options, "knot_derivatives": kd,
            "limits_plan": report, **(extra_info or {})}
    return Trajectory._trusted(np.array(breaks, dtype=np.float64), block, via=via.copy(),
                               method=f"trig{m}", info=info, scalar_joint=scalar)
