"""Per-interval time scaling (``scale_to_limits(method='per_interval')``): stretch only
the knot intervals that violate, re-planning with the producer's own method."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from ..exceptions import InfeasibleLimitsError, InputError
from ..trajectory import Trajectory
from .check import _raise_positions, _with_info
from .extremes import (
    _extremes,
    _interval_factors,
    _interval_of_segments,
    _needed_factors,
    _usage,
)
from .replan import replanner_of
from .spec import QUANTITIES, Limits

FloatArray = NDArray[np.float64]

#: Per-interval scaling gives up when the duration has grown by this factor.
_MAX_STRETCH = 1e6

#: Per-interval scaling stops after this many re-plans without a shorter feasible timing.
_PATIENCE = 10

#: Relative pads of the uniform start (`_FixedPoint._start_uniform`): rounding only.
_START_PADS = (0.0, 4e-16, 2e-15, 1e-14, 1e-13, 1e-12)

#: SLSQP iterations of the polish, and its trust region in log(h / h_start).
_POLISH_ITERATIONS = 30
_POLISH_FTOL = 1e-4
_TRUST = float(np.log(2.0))


def _scale_per_interval(
    traj: Trajectory,
    lim: Limits,
    shrink: bool,
    tol: float,
    max_iterations: int,
    polish: bool | None,
) -> Trajectory:
    """`scale_to_limits(method='per_interval')`: the steps of its Notes, in order."""
    problem = _Problem(traj, lim, shrink, tol)
    search = _FixedPoint(problem)
    search.run(max_iterations)  # steps 1-4
    finish = _finish(problem, search, polish)  # a repair if nothing was feasible; steps 5-7
    if finish.best is None:
        seg_f = _needed_factors(search.current, lim)
        why = f"; the producer refused timings: {problem.refused[-1]}" if problem.refused else ""
        raise InfeasibleLimitsError(
            f"per-interval scaling found no timing within the limits after {search.iterations} "
            f"re-plans (largest needed factor {float(seg_f.max()):.4g}): it stretches only "
            f"intervals that violate, and re-planning can tie a violation to intervals that "
            f"do not, or the producer's fixed boundary values exceed a limit; try "
            f"method='uniform'{why}"
        )
    _, h_best, result = finish.best
    info = {
        "limits_scaling": {
            "method": "per_interval",
            "interval_factors": (h_best / problem.h0).tolist(),
            "stretched": (h_best > problem.h0).tolist(),
            "ever_violated": search.ever.tolist(),
            "iterations": search.iterations,
            "converged": search.converged or finish.polished,
            "uniform_steps": search.uniform_steps,
            "polished": finish.polished,
            "polish_replans": finish.polish_plans,
            "polish_rounds": finish.polish_rounds,
            "tightened": finish.tightened,
            "fixed_point_duration": finish.fixed_point,
            "tolerance": tol,
            "shrink": shrink,
        }
    }
    out = _with_info(result, info)
    _raise_positions(out, lim, original=traj)
    return out


#: A feasible timing: (total duration, interval lengths, re-planned trajectory).
_Best = tuple[float, FloatArray, Trajectory]


class _Problem:
    """What the search re-plans: the producer at new interval lengths `h`, the
    original lengths `h0`, the lower bounds and the limits."""

    def __init__(self, traj: Trajectory, lim: Limits, shrink: bool, tol: float) -> None:
        self.traj = traj
        self.replan, self.options = replanner_of(traj)
        self.knots = np.asarray(traj.knot_times)
        self.positions = np.asarray(traj.knot_positions)
        self.h0 = np.diff(self.knots)
        self.n_int = self.h0.size
        self.lim, self.shrink, self.tol = lim, shrink, tol
        self.lower = self.h0.copy() if not shrink else np.full(self.n_int,
                                                                1e-9 * float(self.h0.sum()))
        self.refused: list[str] = []  # why the producer refused timings
        self.first = self.replan(self.knots, self.positions, **self.options)
        _check_reproduces(traj, self.first)

    def plan(self, h: FloatArray) -> Trajectory | None:
        """The producer's trajectory at interval lengths `h`, or None if it refuses them.

        The original knot times are shifted by the accumulated stretch, so knots before
        the first changed interval keep their exact values. A producer refuses e.g. an
        ill-conditioned trigonometric segment, or (planning within limits) timings it
        cannot meet."""
        shift = np.concatenate([[0.0], np.cumsum(h - self.h0)])
        try:
            return self.replan(self.knots + shift, self.positions, **self.options)
        except (InputError, InfeasibleLimitsError) as exc:
            self.refused.append(str(exc))
            return None

    def too_long(self, h: FloatArray) -> bool:
        """A million times slower (and still violating): give up."""
        return float(h.sum()) > _MAX_STRETCH * float(self.h0.sum())


class _FixedPoint:
    """The fixed-point iteration (steps 1-4 of `scale_to_limits`' Notes) and its state.

    Each iterate is measured (`_measure`), then exactly one move plans the next
    timing: retry a refused step shorter (`_retry_refused`), back off a step that made
    the worst violation worse (`_back_off`), or take a Broyden-Newton step
    (`_newton_step`); a move returns None to stop.
    """

    def __init__(self, problem: _Problem) -> None:
        p = self.problem = problem
        n = p.n_int
        self.free = np.zeros(n, dtype=bool) if not p.shrink else np.ones(n, dtype=bool)
        self.ever = np.zeros(n, dtype=bool)  # violated in some visited timing
        self.segment_interval = _interval_of_segments(p.first)
        self.h = p.h0.copy()
        self.current = p.first  # the last trajectory the producer gave
        self.uniform: _Best | None = None  # a feasible uniform timing, if the start is not
        if p.shrink:
            self._start_uniform()
        self.target = 1.0 - 0.5 * p.tol
        self.log_lower = np.log(p.lower)
        self.converged = False
        self.iterations = 0
        self.alpha = 1.0  # fraction of the step taken; halved when a step makes things worse
        self.accepted: tuple[FloatArray, float, FloatArray] | None = None  # (h, merit, step)
        self.uniform_steps = 0
        # Broyden's estimate of d log f / d log h; -I is the exact law of one interval
        # scaled alone, the off-diagonal terms learn how re-planning couples intervals.
        self.jac = -np.eye(n)
        self.last: tuple[FloatArray, FloatArray] | None = None  # (log h, log f) of the last
        self.last_ok: tuple[FloatArray, FloatArray] | None = None  # last planned h and step
        self.best: _Best | None = None
        self.best_at = 0
        self.least_bad: tuple[float, FloatArray] | None = None  # (merit, h), mildest violation

    def _start_uniform(self) -> None:
        """With every interval free, start from the uniformly scaled timing ``k h0``
        (feasible and exact for producers whose boundary values are zero).

        Re-planned at ``k h0``, the start may miss the limits by rounding (an ulp or two
        above 1), or by a jump of the sampled extremes' accuracy bound (trigonometric
        segments: ~1e-8 relative), and the search would not count it as feasible: it
        could then end longer than uniform scaling (issue 12: 4.6e-5 once). So uniform
        scaling's own factor of the given trajectory, padded by a few ulp at a time up
        to 1e-12, gives a feasible fallback (`uniform`) the result is never longer than;
        the search itself starts where it always did."""
        p = self.problem
        k = float(_needed_factors(p.first, p.lim).max())
        if not (0.0 < k < math.inf and k != 1.0):
            return
        start = p.plan(p.h0 * k)
        if start is None:
            return
        self.h, self.current = p.h0 * k, start
        if not np.any(_needed_factors(start, p.lim) > 1.0):
            return
        k = float(_needed_factors(p.traj, p.lim).max())
        for pad in _START_PADS:
            h = p.h0 * (k * (1.0 + pad))
            fallback = p.plan(h)
            if fallback is None:
                return
            if not np.any(_needed_factors(fallback, p.lim) > 1.0):
                self.uniform = (float(h.sum()), h, fallback)
                return

    def run(self, max_iterations: int) -> None:
        planned: Trajectory | None = self.current
        for self.iterations in range(1, max_iterations + 1):
            if planned is None:
                h = self._retry_refused()
            else:
                self.current = planned
                h = self._move(planned)
            if h is None:
                return
            self.h = h
            planned = self.problem.plan(h)

    def _reset_jacobian(self) -> None:
        self.jac = -np.eye(self.problem.n_int)
        self.last = None

    def _retry_refused(self) -> FloatArray | None:
        """The producer refused the timing: retry the last step shorter."""
        self.alpha *= 0.5
        self._reset_jacobian()
        if self.last_ok is None or self.alpha < 1.0 / 16.0:
            return None
        h_ok, step = self.last_ok
        return np.where(self.free, np.maximum(h_ok * np.exp(self.alpha * step),
                                              self.problem.lower), h_ok)

    def _move(self, current: Trajectory) -> FloatArray | None:
        f, x, g = self._measure(current)
        violating = f > 1.0
        merit = float(f.max())
        if self.best is not None and self.iterations - self.best_at > _PATIENCE:
            return None  # no shorter feasible timing for a while: keep the best one
        if not violating.any():
            if self._feasible(f):
                self.converged = True
                return None
            self.accepted, self.alpha = None, 1.0
        elif self.accepted is not None and merit > self.accepted[1] * (1.0 + 1e-9):
            return self._back_off()
        return self._newton_step(f, x, g, violating, merit)

    def _measure(self, current: Trajectory) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Needed factor per interval `f`; updates the free and violated sets, the
        mildest violation and the Broyden estimate. Returns ``(f, log h, log f)``."""
        p, h = self.problem, self.h
        if current.n_segments != self.segment_interval.size:
            self.segment_interval = _interval_of_segments(current)
        f = np.zeros(p.n_int)
        np.maximum.at(f, self.segment_interval, _needed_factors(current, p.lim))
        violating = f > 1.0
        self.ever |= violating
        self.free |= violating
        merit = float(f.max())
        if violating.any() and (self.least_bad is None or merit < self.least_bad[0]):
            self.least_bad = (merit, h.copy())
        x = np.log(h)
        g = np.log(np.maximum(f, 1e-300))
        if self.last is not None:
            dx, dg = x - self.last[0], g - self.last[1]
            nrm = float(dx @ dx)
            if nrm > 0.0:
                self.jac += np.outer(dg - self.jac @ dx, dx) / nrm
        self.last = (x, g)
        return f, x, g

    def _feasible(self, f: FloatArray) -> bool:
        """Record a feasible timing; whether the search has converged (every free
        interval not at its lower bound uses at least ``1 - tol`` of a limit)."""
        p, h = self.problem, self.h
        total = float(h.sum())
        if self.best is None or total < self.best[0]:
            self.best = (total, h.copy(), self.current)
            self.best_at = self.iterations
        at_bound = h <= p.lower * (1.0 + 1e-12)
        return not (self.free & ~at_bound & (f < 1.0 - p.tol)).any()

    def _back_off(self) -> FloatArray | None:
        """The last step made the worst violation worse: retry it shorter; when that no
        longer helps, stretch every free interval alike (exact if all are free)."""
        assert self.accepted is not None
        h_prev, merit_prev, step_prev = self.accepted
        self.alpha *= 0.5
        self._reset_jacobian()
        free = self.free
        if self.alpha < 1.0 / 16.0:
            uniform = np.where(free, np.log(merit_prev / self.target), 0.0)
            h = np.where(free, h_prev * (merit_prev / self.target), h_prev)
            self.accepted, self.alpha = None, 1.0
            self.uniform_steps += 1
            self.last_ok = (h_prev, uniform)
        else:
            h = np.where(free, np.maximum(h_prev * np.exp(self.alpha * step_prev),
                                          self.problem.lower), h_prev)
            self.last_ok = (h_prev, step_prev)
        return self._unless_too_long(h)

    def _newton_step(self, f: FloatArray, x: FloatArray, g: FloatArray,
                     violating: NDArray[np.bool_], merit: float) -> FloatArray | None:
        """A Newton step in log h on the free intervals not held at their lower bound
        (a clamped interval whose limits are slack stays there), towards ``f = target``."""
        p, h, free = self.problem, self.h, self.free
        active = free & ~((h <= p.lower * (1.0 + 1e-12)) & (f < self.target))
        resid = g - np.log(self.target)
        step = np.zeros(p.n_int)
        if active.any():
            sub = self.jac[np.ix_(active, active)]
            try:
                step[active] = -np.linalg.solve(sub, resid[active])
            except np.linalg.LinAlgError:
                step[active] = resid[active]
            if not np.all(np.isfinite(step)) or np.any(step[active] * resid[active] < -1e-12 *
                                                       np.abs(resid[active]).max()):
                # A learnt coupling that asks a violating interval to shrink is not
                # trusted: fall back to the exact single-interval law.
                self.jac = -np.eye(p.n_int)
                step[active] = resid[active]
        np.clip(step, np.log(0.1), np.log(10.0), out=step)
        if violating.any():
            self.accepted = (h.copy(), merit, step)
        self.last_ok = (h.copy(), step)
        # An interval that is not free keeps its bits.
        h = np.where(free, np.exp(np.maximum(x + self.alpha * step, self.log_lower)), h)
        return self._unless_too_long(h)

    def _unless_too_long(self, h: FloatArray) -> FloatArray | None:
        """`h` to plan next, or None (stop) if it is too long; it is the last iterate
        either way (the polish is skipped after a too long one)."""
        self.h = h
        return None if self.problem.too_long(h) else h


