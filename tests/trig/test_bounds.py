"""The trigonometric block's overshoot bound (``screen``, issue 12, construction speed)
is never below the overshoot of any sample, so trig_spline's OvershootWarning fires
exactly when the sampled check says so (the finiteness bounds: tests/test_finite_bounds)."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from splinetraj import trig_spline
from splinetraj.exceptions import IllConditionedError, InputError, OvershootWarning
from splinetraj.trig import TrigonometricBlock
from splinetraj.trig.spline import _OVERSHOOT_SAMPLES, OVERSHOOT_WARNING_RATIO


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
