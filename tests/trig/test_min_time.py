"""min_time_spline at the edges: via points exactly on a joint bound, very uneven initial
intervals, and the search's own pieces (its compiled rows and extremes against the
block, the split data steps of its LPs)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from splinetraj import Limits, check_limits, min_time_spline
from splinetraj.trig import _slp
from splinetraj.trig._row_lp import RowGenerationLP, _Rows
from splinetraj.trig._search_kernels import search_extremes, search_rows
from splinetraj.trig._slp import MARGIN, Search, _UnitBasis, rest_to_rest
from splinetraj.trig.limited import per_segment_block

LIM = Limits(max_velocity=[1.0, 1.5], max_acceleration=[2.0, 3.0], max_jerk=[20.0, 30.0],
             min_position=[-1.0, -2.0], max_position=[1.0, 2.0])
LO, HI = np.array([-1.0, -2.0]), np.array([1.0, 2.0])
# via points 1-3 of joint 0 and 2-3 of joint 1 lie exactly on a bound
ON_BOUND = np.array([[0.0, 0.0], [1.0, 0.5], [0.2, -2.0], [-1.0, 2.0], [0.5, 0.0]])
INSIDE = np.array([[0.0, 0.0], [0.9, 0.5], [0.2, -1.8], [-0.9, 1.9], [0.5, 0.0]])


def outside(traj, atol: float = 0.0) -> int:
    """Samples at 10 kHz beyond the joint range by more than `atol`."""
    p = traj.sample(rate=1e4).position
    return int(np.count_nonzero((p < LO - atol) | (p > HI + atol)))


def no_search(q, order):
    """The start alone (no step of the search), for comparison."""
    return min_time_spline(q, LIM, order=order, max_iterations=1, tolerance=0.099)


@pytest.mark.parametrize("order", [3, 4, 5])
def test_via_points_on_a_bound_are_passed_and_the_search_moves(order):
    traj = min_time_spline(ON_BOUND, LIM, order=order)
    assert check_limits(traj, LIM).ok
    np.testing.assert_allclose(traj.knot_positions, ON_BOUND, atol=1e-15)
    # the knots themselves evaluate to the bound within rounding; nothing else leaves
    assert outside(traj, atol=1e-12) == 0
    info = traj.info["min_time"]
    # before the fix every LP step was infeasible (the position row at the via point
    # cannot change) and the start came back unchanged
    assert info["accepted_steps"] >= 1
    assert traj.duration < 0.9 * info["start_duration"]
    # within 10 % of the same points planned in a range 10 % wider (the bound only
    # forbids overshooting the via point)
    wide = Limits(max_velocity=[1.0, 1.5], max_acceleration=[2.0, 3.0],
                  max_jerk=[20.0, 30.0], min_position=1.1 * LO, max_position=1.1 * HI)
    assert traj.duration < 1.1 * min_time_spline(ON_BOUND, wide, order=order).duration


def test_a_via_point_on_a_bound_is_a_rest_or_a_touch():
    traj = min_time_spline(ON_BOUND, LIM)
    t = traj.knot_times[1]
    v, a = traj.evaluate(t, 1)[0], traj.evaluate(t, 2)[0]
    assert v == pytest.approx(0.0, abs=1e-12)  # joint 0 at its upper bound
    assert a <= 1e-12  # and turning back inside


@pytest.mark.parametrize("times", [
    [0.0, 1e-3, 1.0, 2.0, 3.0],       # one interval 1e3 times shorter
    [0.0, 1.0, 1.001, 2.0, 3.0],
    [0.0, 1.0, 1000.0, 1001.0, 1002.0],  # one 1e3 times longer
])
def test_very_uneven_initial_intervals_plan_as_well_as_the_default_start(times):
    default = min_time_spline(INSIDE, LIM)
    traj = min_time_spline(INSIDE, LIM, times=times)
    assert check_limits(traj, LIM).ok and outside(traj) == 0
    assert traj.t_start == times[0]
    np.testing.assert_allclose(traj.knot_positions, INSIDE, atol=1e-15)
    # before: 0 accepted steps and 6400-8400 s (the start scaled to its shortest interval)
    assert traj.duration <= 1.02 * default.duration


def test_initial_times_of_a_plan_plan_as_well():
    first = min_time_spline(INSIDE, LIM)
    again = min_time_spline(INSIDE, LIM, times=first.knot_times)
    assert check_limits(again, LIM).ok
    assert again.duration <= 1.02 * first.duration


def _segments(m, seed):
    """Random knot data (S+1, m, J) and segment lengths (S,) of the search's family."""
    rng = np.random.default_rng(seed)
    n_seg, nj = 3, 2
    return rng.normal(size=(n_seg + 1, m, nj)), rng.uniform(0.2, 3.0, n_seg)


