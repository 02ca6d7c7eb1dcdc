"""Planning within the limits: knot derivatives at fixed times (trig_spline(limits=...),
min_jerk_derivatives(limits=...)), min_time_spline, and the scale_to_limits messages."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from splinetraj import (
    Limits,
    Trajectory,
    check_limits,
    cubic_spline,
    min_jerk_derivatives,
    min_time_spline,
    scale_to_limits,
    trig_spline,
)
from splinetraj.exceptions import InfeasibleLimitsError, InputError, LimitsError
from splinetraj.knots import OBJECTIVES
from splinetraj.trig.limited import (
    _MARGIN,
    _assemble,
    _joint_problems,
    _knot_units,
    _limit_arrays,
    for_trig,
    solve_within_limits,
)

SLOW = settings(max_examples=12, deadline=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


def sampled_inside(traj: Trajectory, lim: Limits, rate: float = 2000.0) -> bool:
    """Independent check at `rate` Hz: every sample within 1 + 1e-9 of every limit."""
    s = traj.sample(rate=rate)
    nj = traj.n_joints
    ok = True
    if lim.max_position is not None:
        p = np.asarray(s.position).reshape(len(s.time), nj)
        span = np.asarray(lim.max_position) - np.asarray(lim.min_position)
        ok &= bool(np.all(p <= lim.max_position + 1e-9 * span))
        ok &= bool(np.all(p >= lim.min_position - 1e-9 * span))
    for name in ("velocity", "acceleration", "jerk"):
        hi = lim.upper(name, nj)
        if hi is None:
            continue
        v = np.asarray(getattr(s, name)).reshape(len(s.time), nj)
        ok &= bool(np.all(np.abs(v) <= hi * (1 + 1e-9)))
    return ok


# ------------------------------------------------------- fixed times: feasibility
@SLOW
@given(
    n=st.integers(3, 6),
    nj=st.integers(1, 2),
    seed=st.integers(0, 10_000),
    order=st.sampled_from([3, 4]),
)
def test_the_range_is_always_kept_and_every_via_point_passed(n, nj, seed, order):
    rng = np.random.default_rng(seed)
    t = np.cumsum(np.concatenate([[0.0], rng.uniform(0.6, 1.4, n - 1)]))
    q = rng.uniform(-0.98, 0.98, (n, nj))
    lim = Limits(min_position=-1.0, max_position=1.0)
    traj = trig_spline(t, q, order=order, limits=lim)
    assert check_limits(traj, lim).ok
    assert sampled_inside(traj, lim)
    np.testing.assert_allclose(traj.evaluate(t), q, rtol=0, atol=1e-9)
    # rest to rest
    np.testing.assert_allclose(traj.evaluate(t[[0, -1]], 1), 0.0, atol=1e-9)


@SLOW
@given(seed=st.integers(0, 10_000), mode=st.sampled_from(["equal", "actual"]))
def test_velocity_acceleration_jerk_and_range_within_limits_when_feasible(seed, mode):
    rng = np.random.default_rng(seed)
    n, nj = 5, 2
    q = rng.uniform(-0.9, 0.9, (n, nj))
    t = np.cumsum(np.concatenate([[0.0], np.abs(np.diff(q, axis=0)).max(axis=1) * 2.5 + 0.4]))
    lim = Limits(max_velocity=1.0, max_acceleration=3.0, max_jerk=40.0,
                 min_position=-1.0, max_position=1.0)
    try:
        traj = trig_spline(t, q, limits=lim, optimize_with=mode)
    except InfeasibleLimitsError as exc:
        assert "joint" in str(exc) and "segment" in str(exc)
        return
    assert check_limits(traj, lim).ok
    assert sampled_inside(traj, lim)
    np.testing.assert_allclose(traj.evaluate(t), q, atol=1e-9)


# ----------------------------------------------------------- inactive = closed form
@pytest.mark.parametrize("order,optimize_order,mode,objective", [
    (4, None, "equal", "min_jerk"), (4, None, "actual", "min_jerk"),
    (3, 4, "equal", "min_jerk"), (4, None, "actual", "min_acceleration"),
    (5, None, "actual", "min_jerk"),
])
def test_inactive_limits_give_the_closed_form(order, optimize_order, mode, objective):
    t = np.array([0.0, 0.7, 1.9, 2.6, 4.0, 5.1])
    q = np.array([[0.0, 0.3], [0.5, -0.2], [0.1, 0.4], [0.8, 0.0], [0.3, 0.6], [0.6, 0.1]])
    loose = Limits(max_velocity=1e3, max_acceleration=1e4, max_jerk=1e6,
                   min_position=-10.0, max_position=10.0)
    ref = trig_spline(t, q, order=order, objective=objective, optimize_with=mode,
                      optimize_order=optimize_order)
    got = trig_spline(t, q, order=order, objective=objective, optimize_with=mode,
                      optimize_order=optimize_order, limits=loose)
    assert not got.info["limits_plan"]["constrained"]
    np.testing.assert_array_equal(got.info["knot_derivatives"], ref.info["knot_derivatives"])
    # and the QP itself (forced: no closed-form shortcut) lands on the closed form to 1e-12
    mo = optimize_order or order
    p = OBJECTIVES[objective]
    ends = np.zeros((2, mo, 2))
    ft = for_trig(t, q, mo, p, mode, None, ends, None, order)
    kd, _, report = solve_within_limits(ft, loose)
    kd_ref, _ = min_jerk_derivatives(t, q, order, objective=objective, optimize_with=mode,
                                     optimize_order=mo)
    scale = np.abs(kd_ref).max(axis=(0, 2), keepdims=True)
    np.testing.assert_allclose(kd / scale, kd_ref / scale, rtol=0, atol=1e-12)
    assert report["check_rounds"] == 1


# --------------------------------------------------------------- optimality (KKT)
def _kkt_problem(seed: int):
    rng = np.random.default_rng(seed)
    n, nj = 5, 2
    q = rng.uniform(-0.9, 0.9, (n, nj))
    t = np.cumsum(np.concatenate([[0.0], np.abs(np.diff(q, axis=0)).max(axis=1) * 1.6 + 0.5]))
    lim = Limits(max_velocity=1.0, max_acceleration=3.0, min_position=-1.0, max_position=1.0)
    ends = np.zeros((2, 4, nj))
    ft = for_trig(t, q, 4, 3, "actual", None, ends, None, 4)
    return ft, lim


@pytest.mark.parametrize("seed", [1, 2, 3, 5, 8])
def test_the_constrained_optimum_meets_the_kkt_conditions(seed):
    ft, lim = _kkt_problem(seed)
    try:
        kd, _, report = solve_within_limits(ft, lim, keep_rows=True)
    except InfeasibleLimitsError:
        pytest.skip("these times are infeasible for the limits")
    limits = _limit_arrays(lim, ft.n_joints)
    _, tau = _knot_units(ft)
    units = (tau[:, None] ** np.arange(ft.cost_order)[None, :]).reshape(-1)
    for jp in _joint_problems(ft):
        x_full = kd[:, :, jp.j].reshape(-1) * units
        x = x_full[jp.free]
        # the final working set plus every sample (inactive rows change nothing)
        jp.rows = list(report["working_sets"][jp.j]) + _sample_rows(ft, lim)
        a, lo, hi, _ = _assemble(ft, jp, limits, _MARGIN)
        grad = 2.0 * jp.H @ x + 2.0 * jp.g
        v = a @ x
        assert np.all(v <= hi + 1e-9) and np.all(v >= lo - 1e-9)
        act_hi = np.abs(v - hi) <= 1e-9 * np.maximum(1.0, np.abs(hi))
        act_lo = np.abs(v - lo) <= 1e-9 * np.maximum(1.0, np.abs(lo))
        act = act_hi | act_lo
        if not act.any():
            np.testing.assert_allclose(grad, 0.0, atol=1e-8 * np.abs(jp.g).max())
            continue
        assert act.sum() <= x.size
        # stationarity: grad + A_act^T lam = 0, lam >= 0 on upper, <= 0 on lower bounds
        lam, *_ = np.linalg.lstsq(a[act].T, -grad, rcond=None)
        resid = grad + a[act].T @ lam
        assert np.abs(resid).max() <= 1e-7 * max(1.0, np.abs(grad).max())
        sign = np.where(act_hi[act], 1.0, -1.0)
        assert np.all(sign * lam >= -1e-7 * max(1.0, np.abs(lam).max()))


def _sample_rows(ft, lim):
    """Every sample row of every limited derivative."""
    from splinetraj.trig.limited import _sample_points

    seg, x = _sample_points(ft)
    keys = []
    for r in _limit_arrays(lim, ft.n_joints):
        keys += [(r, int(s), float(xx)) for s, xx in zip(seg, x, strict=True)]
    return keys


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_every_feasible_perturbation_raises_the_cost(seed):
    rng = np.random.default_rng(seed)
    n = 5
    q = rng.uniform(-0.9, 0.9, (n, 1))
    t = np.cumsum(np.concatenate([[0.0], np.abs(np.diff(q, axis=0)).max(axis=1) * 1.6 + 0.5]))
    lim = Limits(max_velocity=1.0, max_acceleration=3.0, min_position=-1.0, max_position=1.0)
    try:
        traj = trig_spline(t, q, limits=lim, optimize_with="actual")
    except InfeasibleLimitsError:
        pytest.skip("infeasible times")
    kd = np.asarray(traj.info["knot_derivatives"])
    cost = float(np.sum(traj.info["cost"]))
    from splinetraj import trig_segments

    tried = 0
    for _ in range(60):
        d = np.zeros_like(kd)
        d[1:-1, 1:] = rng.normal(size=d[1:-1, 1:].shape)
        d *= 1e-3 * np.abs(kd[:, 1:]).max()
        if not check_limits(trig_segments(t, kd + d, order=4), lim).ok:
            continue
        tried += 1
        # the squared jerk of the perturbed spline (the same functional, 'actual' intervals)
        other = trig_spline(t, q, derivatives=(kd + d)[:, 1:], optimize_with="actual")
        assert float(np.sum(other.info["cost"])) >= cost * (1 - 1e-9)
    assert tried > 0


# --------------------------------------------------------------- infeasible times
def test_infeasible_times_raise_the_named_error_and_change_nothing():
    t = np.array([0.0, 0.2, 0.4])
    q = np.array([[0.0], [1.0], [0.0]])
    lim = Limits(max_velocity=1.0, max_acceleration=5.0)
    t_before, q_before = t.copy(), q.copy()
    with pytest.raises(InfeasibleLimitsError, match=r"joint 0 cannot meet its (velocity|acceleration) "
                       r"limit.*segment \d \(t = [0-9.]+ s\)"):
        trig_spline(t, q, limits=lim)
    np.testing.assert_array_equal(t, t_before)
    np.testing.assert_array_equal(q, q_before)
    # nothing kept between calls: a feasible request afterwards is as if first
    t_ok = t * 10
    a = trig_spline(t_ok, q, limits=lim)
    b = trig_spline(t_ok, q, limits=lim)
    np.testing.assert_array_equal(a.info["knot_derivatives"], b.info["knot_derivatives"])
    with pytest.raises(InfeasibleLimitsError, match="joint 0"):
        min_jerk_derivatives(t, q[:, 0], limits=lim)


def test_pinned_values_beyond_a_limit_are_named():
    t = np.array([0.0, 1.0, 2.0])
    q = np.array([0.0, 0.5, 1.0])
    with pytest.raises(InfeasibleLimitsError, match="pinned knot data"):
        trig_spline(t, q, start_derivatives=[3.0, 0.0, 0.0], limits=Limits(max_velocity=1.0))


def test_min_jerk_derivatives_with_limits_meets_them():
    t = np.array([0.0, 1.0, 2.5, 3.0, 4.5])
    q = np.array([0.0, 0.9, -0.9, 0.9, 0.0])
    lim = Limits(min_position=-1.0, max_position=1.0)
    kd, cost = min_jerk_derivatives(t, q, limits=lim, optimize_with="actual")
    from splinetraj import trig_segments

    traj = trig_segments(t, kd, order=4)
    assert check_limits(traj, lim).ok
    kd0, cost0 = min_jerk_derivatives(t, q, optimize_with="actual")
    assert not check_limits(trig_segments(t, kd0, order=4), lim).ok  # the range was active
    assert cost[0] >= cost0[0]


@pytest.mark.parametrize("bad,err,match", [
    ("fast", LimitsError, "must be a splinetraj.Limits"),
    (Limits(max_velocity=[1.0, 2.0, 3.0]), LimitsError, "3 joints"),
])
def test_bad_limits_arguments(bad, err, match):
    with pytest.raises(err, match=match):
        trig_spline([0, 1, 2], [[0, 0], [1, 1], [0, 0]], limits=bad)


def test_limits_need_an_objective():
    with pytest.raises(LimitsError, match="apply to an objective"):
        trig_spline([0, 1, 2], [0, 1, 0], derivatives=np.zeros((3, 3)),
                    limits=Limits(max_velocity=1.0))


def test_limits_travel_in_the_options_and_per_interval_replans_within_them():
    t = np.array([0.0, 1.5, 3.0, 4.5])
    q = np.array([0.0, 0.95, -0.5, 0.0])
    lim = Limits(max_velocity=2.0, max_acceleration=6.0, min_position=-1.0, max_position=1.0)
    traj = trig_spline(t, q, limits=lim)
    again = Trajectory.from_json(traj.to_json())
    assert again.info["options"]["limits"]["max_position"] == 1.0
    scaled = scale_to_limits(traj, lim, method="per_interval", shrink=True)
    assert check_limits(scaled, lim).ok


# ------------------------------------------------------------ scale_to_limits text
def test_per_interval_says_the_retimed_path_crosses_and_returns_it():
    q = [0.7463271287914415, 0.7815624238359995, -0.8944341218962473, -0.5975164189378249,
         0.2698416341269305]
    t = [0.0, 2.408766435777546, 4.307505454651087, 5.04395520380545, 5.573351614539607]
    traj = cubic_spline(t, q)
    lim = Limits(max_velocity=1.0, max_acceleration=1.0, min_position=-1.0, max_position=1.0)
    assert check_limits(traj, Limits(min_position=-1.0, max_position=1.0)).ok
    with pytest.raises(InfeasibleLimitsError, match="crossed by the re-timed path") as info:
        scale_to_limits(traj, lim, method="per_interval", polish=False)
    retimed = info.value.trajectory
    assert isinstance(retimed, Trajectory)
    assert not check_limits(retimed, Limits(min_position=-1.0, max_position=1.0)).ok
    assert "limits_scaling" in retimed.info


def test_uniform_scaling_says_the_path_itself_crosses():
    traj = cubic_spline([0, 1, 2], [0.0, 0.98, 0.5])  # overshoots to 0.997
    lim = Limits(max_velocity=1.0, min_position=-1.0, max_position=0.99)
    with pytest.raises(InfeasibleLimitsError, match="crossed by the path itself"):
        scale_to_limits(traj, lim)


# ---------------------------------------------------------------- min_time_spline
LIM2 = Limits(max_velocity=[1.0, 1.5], max_acceleration=[3.0, 4.0], max_jerk=[30.0, 40.0],
              min_position=[-1.0, -1.0], max_position=[1.0, 1.0])
Q2 = np.array([[0.0, 0.0], [0.8, -0.5], [-0.6, 0.9], [0.2, 0.1]])


@pytest.fixture(scope="module")
def fast2():
    return min_time_spline(Q2, LIM2)


def test_min_time_spline_meets_every_limit_and_passes_the_via_points(fast2):
    traj = fast2
    assert check_limits(traj, LIM2).ok
    assert sampled_inside(traj, LIM2, rate=5000.0)
    np.testing.assert_allclose(traj.knot_positions, Q2, atol=1e-12)
    assert traj.via_mask.sum() == Q2.shape[0] and traj.n_segments == 2 * (Q2.shape[0] - 1)
    for tt in (traj.t_start, traj.t_end):  # rest to rest: derivatives 1..3 vanish
        np.testing.assert_allclose(traj.state(tt)[1:], 0.0, atol=1e-9)
    info = traj.info["min_time"]
    assert info["duration"] == pytest.approx(traj.duration)
    assert info["search_duration"] < info["start_duration"]


def test_min_time_spline_is_shorter_than_scaling_a_min_jerk_plan(fast2):
    # the per-interval scaling of a min-jerk trig4 spline through the same points
    t0 = np.arange(Q2.shape[0], dtype=float)
    ref = scale_to_limits(trig_spline(t0, Q2, limits=Limits(
        min_position=-1.0, max_position=1.0)), LIM2, method="uniform")
    assert fast2.duration < ref.duration


def test_min_time_spline_round_trips_and_is_accepted_everywhere(fast2, tmp_path):
    again = Trajectory.from_json(fast2.to_json())
    ts = np.linspace(fast2.t_start, fast2.t_end, 101)
    np.testing.assert_array_equal(again.evaluate(ts, 2), fast2.evaluate(ts, 2))
    json.loads(fast2.to_json())
    slow = scale_to_limits(fast2, LIM2, method="uniform", shrink=False)
    assert check_limits(slow, LIM2).ok
    stretched = scale_to_limits(fast2.time_scaled(1.0), LIM2, method="uniform")
    assert check_limits(stretched, LIM2).ok


def test_min_time_spline_with_initial_times_and_no_extra_knots():
    traj = min_time_spline(Q2[:3], LIM2, extra_knots=0, times=[1.0, 3.0, 5.0])
    assert traj.t_start == 1.0 and traj.n_segments == 2
    assert check_limits(traj, LIM2).ok


def test_min_time_spline_one_joint_keeps_the_scalar_form():
    lim = Limits(max_velocity=1.0, max_acceleration=2.0, max_jerk=20.0)
    traj = min_time_spline([0.0, 1.0, 0.5], lim, order=3, max_iterations=5)
    assert traj.evaluate(traj.t_end).shape == ()
    assert check_limits(traj, lim).ok


@pytest.mark.parametrize("kwargs,match", [
    ({"order": 2}, "`order` must be an integer in 3..6"),
    ({"order": 4.0}, "`order`"),
    ({"order": True}, "`order`"),
    ({"extra_knots": -1}, "`extra_knots`"),
    ({"extra_knots": 9}, "`extra_knots`"),
    ({"extra_knots": 1.5}, "`extra_knots`"),
    ({"extra_knots": np.nan}, "`extra_knots`"),
    ({"tolerance": np.nan}, "`tolerance`"),
    ({"tolerance": 0.0}, "`tolerance`"),
    ({"tolerance": 0.5}, "`tolerance`"),
    ({"tolerance": "small"}, "`tolerance`"),
    ({"max_iterations": 0}, "`max_iterations`"),
    ({"max_iterations": 2.0}, "`max_iterations`"),
    ({"times": [0.0, 1.0]}, "`times` must hold one time per via point"),
    ({"times": [0.0, 1.0, 1.0, 2.0]}, "strictly increasing"),
    ({"times": [0.0, np.nan, 1.0, 2.0]}, "finite"),
])
def test_min_time_spline_rejects_bad_options(kwargs, match):
    with pytest.raises(InputError, match=match):
        min_time_spline(Q2, LIM2, **kwargs)


def test_min_time_spline_rejects_bad_positions_and_limits():
    with pytest.raises(InputError, match="`positions` must be finite"):
        min_time_spline([[0.0, 0.0], [np.nan, 1.0]], LIM2)
    with pytest.raises(InputError, match="do not move"):
        min_time_spline([[0.1, 0.1], [0.1, 0.1]], LIM2)
    with pytest.raises(InfeasibleLimitsError, match="via point 1 of joint 1"):
        min_time_spline([[0.0, 0.0], [0.5, 1.5]], LIM2)
    with pytest.raises(LimitsError, match="must be a splinetraj.Limits"):
        min_time_spline(Q2, {"max_velocity": 1.0})
    with pytest.raises(LimitsError, match="no finite velocity, acceleration or jerk limit"):
        min_time_spline(Q2, Limits(min_position=-1.0, max_position=1.0))
    with pytest.raises(LimitsError, match="3 joints"):
        min_time_spline(Q2, Limits(max_velocity=[1.0, 1.0, 1.0]))


@settings(max_examples=25, deadline=None)
@given(value=st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-5, 20),
                       st.text(max_size=3), st.none(), st.booleans()),
       name=st.sampled_from(["order", "extra_knots", "tolerance", "max_iterations"]))
def test_fuzzed_min_time_options_fail_with_input_errors(value, name):
    kw = {name: value}
    valid = {
        "order": lambda v: isinstance(v, int) and not isinstance(v, bool) and 3 <= v <= 6,
        "extra_knots": lambda v: isinstance(v, int) and not isinstance(v, bool) and 0 <= v <= 8,
        "tolerance": lambda v: isinstance(v, float) and 0 < v < 0.1,
        "max_iterations": lambda v: isinstance(v, int) and not isinstance(v, bool) and v >= 1,
    }[name](value)
    if valid:
        return  # a valid option plans (covered above); only the rejections are fuzzed here
    with pytest.raises(InputError):
        min_time_spline(Q2, LIM2, **kw)


def test_per_interval_scaling_of_a_min_time_result_says_why_not(fast2):
    with pytest.raises(InputError, match="cannot be re-planned per interval") as err:
        scale_to_limits(fast2, LIM2, method="per_interval")
    assert "method='uniform'" in str(err.value) and "min_time_spline(positions" in str(err.value)


# ------------------------------------------------ the joint range for every interval length
@settings(max_examples=60, deadline=None)
@given(theta=st.floats(1e-3, np.pi), m=st.integers(3, 6), q1=st.floats(-1.0, 1.0))
def test_zero_derivative_segments_are_monotone_up_to_theta_pi(theta, m, q1):
    # the fact the range guarantee rests on: with zero knot derivatives a segment of
    # theta <= pi moves monotonically from one knot to the other (dense samples)
    seg = trig_spline([0.0, 1.0], [0.0, q1], order=m, derivatives=np.zeros((2, m - 1)),
                      time_scale=theta)
    ts = np.linspace(0.0, 1.0, 4001)
    x, v = seg.evaluate(ts), seg.evaluate(ts, 1)
    tol = 1e-12 * max(abs(q1), 1e-300)
    assert x.min() >= min(0.0, q1) - tol and x.max() <= max(0.0, q1) + tol
    assert np.all(v * np.sign(q1) >= -1e-9 * abs(q1))


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_trig_spline_within_a_range_plans_on_any_intervals(data):
    # one interval far longer than the others (eq (7) would give it theta > pi): the
    # default time scale is capped at pi / h_max and the range is met, never refused
    m = data.draw(st.integers(3, 5), label="order")
    n = data.draw(st.integers(2, 5), label="intervals")
    h = np.array(data.draw(st.lists(st.floats(0.25, 1.0), min_size=n, max_size=n), label="h"))
    h[data.draw(st.integers(0, n - 1), label="long")] *= data.draw(st.floats(1.0, 12.0))
    t = np.concatenate([[0.0], np.cumsum(h)])
    # via points inside the range (on a bound: test_via_points_on_a_bound_...)
    q = np.array(data.draw(st.lists(st.lists(st.floats(-0.999, 0.999), min_size=2, max_size=2),
                                    min_size=n + 1, max_size=n + 1), label="q"))
    lim = Limits(min_position=[-1.0, -1.0], max_position=[1.0, 1.0])
    traj = trig_spline(t, q, order=m, limits=lim)
    assert check_limits(traj, lim).ok and sampled_inside(traj, lim)
    np.testing.assert_allclose(traj.knot_positions, q, atol=1e-9)
    theta = traj.info["time_scale"] * h
    assert theta.max() <= np.pi * (1.0 + 1e-12)
    if (np.pi * n / (m * t[-1])) * h.max() <= np.pi:  # eq (7) already fine: unchanged
        assert traj.info["time_scale"] == pytest.approx(np.pi * n / (m * t[-1]), rel=1e-15)


def test_a_creeping_extreme_is_settled_by_the_blend_to_the_anchor():
    # found by hypothesis: the 8 s segment's peak creeps past the range bound by ~1e-9
    # from round to round until DAQP calls the QP infeasible; the blend towards rest at
    # every knot (inside the range) by the least fraction that passes returns a plan
    h = np.array([0.5, 0.25, 8.0, 1.0])
    t = np.concatenate([[0.0], np.cumsum(h)])
    q = np.zeros((5, 2))
    q[:, 1] = [0.0, 0.0, 0.5, 0.5, 0.0]
    lim = Limits(min_position=[-1.0, -1.0], max_position=[1.0, 1.0])
    traj = trig_spline(t, q, order=3, limits=lim)
    plan = traj.info["limits_plan"]
    assert plan["constrained"] and [j for j, _ in plan["blended"]] == [1]
    lam = plan["blended"][0][1]
    assert 0.0 < lam <= 1e-6  # a rounding repair, not a different plan
    assert check_limits(traj, lim).ok and sampled_inside(traj, lim)
    np.testing.assert_allclose(traj.knot_positions, q, atol=1e-12)
    # the blend costs next to nothing: the unconstrained optimum is only 4 % beyond
    # the bound, and rest at every knot costs more than the plan by far
    free = trig_spline(t, q, order=3)
    rest = trig_spline(t, q, order=3, derivatives=np.zeros((5, 2, 2)))
    assert free.info["cost"][1] < traj.info["cost"][1] < rest.info["cost"][1]
    assert traj.info["cost"][0] == free.info["cost"][0]  # joint 0 untouched (all zero)


@pytest.mark.parametrize("m", [3, 4, 5, 6])
def test_via_points_on_a_bound_hold_their_velocity_at_zero(m):
    t = [0.0, 1.0, 2.0, 3.0, 4.0]
    q = np.array([[0.0, 0.3], [1.0, -1.0], [0.2, 0.4], [-1.0, 1.0], [0.0, 0.0]])
    lim = Limits(min_position=[-1.0, -1.0], max_position=[1.0, 1.0])
    traj = trig_spline(t, q, order=m, limits=lim)
    assert traj.info["limits_plan"]["constrained"]
    assert check_limits(traj, lim).ok and sampled_inside(traj, lim)
    kd = traj.info["knot_derivatives"]
    np.testing.assert_array_equal(kd[[1, 3], 1, :], 0.0)  # on the bound: at rest there
    # the same as the QP with those velocities pinned by the caller: nothing is lost
    mask = np.zeros((5, m, 2), dtype=bool)
    mask[0] = mask[-1] = True
    mask[[1, 3], 1, :] = True
    pinned, _ = min_jerk_derivatives(t, q, m, fixed=(mask, np.zeros((5, m, 2))), limits=lim)
    np.testing.assert_allclose(kd, pinned, rtol=1e-9, atol=1e-9)
    # and it is better than rest at every knot
    rest = trig_spline(t, q, order=m, derivatives=np.zeros((5, m - 1, 2)))
    assert np.all(traj.info["cost"] < rest.info["cost"])


def test_range_refusal_names_the_long_segment_and_the_time_scale():
    # a given time scale with theta > pi may leave no way inside: the error says why
    lim = Limits(min_position=[-1.0], max_position=[1.0])
    t, q = [0.0, 1.0, 2.0], [[0.99], [0.999], [-0.99]]
    try:
        traj = trig_spline(t, q, order=4, time_scale=3.9, limits=lim)
    except InfeasibleLimitsError as exc:
        assert "theta = 3.9 rad > pi" in str(exc) and "rad/s makes every theta <= pi" in str(exc)
    else:
        assert check_limits(traj, lim).ok
    fine = trig_spline(t, q, order=4, limits=lim)
    assert check_limits(fine, lim).ok
