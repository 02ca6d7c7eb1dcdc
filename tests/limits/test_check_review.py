"""check_limits under review (review8): what let a violating or undefined trajectory pass,
with a reproducer each, and the fix each one asserts."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from splinetraj import Limits, Trajectory, check_limits, trig_spline
from splinetraj.exceptions import FileFormatError, InputError
from splinetraj.trig.block import TrigonometricBlock


def _one_trig_segment(length: float, theta: float = math.pi) -> Trajectory:
    block = TrigonometricBlock(np.array([theta]), np.array([1.0]), np.array([4]),
                               np.ones((1, 8, 1)))
    return Trajectory([0.0, length], [block], [0], [0], scalar_joint=True)


def test_a_trigonometric_segment_longer_than_its_arc_is_refused() -> None:
    """A segment is defined on its arc ``[0, theta / s]``. Beyond it a front segment's
    evaluation is not its function (sine and cosine of ``u/2`` are computed for
    ``|u/2| <= pi/4``): a kinked curve, NaN at some times, and a derivative bound that is
    none. Accepted before, check_limits passed such a trajectory with max_velocity=14.6
    while its velocity reached -14.9997 (h = 6 s on a 3.14 s arc) and passed one that is
    NaN over most of its length (h = 20 s)."""
    ok = _one_trig_segment(math.pi)  # the arc itself, and within rounding of it
    _one_trig_segment(math.pi * (1.0 + 1e-10))
    for length in (3.2, 6.0, 20.0):
        with pytest.raises(InputError, match=r"`breakpoints`: segment 0 .* is longer than"):
            _one_trig_segment(length)
    data = ok.to_dict()
    data["breakpoints"] = [0.0, 6.0]
    with pytest.raises(FileFormatError, match="is longer than the 3.14159"):
        Trajectory.from_dict(data)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(2, 8), st.sampled_from([0.0, 1e3, 1e6, 1e8]),
       st.floats(0.05, 20.0))
def test_planned_and_rescaled_trig_trajectories_are_never_refused(seed, n, t0, factor) -> None:
    """The length check forgives what rounding gives the producers: knot times far from
    zero (the breakpoints' ulps) and time scaling, through a saved-and-reloaded file."""
    rng = np.random.default_rng(seed)
    t = t0 + np.concatenate([[0.0], np.cumsum(rng.uniform(0.01, 5.0, n - 1))])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # overshoot warnings of random data
        traj = trig_spline(t, rng.uniform(-1.0, 1.0, (n, 2)), order=int(rng.integers(3, 6)))
    for one in (traj, traj.time_scaled(factor)):
        again = Trajectory.from_json(one.to_json())
        assert np.array_equal(again.breakpoints, one.breakpoints)


def test_a_joint_range_near_overflow_still_bounds_the_position() -> None:
    """`hi - lo` of a range of +-1e308 overflows: the slack `rtol * 0.5 * (hi - lo)` was
    inf (NaN for rtol=0), so a position of 1.5e308 passed with ratio 0."""
    traj = Trajectory.from_polynomials([0.0, 1.0], [[1.5e308, 0.0, 0.0, 0.0]])
    lim = Limits(min_position=-1e308, max_position=1e308)
    for rtol in (1e-12, 0.0):
        report = check_limits(traj, lim, rtol=rtol)
        assert not report.ok
        assert report.max_ratio("position") == 1.5
        assert report.violations[0].ratio == 1.5
    inside = Trajectory.from_polynomials([0.0, 1.0], [[0.9e308, 0.0, 0.0, 0.0]])
    assert check_limits(inside, lim).ok
    assert check_limits(inside, lim).max_ratio() == pytest.approx(0.9, rel=1e-15)


#: Velocity of an order-4 front segment (theta = 3.14159, s = 1) with an M-shaped top:
#: stationary points near 1.48, 1.497 and 1.513 s, the higher maximum (1.513) and the
#: minimum in one sample cell (no sign change of the acceleration at its ends), crafted
#: by a linear program (Taylor conditions at 1.497, the rest of the segment below 1).
_M_TOP = np.array([0.0, -0.003034910279854792, -0.4333820522895594, 0.30890479343308686,
                   0.9999419349585997, 0.2961181650714551, -0.824875791816599,
                   0.1370287753930589])
_M_LIMIT = 1.0000012405
_M_TRUE_MAX = 1.0000012411780876  # at t = 1.5129922 s (bounded scalar search, 1e-12 s)


def _m_top() -> Trajectory:
    block = TrigonometricBlock(np.array([3.14159]), np.array([1.0]), np.array([4]),
                               _M_TOP[None, :, None])
    return Trajectory([0.0, 3.14159], [block], [0], [0], scalar_joint=True)


def test_a_hidden_maximum_between_sub_cell_samples_is_found() -> None:
    """The sub-cell samples missed the hidden maximum by 1.1e-9 (relative), 6.8e-10
    beyond the limit, and the verdict, which ignored the accuracy, passed (review8). The
    sign changes of the acceleration between sub-cell samples are now refined like the
    cells' (:func:`splinetraj._sampled.subcell_bounds`): the maximum is found, and fails
    (the accuracy stays > 0: this top is flat even to the sub-cells' Rolle test)."""
    traj = _m_top()
    report = check_limits(traj, Limits(max_velocity=_M_LIMIT))
    ext = report.extremes["velocity"]
    x = np.linspace(1.50, 1.53, 300_001)
    dense = float(np.max(traj.evaluate(x, 1)))
    assert dense == pytest.approx(_M_TRUE_MAX, rel=1e-15)
    assert dense > _M_LIMIT * (1.0 + 1e-10)  # beyond the limit by 100 rtol (6.8e-10)
    assert ext.max_value[0, 0] >= dense  # found (to rounding), not only bounded
    assert ext.max_value[0, 0] == pytest.approx(_M_TRUE_MAX, rel=1e-14)
    assert ext.max_value[0, 0] + ext.accuracy[0, 0] >= dense
    assert not report.ok


def test_a_hidden_maximum_above_the_limit_fails_the_check() -> None:
    """Left open by review8 (xfail): the maximum hidden between the sub-cell samples,
    6.8e-10 beyond the limit, passed. Found by the sub-cell refinement, it fails."""
    report = check_limits(_m_top(), Limits(max_velocity=_M_LIMIT))
    assert not report.ok
    (v,) = report.violations
    assert v.quantity == "velocity"
    assert v.value - v.accuracy == pytest.approx(_M_TRUE_MAX, rel=1e-14)  # attained
    assert v.time == pytest.approx(1.5129922, abs=1e-6)


def test_a_passing_check_is_certified_by_the_accuracy() -> None:
    """The verdict counts each side's accuracy with its extreme (it ignored it, review8):
    this top is flat to the sub-cells' Rolle test (accuracy 2.9e-7 of the peak), so a
    limit between the attained maximum and the maximum plus its accuracy fails, and the
    violation says what was attained and what cannot be excluded."""
    traj = _m_top()
    ext = check_limits(traj, Limits(max_velocity=10.0)).extremes["velocity"]
    top, acc = float(ext.max_value[0, 0]), float(ext.max_accuracy[0, 0])
    assert 0.0 < acc < 1e-6 * top
    limit = top + 0.5 * acc
    report = check_limits(traj, Limits(max_velocity=limit))
    assert not report.ok
    (v,) = report.violations
    assert v.accuracy == acc and v.value == top + acc
    assert "may reach" in str(v) and "attained" in str(v)
    assert report.max_ratio("velocity") == pytest.approx(v.value / limit, rel=1e-15)
    assert check_limits(traj, Limits(max_velocity=(top + acc) * (1.0 + 1e-12))).ok


@pytest.mark.parametrize("h", [1e-106, 1e-107, 1.37e-107, 1e-70, 1e-300])
def test_extremes_of_very_short_cubic_segments_are_exact(h: float) -> None:
    """The extremes were evaluated in unit time and divided by ``h**r``, which for
    ``h**r`` subnormal loses digits: at h = 1e-107 s a jerk of 10.2 was reported as
    10.188 (1.2e-3 low; 1.2e-6 at h = 1e-106 s), so a limit 1e-9 below it passed."""
    for c3 in (1.7, 1.3, 1.9):
        traj = Trajectory.from_polynomials([0.0, h], [[0.0, 2.0, -1.0, c3]])
        jerk = float(traj.evaluate(0.5 * h, 3))
        report = check_limits(traj, Limits(max_velocity=1e300, max_acceleration=1e300,
                                           max_jerk=jerk * (1.0 - 1e-9)))
        assert report.extremes["jerk"].max_value[0, 0] == jerk == 6.0 * c3
        assert not report.ok and [v.quantity for v in report.violations] == ["jerk"]
        for q, r in (("velocity", 1), ("acceleration", 2)):
            ends = traj.evaluate(np.array([0.0, h]), r)
            assert report.extremes[q].max_value[0, 0] == pytest.approx(max(ends), rel=1e-15)


#: A random order-4 block (only E_3, O_3; not crafted): its snap is exactly 0.0 at the
#: middle sample (32), negative just after it and 0 again at 5.7479 s, inside cell 32-33,
#: where the jerk has its minimum. ``signbit(+0.0) == signbit(positive)``: the sign
#: change is bracketed in cell 31-32 (Newton lands on the double root at the sample) and
#: the minimum's cell is only sub-sampled.
_ZERO_AT_SAMPLE = (1.5729906826057447, 0.14021881911679257,
                   np.array([0.0, 0.0, 0.0, -0.07887315015111548, 0.0, 0.0, 0.0,
                             1.2294827091950125]))
_ZERO_LIMITS = Limits(max_jerk=2.0, min_jerk=-2.372e-7)  # asymmetric
_ZERO_TRUE_MIN = -2.3736067314697537e-07  # at t = 5.7478730 s (bounded scalar search)


def _zero_at_sample() -> Trajectory:
    theta, s, c = _ZERO_AT_SAMPLE
    block = TrigonometricBlock(np.array([theta]), np.array([s]), np.array([4]), c[None, :, None])
    return Trajectory([0.0, theta / s], [block], [0], [0], scalar_joint=True)


def test_a_minimum_next_to_an_exact_zero_is_found_and_fails_the_check() -> None:
    """The snap is exactly 0.0 at the middle sample; ``signbit(+0.0)`` read it as
    positive, so the sign change to the jerk minimum just after it was bracketed nowhere,
    and the sub-cells missed the minimum by 2.6e-10 (6.8e-4 of this lower jerk limit):
    the check passed. A zero at a sample now brackets the cells on both sides
    (:func:`splinetraj._sampled.bracket_ends`), so Newton finds the minimum."""
    traj = _zero_at_sample()
    report = check_limits(traj, _ZERO_LIMITS)
    ext = report.extremes["jerk"]
    x = np.linspace(5.6, 5.9, 300_001)
    dense = float(np.min(traj.evaluate(x, 3)))
    assert dense == pytest.approx(_ZERO_TRUE_MIN, rel=1e-11)
    assert dense < -2.372e-7 * (1.0 + 6e-4)  # 6.8e-4 beyond the lower limit
    assert ext.min_value[0, 0] <= dense  # found (to rounding), not only bounded
    assert ext.min_value[0, 0] == pytest.approx(_ZERO_TRUE_MIN, rel=1e-12)
    assert not report.ok
    assert [v.quantity for v in report.violations] == ["jerk"]