def _scaled_data(d, h, m):
    """The search's scaled Hermite data (S, 2m, J): both knots' ``d_c h**c``."""
    p = h[:, None] ** np.arange(m)[None, :]
    return np.ascontiguousarray(np.concatenate([d[:-1] * p[:, :, None], d[1:] * p[:, :, None]],
                                               axis=1))


def _block_values(m, d, h, seg, u, r):
    """Derivative `r` at unit times `u` of segments `seg`, by the block itself."""
    theta = np.full(h.size, math.pi / m)
    (vals,) = per_segment_block(theta, theta / h, d, m).evaluate(seg, u * h[seg], (r,))
    return vals


@settings(max_examples=40, deadline=None)
@given(m=st.integers(3, 6), r=st.integers(0, 3), seed=st.integers(0, 2**32 - 1))
def test_the_compiled_rows_are_the_blocks_linearisation(m, r, seed):
    """`search_rows` at points: the value is the block's, its coefficient on every knot
    datum is the exact change of the block's value (the spline is linear in its data)
    and its interval entry is the derivative in dh/h (central differences); with the
    unit basis from a table (the search's samples) the rows are the same to rounding."""
    d, h = _segments(m, seed)
    n_seg, nj = h.size, d.shape[2]
    ub = _UnitBasis(m, 5)
    rng = np.random.default_rng(seed + 1)
    n_pt = 7
    s_i = rng.integers(0, n_seg, n_pt)
    j_i = rng.integers(0, nj, n_pt)
    u = rng.uniform(0.0, 1.0, n_pt)
    y = _scaled_data(d, h, m)
    c_of = np.concatenate([np.arange(m), np.arange(m)])
    col = np.tile(np.arange(2 * m), (n_pt, 1))
    sig = rng.uniform(0.5, 2.0, (n_pt, 2 * m))
    out = _row_buffers(m, n_pt)
    n = search_rows(ub.stack, ub.par, r, y, h, s_i, u, np.zeros((1, 2 * m)),
                    np.zeros(0, dtype=np.intp), j_i, col, sig, c_of.astype(float), c_of,
                    np.zeros((2, n_pt)), np.ones((2, n_pt), dtype=bool), np.ones(n_pt),
                    1e300, 1e300, True, -1, *out)
    _, cols, vals, rhs = out
    # the same rows from a table of the unit basis at the points' times
    tabled = _row_buffers(m, n_pt)
    n_t = search_rows(ub.stack, ub.par, r, y, h, s_i, u, ub.basis(r, u[::-1].copy()),
                      np.arange(n_pt)[::-1].copy(), j_i, col, sig, c_of.astype(float), c_of,
                      np.zeros((2, n_pt)), np.ones((2, n_pt), dtype=bool), np.ones(n_pt),
                      1e300, 1e300, True, -1, *tabled)
    assert n_t == n
    np.testing.assert_array_equal(tabled[1][:n], cols[:n])
    np.testing.assert_allclose(tabled[2][:n], vals[:n], rtol=1e-12,
                               atol=1e-12 * np.abs(vals[:n]).max())
    np.testing.assert_allclose(tabled[3][:n], rhs[:n], rtol=1e-12,
                               atol=1e-12 * np.abs(rhs[:n]).max())
    assert n == 2 * n_pt  # nothing left out: the trust region reaches every limit
    ref = _block_values(m, d, h, s_i, u, r)[np.arange(n_pt), j_i]
    scale = np.abs(ref).max() + 1.0
    np.testing.assert_allclose(-rhs[:n_pt], ref, rtol=0, atol=1e-11 * scale)
    np.testing.assert_allclose(rhs[n_pt:], ref, rtol=0, atol=1e-11 * scale)
    np.testing.assert_array_equal(cols[:n_pt, 0], s_i)
    np.testing.assert_array_equal(cols[:n, 2 * m + 1], -1)  # no slack column asked for
    for c in range(2 * m):
        bumped = d.copy()
        knot = s_i + c // m
        for p_ in range(n_pt):
            bumped = d.copy()
            bumped[knot[p_], c_of[c], j_i[p_]] += 1.0
            got = _block_values(m, bumped, h, s_i[p_:p_ + 1], u[p_:p_ + 1], r)[0, j_i[p_]]
            np.testing.assert_allclose(vals[p_, 1 + c] / sig[p_, c], got - ref[p_],
                                       rtol=1e-9, atol=1e-10 * scale)
    eps = 1e-6
    for p_ in range(n_pt):
        hp, hm = h.copy(), h.copy()
        hp[s_i[p_]] *= 1.0 + eps
        hm[s_i[p_]] *= 1.0 - eps
        fd = (_block_values(m, d, hp, s_i[p_:p_ + 1], u[p_:p_ + 1], r)[0, j_i[p_]]
              - _block_values(m, d, hm, s_i[p_:p_ + 1], u[p_:p_ + 1], r)[0, j_i[p_]]) / (2 * eps)
        np.testing.assert_allclose(vals[p_, 0], fd, rtol=1e-5, atol=1e-6 * scale)


