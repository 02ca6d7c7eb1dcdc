"""The sampled extreme search of trigonometric blocks (:mod:`splinetraj._sampled`) against
dense sampling: what it reports is attained, what it bounds holds, and at the limits of
plans its accuracy is 0 (the sub-cell refinement, rev9)."""

from __future__ import annotations

import math
import warnings

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from splinetraj import Limits, Trajectory, check_limits, min_time_spline, trig_spline
from splinetraj.limits.spec import QUANTITIES
from splinetraj.robots import FRANKA_PANDA
from splinetraj.trig.block import TrigonometricBlock


@st.composite
def trig_blocks(draw: st.DrawFn) -> Trajectory:
    """Random trigonometric blocks (finite): dense, sparse and near-flat derivatives."""
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    big_m = draw(st.integers(2, 5))
    n = draw(st.integers(1, 3))
    nj = draw(st.integers(1, 3))
    mode = draw(st.sampled_from(["dense", "sparse", "flat"]))
    theta = rng.uniform(0.05, 1.9 * math.pi, n)
    s = 10.0 ** rng.uniform(-0.5, 0.5, n)
    c = rng.standard_normal((n, 2 * big_m, nj)) * 10.0 ** rng.uniform(-2.0, 2.0)
    if mode == "sparse":
        c *= rng.random(c.shape) < 0.3
    elif mode == "flat":
        c[:, 1:] *= 10.0 ** rng.uniform(-9.0, -3.0) * (rng.random(c[:, 1:].shape) < 0.5)
    block = TrigonometricBlock(theta, s, np.full(n, big_m), c)
    breaks = np.concatenate([[0.0], np.cumsum(theta / s)])
    return Trajectory(breaks, [block], np.zeros(n, int), np.arange(n))


def _dense(traj: Trajectory, r: int) -> np.ndarray:
    """Values of derivative r at 1e5 points of every segment, ends included, from the
    segment's own function (the trajectory takes a break time from the next segment),
    (n_segments, 1e5, n_joints)."""
    (block,) = traj.blocks
    h = np.diff(traj.breakpoints)
    u = np.linspace(0.0, 1.0, 100_000)
    return np.stack([block.evaluate(np.full(u.size, k), u * h[k], (r,))[0]
                     for k in range(traj.n_segments)])


@settings(max_examples=40, deadline=None)
@given(trig_blocks())
def test_extremes_are_attained_and_their_accuracy_bounds_dense_samples(traj) -> None:
    """Per segment and joint: no dense sample beyond the extreme plus its accuracy, and
    where the accuracy is 0 none beyond the extreme (up to rounding, 1e-12 of the scale of
    the values); the extremes are attained (the segment's value at the time reported); a check with the limit at the extreme passes,
    and no dense sample crosses the limit by more than 1e-12 of it."""
    big = 1e300
    lim_all = Limits(max_velocity=big, max_acceleration=big, max_jerk=big,
                     min_position=-big, max_position=big)
    report = check_limits(traj, lim_all)
    for r in range(4):
        e = report.extremes[QUANTITIES[r]]
        dense = _dense(traj, r)
        scale = np.abs(dense).max() + 1e-300
        tol = 1e-12 * scale
        d_hi, d_lo = dense.max(axis=1), dense.min(axis=1)
        assert np.all(d_hi <= e.max_value + e.accuracy + tol)
        assert np.all(d_lo >= e.min_value - e.accuracy - tol)
        # what is reported is attained: the value of the segment at the time reported
        (block,) = traj.blocks
        seg = np.repeat(np.arange(traj.n_segments), traj.n_joints)
        joint = np.tile(np.arange(traj.n_joints), traj.n_segments)
        for value, when in ((e.max_value, e.max_time), (e.min_value, e.min_time)):
            local = (when - traj.breakpoints[:-1, None]).reshape(-1)
            (at,) = block.evaluate(seg, local, (r,))
            got = at[np.arange(seg.size), joint].reshape(value.shape)
            np.testing.assert_allclose(got, value, rtol=1e-12, atol=tol)
        exact = e.accuracy == 0.0
        assert np.all((d_hi <= e.max_value + tol)[exact])
        assert np.all((d_lo >= e.min_value - tol)[exact])
    # limits at the extremes found (positive upper, negative lower limits)
    e1 = report.extremes["velocity"]
    hi = np.maximum(e1.max_value.max(axis=0), 1e-6)
    lo = np.minimum(e1.min_value.min(axis=0), -1e-6)
    check = check_limits(traj, Limits(max_velocity=hi, min_velocity=lo))
    assert check.ok
    if np.all(e1.accuracy == 0.0):  # then the verdict is certain: dense samples agree
        dense = _dense(traj, 1).reshape(-1, traj.n_joints)
        scale = np.abs(dense).max()
        assert np.all(dense <= hi * (1.0 + 1e-12) + 1e-12 * scale)
        assert np.all(dense >= lo * (1.0 + 1e-12) - 1e-12 * scale)


def _assert_exact_at_the_limits(traj: Trajectory, lim: Limits) -> int:
    """Every extreme within 1e-3 of its limit is exact (accuracy 0), but on a segment
    that ends at rest: there the accuracy belongs to the other side, the rest itself
    (the derivative and the next are 0 at the end: flat to the sub-cells' Rolle test,
    bounded by Taylor), and stays below 1e-7 of the limit. Returns how many are near."""
    report = check_limits(traj, lim)
    assert report.ok
    at = 0
    last = traj.n_segments - 1
    for q, e in report.extremes.items():
        near = report.ratios[q] > 1.0 - 1e-3
        at += int(near.sum())
        for s, j in zip(*np.nonzero(near & (e.accuracy > 0.0)), strict=True):
            assert s in (0, last) and q != "position", (q, s, j)
            rest = min(abs(e.max_value[s, j]), abs(e.min_value[s, j]))
            assert rest < 1e-12 * max(abs(e.max_value[s, j]), abs(e.min_value[s, j]))
            assert e.accuracy[s, j] < 1e-7 * abs(lim.upper(q, traj.n_joints)[j])
    return at


def test_min_time_plans_are_exact_at_their_limits() -> None:
    """The extremes of min_time_spline plans at their limits are exact (before the
    sub-cell refinement, a position extreme at 0.9996 of its limit inside one of these
    plans had an accuracy of 1e-8)."""
    rng = np.random.default_rng(16)
    lo, hi = np.asarray(FRANKA_PANDA.min_position), np.asarray(FRANKA_PANDA.max_position)
    at = 0
    for _ in range(5):
        q = rng.uniform(lo + 0.05 * (hi - lo), hi - 0.05 * (hi - lo), (6, 7))
        at += _assert_exact_at_the_limits(min_time_spline(q, FRANKA_PANDA), FRANKA_PANDA)
    assert at >= 5  # the plans ride their limits


def test_fixed_time_plans_are_exact_at_their_limits() -> None:
    rng = np.random.default_rng(17)
    at = 0
    for _ in range(5):
        q = rng.uniform(-0.9, 0.9, (5, 2))
        t = np.cumsum(np.concatenate([[0.0], np.abs(np.diff(q, axis=0)).max(axis=1) * 2.0 + 0.3]))
        lim = Limits(max_velocity=1.0, max_acceleration=3.0, max_jerk=40.0,
                     min_position=-1.0, max_position=1.0)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            traj = trig_spline(t, q, limits=lim)
        at += _assert_exact_at_the_limits(traj, lim)
    assert at >= 1