class _Finish:
    """Steps 5-7 of `scale_to_limits`' Notes: the best timing and what was done to it."""

    def __init__(self, best: _Best | None) -> None:
        self.best = best
        self.fixed_point = best[0] if best is not None else None
        self.polished = False
        self.tightened = False
        self.polish_plans = 0
        self.polish_rounds = 0

    def tighten(self, problem: _Problem, free: NDArray[np.bool_]) -> None:
        if self.best is None:
            return
        tight = _tighten(problem.plan, self.best[1], self.best[2], free, problem.lower,
                         problem.lim)
        if tight is not None and float(tight[0].sum()) < self.best[0]:
            self.best = (float(tight[0].sum()), tight[0], tight[1])
            self.tightened = True


def _finish(problem: _Problem, search: _FixedPoint, polish: bool | None) -> _Finish:
    """Repair a search without a feasible iterate, then tighten and polish the best."""
    if search.best is None and search.least_bad is not None:
        # No feasible iterate (e.g. the budget ran out a few per cent short): stretch
        # the free intervals of the mildest violation until it is feasible (the needed
        # factor first, exact for homogeneous producers; see `_stretch_to_feasible`).
        merit, h_bad = search.least_bad
        repaired = _stretch_to_feasible(problem.plan, h_bad, merit, search.free, problem.lim)
        if repaired is not None:
            search.best = (float(repaired[0].sum()), repaired[0], repaired[1])
            search.ever |= repaired[2] & ~search.free  # they violated in a visited timing
            search.free |= repaired[2]
    out = _Finish(search.best)
    free = search.free
    if polish is None:
        # auto: whenever two or more intervals are free (one free interval at its
        # limit is already the shortest timing)
        polish = int(free.sum()) >= 2
    # Tighten before polishing too, so the polish competes with (and starts from)
    # the timing polish=False would return.
    out.tighten(problem, free)
    if polish and free.any() and not problem.too_long(search.h):
        out.polish_rounds = 1  # one round (the trust region is centred on the best timing)
        h_round = out.best[1] if out.best is not None else search.h
        cand = _polish(problem.plan, h_round, free, problem.lower, problem.lim)
        if cand is not None:
            out.polish_plans += cand[2]
            if out.best is None or float(cand[0].sum()) < out.best[0] * (1 - 1e-12):
                out.best = (float(cand[0].sum()), cand[0], cand[1])
                out.polished = True
    if out.polished:
        out.tighten(problem, free)
    if search.uniform is not None and (out.best is None or search.uniform[0] < out.best[0]):
        out.best = search.uniform  # never longer than uniform scaling (`_start_uniform`)
    return out


