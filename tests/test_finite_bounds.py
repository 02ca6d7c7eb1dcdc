"""The cheap finiteness bounds of the blocks (issue 12, construction speed):
``proves_finite`` (and the trigonometric ``screen``) never vouch for a segment whose
position..jerk overflow, vouch for ordinary ones, and the producers' check (bound, else
exact evaluation) refuses exactly what the exact evaluation finds non-finite."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from splinetraj import Trajectory, cubic_spline, trig_spline
from splinetraj.exceptions import IllConditionedError, InputError, OvershootWarning
from splinetraj.segments import PolynomialBlock
from splinetraj.trig import TrigonometricBlock


def exact_finite(block, lengths: np.ndarray, samples: int = 9, rows=None) -> bool:
    """Position..jerk finite at both ends and interior samples of segments `rows`."""
    seg = np.repeat(np.arange(lengths.size) if rows is None else rows, samples)
    x = (lengths[:, None] * np.linspace(0.0, 1.0, samples)).ravel()
    with np.errstate(all="ignore"):
        vals = block.evaluate(seg, x, (0, 1, 2, 3))
    return all(bool(np.isfinite(v).all()) for v in vals)


coefficient = st.builds(
    lambda m, e, sign: sign * m * 10.0**e,
    st.floats(1.0, 9.99), st.integers(-20, 307), st.sampled_from([-1.0, 1.0]),
)


@settings(max_examples=300, deadline=None)
@given(
    st.integers(1, 4), st.integers(0, 5), st.integers(1, 3),
    st.lists(coefficient, min_size=1, max_size=200), st.integers(-110, 60),
)
def test_bound_never_vouches_for_an_overflow(n_seg, degree, nj, pool, exp_h):
    size = n_seg * (degree + 1) * nj
    c = np.resize(np.array(pool), size).reshape(n_seg, degree + 1, nj)
    c[np.isinf(c)] = 1.0  # 9.99e308 overflows the float itself
    lengths = np.full(n_seg, 10.0**exp_h)
    block = PolynomialBlock(c)
    if block.proves_finite(None, lengths):
        assert exact_finite(block, lengths)
    # the producers' check agrees with the exact evaluation either way
    breaks = np.concatenate([[0.0], np.cumsum(lengths)])
    if not np.all(np.diff(breaks) > 0) or not np.isfinite(breaks).all():
        return
    lengths = np.diff(breaks)
    try:
        Trajectory.from_polynomials(breaks, c)
    except IllConditionedError:
        assert not exact_finite(block, lengths, samples=2)
    else:
        assert exact_finite(block, lengths, samples=2)


def test_bound_vouches_for_ordinary_splines_and_not_near_overflow():
    rng = np.random.default_rng(0)
    traj = cubic_spline(np.cumsum(rng.uniform(0.1, 1.0, 50)), rng.standard_normal((50, 7)))
    block = traj.blocks[0]
    assert block.proves_finite(traj.segment_index, np.diff(traj.breakpoints))
    huge = PolynomialBlock(np.array([[[0.0], [0.0], [0.0], [1e305]]]))  # jerk 6e305
    assert not huge.proves_finite(None, np.array([1.0]))
    assert exact_finite(huge, np.array([1.0]))  # finite, but the bound cannot tell
    with pytest.raises(IllConditionedError, match="non-finite velocity"):
        Trajectory.from_polynomials([0.0, 1.0], [[0.0, 0.0, 0.0, 1e308]])
    nan = PolynomialBlock(np.array([[[np.nan], [1.0]]]))
    assert not nan.proves_finite(None, np.array([1.0]))


def test_long_segments_and_high_degrees_fall_back_without_an_error():
    # exp(deg log h) past e**690: inconclusive (no OverflowError), the exact check decides
    block = PolynomialBlock(np.ones((1, 21, 1)) * 1e-300)
    assert not block.proves_finite(None, np.array([1e40]))
    with pytest.raises(IllConditionedError):
        Trajectory.from_polynomials([0.0, 1e40], np.ones((1, 21)))
    assert block.proves_finite(np.array([0]), np.array([2.0]))


def test_rows_select_the_coefficients_bounded():
    c = np.zeros((2, 4, 1))
    c[1, 3, 0] = 1e305  # row 1 would be inconclusive
    block = PolynomialBlock(c)
    assert block.proves_finite(np.array([0]), np.array([1.0]))
    assert not block.proves_finite(np.array([0, 1]), np.array([1.0, 1.0]))


@settings(max_examples=300, deadline=None)
@given(
    st.integers(1, 4), st.integers(2, 6), st.integers(1, 3),
    st.lists(coefficient, min_size=1, max_size=100),
    st.lists(st.floats(1e-6, 6.2), min_size=1, max_size=4),
    st.integers(-100, 100), st.sampled_from([1.0, 1.0 + 1e-12, 1.5, 40.0]),
)
def test_trig_bound_never_vouches_for_an_overflow(n_seg, m, nj, pool, thetas, exp_s,
                                                    stretch):
    c = np.resize(np.array(pool), n_seg * 2 * m * nj).reshape(n_seg, 2 * m, nj)
    theta = np.resize(np.array(thetas), n_seg)
    s = np.full(n_seg, 10.0**exp_s)
    block = TrigonometricBlock(theta, s, np.full(n_seg, m), c)
    rows = np.arange(n_seg)
    lengths = theta / s * stretch  # longer than the segments: extrapolated
    if block.proves_finite(rows, lengths):
        assert exact_finite(block, lengths, rows=rows)
        assert stretch < 1.5 and theta.max() <= math.pi
    if block.screen(np.zeros((n_seg + 1, nj)), lengths)[2]:  # the one-pass variant
        assert exact_finite(block, lengths, rows=rows)
    breaks = np.concatenate([[0.0], np.cumsum(lengths)])
    if not (np.isfinite(breaks).all() and np.all(np.diff(breaks) > 0)):
        return
    lengths = np.diff(breaks)
    if stretch > 1.0 + 1e-9:  # beyond the arcs: a trajectory refuses such segments
        with pytest.raises(InputError, match="is longer than"):
            Trajectory(breaks, [block], np.zeros(n_seg, dtype=np.intp), rows)
        return
    traj = Trajectory(breaks, [block], np.zeros(n_seg, dtype=np.intp), rows)
    try:
        traj._require_finite("test")
    except IllConditionedError:
        assert not exact_finite(block, lengths, 2, rows)
    else:
        assert exact_finite(block, lengths, 2, rows)


def test_trig_bound_vouches_for_ordinary_splines_only():
    rng = np.random.default_rng(1)
    t = np.concatenate([[0.0], np.cumsum(rng.uniform(0.05, 2.0, 40))])
    for mode in ("equal", "actual"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", OvershootWarning)
            traj = trig_spline(t, rng.uniform(-1, 1, (41, 3)), optimize_with=mode)
        block, h = traj.blocks[0], np.diff(traj.breakpoints)
        assert block.proves_finite(traj.segment_index, h)
        assert not block.proves_finite(traj.segment_index, h * 1.01)  # extrapolation
    big = TrigonometricBlock([1.0], [1.0], [4], np.full((1, 8, 1), 1e297))
    assert not big.proves_finite(None, np.array([1.0]))  # jerk up to ~1e302: unknown
    back = TrigonometricBlock([4.0], [1.0], [4], np.ones((1, 8, 1)))
    assert not back.proves_finite(None, np.array([4.0]))  # back segments: exact check
    nan = TrigonometricBlock([1.0], [1.0], [4], np.full((1, 8, 1), np.nan))
    assert not nan.proves_finite(None, np.array([1.0]))


def test_short_trig_intervals_are_refused_as_before():
    # intervals of 1e-103 s: velocity..jerk overflow (the bound is inconclusive and the
    # exact evaluation finds the infinity)
    t = np.arange(5) * 1e-103
    with pytest.raises(IllConditionedError, match="overflow double precision"):
        trig_spline(t, [0.0, 1.0, -1.0, 2.0, 0.0], optimize_with="equal")