def _row_buffers(m, n_pt):
    return (np.empty((n_pt, 2 * m + 3)), np.empty((2 * n_pt, 2 * m + 2), dtype=np.intp),
            np.empty((2 * n_pt, 2 * m + 2)), np.empty(2 * n_pt))


@settings(max_examples=40, deadline=None)
@given(m=st.integers(3, 6), seed=st.integers(0, 2**32 - 1))
def test_the_compiled_extremes_are_values_and_beat_the_samples(m, seed):
    """`search_extremes`: each extreme is the block's value where it says, at least the
    best of the samples and at most the dense extreme (4001 points, to its resolution)."""
    d, h = _segments(m, seed)
    n_seg, nj = h.size, d.shape[2]
    ub = _UnitBasis(m, 5)
    u_s = np.linspace(0.0, 1.0, 13)
    z_s, sv_s = ub.zs(u_s)
    y = _scaled_data(d, h, m)
    orders = np.arange(4, dtype=np.intp)
    u_out = np.empty((4, 2, n_seg, nj))
    v_out = np.empty_like(u_out)
    search_extremes(ub.stack, u_s, z_s, sv_s, y, h, orders, 3, ub.par, u_out, v_out)
    uu = np.linspace(0.0, 1.0, 4001)
    seg = np.repeat(np.arange(n_seg), uu.size)
    for r in range(4):
        dense = _block_values(m, d, h, seg, np.tile(uu, n_seg), r).reshape(n_seg, uu.size, nj)
        samples = _block_values(m, d, h, np.repeat(np.arange(n_seg), u_s.size),
                                np.tile(u_s, n_seg), r).reshape(n_seg, u_s.size, nj)
        scale = np.abs(dense).max()
        for g, sign in ((0, 1.0), (1, -1.0)):
            at = np.stack([_block_values(m, d, h, np.arange(n_seg), u_out[r, g, :, j], r)[:, j]
                           for j in range(nj)], axis=1)
            np.testing.assert_allclose(at, v_out[r, g], rtol=0, atol=1e-12 * scale)
            best = (sign * samples).max(axis=1)
            assert np.all(sign * v_out[r, g] >= best - 1e-12 * scale)
            assert np.all(sign * v_out[r, g] <= (sign * dense).max(axis=1) + 1e-6 * scale)


def test_extremes_are_the_sampled_ones():
    q = INSIDE
    lim_v = np.array([1.0, 1.5]), np.array([2.0, 3.0]), np.array([20.0, 30.0])
    s = Search(q, LIM, 4, 1, rest_to_rest(np.diff(q, axis=0), *lim_v).max(axis=1))
    s.start()
    theta = np.full(s.n_seg, math.pi / 4)
    blk = per_segment_block(theta, theta / s.h, s.d, 4)
    uu = np.linspace(0.0, 1.0, 2001)
    seg = np.repeat(np.arange(s.n_seg), uu.size)
    for r, (umax, vmax, umin, vmin) in s.extremes(s.h, s.d).items():
        (vals,) = blk.evaluate(seg, np.tile(uu, s.n_seg) * s.h[seg], (r,))
        vals = vals.reshape(s.n_seg, uu.size, 2)
        scale = np.abs(vals).max()
        # values of the function where they are said to be ...
        for u_at, v_at in ((umax, vmax), (umin, vmin)):
            for j in range(2):
                (at,) = blk.evaluate(np.arange(s.n_seg), u_at[:, j] * s.h, (r,))
                np.testing.assert_allclose(at[:, j], v_at[:, j], rtol=0, atol=1e-12 * scale)
        # ... and close to the dense extremes (Newton from the best of 13 samples)
        np.testing.assert_allclose(vmax, vals.max(axis=1), atol=5e-3 * scale)
        np.testing.assert_allclose(vmin, vals.min(axis=1), atol=5e-3 * scale)