def _usage_vector(traj: Trajectory, lim: Limits) -> FloatArray:
    """``ratio_r**(1/r)`` for every segment, joint and limited derivative, flattened
    (homogeneous of degree -1 in a common time factor)."""
    n_j = traj.n_joints
    ext = _extremes(traj, lim.derivative_orders, times=False)
    parts = []
    for r in lim.derivative_orders:
        q = QUANTITIES[r]
        lo, hi = lim.lower(q, n_j), lim.upper(q, n_j)
        if lo is None or hi is None:  # cannot happen: derivative_orders are limited
            continue
        parts.append(_usage(ext[r], lo, hi, inflate=True).reshape(-1) ** (1.0 / r))
    return np.concatenate(parts)


#: Where usage entries are attained: (r, segment, joint, unit local time, limit of that side).
_UsagePoints = list[tuple[int, NDArray[np.intp], NDArray[np.intp], FloatArray, FloatArray]]


def _usage_points(traj: Trajectory, lim: Limits) -> tuple[FloatArray, _UsagePoints]:
    """The usage vector of :func:`_usage_vector` and, per limited derivative ``r``,
    where each entry is attained: ``(r, segment, joint, unit local time s, limit of
    the attaining side)``. Re-evaluating derivative ``r`` of a re-planned spline at
    the same unit local times gives each entry to first order in the interval
    changes (envelope theorem: at an interior extreme the derivative in ``s`` is
    0; at an end, ``s`` is fixed), without searching for the extremes again."""
    n_j = traj.n_joints
    ext = _extremes(traj, lim.derivative_orders, times=True)
    t0 = traj.breakpoints[:-1, None]
    h = np.diff(traj.breakpoints)[:, None]
    parts, points = [], []
    for r in lim.derivative_orders:
        q = QUANTITIES[r]
        lo, hi = lim.lower(q, n_j), lim.upper(q, n_j)
        if lo is None or hi is None:  # cannot happen: derivative_orders are limited
            continue
        e = ext[r]
        up = np.maximum(e.max_value + e.max_accuracy, 0.0) / hi
        down = np.minimum(e.min_value - e.min_accuracy, 0.0) / lo
        use_up = up >= down
        parts.append(np.maximum(up, down).reshape(-1) ** (1.0 / r))
        s = np.where(use_up, e.max_time - t0, e.min_time - t0) / h
        side = np.where(use_up, hi[None, :], lo[None, :])
        seg, joint = np.indices(s.shape)
        points.append((r, seg.reshape(-1), joint.reshape(-1), np.clip(s.reshape(-1), 0.0, 1.0),
                       side.reshape(-1)))
    return np.concatenate(parts), points


