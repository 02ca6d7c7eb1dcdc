"""The sampled extreme search of trigonometric blocks (:mod:`splinetraj._sampled`) against
dense sampling: what it reports is attained, what it bounds holds, and at the limits of
plans its accuracy is 0 (the sub-cell refinement, rev9), so that the verdict, which counts
it, is certain and the planners still meet their limits."""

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
        assert np.all(d_hi <= e.max_value + e.max_accuracy + tol)
        assert np.all(d_lo >= e.min_value - e.min_accuracy - tol)
        # what is reported is attained: the value of the segment at the time reported
        (block,) = traj.blocks
        seg = np.repeat(np.arange(traj.n_segments), traj.n_joints)
        joint = np.tile(np.arange(traj.n_joints), traj.n_segments)
        for value, when in ((e.max_value, e.max_time), (e.min_value, e.min_time)):
            local = (when - traj.breakpoints[:-1, None]).reshape(-1)
            (at,) = block.evaluate(seg, local, (r,))
            got = at[np.arange(seg.size), joint].reshape(value.shape)
            np.testing.assert_allclose(got, value, rtol=1e-12, atol=tol)
        assert np.all((d_hi <= e.max_value + tol)[e.max_accuracy == 0.0])
        assert np.all((d_lo >= e.min_value - tol)[e.min_accuracy == 0.0])
    # limits at the extremes found plus their accuracy: the check passes, and it is
    # certain (dense samples agree); limits at the extremes found pass only if exact
    for r, (lo_name, hi_name) in ((1, ("min_velocity", "max_velocity")),
                                  (2, ("min_acceleration", "max_acceleration")),
                                  (3, ("min_jerk", "max_jerk"))):
        e = report.extremes[QUANTITIES[r]]
        dense = _dense(traj, r).reshape(-1, traj.n_joints)
        scale = np.abs(dense).max() + 1e-300
        for with_acc in (True, False):
            hi_v = e.max_value + (e.max_accuracy if with_acc else 0.0)
            lo_v = e.min_value - (e.min_accuracy if with_acc else 0.0)
            hi = np.maximum(hi_v.max(axis=0), 1e-9 * scale)
            lo = np.minimum(lo_v.min(axis=0), -1e-9 * scale)
            check = check_limits(traj, Limits(**{hi_name: hi, lo_name: lo}))
            if with_acc:
                assert check.ok
            if check.ok:
                assert np.all(dense <= hi * (1.0 + 1e-12) + 1e-12 * scale)
                assert np.all(dense >= lo * (1.0 + 1e-12) - 1e-12 * scale)


def _assert_exact_at_the_limits(traj: Trajectory, lim: Limits) -> int:
    """Every extreme within 1e-3 of its limit is exact (its side's accuracy is 0; a rest,
    flat to the sub-cells' Rolle test, has an accuracy on its own side only). Returns
    how many are near."""
    report = check_limits(traj, lim)
    assert report.ok
    at = 0
    n_j = traj.n_joints
    for q, e in report.extremes.items():
        lo, hi = lim.lower(q, n_j), lim.upper(q, n_j)
        if q == "position":
            half = 0.5 * hi - 0.5 * lo
            near_hi = e.max_value > hi - 1e-3 * half
            near_lo = e.min_value < lo + 1e-3 * half
        else:
            near_hi = e.max_value > (1.0 - 1e-3) * hi
            near_lo = e.min_value < (1.0 - 1e-3) * lo
        at += int(near_hi.sum() + near_lo.sum())
        assert np.all(e.max_accuracy[near_hi] == 0.0), q
        assert np.all(e.min_accuracy[near_lo] == 0.0), q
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


def test_a_rest_on_a_bound_is_planned_and_passes() -> None:
    """A trajectory that starts and ends at rest on a joint bound: the sub-cells next to
    a rest are flat to the Rolle test at every scale (the derivatives 1 .. m-1 vanish), so
    a Taylor bound alone leaves an accuracy ~M3 d**3 / 6 on the rest's side, and counted in
    the verdict the planners could not meet the limits (InfeasibleLimitsError). The rest's
    first non-zero derivative keeps its sign over the sub-cell (`_monotone_bounds`): the
    values stay between the ends, the accuracy is rounding-sized."""
    t = [0.0, 1.0, 2.0, 3.0]
    q = np.array([[1.0, -1.0], [0.2, 0.4], [-0.5, 0.9], [1.0, -1.0]])
    lim = Limits(min_position=[-1.0, -1.0], max_position=[1.0, 1.0])
    for m in (3, 4, 5):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            traj = trig_spline(t, q, order=m, limits=lim)
        report = check_limits(traj, lim)
        assert report.ok
        e = report.extremes["position"]
        assert float(max(e.max_accuracy.max(), e.min_accuracy.max())) < 1e-15
    full = Limits(min_position=[-1.0, -1.0], max_position=[1.0, 1.0], max_velocity=2.0,
                  max_acceleration=10.0, max_jerk=100.0)
    assert check_limits(min_time_spline(q, full), full).ok
