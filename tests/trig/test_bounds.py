"""The trigonometric block's cheap bounds (issue 12, construction speed): the
finiteness bound (``proves_finite``) never vouches for a segment whose position..jerk
overflow and vouches for ordinary splines; the overshoot bound (``screen``) is
never below the overshoot of any sample, so trig_spline's OvershootWarning fires exactly
when the sampled check says so."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from splinetraj import Trajectory, trig_spline
from splinetraj.exceptions import IllConditionedError, InputError, OvershootWarning
from splinetraj.trig import TrigonometricBlock
from splinetraj.trig.spline import _OVERSHOOT_SAMPLES, OVERSHOOT_WARNING_RATIO


def exact_finite(block, rows, lengths, samples: int = 9) -> bool:
    """Position..jerk finite at both ends and interior samples of segments `rows`."""
    seg = np.repeat(rows, samples)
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
    st.integers(1, 4), st.integers(2, 6), st.integers(1, 3),
    st.lists(coefficient, min_size=1, max_size=100),
    st.lists(st.floats(1e-6, 6.2), min_size=1, max_size=4),
    st.integers(-100, 100), st.sampled_from([1.0, 1.0 + 1e-12, 1.5, 40.0]),
)
def test_finite_bound_never_vouches_for_an_overflow(n_seg, m, nj, pool, thetas, exp_s,
                                                    stretch):
    c = np.resize(np.array(pool), n_seg * 2 * m * nj).reshape(n_seg, 2 * m, nj)
    theta = np.resize(np.array(thetas), n_seg)
    s = np.full(n_seg, 10.0**exp_s)
    block = TrigonometricBlock(theta, s, np.full(n_seg, m), c)
    rows = np.arange(n_seg)
    lengths = theta / s * stretch  # longer than the segments: extrapolated
    if block.proves_finite(rows, lengths):
        assert exact_finite(block, rows, lengths)
        assert stretch < 1.5 and theta.max() <= math.pi
    if block.screen(np.zeros((n_seg + 1, nj)), lengths)[2]:  # the one-pass variant
        assert exact_finite(block, rows, lengths)
    breaks = np.concatenate([[0.0], np.cumsum(lengths)])
    if not (np.isfinite(breaks).all() and np.all(np.diff(breaks) > 0)):
        return
    lengths = np.diff(breaks)
    traj = Trajectory(breaks, [block], np.zeros(n_seg, dtype=np.intp), rows)
    try:
        traj._require_finite("test")
    except IllConditionedError:
        assert not exact_finite(block, rows, lengths, samples=2)
    else:
        assert exact_finite(block, rows, lengths, samples=2)


def test_finite_bound_vouches_for_ordinary_splines_only():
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


def test_short_intervals_are_refused_as_before():
    # intervals of 1e-103 s: velocity..jerk overflow (the bound is inconclusive and the
    # exact evaluation finds the infinity)
    t = np.arange(5) * 1e-103
    with pytest.raises(IllConditionedError, match="overflow double precision"):
        trig_spline(t, [0.0, 1.0, -1.0, 2.0, 0.0], optimize_with="equal")


def sampled_excess(block, t, q, samples):
    """Per segment: the largest sampled distance past the knots' range / the span."""
    n = t.size - 1
    x = (np.diff(t)[:, None] * (np.arange(1, samples + 1) / (samples + 1))).ravel()
    y = block.evaluate(np.repeat(np.arange(n), samples), x, (0,))[0]
    y = y.reshape(n, samples, -1)
    hi = np.maximum(q[:-1], q[1:])[:, None]
    lo = np.minimum(q[:-1], q[1:])[:, None]
    span = q.max(axis=0) - q.min(axis=0)
    e = np.maximum(y - hi, lo - y).max(axis=1)
    return np.where(span > 0, e / np.where(span > 0, span, 1.0), 0.0).max(axis=1)


@settings(max_examples=60, deadline=None)
@given(
    st.integers(1, 30), st.integers(1, 3), st.sampled_from(["equal", "actual"]),
    st.sampled_from([3, 4, 5]), st.floats(0.0, 3.0), st.integers(0, 2**31),
)
def test_overshoot_bound_is_above_every_sample(n, nj, mode, m, spread, seed):
    rng = np.random.default_rng(seed)
    t = np.concatenate([[0.0], np.cumsum(np.exp(rng.uniform(-spread, spread, n)))])
    q = rng.uniform(-1, 1, (n + 1, nj))
    q[:, 0] = q[0, 0]  # a joint that does not move is skipped by both
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            traj = trig_spline(t, q, m, optimize_with=mode)
        except (IllConditionedError, InputError):  # segments past the order's limits
            assume(False)
    block = traj.blocks[0]
    top, per, finite = block.screen(q, np.diff(t))
    assert top == per.max() and finite == (block.theta.max() <= math.pi)
    assert np.all(sampled_excess(block, t, q, 40) <= per)
    ratio, i, _ = block.overshoot_ratio(t, q, _OVERSHOOT_SAMPLES)
    assert ratio <= per[i] and ratio <= top
    warned = any(issubclass(w.category, OvershootWarning) for w in caught)
    assert warned == (ratio > OVERSHOOT_WARNING_RATIO)  # as the sampled check decides


def test_overshoot_bound_on_ordinary_moves_is_conclusive():
    rng = np.random.default_rng(4)
    for t in (np.arange(1001.0), np.arange(1001) * 0.1,
              np.concatenate([[0.0], np.cumsum(rng.uniform(0.5, 1.5, 1000))])):
        q = rng.uniform(-1, 1, (1001, 2))
        block = trig_spline(t, q, optimize_with="equal").blocks[0]
        top, _, finite = block.screen(q, np.diff(t))
        assert top <= OVERSHOOT_WARNING_RATIO and finite


@pytest.mark.parametrize("m", [3, 4])
def test_screen_of_back_and_nan_segments_proves_nothing(m):
    back = TrigonometricBlock([4.0], [1.0], [m], np.ones((1, 2 * m, 1)))
    top, _, finite = back.screen(np.array([[0.0], [1.0]]), np.array([4.0]))
    assert top == np.inf and not finite
    c = np.ones((3, 2 * m, 2))
    c[1, 2, 1] = np.nan
    nan = TrigonometricBlock([1.0] * 3, [1.0] * 3, [m] * 3, c)
    top, per, finite = nan.screen(np.array([[0.0, 0], [1, 1], [2, 2], [3, 3]]), np.ones(3))
    assert math.isnan(top) and math.isnan(per[1]) and np.isfinite(per[[0, 2]]).all()
    assert not finite
    ok = TrigonometricBlock([1.0] * 3, [1.0] * 3, [m] * 3, np.ones((3, 2 * m, 2)))
    knots = np.array([[0.0, 0], [1, 1], [2, 2], [3, 3]])
    assert ok.screen(knots, np.ones(3))[2]
    assert not ok.screen(knots, np.ones(3) * 1.01)[2]  # longer than theta / s