def _usage_at(traj: Trajectory, points: _UsagePoints) -> FloatArray:
    """The usage entries of `traj` at the fixed points of :func:`_usage_points`."""
    h = np.diff(traj.breakpoints)
    parts = []
    for r, seg, joint, s, side in points:
        vals = np.empty(seg.size)
        for k, block in enumerate(traj.blocks):
            sel = np.flatnonzero(traj.segment_block[seg] == k)
            if sel.size == 0:
                continue
            sg = seg[sel]
            (v,) = block.evaluate(traj.segment_index[sg], s[sel] * h[sg], (r,))
            vals[sel] = v[np.arange(sel.size), joint[sel]]
        parts.append(np.maximum(vals / side, 0.0) ** (1.0 / r))
    return np.concatenate(parts)


def _polish(
    plan: Callable[[FloatArray], Trajectory | None],
    h_start: FloatArray,
    free: NDArray[np.bool_],
    lower: FloatArray,
    lim: Limits,
) -> tuple[FloatArray, Trajectory, int] | None:
    """Local minimum of the total duration over the free intervals subject to every
    limit, from a feasible start, then made exactly feasible.

    SLSQP in ``z = log(h / h_start)`` (free intervals only, a trust region of
    ``|z| <= log 2``): minimise ``sum(h)`` subject to one smooth constraint per
    segment, joint and limited derivative, ``usage <= 1`` (the max over segments
    and joints is split into its parts, so each constraint is smooth where its
    extreme stays at one stationary point or end). Constraint Jacobian by forward
    differences of re-planned splines evaluated at the extremes' fixed unit local
    times (:func:`_usage_points`; one re-plan and no extreme search per free
    interval). The SLSQP point is then repaired: all free intervals stretched by
    the largest needed factor (exact when the producer is homogeneous, e.g. rest
    to rest), else the violating ones, until :func:`_needed_factors` (the exact
    check) shows no violation. Returns ``(h, trajectory, re-plans)`` or None.
    """
    from scipy.optimize import minimize

    idx = np.flatnonzero(free)
    start = plan(h_start)
    if start is None or idx.size == 0:
        return None
    u0, points = _usage_points(start, lim)
    n_cons = u0.size
    plans = [1]
    total0 = float(h_start.sum())
    # Entries far from their limit cannot become active inside the trust region.
    keep = np.flatnonzero(u0 >= 0.25 * float(u0.max()))
    cache: dict[bytes, tuple[FloatArray, Trajectory | None, _UsagePoints | None]] = {}

    def full(z: FloatArray) -> FloatArray:
        h = h_start.copy()
        h[idx] = h_start[idx] * np.exp(z)
        return h

    def at(z: FloatArray) -> tuple[FloatArray, Trajectory | None, _UsagePoints | None]:
        key = z.tobytes()
        hit = cache.get(key)
        if hit is None:
            plans[0] += 1
            traj = plan(full(z))
            u, pts = _usage_points(traj, lim) if traj is not None else (None, None)
            if u is None or u.size != n_cons:
                u, traj, pts = np.full(n_cons, 2.0), None, None
            hit = (u, traj, pts)
            cache.clear()
            cache[key] = hit
        return hit

    def cons(z: FloatArray) -> FloatArray:
        return 1.0 - at(z)[0][keep]

    def cons_jac(z: FloatArray) -> FloatArray:
        _, traj, pts = at(z)
        if traj is None or pts is None:
            return np.zeros((keep.size, idx.size))
        base = _usage_at(traj, pts)[keep]
        jac = np.zeros((keep.size, idx.size))
        step = 1e-6
        for c in range(idx.size):
            zc = z.copy()
            zc[c] += step
            plans[0] += 1
            other = plan(full(zc))
            if other is None or other.n_segments != traj.n_segments:
                continue
            jac[:, c] = -(_usage_at(other, pts)[keep] - base) / step
        return jac

    lo = np.maximum(np.log(np.maximum(lower[idx], 1e-300) / h_start[idx]), -_TRUST)
    lo = np.minimum(lo, 0.0)
    try:
        with np.errstate(all="ignore"):
            res = minimize(
                lambda z: float(full(z).sum()) / total0,
                np.zeros(idx.size),
                jac=lambda z: full(z)[idx] / total0,
                method="SLSQP",
                bounds=[(float(a), _TRUST) for a in lo],
                constraints=[{"type": "ineq", "fun": cons, "jac": cons_jac}],
                options={"maxiter": _POLISH_ITERATIONS, "ftol": _POLISH_FTOL},
            )
    except (ValueError, np.linalg.LinAlgError, InputError):
        return None
    if not np.all(np.isfinite(res.x)):
        return None
    h = full(res.x)
    # SLSQP meets the constraints to its own tolerance; repair with exact checks.
    for attempt in range(20):
        plans[0] += 1
        traj = plan(h)
        if traj is None:
            return None
        f = _interval_factors(traj, lim, h.size)
        if not np.any(f > 1.0):
            return h, traj, plans[0]
        if not math.isfinite(float(f.max())):
            return None
        if attempt < 2:
            # One factor for every free interval: exact if the producer is homogeneous.
            h = np.where(free, h * float(f.max()) * (1.0 + 1e-12 * attempt), h)
        else:  # otherwise stretch the violating ones
            h = np.where(free & (f > 1.0), h * f * (1.0 + 1e-12), h)
    return None


