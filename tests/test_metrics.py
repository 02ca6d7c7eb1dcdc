"""Tests of splinetraj.metrics against closed forms and independent computations."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.polynomial import polynomial as P
from scipy.integrate import quad

from splinetraj import Trajectory, cubic_spline, trig_spline
from splinetraj.exceptions import InputError, TimeDomainError
from splinetraj.metrics import (
    FIGURES_OF_MERIT,
    acceleration_integral,
    figures_of_merit,
    jerk_integral,
    overshoot,
    peak_acceleration,
    peak_jerk,
    peak_velocity,
)
from splinetraj.segments import SegmentBlock

EX1_T = [0.0, 2.0, 4.0, 6.0, 8.0]
KNOTS = [120.0, 60.0, 80.0, 120.0, 0.0]


class _SineBlock(SegmentBlock):
    """Test-only family: ``a * sin(w x + p)`` per segment and joint (not registered)."""

    kind = "test_sine"

    def __init__(self, a: np.ndarray, w: np.ndarray, p: np.ndarray) -> None:
        self.a, self.w, self.p = (np.asarray(v, dtype=float) for v in (a, w, p))

    @property
    def n_segments(self) -> int:
        return self.a.shape[0]

    @property
    def n_joints(self) -> int:
        return self.a.shape[1]

    def evaluate(self, seg: Any, x: Any, derivatives: Sequence[int]) -> list[np.ndarray]:
        a, w, p = self.a[seg], self.w[seg], self.p[seg]
        arg = w * x[:, None] + p
        return [a * w**r * np.sin(arg + r * np.pi / 2) for r in derivatives]

    def state(self, seg: int, x: float, max_derivative: int) -> np.ndarray:
        vals = self.evaluate(np.array([seg]), np.array([x]), range(max_derivative + 1))
        return np.concatenate(vals, axis=0)

    def scale_time(self, factor: float) -> SegmentBlock:
        raise NotImplementedError

    def take(self, indices: Any) -> SegmentBlock:
        raise NotImplementedError

    @classmethod
    def concatenate(cls, blocks: Sequence[SegmentBlock]) -> SegmentBlock:
        raise NotImplementedError

    def to_dict(self) -> dict[str, Any]:
        raise NotImplementedError

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> SegmentBlock:
        raise NotImplementedError


def _sine_trajectory(breaks, a, w, p) -> Trajectory:
    block = _SineBlock(a, w, p)
    n = len(breaks) - 1
    return Trajectory(breaks, [block], np.zeros(n, dtype=np.intp), np.arange(n))


def _dense_peak(traj: Trajectory, d: int, n: int = 200_001) -> np.ndarray:
    """Dense one-sided sampling of every segment (an independent lower bound)."""
    br = traj.breakpoints
    best = 0.0
    for i in range(traj.n_segments):
        t = np.linspace(br[i], br[i + 1], n)
        inner = traj.evaluate(t[:-1], d)
        end = traj.one_sided(t[-1], d, side="left")
        best = np.maximum(best, np.maximum(np.abs(inner).max(axis=0), np.abs(end)))
    return best


# ------------------------------------------------------------ closed forms
def test_overshoot_of_a_parabola_above_and_below():
    up = Trajectory.from_polynomials([0.0, 1.0], [[0.0, 4.0, -3.0]])  # max 4/3 at 2/3
    down = Trajectory.from_polynomials([0.0, 1.0], [[0.0, -4.0, 3.0]])
    assert overshoot(up) == pytest.approx(1.0 / 3.0, rel=1e-12)
    assert overshoot(down) == pytest.approx(1.0 / 3.0, rel=1e-12)


def test_monotone_segment_has_zero_overshoot():
    traj = Trajectory.from_polynomials([0.0, 1.0], [[0.0, 0.0, 3.0, -2.0]])
    assert overshoot(traj) == 0.0


def test_peaks_and_integrals_of_smoothstep():
    traj = Trajectory.from_polynomials([0.0, 1.0], [[0.0, 0.0, 3.0, -2.0]])
    assert peak_velocity(traj) == pytest.approx(1.5, rel=1e-12)
    assert peak_acceleration(traj) == pytest.approx(6.0, rel=1e-12)
    assert peak_jerk(traj) == pytest.approx(12.0, rel=1e-12)
    assert jerk_integral(traj) == pytest.approx(144.0, rel=1e-13)
    assert acceleration_integral(traj) == pytest.approx(12.0, rel=1e-13)  # int (6-12t)^2


def test_results_are_per_joint():
    c = np.zeros((1, 3, 2))
    c[0, :, 0] = [0.0, 4.0, -3.0]  # overshoot 1/3
    c[0, :, 1] = [0.0, 1.0, 0.0]  # straight line
    traj = Trajectory.from_polynomials([0.0, 1.0], c)
    out = overshoot(traj)
    assert out.shape == (2,)
    np.testing.assert_allclose(out, [1.0 / 3.0, 0.0], rtol=1e-12, atol=0)
    np.testing.assert_allclose(peak_velocity(traj), [4.0, 1.0], rtol=1e-12)


def test_sine_segments_peaks_and_integrals():
    # two segments, amplitudes 2 and 5, frequency 3 rad/s, phase 0.3; one joint.
    a = np.array([[2.0], [5.0]])
    w = np.array([[3.0], [3.0]])
    p = np.array([[0.3], [0.3]])
    traj = _sine_trajectory([0.0, 1.0, 2.5], a, w, p)
    # the second segment runs x in [0, 1.5]: 3x + 0.3 spans > pi, so |jerk| reaches 5 * 27
    assert peak_jerk(traj)[0] == pytest.approx(5.0 * 27.0, rel=1e-10)
    assert peak_velocity(traj)[0] == pytest.approx(15.0, rel=1e-10)

    def sq(x, amp, r):
        return (amp * 3.0**r * np.sin(3.0 * x + 0.3 + r * np.pi / 2)) ** 2

    exact = sum(
        quad(sq, 0.0, h, args=(amp, 3), epsabs=0, epsrel=1e-13, limit=200)[0]
        for amp, h in ((2.0, 1.0), (5.0, 1.5))
    )
    assert jerk_integral(traj)[0] == pytest.approx(exact, rel=1e-12)


def test_quadrature_of_fast_sine_matches_dense_quadrature():
    """An oscillating segment (20 rad over the segment) still integrates to rounding."""
    traj = _sine_trajectory([0.0, 2.0], [[1.0]], [[10.0]], [[0.1]])
    dense = quad(
        lambda x: (1000.0 * np.sin(10 * x + 0.1 + 1.5 * np.pi)) ** 2,
        0.0, 2.0, epsabs=0, epsrel=1e-13, limit=500,
    )[0]
    assert jerk_integral(traj)[0] == pytest.approx(dense, rel=1e-13)


# ---------------------------------------------------------------- oracles
def test_cubic_peaks_agree_with_dense_sampling():
    traj = cubic_spline(EX1_T, KNOTS)
    for d, fn in ((1, peak_velocity), (2, peak_acceleration), (3, peak_jerk)):
        dense = _dense_peak(traj, d)
        got = fn(traj)
        assert got >= dense * (1 - 1e-12)
        assert got == pytest.approx(float(dense), rel=1e-6)


def test_peak_jerk_uses_one_sided_values_only():
    traj = cubic_spline(EX1_T, KNOTS)
    c = traj.to_ppoly().c  # descending powers, jerk = 6 * c[0]
    assert peak_jerk(traj) == pytest.approx(float(np.abs(6.0 * c[0]).max()), rel=1e-14)


def _poly_oracle_peak(coeffs: np.ndarray, h: float, d: int) -> float:
    """max |p^(d)| on [0, h] from the real roots of p^(d+1) (ascending coefficients)."""
    pd = P.polyder(coeffs, d) if d else coeffs
    cands = [0.0, h]
    dd = P.polytrim(P.polyder(pd), 1e-9 * max(1.0, float(np.abs(pd).max())))
    roots = P.polyroots(dd) if len(dd) > 1 else []
    cands += [r.real for r in np.atleast_1d(roots) if abs(r.imag) < 1e-12 and 0 <= r.real <= h]
    return float(np.max(np.abs(P.polyval(np.array(cands), pd))))


coef_st = st.lists(st.floats(-50, 50, allow_nan=False), min_size=4, max_size=6)


@settings(max_examples=40, deadline=None)
@given(coef_st, st.floats(0.2, 5.0))
def test_polynomial_peaks_and_integrals_match_oracles(coeffs, h):
    c = np.array(coeffs)
    traj = Trajectory.from_polynomials([0.0, h], c[None, :])
    for d, fn in ((1, peak_velocity), (2, peak_acceleration), (3, peak_jerk)):
        want = _poly_oracle_peak(c, h, d)
        assert fn(traj) == pytest.approx(want, rel=1e-9, abs=1e-9)
    for d, fn in ((2, acceleration_integral), (3, jerk_integral)):
        pd = P.polyder(c, d)
        sq = P.polyint(P.polymul(pd, pd))
        want = float(P.polyval(h, sq) - P.polyval(0.0, sq))
        assert fn(traj) == pytest.approx(want, rel=1e-11, abs=1e-9)


@settings(max_examples=25, deadline=None)
@given(st.floats(0.5, 7.5))
def test_window_splits_integrals_and_peaks(cut):
    traj = cubic_spline(EX1_T, KNOTS)
    for fn in (jerk_integral, acceleration_integral):
        whole = fn(traj)
        parts = fn(traj, window=(0.0, cut)) + fn(traj, window=(cut, 8.0))
        assert parts == pytest.approx(whole, rel=1e-12)
    for fn in (peak_velocity, peak_acceleration, peak_jerk, overshoot):
        whole = fn(traj)
        parts = max(fn(traj, window=(0.0, cut)), fn(traj, window=(cut, 8.0)))
        assert parts == pytest.approx(whole, rel=1e-12, abs=1e-12)


def test_peak_next_to_a_window_edge_is_refined():
    # Example I's overshoot peaks at t = 5.5423 s, 4.6 ms before this window's end:
    # between the last two samples of the cut segment, so only the end-sample
    # candidate brackets it.
    traj = cubic_spline(EX1_T, KNOTS)
    assert overshoot(traj, window=(0.0, 5.546875)) == pytest.approx(overshoot(traj), rel=1e-12)


def test_overshoot_spans_non_via_breakpoints():
    traj = cubic_spline(
        EX1_T, KNOTS, start_acceleration=0.0, end_acceleration=0.0,
        acceleration_method="extra_knots",
    )
    assert traj.n_segments == 6 and traj.via_mask.sum() == 5
    t = np.linspace(0.0, 8.0, 400_001)
    q = traj.evaluate(t)
    worst = 0.0
    for k in range(4):
        m = (t >= EX1_T[k]) & (t <= EX1_T[k + 1])
        lo, hi = min(KNOTS[k], KNOTS[k + 1]), max(KNOTS[k], KNOTS[k + 1])
        worst = max(worst, q[m].max() - hi, lo - q[m].min())
    assert overshoot(traj) == pytest.approx(worst, rel=1e-6)


def test_figures_of_merit_has_every_name():
    fom = figures_of_merit(cubic_spline(EX1_T, KNOTS), window=(2.0, 5.0))
    assert tuple(fom) == FIGURES_OF_MERIT
    assert all(isinstance(v, float) and v >= 0 for v in fom.values())


# ----------------------------------------------------------------- errors
def test_bad_window_is_named():
    traj = cubic_spline(EX1_T, KNOTS)
    with pytest.raises(InputError, match=r"`window` must satisfy t_a < t_b"):
        peak_jerk(traj, window=(3.0, 2.0))
    with pytest.raises(TimeDomainError, match=r"`window` must lie in the trajectory's domain"):
        overshoot(traj, window=(-1.0, 2.0))
    with pytest.raises(InputError, match=r"`window` must be a pair"):
        jerk_integral(traj, window=3.0)
    with pytest.raises(InputError, match=r"`window\[1\]` must be finite"):
        jerk_integral(traj, window=(0.0, float("nan")))


def test_non_trajectory_is_rejected():
    with pytest.raises(InputError, match=r"`trajectory` must be a splinetraj Trajectory; got list"):
        overshoot([1.0, 2.0])


# ------------------------------------------------- trigonometric segments
def _trig_examples():
    from splinetraj.trig import trig_spline

    return [
        trig_spline(EX1_T, KNOTS, order=4),
        trig_spline([0.0, 1.0, 4.0, 9.0, 10.0], KNOTS, order=3, optimize_with="actual"),
        trig_spline([0.0, 3.0, 4.0, 6.0, 12.0], KNOTS, order=4, optimize_with="actual"),
    ]


@pytest.mark.parametrize("k", [0, 1, 2])
def test_trig_integrals_match_a_much_denser_quadrature(k):
    traj = _trig_examples()[k]
    br = traj.breakpoints
    x, w = np.polynomial.legendre.leggauss(400)
    for d, fn in ((2, acceleration_integral), (3, jerk_integral)):
        dense = 0.0
        for i in range(traj.n_segments):
            a, b = br[i], br[i + 1]
            t = 0.5 * (a + b) + 0.5 * (b - a) * x
            t = np.clip(t, a, np.nextafter(b, a))  # stay in segment i (half-open)
            dense += 0.5 * (b - a) * float(w @ traj.evaluate(t, d) ** 2)
        assert fn(traj) == pytest.approx(dense, rel=1e-13)


@pytest.mark.parametrize("k", [0, 1, 2])
def test_trig_peaks_agree_with_dense_sampling(k):
    traj = _trig_examples()[k]
    for d, fn in ((1, peak_velocity), (2, peak_acceleration), (3, peak_jerk)):
        dense = float(_dense_peak(traj, d))
        got = fn(traj)
        assert got >= dense * (1 - 1e-12)
        assert got == pytest.approx(dense, rel=1e-6)


@settings(max_examples=15, deadline=None)
@given(st.floats(0.3, 7.7), st.sampled_from([3, 4]))
def test_window_cutting_trig_segments_splits_peaks_and_integrals(cut, order):
    """A window end inside a trigonometric segment: the part is searched by the blocks'
    sampled search from an offset (issue 12); the two parts give the whole back."""
    traj = trig_spline(EX1_T, KNOTS, order=order)
    for fn in (jerk_integral, acceleration_integral):
        parts = fn(traj, window=(0.0, cut)) + fn(traj, window=(cut, 8.0))
        assert parts == pytest.approx(fn(traj), rel=1e-12)
    for fn in (peak_velocity, peak_acceleration, peak_jerk, overshoot):
        left, right = fn(traj, window=(0.0, cut)), fn(traj, window=(cut, 8.0))
        assert max(left, right) == pytest.approx(fn(traj), rel=1e-12, abs=1e-12)
        t = np.linspace(0.0, cut, 4001)
        if fn is not overshoot:  # the left part's peak is at least what dense samples show
            d = {peak_velocity: 1, peak_acceleration: 2, peak_jerk: 3}[fn]
            assert left >= float(np.abs(traj.evaluate(t, d)).max()) * (1 - 1e-12)
