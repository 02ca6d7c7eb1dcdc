"""check_limits after issue 16: the sub-cell Taylor bound on sampled extremes; NaN fails."""

from __future__ import annotations

import numpy as np
import pytest

from splinetraj import Limits, check_limits, scale_to_limits


@pytest.mark.parametrize("seed", range(4))
def test_uniform_scaling_of_trig_ends_at_the_limit(seed: int) -> None:
    """Issue 16: check_limits' accuracy bound for trigonometric blocks was up to 1.9 % of
    the peak at flat extrema, so uniform scaling (which inflates by it) ended 1-1.2 %
    below the limit; with the sub-cell Taylor bound it ends within 1e-6 of it (and never
    above: dense sampling)."""
    from splinetraj import trig_spline

    rng = np.random.default_rng(seed)
    t = np.cumsum(np.r_[0, rng.uniform(0.5, 2, 5)])
    traj = trig_spline(t, rng.uniform(-1, 1, (6, 2)), order=4)
    for lim in (Limits(max_velocity=0.5, max_acceleration=0.7, max_jerk=2.0),
                Limits(max_velocity=1.0, max_acceleration=0.7, max_jerk=1.3)):
        out = scale_to_limits(traj, lim, shrink=True)
        tt = np.linspace(out.t_start, out.t_end, 100_001)
        used = max(float(np.abs(out.evaluate(tt, r)).max()) / float(getattr(lim, name))
                   for r, name in ((1, "max_velocity"), (2, "max_acceleration"), (3, "max_jerk")))
        assert 1.0 - 1e-6 <= used <= 1.0 + 1e-12
        acc = check_limits(out, lim).extremes
        for e in acc.values():
            assert float((e.accuracy.max(axis=0) / e.peak).max()) < 1e-6


def test_nan_is_a_violation() -> None:
    """Issue 16: a trajectory with a NaN coefficient fails the check (ratio inf)
    instead of passing (NaN compares False against every limit)."""
    import math

    from splinetraj import Trajectory
    from splinetraj.segments import PolynomialBlock

    c = np.zeros((2, 4, 1))
    c[1, 1, 0] = math.nan
    traj = Trajectory(np.array([0.0, 1.0, 2.0]), (PolynomialBlock(c),),
                      np.zeros(2, dtype=np.intp), np.arange(2, dtype=np.intp), scalar_joint=True)
    report = check_limits(traj, Limits(max_velocity=1.0, min_position=-1.0, max_position=1.0))
    assert not report.ok
    assert report.max_ratio() == math.inf
    assert {v.quantity for v in report.violations} == {"position", "velocity"}


def test_unlimited_acceleration_warns_and_shrink_default_is_the_same() -> None:
    """Issue 16: UR5E has no acceleration limit; scaling against it warns, and shrink
    defaults to False for every method (uniform was True): never faster than planned."""
    import warnings

    from splinetraj import cubic_spline
    from splinetraj.exceptions import UnlimitedQuantityWarning
    from splinetraj.robots import UR5E

    t = [0.0, 2.5, 5.0, 7.5]
    q = 0.1 * np.array([[0.0] * 6, [1.0, -1.0, 1.0, 0.5, 0.2, 0.0],
                        [1.5, -0.5, 0.2, 0.0, 0.0, 1.0], [0.0] * 6])
    traj = cubic_spline(t, q)  # slow: uniform could speed it up
    with pytest.warns(UnlimitedQuantityWarning, match=r"acceleration of joint 0 \(shoulder_pan_joint\), joint 1"):
        out = scale_to_limits(traj, UR5E)
    assert out.duration == traj.duration
    with pytest.warns(UnlimitedQuantityWarning):
        fast = scale_to_limits(traj, UR5E, shrink=True)
    assert fast.duration < traj.duration
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        scale_to_limits(traj, Limits(max_velocity=3.0, max_acceleration=10.0))
    with warnings.catch_warnings():
        warnings.simplefilter("error", UnlimitedQuantityWarning)
        with pytest.raises(UnlimitedQuantityWarning):
            scale_to_limits(traj, UR5E, method="per_interval")