#: Stretch rounds `_stretch_to_feasible` may take.
_REPAIR_ROUNDS = 24

#: `_stretch_to_feasible` gives up once its stretch exceeds the needed factor this many
#: times (re-planning couples the intervals so that stretching the free ones does not
#: help; the stretch grew until the segments' powers overflowed, once, before this).
_REPAIR_MAX = 1e3


def _stretch_to_feasible(
    plan: Callable[[FloatArray], Trajectory | None],
    h: FloatArray,
    factor: float,
    free: NDArray[np.bool_],
    lim: Limits,
) -> tuple[FloatArray, Trajectory, NDArray[np.bool_]] | None:
    """Stretch the free intervals of a violating timing by a common factor until it
    meets the limits; the feasible ``(h, trajectory, free)`` or None.

    The first factor is the needed `factor` (> 1, exact for homogeneous producers),
    with a little padding for rounding. Re-planning couples the intervals (fixed
    boundary values, quintic ends), so the stretched timing may still violate: the
    next factor comes from a secant step on ``log(largest needed factor)`` against
    ``log(stretch)``, and intervals that start violating join the free ones (as in
    the fixed point; the secant restarts then).
    """
    free = free.copy()
    stretch = factor
    history: list[tuple[float, float]] = []  # (log stretch, log largest needed factor)
    for _ in range(_REPAIR_ROUNDS):
        if not stretch <= _REPAIR_MAX * factor:
            return None  # diverging: stretching the free intervals does not help
        f = None
        for pad in (1e-12, 1e-9, 1e-6, 1e-3):
            cand = np.where(free, h * (stretch * (1.0 + pad)), h)
            out = plan(cand)
            if out is None:
                continue
            f = _interval_factors(out, lim, h.size)
            if not np.any(f > 1.0):
                return cand, out, free
        if f is None:
            return None
        f_max = float(f.max())
        if not math.isfinite(f_max):
            return None
        if np.any((f > 1.0) & ~free):
            free |= f > 1.0
            history = []
        history.append((math.log(stretch), math.log(f_max)))
        step = math.log(f_max)  # the homogeneous law: slope -1
        if len(history) >= 2:
            (x0, y0), (x1, y1) = history[-2], history[-1]
            if x1 != x0 and (y1 - y0) / (x1 - x0) < 0.0:
                step = -y1 / ((y1 - y0) / (x1 - x0))
        stretch *= math.exp(min(max(step, math.log(f_max)), 20.0 * math.log(f_max)))
    return None


