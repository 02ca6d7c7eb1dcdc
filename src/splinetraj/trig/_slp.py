"""The search of :func:`~splinetraj.min_time_spline`: sequential linear programming.

The unknowns are the segment lengths ``h`` and the free knot data ``d`` of a
trigonometric spline whose segments all have ``theta = pi / m`` (see
:mod:`splinetraj.trig.min_time`): derivative ``r`` at unit local time ``u`` is
``h_i**-r sum_c U_c^(r)(u) h_i**c d_c``, smooth in ``(h, d)``.

The search (sequential linear programming in the intervals and the knot data, measured
against alternatives in docs/limits.md):

1. start: the knot data of the clamped cubic spline through the via points (its
   positions at the free knots, its velocity, acceleration and jerk at every knot),
   drawn halfway towards the chord, and then onto it, in each interval and joint
   whose positions leave the range; intervals first the slowest joint's rest-to-rest
   time, then ``_START_ROUNDS`` times each interval scaled by its own factor to the
   limits (the cubic follows the new intervals), then one uniform time scaling
   (exact: derivative ``r`` scales as ``k**-r``). Measured on the benchmark sets: the
   start is 1.29-1.30x the search's result (median; 1.51-1.57x with the harmonic-mean
   knot velocities and the rest-to-rest intervals of before, 1.41-1.50x with those
   velocities and the per-interval scaling);
2. linearise every limit at sample points (``_SAMPLES`` per segment) and at each
   segment's current extremes in the step ``(dh/h, data step)`` and solve the LP
   "shortest total duration" inside a trust region (HiGHS dual simplex through
   ``highspy``, rows by row generation, cold:
   :class:`~splinetraj.trig._row_lp.RowGenerationLP`); each data step costs
   ``_DATA_COST`` (split ``p - n``: a datum no row needs stays); rows that cannot
   reach their limit inside the trust region, or that no step can change, are left
   out (the rows and the extremes are compiled kernels:
   :mod:`splinetraj.trig._search_kernels`);
3. the step is made feasible without the linearisation: positions by an LP in the
   knot data at the new intervals (exact there; re-solved with the positions' new
   extremes added, up to ``_EXCHANGE_RESTORE`` rounds), velocity, acceleration and
   jerk by one uniform time scaling; it is kept if the total duration fell, else the
   fractions ``_LINE`` of the LP's step are tried (no LP) before the trust region
   shrinks;
4. a kept step that gains less than ``_RHO`` of what its LP promised shrinks the
   trust region (the linearisation was poor there); one that does not is a small
   step if it gains less than `tolerance` of the duration, or less than ``_PREDICT``
   times that while the next gain predicted from the last two would be below it;
   stop after ``_SMALL_STEPS`` small steps in a row, or when the trust region has
   shrunk below ``_TRUST_MIN``, or after `max_iterations`.

A via point on (within the margin of) a bound of the joint range can only be touched:
its velocity (and jerk) stay 0 and its acceleration points inward, and the range the
search keeps positions in is widened there by the knot's own rounding.

Measured (``python benchmarks/bench_limits.py --only-min-time``, its breakdown line, at
23:05 UTC on a shared machine, load 4-5): 4 steps and 8 LPs per plan (6 and 12 with the
rest-to-rest start and without the predicted stop, 8 and 18-20 before the split data
steps); planning 21.6-22.4 ms against TOPP-RA's 24.9-25.1 ms at 5 via points, 40.6-42.1
against 50.5-50.6 ms at 10 (main before these changes, in the run just after: 29.3
against 25.6 and 66.6 against 51.0 ms); durations / TOPP-RA's median 1.023 and 0.990,
p90 1.064 and 1.023 (before 1.025 / 1.052 and 0.999 / 1.025). The LPs (HiGHS and the
building and checking of their rows) take 50-62 % of the time, the assembly of the rows
9-10 %, the extremes 11 %, the exact finish's ``check_limits`` 4-5 %, the start and
bookkeeping the rest (14-24 %).
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..limits.spec import QUANTITIES, Limits
from ._row_lp import RowGenerationLP, _Rows, new_solver
from ._search_kernels import search_extremes, search_rows
from ._start import StartMixin
from .limited import per_segment_block

__all__ = ["Search", "MARGIN", "rest_to_rest"]

FloatArray = NDArray[np.float64]

#: Samples per segment in the linearised problem (the extremes are added to them).
_SAMPLES = 13

#: Points whose extremes are kept (a step evaluates a few points several times).
_CACHED_POINTS = 6

#: Newton steps refining each segment's extremes in the search.
_NEWTON = 3

#: LP solves per step: the new point's violated extremes are added and the LP re-solved
#: (measured: 3 rounds gave 0.5-1 % shorter results at twice the LP time; the
#: restoration LP and the line search recover most of it).
_EXCHANGE = 1

#: The same for the restoration at fixed intervals, where only the positions' new
#: extremes are added (its rows are exact there, so a round or two meets them). With
#: one round, on 6 of the benchmark sets, the restored point left the range by
#: 1e-6..1e-3 of the span in 0 to 11 of a plan's 10-15 steps, each a step lost.
_EXCHANGE_RESTORE = 3

#: A step that gains less than this many times the tolerance also stops the search
#: when the next gain, predicted from the last two (``gain**2 / previous gain``: linear
#: convergence), would be below the tolerance. Measured on the benchmark sets (with the
#: cubic start): 4 steps and 8 LPs per plan instead of 5 and 10, durations 0.1-0.5 %
#: longer (median; p90 1.064 instead of 1.044 of TOPP-RA's at 5 via points, 1.023
#: instead of 1.016 at 10), as with a tolerance of 2e-2.
_PREDICT = 2.0

#: Share of its LP's promised gain below which a kept step shrinks the trust region and
#: is not taken as a sign of convergence. Measured: no benchmark set has a step below
#: it; on docs/cli.md's two-joint example the third step gained 0.26 % of the 3.3 % its
#: LP promised (the search stopped there at 2.954 s; 2.871 s with the rule).
_RHO = 0.25

#: Relative margin of the limits in the search (the exact finish restores them).
MARGIN = 2e-4

#: Steps in a row that gain less than the tolerance before the search stops. Measured
#: on the benchmark sets (split data steps, trust region 0.2): 1 instead of 2 gives
#: durations 0.3-0.8 % longer (median) with 2 LPs fewer per plan.
_SMALL_STEPS = 1

#: Trust region: initial and largest relative interval change; knot data may move by
#: `_DATA_BOX` times the trust region, in units of the limit of their derivative (on
#: top of following their segments' time scale); the factors it grows by after an
#: accepted step and shrinks by after a rejected one. Measured on the benchmark sets
#: with the split data steps: 0.25 needs 6 steps where 0.2 needs 7 at about the same
#: LP size; 0.4 needs 4-5 steps, but more rows reach their limit inside the trust
#: region and each LP takes about 2x as long (slower overall).
_TRUST0, _TRUST_MAX, _TRUST_MIN = 0.25, 0.25, 0.01
_TRUST_UP, _TRUST_DOWN = 2.0, 0.3
_DATA_BOX = 1.0

#: Fractions of a rejected step tried before the trust region shrinks (each costs one
#: evaluation of the extremes, no LP).
_LINE = (0.5, 0.25)

#: Cost of a data step (per unit of its scale ``sigma``, summed over the data) in the
#: LPs, relative to the duration: it only breaks ties, so that a datum no row needs
#: stays where it is. Without it (a zero-cost boxed column sits at a bound) every step
#: moved 100-160 of the 175 data of a 5-point plan by the full trust region, and the
#: step's point needed 5-12 % of uniform stretch; with it 30-70 move.
_DATA_COST = 1e-3


@lru_cache(maxsize=8)
def _unit_block(m: int) -> Any:
    """One segment of length 1 s (``s = theta = pi / m``) whose 2m "joints" are the unit
    Hermite data: evaluating it gives the basis ``U^(r)(u)``."""
    theta = math.pi / m
    kd = np.zeros((2, m, 2 * m))
    for e in (0, 1):
        kd[e, np.arange(m), e * m + np.arange(m)] = 1.0
    return per_segment_block(np.array([theta]), np.array([theta]), kd, m)


class _UnitBasis:
    """``U^(r)(u)`` of :func:`_unit_block` in the block's own form ``E_r(z) + S O_r(z)``
    (see :mod:`splinetraj.trig.block`): its derivative stack and parameters, as the
    compiled kernels of :mod:`splinetraj.trig._search_kernels` take them, so their
    values are the block's to rounding."""

    def __init__(self, m: int, r_max: int):
        blk = _unit_block(m)
        self.m = m
        stack, par = blk.derivative_form(r_max)
        # (R+1, 2m+1, 2m): E_0..E_m, O_0..O_{m-1}; C order for the kernels
        self.stack = np.ascontiguousarray(stack[0], dtype=np.float64)
        self.theta = math.pi / m
        self.half, self.inv_c, self.inv_sh = (float(par[k, 0]) for k in range(3))
        self.par = np.array([self.theta, self.half, self.inv_c, self.inv_sh])

    def basis(self, r: int, u: FloatArray) -> FloatArray:
        """``U^(r)(u)`` (len(u), 2m) at unit times `u`, summed in the compiled rows' order
        (:func:`~splinetraj.trig._search_kernels.search_rows` takes it as a table)."""
        z, sv = self.zs(u)
        m = self.m
        design = np.empty((u.size, 2 * m + 1))
        design[:, 0] = 1.0
        design[:, m + 1] = sv
        for k in range(1, m + 1):
            design[:, k] = design[:, k - 1] * z
            if k < m:
                design[:, m + 1 + k] = design[:, m + k] * z
        out = np.zeros((u.size, 2 * m))
        for k in range(2 * m + 1):
            out += design[:, k, None] * self.stack[r, k][None, :]
        return out

    def zs(self, u: FloatArray) -> tuple[FloatArray, FloatArray]:
        """``z`` and ``S`` at unit times `u`."""
        w = 0.5 * (self.theta * u - self.half)
        sh = np.sin(w)
        return sh * sh * self.inv_c, (2.0 * self.inv_sh) * sh * np.cos(w)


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


