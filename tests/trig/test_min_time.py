"""min_time_spline at the edges: via points exactly on a joint bound, very uneven initial
intervals, and the search's own pieces (the numpy basis against the block, the warm
start against a cold one)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from splinetraj import Limits, check_limits, min_time_spline
from splinetraj.trig._row_lp import RowGenerationLP
from splinetraj.trig._slp import Search, _unit_block, _UnitBasis, rest_to_rest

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


@pytest.mark.parametrize("m", [3, 4, 5, 6])
def test_the_numpy_basis_is_the_blocks(m):
    ub = _UnitBasis(m, m + 2)
    u = np.linspace(0.0, 1.0, 37)
    blk = _unit_block(m)
    for r in range(m + 3):
        (ref,) = blk.evaluate(np.zeros(u.size, dtype=np.intp), u, (r,))
        got = ub.at(u, r)
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-13 * np.abs(ref).max())
        y = np.random.default_rng(r).normal(size=(u.size, 2 * m))
        z, sv = ub.zs(u)
        np.testing.assert_allclose(ub.value(ub.project(y, r), z, sv),
                                   np.einsum("pc,pc->p", ref, y),
                                   rtol=0, atol=1e-12 * np.abs(ref).max() * 2 * m)


def test_extremes_are_the_sampled_ones():
    q = INSIDE
    lim_v = np.array([1.0, 1.5]), np.array([2.0, 3.0]), np.array([20.0, 30.0])
    s = Search(q, LIM, 4, 1, rest_to_rest(np.diff(q, axis=0), *lim_v).max(axis=1))
    s.start()
    from splinetraj.trig.limited import per_segment_block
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


def test_the_warm_start_gives_the_cold_optimum(monkeypatch):
    """Each LP of the search solved from the previous basis has the optimum of the same
    LP solved cold (the objective value, to the solver's 1e-7 feasibility tolerance;
    the vertex may differ where it is degenerate)."""
    seen = []
    original = RowGenerationLP.solve

    def solve_twice(self):
        x = original(self)
        if x is not None and self.warm_used:
            cold = RowGenerationLP(self.c, self.lb, self.ub)
            for rows in self.all_rows:
                cold.add_candidates(rows._replace(keys=np.full(rows.keys.size, -1)))
            y = original(cold)
            seen.append((float(self.c @ x), float(self.c @ y)))
        return x

    monkeypatch.setattr(RowGenerationLP, "solve", solve_twice)
    min_time_spline(INSIDE, LIM, max_iterations=6)
    assert len(seen) >= 3
    for warm, cold in seen:
        assert warm == pytest.approx(cold, rel=1e-6, abs=1e-6)


def test_the_search_is_deterministic():
    a = min_time_spline(INSIDE, LIM)
    b = min_time_spline(INSIDE, LIM)
    assert a.to_json() == b.to_json()
    np.testing.assert_array_equal(a.info["knot_derivatives"], b.info["knot_derivatives"])