def _tighten(
    plan: Callable[[FloatArray], Trajectory | None],
    h: FloatArray,
    traj: Trajectory,
    free: NDArray[np.bool_],
    lower: FloatArray,
    lim: Limits,
) -> tuple[FloatArray, Trajectory] | None:
    """Shrink the free intervals of a feasible timing by its largest needed factor
    ``g < 1`` (not below `lower`); exact for homogeneous producers (all intervals
    free, rest to rest), verified in every case. Returns the shorter feasible
    ``(h, trajectory)`` or None."""
    g = float(_needed_factors(traj, lim).max())
    if not 0.0 < g < 1.0:
        return None
    for pad in (1e-14, 1e-12):  # rounding may leave the limiting entry a few ulp above 1
        cand = np.where(free, np.maximum(h * (g * (1.0 + pad)), lower), h)
        if float(cand.sum()) >= float(h.sum()):
            return None
        out = plan(cand)
        if out is not None and not np.any(_needed_factors(out, lim) > 1.0):
            return cand, out
    return None


def _check_reproduces(traj: Trajectory, replanned: Trajectory) -> None:
    """Raise if re-planning at the trajectory's own knot times does not give it back."""
    if replanned.n_segments != traj.n_segments or replanned.n_joints != traj.n_joints:
        ok = False
    else:
        mids = 0.5 * (traj.breakpoints[:-1] + traj.breakpoints[1:])
        pts = np.concatenate([traj.breakpoints, mids])
        dur = traj.duration
        # Derivative d times duration**d: one scale (position units) for all orders.
        a = [np.asarray(traj.evaluate(pts, d)) * dur**d for d in (0, 1, 2)]
        b = [np.asarray(replanned.evaluate(pts, d)) * dur**d for d in (0, 1, 2)]
        scale = max(max(float(np.abs(x).max()) for x in a), 1e-300)
        ok = all(float(np.abs(x - y).max()) <= 1e-9 * scale for x, y in zip(a, b, strict=True))
    if not ok:
        raise InputError(
            "`trajectory` is not reproduced by re-planning with its own info['options'] at "
            "its knot times (was it modified after planning, e.g. time_scaled with non-zero "
            "boundary velocities?); use method='uniform'"
        )