class Search(StartMixin):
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
        self.ub = _UnitBasis(m, 5)
        self._z_s, self._sv_s = self.ub.zs(self.u)
        self._orders_arr = np.asarray(self.orders, dtype=np.intp)
        self.lp_solves = 0
        self._ext_cache: dict[tuple[bytes, bytes], Any] = {}
        self._solver = new_solver()
        s_e, j_e = (a.ravel() for a in np.indices((n_seg, nj)))
        self._ext_points = (np.concatenate([s_e, s_e]), np.concatenate([j_e, j_e]))
        self._ext_static = self._static_terms(*self._ext_points)
        # every sample of every segment and joint, and the columns of its rows
        s_i, k_i, j_i = (a.ravel() for a in np.indices((n_seg, self.u.size, nj)))
        self._samples = (s_i, self.u[k_i], j_i)
        self._sample_static = self._static_terms(s_i, j_i)
        self._sample_k = np.ascontiguousarray(k_i, dtype=np.intp)
        self._sample_basis = {r: self.ub.basis(r, self.u) for r in self.orders}
        self._no_k = np.zeros(0, dtype=np.intp)
        self._no_basis = np.zeros((1, 2 * m))
        self._bounds_cache: dict[tuple[int, int], Any] = {}
        # per order: the tightened bounds (2, J) (upper, lower; 0 where absent), where
        # they exist, and 1 / the scale of the rows
        self._tight = {}
        for r, (lo, hi, scl) in self.lims.items():
            bounds = np.stack([hi, lo])
            fin = np.isfinite(bounds)
            tight = (bounds - np.array([[1.0], [-1.0]]) * MARGIN * scl if r == 0
                     else bounds * (1.0 - MARGIN))
            self._tight[r] = (np.where(fin, tight, 0.0), fin, 1.0 / scl)
        self.range_ok = self._range_ok() if 0 in self.lims else (np.zeros(0), np.zeros(0))
        # via points on a bound (within the margin): (knots, joints) at the upper, lower
        self.on_bound: list[tuple[NDArray[np.intp], NDArray[np.intp]]] = []
        for side in (1.0, -1.0):
            if 0 in self.lims:
                lo, hi, span = self.lims[0]
                bound = hi if side > 0 else lo
                near = self.via[:, None] & (side * (d[:, 0] - bound) >= -MARGIN * span)
                knots, joints = np.nonzero(near)
                self.on_bound.append((knots, joints))
            else:
                self.on_bound.append((np.zeros(0, dtype=np.intp), np.zeros(0, dtype=np.intp)))

    # ------------------------------------------------------------ evaluation
    def _y(self, h: FloatArray, d: FloatArray) -> FloatArray:
        p = h[:, None] ** np.arange(self.m)[None, :]
        return np.concatenate([d[:-1] * p[:, :, None], d[1:] * p[:, :, None]], axis=1)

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
        n_o = len(self.orders)
        u_out = np.empty((n_o, 2, self.n_seg, self.nj))
        v_out = np.empty_like(u_out)
        search_extremes(self.ub.stack, self.u, self._z_s, self._sv_s, self._y(h, d),
                        np.ascontiguousarray(h, dtype=np.float64), self._orders_arr,
                        _NEWTON, self.ub.par, u_out, v_out)
        out = {r: (u_out[a, 0], v_out[a, 0], u_out[a, 1], v_out[a, 1])
               for a, r in enumerate(self.orders)}
        if len(self._ext_cache) >= _CACHED_POINTS:
            self._ext_cache.pop(next(iter(self._ext_cache)))
        self._ext_cache[key] = out
        return out

    def _segment_needed(self, h: FloatArray, d: FloatArray) -> FloatArray:
        """Per segment, the time factor that brings velocity..jerk to (1 - margin) of
        the limits (:meth:`needed` for each segment alone)."""
        g = np.zeros(self.n_seg)
        for r, (_, v_max, _, v_min) in self.extremes(h, d).items():
            if r == 0:
                continue
            lo, hi, _ = self.lims[r]
            with np.errstate(invalid="ignore", divide="ignore"):
                ratio = np.maximum(np.where(np.isfinite(hi), v_max / hi, 0.0),
                                   np.where(np.isfinite(lo), v_min / lo, 0.0))
            g = np.maximum(g, (ratio.max(axis=1) / (1.0 - MARGIN)) ** (1.0 / r))
        return g

    def needed(self, h: FloatArray, d: FloatArray) -> float:
        """Uniform time factor that brings velocity..jerk to (1 - margin) of the limits
        (at the refined extremes)."""
        return float(self._segment_needed(h, d).max())

    def _range_ok(self) -> tuple[FloatArray, FloatArray]:
        """Per (segment, joint) the range the search keeps positions in: the joint range
        tightened by half the margin, widened back to a via point of the segment that
        lies within that margin of a bound (on it, say: the knot cannot move), plus the
        rounding of the segment's value there (a few ulp)."""
        lo, hi, span = self.lims[0]
        tight = 0.5 * MARGIN * span
        ulps = 8.0 * np.finfo(float).eps * np.maximum(np.maximum(np.abs(lo), np.abs(hi)), span)
        ends = np.stack([self.d[:-1, 0], self.d[1:, 0]])  # (2, S, J)
        via = np.stack([self.via[:-1], self.via[1:]])[:, :, None]
        top = np.where(via, np.minimum(ends, hi) + ulps, -np.inf).max(axis=0)
        bottom = np.where(via, np.maximum(ends, lo) - ulps, np.inf).min(axis=0)
        return np.minimum(lo + tight, bottom), np.maximum(hi - tight, top)

    def positions_ok(self, h: FloatArray, d: FloatArray) -> bool:
        if 0 not in self.lims:
            return True
        _, p_max, _, p_min = self.extremes_of(h, d, 0)
        lo_ok, hi_ok = self.range_ok
        return bool(np.all(p_max <= hi_ok) and np.all(p_min >= lo_ok))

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
        pts: dict[int, list[tuple[NDArray[np.intp], FloatArray, NDArray[np.intp]]]] = {}
        s_e, j_e = self._ext_points
        for r, (umax, _, umin, _) in self.extremes(h, d).items():
            pts[r] = [self._samples, (s_e, np.concatenate([umax.ravel(), umin.ravel()]), j_e)]
        return pts

    def violated_points(self, h: FloatArray, d: FloatArray
                        ) -> dict[int, tuple[NDArray[np.intp], FloatArray, NDArray[np.intp]]]:
        """The extremes of (h, d) beyond their (tightened) limit, per order."""
        out = {}
        for r, (umax, vmax, umin, vmin) in self.extremes(h, d).items():
            lo, hi, scl = self.lims[r]
            if r == 0:
                lo_ok, hi_ok = self.range_ok
                up, down = vmax > hi_ok, vmin < lo_ok
            else:
                up = np.isfinite(hi) & (vmax > hi * (1.0 - 0.5 * MARGIN))
                down = np.isfinite(lo) & (vmin < lo * (1.0 - 0.5 * MARGIN))
            s1, j1 = np.nonzero(up)
            s2, j2 = np.nonzero(down)
            if s1.size + s2.size:
                out[r] = (np.concatenate([s1, s2]), np.concatenate([umax[s1, j1], umin[s2, j2]]),
                          np.concatenate([j1, j2]))
        return out

    def _static_terms(self, s_i: NDArray[np.intp], j_i: NDArray[np.intp]
                      ) -> tuple[NDArray[np.intp], FloatArray]:
        """Columns of the two knots' data at points of segments `s_i`, joints `j_i` (-1
        where pinned) and their scale (0 where pinned), (P, 2m) each."""
        fcol = self.fidx[s_i[:, None] + self._end_of[None, :], self._c_of[None, :]]
        col = np.where(fcol >= 0, self.n_seg + j_i[:, None] * self.nf + fcol, -1)
        sig = np.where(fcol >= 0, self.sigma[self._c_of[None, :], j_i[:, None]], 0.0)
        return col, sig

    def _bounds_at(self, r: int, j_i: NDArray[np.intp]
                   ) -> tuple[FloatArray, NDArray[np.bool_], FloatArray]:
        """The tightened bounds of order `r` at joints `j_i` (2, P) (upper, lower), where
        they exist (2, P), and 1 / the row scale (P,); kept for the fixed point sets."""
        key = (r, id(j_i))
        got = self._bounds_cache.get(key)
        if got is None:
            tight, finite, inv_scl = self._tight[r]
            # C order: the compiled rows take them as such
            got = (np.ascontiguousarray(tight[:, j_i]), np.ascontiguousarray(finite[:, j_i]),
                   np.ascontiguousarray(inv_scl[j_i]))
            if j_i is self._samples[2] or j_i is self._ext_points[1]:
                self._bounds_cache[key] = got
        return got

    def _rows(self, h: FloatArray, d: FloatArray,
              pts: dict[int, list[tuple[NDArray[np.intp], FloatArray, NDArray[np.intp]]]],
              trust: float, data_box: float, with_h: bool, soft: bool) -> _Rows:
        """Linearised rows (normalised by their limit) at the points `pts`, columns
        ``[dh/h (S), data (J nf), slack (1)]``: each row has its segment's interval
        column (with `with_h`: the step), the 2m data of its segment's two knots and the
        slack (-1 where absent;
        :func:`~splinetraj.trig._search_kernels.search_rows`). A row that cannot reach
        its limit inside the trust region is left out."""
        m, n_seg, nj, nf = self.m, self.n_seg, self.nj, self.nf
        y = self._y(h, d)
        h = np.ascontiguousarray(h, dtype=np.float64)
        cols_l, vals_l, rhs_l = [], [], []
        slack_col = n_seg + nj * nf if soft else -1
        for r, groups in pts.items():
            for s_i, u_flat, j_i in groups:
                basis, k_b = self._no_basis, self._no_k
                if s_i is self._samples[0]:
                    col, sig = self._sample_static
                    basis, k_b = self._sample_basis[r], self._sample_k
                elif s_i is self._ext_points[0]:
                    col, sig = self._ext_static
                else:
                    col, sig = self._static_terms(s_i, j_i)
                tight, finite, inv_scl = self._bounds_at(r, j_i)
                n_pt = s_i.size
                work = np.empty((n_pt, 2 * m + 3))
                cols = np.empty((2 * n_pt, 2 * m + 2), dtype=np.intp)
                vals = np.empty((2 * n_pt, 2 * m + 2))
                rhs = np.empty(2 * n_pt)
                n = search_rows(self.ub.stack, self.ub.par, r, y, h, s_i,
                                np.ascontiguousarray(u_flat, dtype=np.float64), basis, k_b,
                                j_i, col, sig,
                                self.rho, self._c_of, tight, finite, inv_scl, trust * with_h,
                                data_box, with_h, slack_col if r > 0 else -1, work, cols,
                                vals, rhs)
                if n:
                    cols_l.append(cols[:n])
                    vals_l.append(vals[:n])
                    rhs_l.append(rhs[:n])
        if not rhs_l:
            return _Rows(np.zeros((0, 2 * m + 2), dtype=np.intp), np.zeros((0, 2 * m + 2)),
                         np.zeros(0))
        return _Rows(np.concatenate(cols_l), np.concatenate(vals_l), np.concatenate(rhs_l))

    def _hold_on_bounds(self, d: FloatArray, lb: FloatArray, ub: FloatArray) -> None:
        """At a via point on (within the margin of) a bound of the range, the motion may
        only touch it: velocity (and jerk) held at 0, acceleration pointing inward,
        by the bounds of the step's variables."""
        n_seg, nf = self.n_seg, self.nf
        for sign, (ks, js) in ((1.0, self.on_bound[0]), (-1.0, self.on_bound[1])):
            if ks.size == 0:
                continue
            for c in (1, 2, 3)[: self.m - 1]:
                f = self.fidx[ks, c]
                ok = f >= 0
                k, j = ks[ok], js[ok]
                idx = n_seg + j * nf + f[ok]
                to_zero = -d[k, c, j] / self.sigma[c, j]
                if c == 2:  # inward: d2 <= 0 at the upper bound, >= 0 at the lower
                    if sign > 0:
                        ub[idx] = np.minimum(ub[idx], to_zero)
                    else:
                        lb[idx] = np.maximum(lb[idx], to_zero)
                    lb[idx] = np.minimum(lb[idx], ub[idx])
                else:
                    lb[idx] = ub[idx] = to_zero

    def _lp(self, h: FloatArray, d: FloatArray, trust: float, with_h: bool
            ) -> tuple[FloatArray, FloatArray] | None:
        """One step of the search (`with_h`), or a restoration of the positions at fixed
        intervals (velocity..jerk elastic): the LP at the base points, re-solved with the
        new point's violated extremes added (linearised at the base point) until there
        are none or `_EXCHANGE` (`_EXCHANGE_RESTORE`) rounds have passed. Returns the
        new (h, d) or None."""
        n_seg, nj, nf = self.n_seg, self.nj, self.nf
        soft = not with_h
        box = _DATA_BOX * trust
        pts = self.base_points(h, d)
        n_d = nj * nf
        n_var = n_seg + n_d + 1
        c = np.zeros(n_var)
        lb = np.full(n_var, -box)
        ub = np.full(n_var, box)
        lb[-1] = ub[-1] = 0.0
        if with_h:
            c[:n_seg] = h / float(h.sum())
            lb[:n_seg] = np.maximum(-trust, self.h_min / h - 1.0)
            ub[:n_seg] = trust
        else:
            lb[:n_seg] = ub[:n_seg] = 0.0
            c[-1] = 1.0
            ub[-1] = np.inf
        self._hold_on_bounds(d, lb, ub)
        out = None
        lp = RowGenerationLP(c, lb, ub, slice(n_seg, n_seg + n_d), _DATA_COST / max(n_d, 1),
                             self._solver)
        rounds = _EXCHANGE if with_h else _EXCHANGE_RESTORE
        for round_ in range(rounds):
            lp.add_candidates(self._rows(h, d, pts, trust, box, with_h, soft))
            self.lp_solves += 1
            x = lp.solve()
            if x is None:
                return out
            h_new = h * (1.0 + x[:n_seg])
            d_new = d.copy()
            step = x[n_seg: n_seg + n_d].reshape(nj, nf)
            d_new[self.fk, self.fc, :] += (step * self.sigma[self.fc, :].T).T
            out = (h_new, d_new)
            if round_ == rounds - 1:
                break
            new = self.violated_points(h_new, d_new)
            if not with_h:
                new.pop(1, None), new.pop(2, None), new.pop(3, None)  # elastic there
            if not new:
                break
            pts = {r: [p] for r, p in new.items()}  # only the new points' rows next round
        return out

    # ------------------------------------------------------------------ run
    def _feasible(self, h: FloatArray, d: FloatArray) -> tuple[FloatArray, FloatArray] | None:
        """(h, d) scaled uniformly to velocity..jerk, or None if it leaves the range."""
        if not self.positions_ok(h, d):
            return None
        return self.scaled(h, d, self.needed(h, d))

    def _restored(self, h_new: FloatArray, d_new: FloatArray, trust: float
                  ) -> tuple[FloatArray, FloatArray] | None:
        """The LP step made feasible: the best knot data at the new intervals (exact there:
        the constraints are linear in the data; positions hard, the largest excess of
        velocity..jerk minimised) if they need less scaling, then the uniform scaling."""
        fixed = self._lp(h_new, d_new, trust, False)
        if fixed is not None and self.positions_ok(*fixed) and (
                not self.positions_ok(h_new, d_new)
                or self.needed(*fixed) <= self.needed(h_new, d_new)):
            h_new, d_new = fixed
        return self._feasible(h_new, d_new)

    def run(self, tolerance: float, max_iterations: int) -> dict[str, Any]:
        trust = _TRUST0
        iterations = accepted = 0
        start_total = float(self.h.sum())
        small = 0
        last_gain = 0.0
        for iterations in range(1, max_iterations + 1):  # noqa: B007 (reported)
            total = float(self.h.sum())
            step = self._lp(self.h, self.d, trust, True)
            new = None if step is None else self._restored(*step, trust)
            if (new is None or float(new[0].sum()) >= total) and step is not None:
                for alpha in _LINE:
                    cand = self._feasible(self.h + alpha * (step[0] - self.h),
                                          self.d + alpha * (step[1] - self.d))
                    if cand is not None and float(cand[0].sum()) < total:
                        new = cand
                        break
            if new is not None and float(new[0].sum()) < total:
                gain = total - float(new[0].sum())
                assert step is not None
                self.h, self.d = new
                accepted += 1
                if gain < _RHO * (total - float(step[0].sum())):
                    # the linearisation was poor: a small gain says nothing of convergence
                    trust *= _TRUST_DOWN
                    if trust < _TRUST_MIN:
                        break
                    continue
                trust = min(_TRUST_MAX, _TRUST_UP * trust)
                predicted = gain * gain / last_gain if last_gain > 0 else gain
                last_gain = gain
                if gain < tolerance * total or (gain < _PREDICT * tolerance * total
                                                and predicted < tolerance * total):
                    small += 1
                else:
                    small = 0
                if small >= _SMALL_STEPS:
                    break
            else:
                trust *= _TRUST_DOWN
                if trust < _TRUST_MIN:
                    break
        return {"iterations": iterations, "accepted_steps": accepted,
                "lp_solves": self.lp_solves, "start_duration": start_total,
                "search_duration": float(self.h.sum())}
