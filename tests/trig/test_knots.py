"""Tests of splinetraj.knots.min_jerk_derivatives (closed-form optimal knot derivatives).

Oracles: an independent dense least-squares minimisation of the sampled
objective (the jerk at many Gauss points is linear in the free derivatives;
the segments are built by ``trig_segments``, not by the banded system), and
perturbation (every small change of a free derivative raises the cost).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from splinetraj import min_jerk_derivatives, trig_segments
from splinetraj.exceptions import InputError
from splinetraj.trig import knots
from splinetraj.trig._knot_kernels import _toeplitz_solve
from splinetraj.trig.block import _unit_gram

Q = np.array([120.0, 60.0, 80.0, 120.0, 0.0])


def _dense_cost(times, kd, m, p, time_scale=None, n_gauss=60):
    """Sampled objective sum_i int (y^(p))^2 dt with a 60-point rule per segment."""
    traj = trig_segments(times, kd, order=m, time_scale=time_scale)
    x, w = np.polynomial.legendre.leggauss(n_gauss)
    total = 0.0
    for a, b in zip(times[:-1], times[1:], strict=True):
        tt = 0.5 * (b - a) * (x + 1) + a
        y = traj.evaluate(tt, p).reshape(tt.size, -1)
        total = total + 0.5 * (b - a) * (w[:, None] * y**2).sum(axis=0)
    return np.asarray(total)


def _lstsq_oracle(times, q, m, p, mask, values, time_scale=None):
    """Minimise the sampled objective over the free derivatives by dense least squares."""
    x, w = np.polynomial.legendre.leggauss(40)
    samples, weights = [], []
    for a, b in zip(times[:-1], times[1:], strict=True):
        samples.append(0.5 * (b - a) * (x + 1) + a)
        weights.append(0.5 * (b - a) * w)
    tt, ww = np.concatenate(samples), np.sqrt(np.concatenate(weights))
    tt = np.clip(tt, times[0], times[-1])
    base = values.copy()
    base[:, 0] = q
    mask = mask.copy()
    mask[:, 0] = True  # positions are always pinned
    base[~mask] = 0.0
    free = np.argwhere(~mask)

    def jerk(kd):
        return trig_segments(times, kd, order=m, time_scale=time_scale).evaluate(tt, p) * ww

    b0 = jerk(base)
    cols = []
    for k, r in free:
        e = base.copy()
        e[k, r] += 1.0
        cols.append(jerk(e) - b0)
    a_mat = np.stack(cols, axis=1)
    sol = np.linalg.lstsq(a_mat, -b0, rcond=None)[0]
    kd = base.copy()
    for (k, r), v in zip(free, sol, strict=True):
        kd[k, r] = v
    return kd


def _default_fixed(n_knots, m):
    mask = np.zeros((n_knots, m), dtype=bool)
    mask[:, 0] = True
    mask[0] = mask[-1] = True
    return mask, np.zeros((n_knots, m))


@pytest.mark.parametrize("m", [2, 3, 4, 5])
@pytest.mark.parametrize("objective", ["min_jerk", "min_acceleration"])
def test_actual_optimum_matches_dense_least_squares(m, objective) -> None:
    p = 3 if objective == "min_jerk" else 2
    times = np.array([0.0, 1.0, 4.0, 9.0, 10.0])  # Example III intervals
    kd, cost = min_jerk_derivatives(times, Q, m, objective=objective, optimize_with="actual")
    mask, values = _default_fixed(5, m)
    oracle = _lstsq_oracle(times, Q, m, p, mask, values)
    scale = np.abs(oracle).max(axis=0) + 1e-300
    assert np.allclose(kd[:, :, 0] / scale, oracle / scale, atol=1e-8)
    assert np.allclose(cost, _dense_cost(times, kd[:, :, 0], m, p), rtol=1e-10)


def test_equal_mode_is_the_actual_optimum_on_equalised_times() -> None:
    times = np.array([0.0, 1.0, 4.0, 9.0, 10.0])
    kd, cost = min_jerk_derivatives(times, Q, 4, optimize_with="equal")
    eq_times = np.linspace(0.0, 10.0, 5)
    kd_eq, cost_eq = min_jerk_derivatives(eq_times, Q, 4, optimize_with="actual")
    assert np.allclose(kd, kd_eq, rtol=1e-12, atol=1e-12)
    # the reported cost is that of the spline built on the real intervals
    assert np.allclose(cost, _dense_cost(times, kd[:, :, 0], 4, 3), rtol=1e-10)
    assert cost[0] > cost_eq[0]


def test_perturbation_raises_cost() -> None:
    rng = np.random.default_rng(0)
    times = np.cumsum(np.r_[0.0, rng.uniform(0.5, 2.0, 6)])
    q = rng.uniform(-50, 50, 7)
    kd, cost = min_jerk_derivatives(times, q, 4, optimize_with="actual")
    kd = np.asarray(kd)[:, :, 0]
    base = _dense_cost(times, kd, 4, 3)
    assert np.allclose(base, cost, rtol=1e-10)
    for k in range(1, 6):
        for r in range(1, 4):
            for sign in (1.0, -1.0):
                pert = kd.copy()
                pert[k, r] += sign * 1e-3 * (np.abs(kd[:, r]).max() + 1.0)
                assert _dense_cost(times, pert, 4, 3)[0] > base[0]


def test_fixed_interior_derivatives_and_per_joint_masks() -> None:
    times = np.array([0.0, 1.0, 2.0, 3.5, 4.0])
    q = np.stack([Q, -Q / 2], axis=1)
    mask = np.zeros((5, 4, 2), dtype=bool)
    mask[0] = mask[-1] = True
    mask[2, 1, 0] = True  # joint 0: velocity pinned at knot 2
    values = np.zeros((5, 4, 2))
    values[2, 1, 0] = 33.0
    values[0, 1, 1] = -5.0  # joint 1 starts moving
    kd, cost = min_jerk_derivatives(times, q, 4, optimize_with="actual", fixed=(mask, values))
    assert kd[2, 1, 0] == 33.0 and kd[0, 1, 1] == -5.0
    assert np.array_equal(kd[:, 0], q)
    for j in range(2):
        oracle = _lstsq_oracle(times, q[:, j], 4, 3, mask[:, :, j], values[:, :, j])
        scale = np.abs(oracle).max(axis=0)
        assert np.allclose(kd[:, :, j] / scale, oracle / scale, atol=1e-8)
        assert np.allclose(cost[j], _dense_cost(times, kd[:, :, j], 4, 3), rtol=1e-10)


def test_two_segment_window_with_pinned_ends() -> None:
    """The online replanning call: all of 0..m-1 pinned at both window ends."""
    rng = np.random.default_rng(1)
    times = np.array([3.0, 4.5, 6.0])
    q = rng.uniform(-1, 1, (3, 7))
    mask = np.zeros((3, 4, 7), dtype=bool)
    mask[0] = mask[2] = True
    values = rng.standard_normal((3, 4, 7))
    kd, cost = min_jerk_derivatives(times, q, 4, fixed=(mask, values), time_scale=0.6)
    assert np.array_equal(kd[[0, 2], 1:], values[[0, 2], 1:])
    for j in (0, 6):
        oracle = _lstsq_oracle(times, q[:, j], 4, 3, mask[:, :, j], values[:, :, j], 0.6)
        assert np.allclose(kd[1, 1:, j], oracle[1, 1:], rtol=1e-7, atol=1e-9)
    traj = trig_segments(times, kd, 4, time_scale=0.6)
    assert np.allclose(traj.state(6.0), kd[2], atol=1e-9)


def test_optimize_order_cost_is_that_of_the_lower_order_spline() -> None:
    times = np.array([0.0, 2.0, 3.0, 5.0, 8.0])
    kd, cost = min_jerk_derivatives(times, Q, 3, optimize_order=4)
    assert kd.shape == (5, 4, 1)
    assert np.allclose(cost, _dense_cost(times, kd[:, :3, 0], 3, 3), rtol=1e-10)


@pytest.mark.parametrize("objective", ["min_jerk", "min_acceleration"])
@pytest.mark.parametrize("optimize_with", ["equal", "actual"])
def test_build_order_is_a_deprecated_alias_of_optimize_order(objective, optimize_with) -> None:
    """The old spelling (order = the optimised order, build_order = the built one) warns
    and gives the same bits as the spelling shared with trig_spline."""
    times = np.array([0.0, 2.0, 3.0, 5.0, 8.0])
    new = min_jerk_derivatives(times, Q, 3, objective=objective, optimize_with=optimize_with,
                               optimize_order=4)
    with pytest.warns(DeprecationWarning, match="build_order"):
        old = min_jerk_derivatives(times, Q, 4, objective=objective,
                                   optimize_with=optimize_with, build_order=3)
    for a, b in zip(new, old, strict=True):
        assert np.array_equal(a, b)
    with pytest.warns(DeprecationWarning), pytest.raises(InputError, match="not both"):
        min_jerk_derivatives(times, Q, 4, build_order=3, optimize_order=4)
    with pytest.warns(DeprecationWarning), pytest.raises(InputError, match="`build_order` must be <= `order`=4"):
        min_jerk_derivatives(times, Q, 4, build_order=5)


def test_large_n_solves() -> None:
    n = 20000
    times = np.arange(n + 1.0)
    q = np.sin(times / 50.0)
    kd, cost = min_jerk_derivatives(times, q, 4)
    assert kd.shape == (n + 1, 4, 1) and np.isfinite(cost).all()
    # far from the ends the optimum is the smooth sine's derivatives, to a few per cent
    mid = n // 2
    assert kd[mid, 1, 0] == pytest.approx(np.cos(mid / 50.0) / 50.0, rel=0.05, abs=1e-4)


def _both_paths(monkeypatch, times, q, m, objective, ends, time_scale=None):
    """(block-Toeplitz fast path, general banded path) results for equal intervals."""
    nk = times.size
    mask = np.zeros((nk, m, q.shape[1]), dtype=bool)
    mask[0] = mask[-1] = True
    values = np.zeros(mask.shape)
    values[0, 1:], values[-1, 1:] = ends
    fast = min_jerk_derivatives(times, q, m, objective=objective, fixed=(mask, values),
                                time_scale=time_scale)
    with monkeypatch.context() as mp:
        mp.setattr(knots, "_ends_pinned_only", lambda mask: False)
        general = min_jerk_derivatives(times, q, m, objective=objective,
                                       fixed=(mask, values), time_scale=time_scale)
    return fast, general


@pytest.mark.parametrize("m", [2, 3, 4, 5, 6])
@pytest.mark.parametrize("objective", ["min_jerk", "min_acceleration"])
@pytest.mark.parametrize("n", [2, 3, 4, 25, 400])
def test_toeplitz_path_matches_general_banded_path(monkeypatch, m, objective, n) -> None:
    """Equal intervals with only the ends pinned take the block-Toeplitz solver, whose
    factor is frozen once it has converged (n = 400: after ~15-25 knots; n <= 25:
    mostly never). It agrees with the general banded LDL^T to 1e-11 of the data."""
    rng = np.random.default_rng(100 * m + n)
    times = np.linspace(0.0, 2.0 * n, n + 1)
    q = rng.uniform(-1, 1, (n + 1, 2))
    ends = rng.standard_normal((2, m - 1, 2))
    (kd_f, c_f), (kd_g, c_g) = _both_paths(monkeypatch, times, q, m, objective, ends)
    unit = (2.0 / 2) ** np.arange(m)  # derivative r on the scale (h/2)**r, h = 2 s
    scale = np.abs(kd_g * unit[None, :, None]).max()
    np.testing.assert_allclose(kd_f * unit[None, :, None], kd_g * unit[None, :, None],
                               rtol=0, atol=1e-11 * scale)
    np.testing.assert_allclose(c_f, c_g, rtol=1e-11)
    assert np.array_equal(kd_f[[0, -1]], kd_g[[0, -1]])  # pinned data copied exactly


def test_toeplitz_factor_freezes_and_still_solves_exactly() -> None:
    """The kernel reports where the factor froze; the result satisfies the normal
    equations (dense check) on a long spline."""
    m, n = 4, 300
    theta = math.pi / m
    qh = np.asarray(_unit_gram(m, 3, theta))
    rng = np.random.default_rng(5)
    pos = rng.uniform(-1, 1, (n + 1, 1))
    ends = np.zeros((2, m, 1))
    ends[0, 1:, 0] = rng.standard_normal(m - 1)
    out = np.empty((n + 1, m, 1))
    cost = np.empty(1)
    frozen = _toeplitz_solve(qh, pos, ends, 1.0, out, cost)
    assert 5 <= frozen <= 60
    # gradient of sum_i x_i^T Q x_i with respect to every free entry vanishes
    grad = np.zeros((n + 1, m))
    x = out[:, :, 0]
    for i in range(n):
        v = np.r_[x[i], x[i + 1]]
        g = 2.0 * qh @ v
        grad[i] += g[:m]
        grad[i + 1] += g[m:]
    scale = np.abs(qh).max() * np.abs(x).max()
    assert np.abs(grad[1:-1, 1:]).max() <= 1e-12 * scale
    direct = sum(np.r_[x[i], x[i + 1]] @ qh @ np.r_[x[i], x[i + 1]] for i in range(n))
    assert cost[0] == pytest.approx(direct, rel=1e-12)


def test_toeplitz_factor_that_does_not_converge_falls_back_to_the_banded_path(
    monkeypatch,
) -> None:
    """Order 2 with the jerk objective on short segments (theta = 0.1) needs ~11 000
    knots to reach a steady factor: the kernel gives up at `_STEADY_CAP` and the
    banded path solves, with the same result as when it is forced."""
    m, n = 2, 600
    qh = np.asarray(_unit_gram(m, 3, 0.1))
    pos = np.sin(np.arange(n + 1.0) / 20.0)[:, None]
    ends = np.zeros((2, m, 1))
    out = np.empty((n + 1, m, 1))
    assert _toeplitz_solve(qh, pos, ends, 0.05, out, np.empty(1)) == -2
    times = np.arange(n + 1.0)
    (kd_f, c_f), (kd_g, c_g) = _both_paths(monkeypatch, times, pos, m, "min_jerk",
                                           ends[:, 1:], time_scale=0.1)
    assert np.array_equal(kd_f, kd_g) and np.array_equal(c_f, c_g)


@settings(max_examples=30, deadline=None)
@given(
    m=st.integers(2, 6),
    n=st.integers(2, 80),
    theta=st.floats(0.1, 3.0),
    seed=st.integers(0, 2**31 - 1),
)
def test_property_toeplitz_path_agrees(m, n, theta, seed) -> None:
    rng = np.random.default_rng(seed)
    times = np.arange(n + 1.0)
    q = rng.uniform(-1, 1, (n + 1, 1))
    ends = rng.standard_normal((2, m - 1, 1))
    with pytest.MonkeyPatch.context() as mp:
        (kd_f, c_f), (kd_g, c_g) = _both_paths(mp, times, q, m, "min_jerk", ends, theta)
    unit = 0.5 ** np.arange(m)  # derivative r on the scale (h/2)**r, h = 1 s
    scale = np.abs(kd_g * unit[None, :, None]).max()
    assert np.abs((kd_f - kd_g) * unit[None, :, None]).max() <= 1e-10 * scale
    assert c_f[0] == pytest.approx(c_g[0], rel=1e-10)


@settings(max_examples=25, deadline=None)
@given(
    m=st.integers(2, 5),
    h=st.lists(st.floats(0.2, 3.0), min_size=2, max_size=5),
    seed=st.integers(0, 2**31 - 1),
)
def test_property_optimum_is_stationary(m, h, seed) -> None:
    rng = np.random.default_rng(seed)
    times = np.r_[0.0, np.cumsum(h)]
    q = rng.uniform(-10, 10, times.size)
    kd, cost = min_jerk_derivatives(times, q, m, optimize_with="actual")
    kd = np.asarray(kd)[:, :, 0]
    base = _dense_cost(times, kd, m, 3)[0]
    assert base == pytest.approx(cost[0], rel=1e-9)
    k = int(rng.integers(1, times.size - 1))
    r = int(rng.integers(1, m))
    step = 1e-4 * (np.abs(kd[:, r]).max() + 1.0)
    up, down = kd.copy(), kd.copy()
    up[k, r] += step
    down[k, r] -= step
    c_up = _dense_cost(times, up, m, 3)[0]
    c_down = _dense_cost(times, down, m, 3)[0]
    assert c_up > base and c_down > base
    # stationary: the first-order change is tiny compared with the second-order one
    assert abs(c_up - c_down) <= 1e-3 * (c_up + c_down - 2 * base) + 1e-9 * base


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(objective="min_snap"), r"`objective` must be one of"),
        (dict(optimize_with="median"), r"`optimize_with` must be one of"),
        (dict(optimize_order=3), r"`optimize_order` must be >= `order`=4; got 3"),
        (dict(optimize_order=7), r"`optimize_order` must be an integer in 2\.\.6; got 7"),
        (dict(fixed=np.zeros((5, 4))), r"`fixed` must be a pair \(mask, values\)"),
        (dict(fixed=(np.zeros((5, 4)), np.zeros((5, 4)))), r"`fixed\[0\]` \(mask\) must be a boolean"),
        (dict(fixed=(np.ones((5, 3), bool), np.zeros((5, 3)))), r"`fixed\[0\]` must have shape"),
        (dict(fixed=(np.ones((5, 4), bool), np.full((5, 4), np.nan))), r"`fixed\[1\]` must be finite"),
        (dict(time_scale=0.0), r"`time_scale` must be a finite scalar > 0"),
        (dict(order=1), r"`order` must be an integer in 2\.\.6; got 1"),
    ],
)
def test_bad_input(kwargs, match) -> None:
    with pytest.raises(InputError, match=match):
        min_jerk_derivatives([0, 2, 4, 6, 8], Q, **kwargs)


def test_unpinned_nan_values_are_ignored() -> None:
    mask, values = _default_fixed(5, 4)
    values[2, 1] = np.nan  # not pinned: ignored
    kd, _ = min_jerk_derivatives([0, 2, 4, 6, 8], Q, 4, fixed=(mask, values))
    assert np.isfinite(kd).all()