def test_the_split_data_steps_stay_where_no_row_needs_them():
    """The LP's data steps are ``p - n`` with a small cost: a datum that appears in no
    row stays 0 (a boxed column without cost sat at a bound of its box), the optimum
    is the plain LP's, and the returned x is the compact one."""
    # min -x0 s.t. x0 + x1 <= 1, |x| <= 2 (x1, x2 the split data; x2 in no row)
    c = np.array([-1.0, 0.0, 0.0])
    lb, ub = np.full(3, -2.0), np.full(3, 2.0)
    lp = RowGenerationLP(c, lb, ub, slice(1, 3), 1e-6)
    lp.add_candidates(_Rows(np.array([[0, 1]]), np.array([[1.0, 1.0]]), np.array([1.0])))
    x = lp.solve()
    assert x is not None and x.shape == (3,)
    np.testing.assert_allclose(x, [2.0, -1.0, 0.0], atol=1e-9)
    # without the split cost x2 sits at a bound
    free = RowGenerationLP(c, lb, ub, slice(3, 3), 0.0)
    free.add_candidates(_Rows(np.array([[0, 1]]), np.array([[1.0, 1.0]]), np.array([1.0])))
    y = free.solve()
    assert y is not None and abs(y[2]) == pytest.approx(2.0)


def test_the_step_points_need_little_stretch(monkeypatch):
    """On the first benchmark set, the step's own points (before the restoration) need
    at most 20 % of uniform stretch with the split data steps; with additive data steps
    and no data cost (before) the largest was 42 %."""
    from splinetraj.robots import FRANKA_PANDA

    lim = Limits(min_position=FRANKA_PANDA.min_position, max_position=FRANKA_PANDA.max_position,
                 max_velocity=FRANKA_PANDA.max_velocity,
                 max_acceleration=FRANKA_PANDA.max_acceleration, max_jerk=FRANKA_PANDA.max_jerk)
    seen = []
    original = Search._restored

    def recording(self, h_new, d_new, trust):
        seen.append(self.needed(h_new, d_new))
        return original(self, h_new, d_new, trust)

    monkeypatch.setattr(Search, "_restored", recording)
    traj = min_time_spline(_panda_sets(5, 1)[0], lim)
    assert check_limits(traj, lim).ok
    assert len(seen) >= 3
    assert max(seen) < 1.2


@pytest.mark.parametrize("order", [3, 4, 5])
def test_one_interval_without_free_knots_has_no_free_data(order):
    """Two via points and no free knot: one segment whose data are all pinned (rest at
    both ends), so the LPs have no data step (its cost divided by their number raised
    ZeroDivisionError); only the interval moves."""
    q = np.array([[0.0, 0.0], [0.8, -1.5]])
    traj = min_time_spline(q, LIM, order=order, extra_knots=0)
    assert check_limits(traj, LIM).ok and outside(traj) == 0
    assert traj.n_segments == 1
    assert traj.duration <= traj.info["min_time"]["start_duration"] * (1.0 + 1e-3)


def test_the_search_is_deterministic():
    a = min_time_spline(INSIDE, LIM)
    b = min_time_spline(INSIDE, LIM)
    assert a.to_json() == b.to_json()
    np.testing.assert_array_equal(a.info["knot_derivatives"], b.info["knot_derivatives"])


def _panda_sets(n_points, count):
    """The first random sets of benchmarks/bench_limits.py (seed 2026 + n_points)."""
    from splinetraj.robots import FRANKA_PANDA

    lo, hi = np.asarray(FRANKA_PANDA.min_position), np.asarray(FRANKA_PANDA.max_position)
    rng = np.random.default_rng(2026 + n_points)
    inner = lo + 0.05 * (hi - lo), hi - 0.05 * (hi - lo)
    return [rng.uniform(*inner, (n_points, 7)) for _ in range(count)]


