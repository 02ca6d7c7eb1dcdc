"""Knot derivatives chosen within actuator limits at fixed knot times: one QP per joint.

The objective of :func:`~splinetraj.knots.min_jerk_derivatives` (integral of squared
jerk or acceleration) is a quadratic form in the knot data, and the value of any
derivative of a trigonometric segment at any time is linear in the Hermite data of its
two knots (Definition 1: each segment is fixed by derivatives ``0..m-1`` at its ends).
So "the same cost, subject to the limits" is a convex QP; with per-joint limits the
joints decouple, one small dense QP each.

Exactness: the limits are first imposed at sample points (``_SAMPLES`` per segment,
both ends included), by constraint generation (start from the samples the closed form
violates, add every sample the QP solution violates, re-solve); then
:func:`~splinetraj.limits.check_limits` is the arbiter: every extreme it finds beyond
(or within ``_NEAR`` of) a limit becomes a constraint at its own time, and the QP is
solved again, until the check passes. The constraints are imposed with a relative
margin ``_MARGIN`` (1e-9), which makes the loop finite: an added extreme moves by a
small amount when the solution changes, and the value at the moved extreme differs
from the constrained one at second order.

Solver: DAQP (dual active-set, dense; ``daqp`` on PyPI), chosen by
``python benchmarks/bench_qp_solvers.py`` on these problems (7 joints, 5-20 knots,
trig4 minimum jerk, limits active): see docs/limits.md for the table (DAQP was the
fastest of DAQP, quadprog, proxsuite, PIQP, OSQP, Clarabel and HiGHS on every size,
and, as an active-set method, solves the QP to rounding, which the exactness loop
needs). Its primal tolerance is set to 1e-12 on rows normalised by their limit.

Infeasibility: the joint range can always be met when every via point is inside it and
every segment has ``theta <= pi`` (zero knot derivatives then make each segment
monotone between its knots); velocity, acceleration and jerk limits may make the given
times infeasible. Then a phase-1 LP (HiGHS through :func:`scipy.optimize.linprog`: the
smallest uniform excess of the limits that the joint can reach) names the joint, the
quantity, the segment and the time of the binding constraint, in an
:class:`~splinetraj.exceptions.InfeasibleLimitsError`.

Rounding: where an extreme creeps between rounds (e.g. a long segment's flat peak at
the range bound), the rows added at its successive times become nearly parallel and
the QP can stall or be declared infeasible at a point that misses the limit by ~1e-9.
Then, if the *anchor* (every free derivative zero: at rest at each knot, monotone
segments inside the range) passes the exact check for that joint, the joint's last QP
point is moved towards the anchor by the smallest fraction ``lambda`` of a geometric
ladder (``_BLEND``) that passes it: the constraint set is convex, so the blend is
within the limits, and its cost exceeds the QP's by ``O(lambda)`` (1e-8 on the
example of ``tests/trig/test_limited.py``). The report's ``'blended'`` lists
``(joint, lambda)``; a joint whose anchor fails too is refused as above.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, NoReturn

import numpy as np
from numpy.typing import NDArray

from ..exceptions import InfeasibleLimitsError
from ..limits.check import check_limits
from ..limits.spec import QUANTITIES, Limits
from ..trajectory import Trajectory
from .block import TrigonometricBlock, _effective, _segment_coefficients, _segment_grams

__all__ = ["FixedTimes", "solve_within_limits", "SOLVER"]

FloatArray = NDArray[np.float64]

#: The QP solver (see the module docstring and docs/limits.md for the benchmark).
SOLVER = "daqp"

#: Sample points per segment at which the limits are imposed first (ends included).
_SAMPLES = 17

#: Relative margin of every imposed limit (see the module docstring).
_MARGIN = 1e-9

#: An extreme within this fraction of its limit is imposed too (fewer check rounds).
_NEAR = 1e-6

#: Rounds of (QP, check_limits) before giving up (never reached in the tests: 2-4).
_MAX_ROUNDS = 30

#: Rounds of constraint generation on the samples within one check round.
_MAX_SAMPLE_ROUNDS = 20

#: Fractions tried, in order, to move a stalled joint's QP point towards the anchor.
_BLEND = (1e-8, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 0.1, 0.5, 1.0)


@dataclass(frozen=True, eq=False)
class FixedTimes:
    """A knot-derivative QP at fixed times: what is built, what is minimised, what is free.

    Attributes
    ----------
    breaks : (n+1,) array
        Breakpoints of the built spline, seconds.
    theta, scale : (n,) arrays
        Normalised length and time scale (rad, rad/s) of each built segment.
    order : int
        Order ``mb`` of the built segments.
    cost_theta, cost_scale : (n,) arrays
        The same for the segments of the objective (``optimize_with='equal'`` uses
        equal intervals there).
    cost_order : int
        Order ``mo >= mb`` of the objective's spline (its derivatives ``mb..mo-1``
        are free unknowns that do not enter the built spline).
    power : int
        3: integral of squared jerk; 2: of squared acceleration.
    mask, values : (n+1, mo, nj) arrays
        Pinned entries (real-time units) and their values; the rest is free.
    """

    breaks: FloatArray
    theta: FloatArray
    scale: FloatArray
    order: int
    cost_theta: FloatArray
    cost_scale: FloatArray
    cost_order: int
    power: int
    mask: NDArray[np.bool_]
    values: FloatArray
    _cache: dict[str, Any] = field(default_factory=dict, repr=False)

    @property
    def n_segments(self) -> int:
        return int(self.theta.size)

    @property
    def n_joints(self) -> int:
        return int(self.mask.shape[2])


def per_segment_block(theta: FloatArray, scale: FloatArray, kd: FloatArray, m: int
                      ) -> TrigonometricBlock:
    """Order-`m` segments with per-segment ``theta`` and ``scale`` from Hermite data ``kd``
    (n+1, >= m, nj) in real-time units."""
    kd_m = np.ascontiguousarray(kd[:, :m])
    coeffs = _segment_coefficients(m, theta, scale, kd_m)
    return TrigonometricBlock._trusted(
        np.array(theta, dtype=np.float64), np.array(scale, dtype=np.float64),
        np.full(theta.size, m, dtype=np.intp), coeffs,
    )


def trajectory_of(ft: FixedTimes, block: TrigonometricBlock, *,
                  via: NDArray[np.bool_] | None = None, method: str | None = None,
                  info: dict[str, Any] | None = None, scalar_joint: bool = False) -> Trajectory:
    """The built spline of `ft` made of `block`."""
    return Trajectory._trusted(
        np.array(ft.breaks, dtype=np.float64), block, via=via,
        method=method or f"trig{ft.order}", info=info or {}, scalar_joint=scalar_joint,
    )


# ---------------------------------------------------------------- the QP data
def _knot_units(ft: FixedTimes) -> tuple[FloatArray, FloatArray]:
    """Per-segment unit ``hh = eff / (2 s)`` of the objective and per-knot unit ``tau``
    (geometric mean of the adjacent segments' units, as the closed form)."""
    eff, _ = _effective(ft.cost_theta)
    hh = eff / (2.0 * ft.cost_scale)
    tau = np.empty(hh.size + 1)
    tau[0], tau[-1] = hh[0], hh[-1]
    tau[1:-1] = np.sqrt(hh[:-1] * hh[1:])
    return hh, tau


def _gram(ft: FixedTimes) -> FloatArray:
    """The objective as a dense quadratic form ``M`` over all knot data, (N, N) with
    ``N = (n+1) mo``, in the scaled unknowns ``kd[k, c] * tau_k**c`` (cached)."""
    got = ft._cache.get("gram")
    if got is not None:
        return got
    mo, p = ft.cost_order, ft.power
    n = ft.n_segments
    hh, tau = _knot_units(ft)
    qhat = _segment_grams(mo, p, np.ascontiguousarray(ft.cost_theta))
    log_u = np.log(hh)
    weight = np.exp(-(2 * p - 1) * (log_u - log_u.mean()))
    powers = np.arange(mo)
    big = np.zeros(((n + 1) * mo, (n + 1) * mo))
    for i in range(n):
        lam = np.concatenate([(hh[i] / tau[i]) ** powers, (hh[i] / tau[i + 1]) ** powers])
        idx = np.concatenate([i * mo + powers, (i + 1) * mo + powers])
        big[np.ix_(idx, idx)] += weight[i] * (lam[:, None] * qhat[i] * lam[None, :])
    big = 0.5 * (big + big.T)
    ft._cache["gram"] = big
    return big


def _basis(ft: FixedTimes) -> TrigonometricBlock:
    """Built segments whose 2 mb "joints" are unit Hermite data: joint ``c + mb (k % 2)``
    is derivative ``c`` at the knots of parity ``k % 2``, so that evaluating it at a
    point of segment ``i`` gives the coefficients of both knots' data (cached)."""
    got = ft._cache.get("basis")
    if got is not None:
        return got
    mb, n = ft.order, ft.n_segments
    kd = np.zeros((n + 1, mb, 2 * mb))
    for k in range(n + 1):
        kd[k, np.arange(mb), np.arange(mb) + mb * (k % 2)] = 1.0
    blk = per_segment_block(ft.theta, ft.scale, kd, mb)
    ft._cache["basis"] = blk
    return blk


def _rows(ft: FixedTimes, r: int, seg: NDArray[np.intp], x: FloatArray) -> FloatArray:
    """Coefficients (len(seg), N) of derivative `r` at local times `x` of segments
    `seg`, acting on the scaled unknowns of every knot."""
    mb, mo = ft.order, ft.cost_order
    (vals,) = _basis(ft).evaluate(seg, x, (r,))
    _, tau = _knot_units(ft)
    out = np.zeros((seg.size, (ft.n_segments + 1) * mo))
    rows = np.arange(seg.size)
    for e in (0, 1):
        k = seg + e
        for c in range(mb):
            out[rows, k * mo + c] = vals[rows, c + mb * (k % 2)] / tau[k] ** c
    return out


def _depends(full: FloatArray, free: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """Rows of `full` that depend on the `free` unknowns (not only by rounding: a value
    at a knot whose data is pinned evaluates the other cardinal functions to ~1e-17,
    not 0), relative to each row's own size."""
    size = np.abs(full[:, free]).sum(axis=1)
    return size > 1e-12 * np.maximum(np.abs(full).sum(axis=1), 1e-300)


def _limit_arrays(lim: Limits, n_joints: int) -> dict[int, tuple[FloatArray, FloatArray]]:
    """(lower, upper) per limited derivative order (0: the joint range)."""
    out = {}
    if lim.max_position is not None:
        lo, hi = lim.lower("position", n_joints), lim.upper("position", n_joints)
        if lo is not None and hi is not None:
            out[0] = (lo, hi)
    for r in lim.derivative_orders:
        lo, hi = lim.lower(QUANTITIES[r], n_joints), lim.upper(QUANTITIES[r], n_joints)
        if lo is not None and hi is not None:
            out[r] = (lo, hi)
    return out


@dataclass
class _Joint:
    """One joint's QP: ``min x^T H x + 2 g^T x`` over its free scaled unknowns ``x``,
    subject to ``lo <= A x + c <= hi`` for the rows of its working set."""

    j: int
    free: NDArray[np.bool_]
    known: FloatArray  # scaled values of every entry (free ones 0)
    H: FloatArray
    g: FloatArray
    rows: list[tuple[int, int, float]] = field(default_factory=list)  # (r, segment, x)
    keys: set[tuple[int, int, float]] = field(default_factory=set)
    pads: dict[tuple[int, int, float], float] = field(default_factory=dict)
    x: FloatArray | None = None
    dirty: bool = True
    blend: float | None = None  # set once the joint is settled by `_blend_to_anchor`

    def add(self, key: tuple[int, int, float], pad: float = 0.0) -> None:
        """Add the row `key`; `pad` (limit units, >= 0) tightens its bounds further:
        the accuracy of a sampled extreme, which the exact check counts with it."""
        if key not in self.keys:
            self.keys.add(key)
            self.rows.append(key)
            self.dirty = True
        if pad > self.pads.get(key, 0.0):
            self.pads[key] = pad
            self.dirty = True


def _joint_problems(ft: FixedTimes) -> list[_Joint]:
    big = _gram(ft)
    _, tau = _knot_units(ft)
    mo = ft.cost_order
    units = (tau[:, None] ** np.arange(mo)[None, :]).reshape(-1)
    out = []
    for j in range(ft.n_joints):
        pinned = ft.mask[:, :, j].reshape(-1)
        free = ~pinned
        known = np.where(pinned, ft.values[:, :, j].reshape(-1) * units, 0.0)
        h = big[np.ix_(free, free)]
        g = big[np.ix_(free, pinned)] @ known[pinned]
        out.append(_Joint(j, free, known, h, g))
    return out


# ------------------------------------------------------------------ solving
def _bounds(lim_r: tuple[FloatArray, FloatArray], r: int, j: int, margin: float
            ) -> tuple[float, float, float]:
    lo, hi = float(lim_r[0][j]), float(lim_r[1][j])
    if r == 0:
        span = hi - lo
        return lo + margin * span, hi - margin * span, span
    scale = max(abs(lo), abs(hi)) if math.isfinite(lo) and math.isfinite(hi) else (
        abs(hi) if math.isfinite(hi) else abs(lo))
    return lo * (1.0 - margin), hi * (1.0 - margin), scale


def _assemble(ft: FixedTimes, jp: _Joint, limits: dict[int, tuple[FloatArray, FloatArray]],
              margin: float
              ) -> tuple[FloatArray, FloatArray, FloatArray, list[tuple[int, int, float]]]:
    """Rows of the working set, normalised by their limit: (A, lo, hi, their keys)."""
    if not jp.rows:
        return np.zeros((0, int(jp.free.sum()))), np.zeros(0), np.zeros(0), []
    by_r: dict[int, list[tuple[int, int, float]]] = {}
    for key in jp.rows:
        by_r.setdefault(key[0], []).append(key)
    a_parts, lo_parts, hi_parts, keys = [], [], [], []
    for r, pts in by_r.items():
        seg = np.array([p[1] for p in pts], dtype=np.intp)
        xs = np.array([p[2] for p in pts])
        full = _rows(ft, r, seg, xs)
        lo, hi, scale = _bounds(limits[r], r, jp.j, margin)
        const = full @ jp.known
        a = full[:, jp.free]
        dep = _depends(full, jp.free)  # constant rows were checked up front
        pad = np.array([jp.pads.get(p, 0.0) for p in pts])[dep]
        a_parts.append(a[dep] / scale)
        lo_parts.append((lo + pad - const[dep]) / scale)
        hi_parts.append((hi - pad - const[dep]) / scale)
        keys += [key for key, d in zip(pts, dep, strict=True) if d]
    if not keys:
        return np.zeros((0, int(jp.free.sum()))), np.zeros(0), np.zeros(0), []
    return np.vstack(a_parts), np.concatenate(lo_parts), np.concatenate(hi_parts), keys


def _solve_qp(h: FloatArray, g: FloatArray, a: FloatArray, lo: FloatArray, hi: FloatArray
              ) -> FloatArray | None:
    """``argmin x^T h x + 2 g^T x`` subject to ``lo <= a x <= hi`` (DAQP); None if infeasible.

    If DAQP declares the rows as given infeasible, it is asked again with every row
    scaled to unit norm (the same constraints): next to a knot on a bound a row's
    coefficients can be 1e-5 of its neighbours' while its margin is 1e-9, which DAQP's
    absolute primal tolerance reads as infeasible. Only then: scaling every row from
    the start changes the other plans too (e.g. which timings
    ``scale_to_limits(method='per_interval')`` accepts)."""
    if a.shape[0] == 0:
        return np.asarray(np.linalg.solve(h, -g), dtype=np.float64)
    x = _daqp(h, g, a, lo, hi)
    if x is None:
        norm = np.linalg.norm(a, axis=1)
        norm[norm == 0.0] = 1.0
        x = _daqp(h, g, a / norm[:, None], lo / norm, hi / norm)
    return x


def _daqp(h: FloatArray, g: FloatArray, a: FloatArray, lo: FloatArray, hi: FloatArray
          ) -> FloatArray | None:
    import daqp

    lo = np.where(np.isfinite(lo), lo, -1e30)
    hi = np.where(np.isfinite(hi), hi, 1e30)
    x, _, flag, _ = daqp.solve(
        np.ascontiguousarray(2.0 * h), np.ascontiguousarray(2.0 * g), np.ascontiguousarray(a),
        np.ascontiguousarray(hi), np.ascontiguousarray(lo), np.zeros(hi.size, dtype=np.int32),
        primal_tol=1e-12,
    )
    if flag < 1:
        return None
    return np.asarray(x, dtype=np.float64)


def _sample_points(ft: FixedTimes) -> tuple[NDArray[np.intp], FloatArray]:
    h = np.diff(ft.breaks)
    u = np.linspace(0.0, 1.0, _SAMPLES)
    seg = np.repeat(np.arange(ft.n_segments), _SAMPLES)
    return seg, (h[:, None] * u[None, :]).reshape(-1)


def solve_within_limits(ft: FixedTimes, lim: Limits, start: FloatArray | None = None, *,
                        keep_rows: bool = False
                        ) -> tuple[FloatArray, TrigonometricBlock, dict[str, Any]]:
    """Knot data (n+1, mo, nj) minimising the objective of `ft` subject to `lim`.

    `start` (optional, same shape): knot data whose violations seed the working sets
    (e.g. the closed-form optimum). Returns ``(kd, block, report)``: the built
    segments (``check_limits`` of their trajectory passes) and the rounds, the
    constraint counts and the joints settled by a blend, ``'blended'``: ``(joint,
    lambda)`` pairs (module docstring; with `keep_rows`, also each joint's final working
    set as ``(derivative, segment, local time)`` keys, for the optimality tests).

    Raises
    ------
    InfeasibleLimitsError
        If a joint cannot meet its limits at these times (names the joint, quantity,
        segment and time).
    """
    limits = _limit_arrays(lim, ft.n_joints)
    joints = _joint_problems(ft)
    mo = ft.cost_order
    _, tau = _knot_units(ft)
    units = (tau[:, None] ** np.arange(mo)[None, :]).reshape(-1)
    seg_s, x_s = _sample_points(ft)
    sample_rows = {r: _rows(ft, r, seg_s, x_s) for r in limits}
    checks = 0
    qp_solves = 0
    for jp in joints:  # constant rows (pinned data only): infeasible before any QP
        for r, full in sample_rows.items():
            dep = _depends(full, jp.free)
            const = full @ jp.known
            lo, hi, _ = _bounds(limits[r], r, jp.j, 0.0)
            bad = ~dep & ((const > hi + 1e-12 * abs(hi)) | (const < lo - 1e-12 * abs(lo)))
            if bad.any():
                k = int(np.argmax(bad))
                _raise_pinned(ft, lim.joint_label(jp.j), r, int(seg_s[k]), float(x_s[k]),
                              float(const[k]), lo, hi)
    seed: list[FloatArray | None] = [
        None if start is None else np.asarray(start[:, :, jp.j]).reshape(-1) * units
        for jp in joints
    ]

    def settle(jp: _Joint) -> bool:
        lam = _blend_to_anchor(ft, lim, jp, joints, units)
        if lam is not None:
            jp.blend = lam
            jp.dirty = False
        return lam is not None

    for _ in range(_MAX_ROUNDS):
        for jp, sd in zip(joints, seed, strict=True):
            if jp.blend is not None:
                continue
            # constraint generation on the samples
            x_cur = jp.x if jp.x is not None else (sd[jp.free] if sd is not None else None)
            for _ in range(_MAX_SAMPLE_ROUNDS):
                if x_cur is not None:
                    full_x = jp.known.copy()
                    full_x[jp.free] = x_cur
                    for r, full in sample_rows.items():
                        lo, hi, _ = _bounds(limits[r], r, jp.j, 0.5 * _MARGIN)
                        v = full @ full_x
                        dep = _depends(full, jp.free)
                        for kk in np.flatnonzero(dep & ((v > hi) | (v < lo))):
                            jp.add((r, int(seg_s[kk]), float(x_s[kk])))
                if not jp.dirty:
                    break
                a, lo_v, hi_v, _ = _assemble(ft, jp, limits, _MARGIN)
                qp_solves += 1
                x_new = _solve_qp(jp.H, jp.g, a, lo_v, hi_v)
                if x_new is None:
                    if settle(jp):
                        break
                    _raise_infeasible(ft, jp, limits, lim.joint_label(jp.j))
                jp.x = x_cur = x_new
                jp.dirty = False
        kd, block, report = _checked(ft, lim, joints, units)
        checks += 1
        if report.ok:
            return kd, block, _plan_report(joints, checks, qp_solves, keep_rows)
        _add_extremes(ft, joints, report)
    failing = [jp for jp in joints if _joint_ratio(report, jp.j) > 1.0]
    if all(settle(jp) for jp in failing):  # the rounds ran out within rounding
        kd, block, report = _checked(ft, lim, joints, units)
        if report.ok:
            return kd, block, _plan_report(joints, checks + 1, qp_solves, keep_rows)
    raise InfeasibleLimitsError(  # pragma: no cover - not reached in the tests
        f"the limits could not be met exactly after {_MAX_ROUNDS} rounds of the exact check "
        f"(largest ratio {report.max_ratio():.12g})"
    )


def _plan_report(joints: list[_Joint], checks: int, qp_solves: int, keep_rows: bool
                 ) -> dict[str, Any]:
    """What `solve_within_limits` reports (its docstring)."""
    out: dict[str, Any] = {
        "solver": SOLVER, "check_rounds": checks, "qp_solves": qp_solves,
        "constraints": [len(jp.rows) for jp in joints],
        "blended": [(jp.j, jp.blend) for jp in joints if jp.blend is not None],
    }
    if keep_rows:
        out["working_sets"] = [list(jp.rows) for jp in joints]
    return out


def _knot_data(ft: FixedTimes, joints: list[_Joint], units: FloatArray) -> FloatArray:
    """Knot data (n+1, mo, nj) in real-time units from every joint's current point."""
    kd = np.array(ft.values, dtype=np.float64)
    for jp in joints:
        full_x = jp.known.copy()
        if jp.x is not None:
            full_x[jp.free] = jp.x
        kd[:, :, jp.j] = (full_x / units).reshape(-1, ft.cost_order)
    kd[ft.mask] = ft.values[ft.mask]
    return kd


def _checked(ft: FixedTimes, lim: Limits, joints: list[_Joint], units: FloatArray
             ) -> tuple[FloatArray, TrigonometricBlock, Any]:
    """The knot data of the joints' points, their segments and ``check_limits``."""
    kd = _knot_data(ft, joints, units)
    block = per_segment_block(ft.theta, ft.scale, kd, ft.order)
    return kd, block, check_limits(trajectory_of(ft, block), lim)


def _joint_ratio(report: Any, j: int) -> float:
    """The largest ratio to its limit of any checked quantity of joint `j`."""
    return max((float(np.max(r[:, j])) for r in report.ratios.values()), default=0.0)


def _blend_to_anchor(ft: FixedTimes, lim: Limits, jp: _Joint, joints: list[_Joint],
                     units: FloatArray) -> float | None:
    """Move joint `jp`'s point ``x`` (its last QP point; before any, the unconstrained
    optimum) to ``(1 - lambda) x`` (the anchor: free data zero) for the first `_BLEND`
    fraction whose exact check passes for that joint; return it (``jp.x`` updated), or
    None (``jp.x`` unchanged) if even the anchor fails."""
    before = jp.x
    x: FloatArray = (before if before is not None
                     else np.asarray(np.linalg.solve(jp.H, -jp.g), dtype=np.float64))
    for lam in _BLEND:
        jp.x = (1.0 - lam) * x
        if _joint_ratio(_checked(ft, lim, joints, units)[2], jp.j) <= 1.0:
            return lam
    jp.x = before
    return None


def _add_extremes(ft: FixedTimes, joints: list[_Joint], report: Any) -> None:
    """Every extreme beyond or within `_NEAR` of its limit becomes a row of its joint,
    tightened by twice its accuracy (the check counts the accuracy with the extreme,
    and it changes a little with the next solution)."""
    t0 = ft.breaks[:-1]
    for q, ext in report.extremes.items():
        r = QUANTITIES.index(q)
        ratio = report.ratios[q]
        for s, j in zip(*np.nonzero(ratio > 1.0 - _NEAR), strict=True):
            jp = joints[j]
            for tm, acc in ((ext.max_time[s, j], ext.max_accuracy[s, j]),
                            (ext.min_time[s, j], ext.min_accuracy[s, j])):
                x = float(min(max(tm - t0[s], 0.0), ft.breaks[s + 1] - t0[s]))
                jp.add((r, int(s), x), 2.0 * float(acc))


# ----------------------------------------------------------- diagnostics
def _where(ft: FixedTimes, s: int, x: float) -> str:
    return f"segment {s} (t = {float(ft.breaks[s]) + x:.6g} s)"


def _raise_pinned(ft: FixedTimes, who: str, r: int, s: int, x: float, value: float, lo: float,
                  hi: float) -> NoReturn:
    q = QUANTITIES[r]
    lim_v = hi if value > hi else lo
    raise InfeasibleLimitsError(
        f"{who}: the pinned knot data alone put its {q} at {value:.6g} in "
        f"{_where(ft, s, x)}, beyond the limit {lim_v:.6g}; no choice of the free knot "
        "derivatives changes that (check the boundary values and the via points)"
    )


def _raise_infeasible(ft: FixedTimes, jp: _Joint, limits: dict[int, tuple[FloatArray, FloatArray]],
                      who: str) -> NoReturn:
    """Phase 1: the smallest uniform excess ``sigma`` of joint `jp`'s limits (over its
    working set) and the binding row; raise naming them."""
    from scipy.optimize import linprog

    a, lo, hi, rows = _assemble(ft, jp, limits, 0.0)
    order = [key[0] for key in rows]
    n = a.shape[1]
    # rows: a x - sigma <= hi, -a x - sigma <= -lo (normalised rows: sigma in limit units);
    # position rows stay hard (the range is always reachable at rest)
    soft = np.array([0.0 if r == 0 else 1.0 for r in order])
    a_ub = np.block([[a, -soft[:, None]], [-a, -soft[:, None]]])
    b_ub = np.concatenate([hi, -lo])
    ok = np.isfinite(b_ub)
    c = np.zeros(n + 1)
    c[-1] = 1.0
    res = linprog(c, A_ub=a_ub[ok], b_ub=b_ub[ok], bounds=[(None, None)] * n + [(0, None)],
                  method="highs")
    if res.status != 0 or res.x is None:
        long = np.flatnonzero(ft.theta > math.pi)
        if long.size:
            i = int(long[0])
            h_max = float(np.max(np.diff(ft.breaks)))
            why = (f"segment {i} has theta = {float(ft.theta[i]):.6g} rad > pi (time scale "
                   f"{float(ft.scale[i]):.6g} rad/s), and a segment longer than pi is not "
                   f"monotone at rest; a time scale <= pi / {h_max:.6g} s = "
                   f"{math.pi / h_max:.6g} rad/s makes every theta <= pi, where the range can "
                   "always be met (trig_spline's default time scale does that when the limits "
                   "hold a joint range)")
        else:
            why = ("the pinned end derivatives (start/end velocity...) leave the range whatever "
                   "the free ones")
        raise InfeasibleLimitsError(
            f"{who}: no knot derivatives keep it inside its joint range at these "
            f"times: {why}"
        )
    duals = np.zeros(b_ub.size)
    duals[ok] = -np.asarray(res.ineqlin.marginals)
    k = int(np.argmax(duals)) % len(rows)
    r, s, x = rows[k]
    sigma = float(res.x[-1])
    q = QUANTITIES[r]
    if sigma <= 1e-9:
        raise InfeasibleLimitsError(
            f"{who}: the QP found no knot derivatives within the limits at these times "
            f"although they can be met to within rounding (binding: its {q} in "
            f"{_where(ft, s, x)}); the 1e-9 margin of the constraints cannot hold there (a via "
            "point on a bound, or very uneven intervals): move the via point inside or make "
            "the intervals more even"
        )
    _, hi_j, scale = _bounds(limits[r], r, jp.j, 0.0)
    ratio = 1.0 + sigma / max(hi_j / scale, 1e-300)
    raise InfeasibleLimitsError(
        f"{who} cannot meet its {q} limit ({hi_j:.6g}) at these knot times: in "
        f"{_where(ft, s, x)} its {q} must reach at least {ratio:.4g}"
        f" times the limit whatever the knot derivatives; lengthen segment {s} or plan with "
        "splinetraj.min_time_spline"
    )


# --------------------------------------------------------------- trig_spline
def for_trig(t: FloatArray, q: FloatArray, mo: int, p: int, mode: str,
             mask: NDArray[np.bool_] | None, values: FloatArray, s_given: float | None,
             mb: int) -> FixedTimes:
    """The problem :func:`~splinetraj.knots.min_jerk_derivatives` solves in closed form
    (same arguments as its `_solve`), as a :class:`FixedTimes`."""
    from .block import default_scale as _default_scale

    n = t.size - 1
    h = np.diff(t)
    s = _default_scale(t, mo) if s_given is None else s_given
    h_opt = np.full(n, float(t[-1] - t[0]) / n) if mode == "equal" else h
    s_b = _default_scale(t, mb) if s_given is None else s_given
    if mask is None:  # the usual pattern: the ends pinned to `values` (2, mo, nj)
        ends = values
        mask = np.zeros((t.size, mo, ends.shape[2]), dtype=bool)
        mask[0] = mask[-1] = True
        values = np.zeros((t.size, mo, ends.shape[2]))
        values[0], values[-1] = ends[0], ends[1]
    values = np.array(values, dtype=np.float64)
    values[:, 0] = q
    mask = np.array(mask, dtype=bool)
    mask[:, 0] = True
    return FixedTimes(
        breaks=np.array(t, dtype=np.float64), theta=s_b * h, scale=np.full(n, s_b), order=mb,
        cost_theta=s * h_opt, cost_scale=np.full(n, s), cost_order=mo, power=p,
        mask=mask, values=np.where(mask, values, 0.0),
    )


def plan_trig(t: FloatArray, q: FloatArray, mo: int, p: int, mode: str,
              mask: NDArray[np.bool_] | None, values: FloatArray, s_given: float | None, mb: int,
              lim: Limits, kd_closed: FloatArray, block: TrigonometricBlock | None
              ) -> tuple[FloatArray, TrigonometricBlock, dict[str, Any]]:
    """Within `lim`: the closed form ``kd_closed`` (with its built `block`, or None to
    build it) if it passes :func:`check_limits`, else the QP optimum. Returns
    ``(kd (n+1, mo, nj), built block, report)``; ``report['constrained']`` says which."""
    ft = for_trig(t, q, mo, p, mode, mask, values, s_given, mb)
    if block is None:
        block = per_segment_block(ft.theta, ft.scale, kd_closed, mb)
    closed = Trajectory._trusted(np.array(t, dtype=np.float64), block, method=f"trig{mb}",
                                 info={}, scalar_joint=False)
    if check_limits(closed, lim).ok:
        return kd_closed, block, {"constrained": False, "solver": SOLVER}
    kd, built, report = solve_within_limits(_held_on_bounds(ft, lim), lim, start=kd_closed)
    return kd, built, {"constrained": True, **report}


def _held_on_bounds(ft: FixedTimes, lim: Limits) -> FixedTimes:
    """`ft` with the velocity pinned to 0 at every interior via point that lies on a
    bound of its joint's range: the path must not cross the bound on either side of
    the knot, so its (continuous) velocity there is 0 in every feasible plan; pinning
    it loses nothing and spares the QP rows that cannot hold their margin there."""
    nj = ft.n_joints
    hi, lo = lim.upper("position", nj), lim.lower("position", nj)
    if hi is None or lo is None or ft.cost_order < 2:
        return ft
    q = ft.values[1:-1, 0]
    on = ((q >= hi) | (q <= lo)) & ~ft.mask[1:-1, 1]
    if not on.any():
        return ft
    mask, values = ft.mask.copy(), ft.values.copy()
    mask[1:-1, 1] |= on
    values[1:-1, 1][on] = 0.0
    return replace(ft, mask=mask, values=values, _cache={})