@pytest.mark.parametrize("rounds, fails", [(1, True), (_slp._EXCHANGE_RESTORE, False)])
def test_restored_points_stay_in_the_range(monkeypatch, rounds, fails):
    """The restoration at fixed intervals adds the positions' new extremes and re-solves:
    each restored point then stays in the range (with one round, on this benchmark set,
    one left it and its step was lost; on the first set, before the split data steps,
    some left it by 1e-6..1e-3 of the span; with the cubic start, 2 of the first 20
    5-point sets and 7 of the 10-point ones lose a step so)."""
    from splinetraj.robots import FRANKA_PANDA

    monkeypatch.setattr(_slp, "_EXCHANGE_RESTORE", rounds)
    lim = Limits(min_position=FRANKA_PANDA.min_position, max_position=FRANKA_PANDA.max_position,
                 max_velocity=FRANKA_PANDA.max_velocity,
                 max_acceleration=FRANKA_PANDA.max_acceleration, max_jerk=FRANKA_PANDA.max_jerk)
    seen = []
    original = Search._lp

    def recording(self, h, d, trust, with_h):
        out = original(self, h, d, trust, with_h)
        if not with_h and out is not None:
            seen.append(self.positions_ok(*out))
        return out

    monkeypatch.setattr(Search, "_lp", recording)
    traj = min_time_spline(_panda_sets(5, 17)[16], lim)
    assert check_limits(traj, lim).ok
    assert len(seen) >= 4
    assert (not all(seen)) is fails


@settings(max_examples=30, deadline=None)
@given(n=st.integers(2, 7), extra=st.integers(0, 3), seed=st.integers(0, 2**32 - 1))
def test_the_start_is_scipys_clamped_cubic(n, extra, seed):
    """The start's cubic (:meth:`Search._clamped_cubic`) is scipy's ``CubicSpline`` with
    ``bc_type='clamped'`` at every knot: positions, velocity, acceleration, and the mean
    of the jerks on both sides of an interior via point."""
    from scipy.interpolate import CubicSpline

    rng = np.random.default_rng(seed)
    q = rng.uniform(-1.0, 1.0, (n, 2))
    s = Search(q, LIM, 4, extra, rng.uniform(0.2, 3.0, n - 1))
    h = s.h * rng.uniform(0.5, 1.5, s.h.size)
    got = s._clamped_cubic(h)
    t = np.concatenate([[0.0], np.cumsum(h)])
    ref = CubicSpline(t[s.via], q, bc_type="clamped")
    scale = np.abs(q).max() + 1.0
    for c in range(3):
        want = ref(t, c)
        np.testing.assert_allclose(got[c], want, rtol=0,
                                   atol=1e-12 * scale / np.min(h) ** c)
    # jerk: constant per interval, the mean of both sides at the interior via points
    mid = 0.5 * (t[:-1] + t[1:])
    per_seg = ref(mid, 3)
    want = np.concatenate([per_seg[:1], per_seg])
    want[-1] = per_seg[-1]
    inner = np.flatnonzero(s.via[1:-1]) + 1
    want[inner] = 0.5 * (per_seg[inner - 1] + per_seg[inner])
    np.testing.assert_allclose(got[3], want, rtol=0, atol=1e-10 * scale / np.min(h) ** 3)


@settings(max_examples=30, deadline=None)
@given(n=st.integers(2, 8), m=st.integers(3, 6), extra=st.integers(0, 2),
       seed=st.integers(0, 2**32 - 1))
@example(n=6, m=3, extra=1, seed=299337612)
def test_the_start_stays_in_the_range(n, m, extra, seed):
    """Via points anywhere in the range, some on its bounds: the start (the cubic drawn
    towards the chord where it leaves the range) keeps every position inside the joint
    range (the search's tightened range too, unless two successive via points of a
    joint lie on one bound: the chord between them is on it) and needs no stretch
    (velocity..jerk at (1 - margin) of the limits at most)."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(LO, HI, (n, 2))
    on = rng.random((n, 2)) < 0.2
    q = np.where(on, np.where(rng.random((n, 2)) < 0.5, LO, HI), q)
    if not np.any(q != q[0]):
        return
    lim_v = np.array([1.0, 1.5]), np.array([2.0, 3.0]), np.array([20.0, 30.0])
    s = Search(q, LIM, m, extra, np.maximum(
        rest_to_rest(np.diff(q, axis=0), *lim_v).max(axis=1), 1e-3))
    s.start()
    assert np.all(np.isfinite(s.h)) and np.all(s.h > 0)
    _, p_max, _, p_min = s.extremes_of(s.h, s.d, 0)
    assert np.all(p_max <= HI + 1e-12) and np.all(p_min >= LO - 1e-12)
    # two successive via points of a joint within the search's margin of one bound
    # (found by hypothesis: 1.0 and 0.99970695 of the range [-1, 1]): the chord between
    # them, where the free knot starts, is inside the range but may be inside the margin
    near = MARGIN * (HI - LO)
    up, down = q >= HI - near, q <= LO + near
    on_one_bound = np.any((up[1:] & up[:-1]) | (down[1:] & down[:-1]))
    assert s.positions_ok(s.h, s.d) or on_one_bound
    assert s.needed(s.h, s.d) == pytest.approx(1.0, rel=1e-9)
