"""Tests for splinetraj.limits: limit checks, uniform and per-interval time scaling."""

from __future__ import annotations

import math
import warnings
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from scipy.interpolate import CubicSpline

from splinetraj import Trajectory, cubic_spline
from splinetraj.exceptions import InfeasibleLimitsError, InputError, LimitsError
from splinetraj.limits import (
    Limits,
    check_limits,
    register_replanner,
    scale_to_limits,
)
from splinetraj.segments import PolynomialBlock, SegmentBlock

RTOL = 1e-9


# ------------------------------------------------------------------ helpers
def sampled_ok(traj: Trajectory, lim: Limits, rate: float = 1000.0) -> tuple[bool, float]:
    """Independent check at `rate` Hz: (no sample beyond a limit (rel 1e-9), worst ratio)."""
    s = traj.sample(rate=rate)
    n_j = traj.n_joints
    worst = 0.0
    ok = True
    for name, vals in (("velocity", s.velocity), ("acceleration", s.acceleration),
                       ("jerk", s.jerk)):
        hi = getattr(lim, f"max_{name}")
        if hi is None:
            continue
        lo = getattr(lim, f"min_{name}")
        hi = np.broadcast_to(hi, (n_j,))
        lo = -hi if lo is None else np.broadcast_to(lo, (n_j,))
        v = np.asarray(vals).reshape(len(s.time), n_j)
        ratio = np.maximum(np.maximum(v, 0) / hi, np.minimum(v, 0) / lo)
        worst = max(worst, float(ratio.max()))
        ok &= bool(np.all(v <= hi * (1 + RTOL))) and bool(np.all(v >= lo * (1 + RTOL)))
    return ok, worst


def dense_extremes(traj: Trajectory, r: int, n: int = 20001) -> tuple[np.ndarray, np.ndarray]:
    t = np.linspace(traj.t_start, traj.t_end, n)
    t = np.unique(np.concatenate([t, traj.breakpoints]))
    v = np.asarray(traj.evaluate(t, r)).reshape(t.size, -1)
    # one-sided values at the interior breakpoints too
    if traj.n_segments > 1:
        left = np.asarray(traj.one_sided(traj.breakpoints[1:-1], r, "left")).reshape(
            traj.n_segments - 1, -1
        )
        v = np.vstack([v, left])
    return v.max(axis=0), v.min(axis=0)


PANDA = Limits(
    max_velocity=[2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61],
    max_acceleration=[15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0],
    max_jerk=[7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0],
)


class SineBlock(SegmentBlock):
    """A test-only non-polynomial family: y = amp * sin(omega * x + phase) per joint."""

    kind = "test_sine"

    def __init__(self, amp: np.ndarray, omega: np.ndarray, phase: np.ndarray) -> None:
        self.amp, self.omega, self.phase = (np.asarray(a, float) for a in (amp, omega, phase))

    @property
    def n_segments(self) -> int:
        return self.amp.shape[0]

    @property
    def n_joints(self) -> int:
        return self.amp.shape[1]

    def evaluate(self, seg: Any, x: Any, derivatives: Any) -> list[np.ndarray]:
        a, w, p = self.amp[seg], self.omega[seg], self.phase[seg]
        arg = w * x[:, None] + p
        return [a * w**r * np.sin(arg + r * np.pi / 2) for r in derivatives]

    def state(self, seg: int, x: float, max_derivative: int) -> np.ndarray:
        return np.stack(self.evaluate(np.array([seg]), np.array([x]), range(max_derivative + 1)))[
            :, 0
        ]

    def scale_time(self, factor: float) -> SineBlock:
        return SineBlock(self.amp, self.omega / factor, self.phase)

    def take(self, indices: Any) -> SineBlock:
        i = np.asarray(indices)
        return SineBlock(self.amp[i], self.omega[i], self.phase[i])

    @classmethod
    def concatenate(cls, blocks: Any) -> SineBlock:
        return SineBlock(*(np.concatenate([getattr(b, k) for b in blocks]) for k in
                           ("amp", "omega", "phase")))

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> SineBlock:
        raise NotImplementedError


def mixed_trajectory() -> Trajectory:
    """Polynomial - sine - polynomial, 2 joints (not continuous: only for checks)."""
    poly = PolynomialBlock(np.array([[[0.0, 1.0], [1.0, -2.0], [0.5, 0.3]],
                                     [[1.0, 0.0], [-1.0, 0.5], [0.0, 0.1]]]))
    sine = SineBlock(np.array([[1.0, 0.5]]), np.array([[3.0, 7.0]]), np.array([[0.2, -1.0]]))
    return Trajectory([0.0, 1.0, 3.0, 4.0], [poly, sine], [0, 1, 0], [0, 0, 1])


# ------------------------------------------------------------------ Limits
@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"max_velocity": -1.0}, r"`max_velocity` must be > 0.*max_velocity=-1.0"),
        ({"max_velocity": 0.0}, r"`max_velocity` must be > 0"),
        ({"max_acceleration": [1.0, np.nan]}, r"`max_acceleration` must not be NaN; "
                                              r"max_acceleration\[1\]=nan"),
        ({"max_jerk": [1.0, 2.0, -np.inf]}, r"`max_jerk` must be > 0.*max_jerk\[2\]=-inf"),
        ({"max_velocity": [[1.0, 2.0]]}, r"`max_velocity` must be a scalar or have shape "
                                         r"\(n_joints,\).*\(1, 2\)"),
        ({"max_velocity": []}, r"`max_velocity` must be a scalar or have shape"),
        ({"max_velocity": "fast"}, r"`max_velocity` must be numeric"),
        ({"max_velocity": 1.0, "min_velocity": 0.5}, r"`min_velocity` must be < 0.*=0.5"),
        ({"min_velocity": -1.0}, r"`min_velocity` needs `max_velocity`"),
        ({"max_velocity": [1.0, 2.0], "max_acceleration": [1.0, 2.0, 3.0]},
         r"`max_acceleration` has 3 entries but `max_velocity` has 2"),
        ({"max_position": 1.0}, r"give both position bounds or neither; `min_position`"),
        ({"min_position": [0.0, 1.0], "max_position": [1.0, 1.0]},
         r"`max_position` must be > `min_position`; joint 1"),
        ({"min_position": -np.inf, "max_position": 1.0},
         r"without a range has `min_position`=-inf and `max_position`=inf; joint 0"),
        ({"min_position": np.inf, "max_position": np.inf}, r"`min_position` must be finite"),
        ({"min_position": -1.0, "max_position": -np.inf}, r"`max_position` must be finite"),
    ],
)
def test_limits_rejects_bad_values(kwargs: dict[str, Any], match: str) -> None:
    with pytest.raises(LimitsError, match=match):
        Limits(**kwargs)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"max_velocity": [1.0, 2.0], "joint_names": ["a"]},
         r"`joint_names` has 1 names but `max_velocity` has 2 entries"),
        ({"max_velocity": 1.0, "joint_names": ["a", "a"]}, r"`joint_names` must be distinct"),
        ({"max_velocity": 1.0, "joint_names": "ab"}, r"sequence of non-empty strings"),
        ({"max_velocity": 1.0, "joint_names": ["a", ""]}, r"sequence of non-empty strings"),
        ({"max_velocity": 1.0, "joint_names": [1, 2]}, r"sequence of non-empty strings"),
    ],
)
def test_limits_rejects_bad_joint_names(kwargs: dict[str, Any], match: str) -> None:
    with pytest.raises(LimitsError, match=match):
        Limits(**kwargs)


def test_joint_names_select_convert_and_extend() -> None:
    lim = Limits(max_velocity=[1.0, 2.0, 3.0], min_position=[-1.0, -np.inf, 0.0],
                 max_position=[1.0, np.inf, 2.0], max_jerk=7.0, joint_names=["a", "b", "c"])
    assert lim.n_joints == 3 and lim.joint_names == ("a", "b", "c")
    assert Limits(max_velocity=1.0, joint_names=["x", "y"]).n_joints == 2
    sub = lim.for_joints(["c", "a"])
    assert sub.joint_names == ("c", "a") and sub.max_velocity.tolist() == [3.0, 1.0]
    assert sub.min_position.tolist() == [0.0, -1.0] and float(sub.max_jerk) == 7.0
    with pytest.raises(LimitsError, match=r"no limits for joint\(s\) 'z'; the limits have a, b, c"):
        lim.for_joints(["a", "z"])
    with pytest.raises(LimitsError, match=r"record no `joint_names`"):
        Limits(max_velocity=1.0).for_joints(["a"])
    deg = lim.to_degrees()
    k = 180.0 / math.pi
    assert deg.joint_names == lim.joint_names
    np.testing.assert_array_equal(deg.max_velocity, lim.max_velocity * k)
    np.testing.assert_array_equal(deg.min_position, lim.min_position * k)
    assert float(deg.max_jerk) == 7.0 * k
    more = lim.with_limits(max_acceleration=[4.0, 5.0, 6.0], max_jerk=None)
    assert more.max_acceleration.tolist() == [4.0, 5.0, 6.0] and more.max_jerk is None
    assert more.joint_names == lim.joint_names and lim.max_acceleration is None  # a copy
    with pytest.raises(LimitsError, match=r"unknown limit field\(s\) \['max_speed'\]"):
        lim.with_limits(max_speed=1.0)
    with pytest.raises(LimitsError, match=r"`max_acceleration` has 2 entries"):
        lim.with_limits(max_acceleration=[1.0, 2.0])


def test_joints_without_a_range_and_unlimited_joints() -> None:
    """-inf/inf position bounds (a continuous joint) and an inf rate limit: checked as
    "no limit" for that joint, said by `unchecked`, recorded by time scaling."""
    traj = cubic_spline([0.0, 1.0, 2.0], [[0.0, 0.0], [1.0, 40.0], [0.0, 80.0]])
    lim = Limits(max_velocity=[1.0, np.inf], min_position=[-2.0, -np.inf],
                 max_position=[2.0, np.inf])
    report = check_limits(traj, lim)
    assert report.ratios["position"][:, 1].tolist() == [0.0, 0.0]
    assert report.ratios["velocity"][:, 1].tolist() == [0.0, 0.0]
    assert report.unchecked == ("position of joint 1", "velocity of joint 1", "acceleration",
                                "jerk")
    assert [v.joint for v in report.violations] == [0, 0]  # joint 0 only: 1.5 > 1
    scaled = scale_to_limits(traj, lim)
    assert check_limits(scaled, lim).ok
    assert scaled.info["limits_scaling"]["unlimited"] == report.unchecked
    full = check_limits(traj, Limits(max_velocity=100.0, max_acceleration=1e3, max_jerk=1e4,
                                     min_position=-100.0, max_position=100.0))
    assert full.unchecked == () and "not checked" not in full.summary()


def test_limits_are_value_errors_and_read_only() -> None:
    assert issubclass(LimitsError, ValueError)
    lim = Limits(max_velocity=[1.0, 2.0], min_velocity=-0.5, max_acceleration=3.0)
    assert lim.n_joints == 2
    assert lim.derivative_orders == (1, 2)
    assert lim.lower("velocity", 2).tolist() == [-0.5, -0.5]
    assert lim.lower("acceleration", 2).tolist() == [-3.0, -3.0]
    assert lim.upper("jerk", 2) is None
    with pytest.raises(ValueError, match="read-only"):
        lim.max_velocity[0] = 5.0
    with pytest.raises(LimitsError, match="given for 2 joints but the trajectory has 3"):
        lim.upper("velocity", 3)


def test_infinite_maximum_means_no_limit_for_that_joint() -> None:
    traj = cubic_spline([0.0, 1.0], [[0.0, 0.0], [1.0, 10.0]])
    rep = check_limits(traj, Limits(max_velocity=[2.0, np.inf]))
    assert rep.ok
    assert rep.ratios["velocity"][:, 1].max() == 0.0


# ------------------------------------------------------------------ checks
@pytest.mark.parametrize("seed", range(5))
def test_cubic_extremes_match_scipy_roots(seed: int) -> None:
    """Oracle: scipy's clamped CubicSpline, stationary points from PPoly.roots."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 9))
    t = np.cumsum(rng.uniform(0.05, 2.0, n))
    q = rng.uniform(-2.0, 2.0, (n, 3))
    traj = cubic_spline(t, q)
    rep = check_limits(traj, Limits(max_velocity=1.0, max_acceleration=1.0, max_jerk=1.0,
                                    min_position=-100.0, max_position=100.0))
    for j in range(3):
        cs = CubicSpline(t, q[:, j], bc_type="clamped")
        for r, name in enumerate(("position", "velocity", "acceleration")):
            stat = cs.derivative(r + 1).roots(extrapolate=False)
            pts = np.concatenate([t, stat[np.isfinite(stat)]])
            vals = cs(pts, r)
            ext = rep.extremes[name]
            scale = max(1.0, float(np.abs(vals).max()))
            assert abs(ext.max_value[:, j].max() - vals.max()) <= 1e-11 * scale
            assert abs(ext.min_value[:, j].min() - vals.min()) <= 1e-11 * scale


@pytest.mark.parametrize("method", ["quintic_ends", "extra_knots"])
def test_extremes_bound_dense_samples_and_are_attained(method: str) -> None:
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.2, 1.5, 6))
    q = rng.uniform(-1.0, 1.0, (6, 2))
    traj = cubic_spline(t, q, start_acceleration=[0.5, -1.0], end_acceleration=0.0,
                        acceleration_method=method)
    rep = check_limits(traj, Limits(max_velocity=1.0, max_acceleration=1.0, max_jerk=1.0,
                                    min_position=-10.0, max_position=10.0))
    for r, name in enumerate(("position", "velocity", "acceleration", "jerk")):
        ext = rep.extremes[name]
        hi, lo = dense_extremes(traj, r)
        scale = max(1.0, float(np.abs(hi).max()), float(np.abs(lo).max()))
        # never below a sample, and only rounding above the best of 20001 samples
        # (polynomials of degree <= 5: the sampling error is at most ~1e-7 here)
        assert np.all(ext.max_value.max(axis=0) >= hi - 1e-12 * scale)
        assert np.all(ext.min_value.min(axis=0) <= lo + 1e-12 * scale)
        assert np.all(ext.max_value.max(axis=0) <= hi + 1e-6 * scale)
        # attained where reported (segment-wise, on the segment's own polynomial)
        for s in range(traj.n_segments):
            for j in range(2):
                tm = ext.max_time[s, j]
                assert traj.breakpoints[s] <= tm <= traj.breakpoints[s + 1]
                x = np.array([tm - traj.breakpoints[s]])
                blk = traj.blocks[traj.segment_block[s]]
                (val,) = blk.evaluate(np.array([traj.segment_index[s]]), x, (r,))
                assert val[0, j] == pytest.approx(ext.max_value[s, j], rel=1e-12, abs=1e-12)


def test_quintic_roots_match_numpy_polyroots() -> None:
    """Oracle for degree-5 segments: numpy's polynomial roots per segment and joint."""
    rng = np.random.default_rng(11)
    t = np.cumsum(rng.uniform(0.3, 1.0, 3))
    q = rng.uniform(-1, 1, (3, 2))
    traj = cubic_spline(t, q, start_acceleration=1.0, end_acceleration=-1.0)
    rep = check_limits(traj, Limits(max_velocity=1.0, max_acceleration=1.0))
    c = traj.blocks[0].coefficients
    h = np.diff(traj.breakpoints)
    for s in range(traj.n_segments):
        for j in range(2):
            p = np.polynomial.Polynomial(c[s, :, j])
            for r, name in ((1, "velocity"), (2, "acceleration")):
                d = p.deriv(r)
                roots = d.deriv().roots()
                cand = [0.0, h[s]] + [x.real for x in roots
                                      if abs(x.imag) < 1e-9 and 0 <= x.real <= h[s]]
                vals = d(np.array(cand))
                assert rep.extremes[name].max_value[s, j] == pytest.approx(vals.max(), abs=1e-12)
                assert rep.extremes[name].min_value[s, j] == pytest.approx(vals.min(), abs=1e-12)


def test_sampled_family_is_refined_to_the_exact_extreme() -> None:
    traj = mixed_trajectory()
    rep = check_limits(traj, Limits(max_velocity=100.0, max_acceleration=1000.0,
                                    max_jerk=1e4))
    amp, omega, phase = np.array([1.0, 0.5]), np.array([3.0, 7.0]), np.array([0.2, -1.0])
    for r, name in ((1, "velocity"), (2, "acceleration"), (3, "jerk")):
        ext = rep.extremes[name]
        # the sine segment (1) covers several periods for joint 1: the extreme is
        # amp * omega**r exactly; for joint 0 (0.95 periods) compare with dense samples
        assert ext.max_value[1, 1] == pytest.approx(0.5 * 7.0**r, rel=1e-13)
        assert ext.min_value[1, 1] == pytest.approx(-0.5 * 7.0**r, rel=1e-13)
        x = np.linspace(0.0, 2.0, 200001)
        v = amp[0] * omega[0] ** r * np.sin(omega[0] * x + phase[0] + r * np.pi / 2)
        assert ext.max_value[1, 0] >= v.max() - 1e-12
        assert ext.max_value[1, 0] <= v.max() + 1e-8
        # every extremum of a sine is simple: nothing can hide between samples
        assert np.all(ext.accuracy == 0)


def test_accuracy_covers_what_sampling_cannot_see() -> None:
    # 64.3 periods in one segment sampled at 65 points: the samples alias badly
    omega = 2 * np.pi * 64.3
    sine = SineBlock(np.array([[1.0]]), np.array([[omega]]), np.array([[0.3]]))
    traj = Trajectory([0.0, 1.0], [sine], [0], [0])
    rep = check_limits(traj, Limits(max_velocity=1.0))
    ext = rep.extremes["velocity"]
    true_max = omega  # amp * omega
    assert ext.max_value[0, 0] <= true_max + 1e-9
    assert ext.max_value[0, 0] + ext.accuracy[0, 0] >= true_max
    # the aliased cells are suspect; the sign changes between their sub-cell samples are
    # refined, so the maximum is found, not only bounded (the accuracy was > 0 before)
    assert ext.max_value[0, 0] == pytest.approx(true_max, rel=1e-12)


def test_subcell_samples_keep_the_largest_of_several_cells() -> None:
    # Two suspect cells of one segment and joint whose sub-cell samples both exceed
    # the extreme found before them: the first cell's (5) is the larger and must be
    # kept (the search once compared each with the earlier extreme, and the last won).
    from splinetraj._sampled import SUBCELLS, subcell_bounds

    class Flat:
        def evaluate(self, rows: Any, x: Any, orders: Any) -> list[np.ndarray]:
            x = np.asarray(x, dtype=float)
            f = np.where(np.isclose(x, 0.25), 5.0, np.where(np.isclose(x, 0.75), 4.0, 0.0))
            return [f[:, None], np.zeros((x.size, 1)), np.zeros((x.size, 1))]

        def derivative_bound(self, rows: Any, derivative: int) -> None:
            return None  # no bound: no monotone sub-cells

    assert SUBCELLS % 2 == 0  # the cells' midpoints 0.25 and 0.75 are sub-cell samples
    found = (np.array([[3.0]]), np.array([[0.0]]), np.array([[-1.0]]), np.array([[0.0]]))
    reach_hi, reach_lo = np.full((1, 1), -np.inf), np.full((1, 1), np.inf)
    subcell_bounds(Flat(), np.array([0]), np.array([1.0]), 1, np.ones((1, 2, 1), bool),
                   np.zeros((1, 1)), 3, found, reach_hi, reach_lo)
    assert found[0][0, 0] == 5.0 and found[1][0, 0] == pytest.approx(0.25)
    assert found[2][0, 0] == -1.0 and reach_hi[0, 0] == 5.0


def test_violations_report_joint_time_value_limit_and_ratio() -> None:
    traj = cubic_spline([0.0, 1.0, 2.0], [[0.0, 0.0], [1.0, 0.1], [0.0, 0.0]])
    lim = Limits(max_velocity=[1.0, 1.0], min_velocity=[-0.5, -1.0], max_acceleration=100.0)
    rep = check_limits(traj, lim)
    assert not rep.ok
    vel = [v for v in rep.violations if v.quantity == "velocity"]
    # joint 0: +1.5 at t=0.5 (limit 1) and -1.5 at t=1.5 (limit -0.5); joint 1 is fine
    assert [(v.joint, v.segment) for v in vel] == [(0, 0), (0, 1)]
    assert vel[0].time == pytest.approx(0.5) and vel[0].value == pytest.approx(1.5)
    assert vel[0].limit == 1.0 and vel[0].ratio == pytest.approx(1.5)
    assert vel[1].time == pytest.approx(1.5) and vel[1].limit == -0.5
    assert vel[1].ratio == pytest.approx(3.0)
    assert rep.max_ratio("velocity") == pytest.approx(3.0)
    text = rep.summary()
    assert "2 violation(s)" in text and "velocity of joint 0 is -1.5 at t=1.5 s" in text
    assert str(rep) == text


def test_position_bounds_find_the_overshoot() -> None:
    traj = cubic_spline([0.0, 1.0, 2.0, 3.0], [0.0, 1.0, 1.0, 0.0])
    peak = float(traj.evaluate(1.5))
    assert peak > 1.0  # the cubic overshoots between the two equal knots
    rep = check_limits(traj, Limits(min_position=-1.0, max_position=1.0))
    (v,) = rep.violations
    assert v.quantity == "position" and v.time == pytest.approx(1.5)
    assert v.value == pytest.approx(peak, rel=1e-14) and v.limit == 1.0
    with pytest.raises(InfeasibleLimitsError, match="position limits are crossed by the path"):
        scale_to_limits(traj, Limits(max_velocity=1.0, min_position=-1.0, max_position=1.0))


def test_check_limits_rejects_bad_arguments() -> None:
    traj = cubic_spline([0.0, 1.0], [0.0, 1.0])
    with pytest.raises(LimitsError, match="`limits` must be a splinetraj.Limits; got dict"):
        check_limits(traj, {"max_velocity": 1.0})  # type: ignore[arg-type]
    with pytest.raises(InputError, match="`trajectory` must be a splinetraj.Trajectory"):
        check_limits([0.0, 1.0], Limits(max_velocity=1.0))  # type: ignore[arg-type]
    with pytest.raises(InputError, match="`rtol` must be >= 0"):
        check_limits(traj, Limits(max_velocity=1.0), rtol=-1.0)
    with pytest.raises(LimitsError, match="given for 2 joints but the trajectory has 1"):
        check_limits(traj, Limits(max_velocity=[1.0, 1.0]))


# ------------------------------------------------------------------ scaling laws
@pytest.mark.parametrize("k", [0.25, 1.0, 3.7])
def test_scaling_laws_of_the_extremes(k: float) -> None:
    rng = np.random.default_rng(5)
    t = np.cumsum(rng.uniform(0.1, 1.0, 5)) + 2.0
    traj = cubic_spline(t, rng.uniform(-1, 1, (5, 3)), start_acceleration=0.0,
                        end_acceleration=0.0)
    lim = Limits(max_velocity=1.0, max_acceleration=1.0, max_jerk=1.0,
                 min_position=-5.0, max_position=5.0)
    a, b = check_limits(traj, lim), check_limits(traj.time_scaled(k), lim)
    for r, name in enumerate(("position", "velocity", "acceleration", "jerk")):
        ea, eb = a.extremes[name], b.extremes[name]
        np.testing.assert_allclose(eb.max_value, ea.max_value / k**r, rtol=1e-12, atol=1e-13)
        np.testing.assert_allclose(eb.min_value, ea.min_value / k**r, rtol=1e-12, atol=1e-13)
        if r:
            np.testing.assert_allclose(b.ratios[name], a.ratios[name] / k**r, rtol=1e-12,
                                       atol=1e-13)


def test_uniform_factor_is_the_exact_smallest() -> None:
    rng = np.random.default_rng(8)
    t = np.cumsum(rng.uniform(0.1, 1.0, 6))
    traj = cubic_spline(t, rng.uniform(-1, 1, (6, 2)))
    lim = Limits(max_velocity=[0.7, 1.1], max_acceleration=2.0, max_jerk=[9.0, 30.0])
    rep = check_limits(traj, lim)
    expected = max(rep.max_ratio("velocity"), rep.max_ratio("acceleration") ** 0.5,
                   rep.max_ratio("jerk") ** (1 / 3))
    out = scale_to_limits(traj, lim)
    k = out.info["limits_scaling"]["factor"]
    assert k == pytest.approx(expected, rel=1e-14)
    assert out.duration == pytest.approx(k * traj.duration, rel=1e-14)
    after = check_limits(out, lim)
    assert after.ok
    assert after.max_ratio() == pytest.approx(1.0, abs=1e-12)  # one limit is active
    # slightly faster violates
    assert not check_limits(traj.time_scaled(k * (1 - 1e-9)), lim).ok
    # shrink=False never speeds up a slow trajectory
    slow = traj.time_scaled(10 * k)
    assert scale_to_limits(slow, lim, shrink=False).duration == slow.duration
    assert scale_to_limits(slow, lim).duration == slow.duration  # the default (issue 16)
    assert scale_to_limits(slow, lim, shrink=True).duration == pytest.approx(
        out.duration, rel=1e-12)


def test_uniform_works_for_any_trajectory_and_keeps_the_path() -> None:
    traj = mixed_trajectory()
    lim = Limits(max_velocity=1.0, max_acceleration=5.0)
    out = scale_to_limits(traj, lim)
    k = out.info["limits_scaling"]["factor"]
    assert check_limits(out, lim).ok
    assert sampled_ok(out, lim)[0]
    u = np.linspace(0.0, 1.0, 50)
    np.testing.assert_allclose(out.evaluate(out.t_start + u * out.duration),
                               traj.evaluate(traj.t_start + u * traj.duration), atol=1e-12)
    assert out.duration == pytest.approx(k * traj.duration)


def test_still_trajectory_is_returned_unchanged() -> None:
    traj = cubic_spline([0.0, 1.0, 2.0], [[1.0, 2.0]] * 3)
    out = scale_to_limits(traj, Limits(max_velocity=1.0))
    assert out.duration == traj.duration and out.info["limits_scaling"]["factor"] == 1.0


# ------------------------------------------------------------------ per interval
def test_per_interval_stretches_only_what_needs_it() -> None:
    # a fast jump in the middle interval; the others are slow and far from the limits
    t = [0.0, 4.0, 8.0, 8.5, 12.5, 16.5]
    q = [0.0, 0.2, 0.4, 1.4, 1.6, 1.8]
    traj = cubic_spline(t, q)
    lim = Limits(max_velocity=1.0, max_acceleration=3.0)
    before = check_limits(traj, lim)
    assert not before.ok
    out = scale_to_limits(traj, lim, method="per_interval")
    info = out.info["limits_scaling"]
    h0, h1 = np.diff(t), np.diff(out.knot_times)
    assert check_limits(out, lim).ok and sampled_ok(out, lim)[0]
    never = ~np.array(info["ever_violated"])
    assert never.any()
    assert np.all(np.array(info["interval_factors"])[never] == 1.0)  # exactly
    np.testing.assert_allclose(h1[never], h0[never], rtol=1e-14)
    assert np.all(h1 >= h0 * (1 - 1e-15))
    first = int(np.argmax(~never))  # knots before the first stretched interval keep their bits
    assert np.array_equal(out.knot_times[: first + 1], np.array(t)[: first + 1])
    assert info["stretched"] == (np.array(info["interval_factors"]) > 1.0).tolist()
    assert info["stretched"] == [False, False, True, False, False]
    assert info["converged"]
    # the stretched intervals are tight: each has a limit within the tolerance
    assert check_limits(out, lim).max_ratio() >= 1 - info["tolerance"]
    np.testing.assert_allclose(out.knot_positions, q, atol=1e-13)
    assert out.info["producer"] == "cubic_spline"
    # shorter than stretching everything uniformly
    assert out.duration < scale_to_limits(traj, lim, shrink=False).duration


def test_per_interval_repairs_a_timing_the_fixed_point_leaves_short() -> None:
    """Found by hypothesis: quintic ends with zero end accelerations and an asymmetric
    velocity limit. The fixed point ends 1-10 % short; stretching the free intervals by
    the needed factor is not enough (the first interval's peak falls slowly with its
    length), so the repair iterates (secant on the needed factor) to a feasible timing."""
    t = [0.0, 1.35114968, 2.09764341, 2.99708187, 4.01555315, 4.93851674]
    q = [0.79394559, -0.21435774, 0.25939988, -0.58059246, -0.77666797, -0.58658046]
    traj = cubic_spline(t, q, start_acceleration=0.0, end_acceleration=0.0)
    lim = Limits(max_velocity=[0.91414989], max_acceleration=[12.28761169],
                 min_velocity=[-0.67717586])
    out = scale_to_limits(traj, lim, method="per_interval")
    assert check_limits(out, lim).ok and sampled_ok(out, lim)[0]
    info = out.info["limits_scaling"]
    never = ~np.array(info["ever_violated"])
    assert never.any() and np.all(np.array(info["interval_factors"])[never] == 1.0)
    np.testing.assert_allclose(np.diff(out.knot_times)[never], np.diff(t)[never], rtol=1e-14)
    # (differences of knot times near 10 s carry ~2e-15 s of rounding)
    assert np.all(np.diff(out.knot_times) >= np.diff(t) * (1 - 1e-14))


def test_per_interval_with_shrink_reaches_every_interval_at_a_limit() -> None:
    rng = np.random.default_rng(2)
    q = rng.uniform(-2.0, 2.0, (7, 7))
    traj = cubic_spline(np.arange(7.0), q)
    out = scale_to_limits(traj, PANDA, method="per_interval", shrink=True)
    info = out.info["limits_scaling"]
    assert info["converged"] and check_limits(out, PANDA).ok
    assert sampled_ok(out, PANDA)[0]
    rep = check_limits(out, PANDA)
    seg_ratio = np.maximum.reduce([
        rep.ratios["velocity"].max(axis=1),
        np.sqrt(rep.ratios["acceleration"].max(axis=1)),
        np.cbrt(rep.ratios["jerk"].max(axis=1)),
    ])
    assert np.all(seg_ratio <= 1.0)
    if not info["polished"]:  # a fixed point: every interval is at one of its limits
        assert np.all(seg_ratio >= 1 - info["tolerance"])
    assert out.duration <= scale_to_limits(traj, PANDA).duration * (1 + 1e-12)
    fixed = scale_to_limits(traj, PANDA, method="per_interval", shrink=True, polish=False)
    assert out.duration <= fixed.duration * (1 + 1e-12)


@pytest.mark.parametrize("method", ["quintic_ends", "extra_knots"])
def test_per_interval_replans_with_the_same_options(method: str) -> None:
    t = np.array([0.0, 0.5, 1.0, 1.5, 2.0])
    q = np.array([[0.0, 1.0], [1.0, 0.0], [0.5, 0.5], [2.0, -1.0], [1.0, 0.0]])
    traj = cubic_spline(t, q, start_velocity=[0.2, 0.0], end_velocity=0.0,
                        start_acceleration=0.0, end_acceleration=0.0,
                        acceleration_method=method)
    lim = Limits(max_velocity=2.0, max_acceleration=[8.0, 6.0], max_jerk=60.0)
    out = scale_to_limits(traj, lim, method="per_interval")
    assert out.method == traj.method
    assert out.info["options"] == traj.info["options"]
    assert check_limits(out, lim).ok and sampled_ok(out, lim)[0]
    np.testing.assert_allclose(out.evaluate(out.t_start, 1), [0.2, 0.0], atol=1e-14)
    np.testing.assert_allclose(out.evaluate(out.t_end, 2), [0.0, 0.0], atol=1e-12)


def test_scalar_joint_trajectories_keep_their_shape() -> None:
    traj = cubic_spline([0.0, 1.0, 2.0, 3.0], [0.0, 2.0, 1.0, 1.5])
    lim = Limits(max_velocity=1.0, max_acceleration=2.0)
    for method in ("uniform", "per_interval"):
        out = scale_to_limits(traj, lim, method=method)
        assert out.scalar_joint and out.evaluate(0.5).shape == ()
        assert check_limits(out, lim).ok and sampled_ok(out, lim)[0]


def test_per_interval_needs_a_replannable_producer() -> None:
    traj = Trajectory.from_polynomials([0.0, 1.0, 2.0], [[0.0, 0.0, 3.0], [3.0, 6.0, -3.0]])
    with pytest.raises(InputError, match=r"cannot be re-planned.*info\['producer'\]=None.*"
                                         r"method='uniform'"):
        scale_to_limits(traj, Limits(max_velocity=1.0), method="per_interval")
    assert check_limits(scale_to_limits(traj, Limits(max_velocity=1.0)),
                        Limits(max_velocity=1.0)).ok


def test_per_interval_refuses_a_trajectory_its_options_do_not_reproduce() -> None:
    traj = cubic_spline([0.0, 1.0, 2.0], [0.0, 1.0, 0.5], start_velocity=0.5)
    with pytest.raises(InputError, match="not reproduced by re-planning"):
        scale_to_limits(traj.time_scaled(2.0), Limits(max_velocity=0.1), method="per_interval")
    # without boundary velocities a time-scaled cubic re-plans to itself
    rest = cubic_spline([0.0, 1.0, 2.0], [0.0, 1.0, 0.5]).time_scaled(0.5)
    out = scale_to_limits(rest, Limits(max_velocity=1.0), method="per_interval")
    assert check_limits(out, Limits(max_velocity=1.0)).ok


def test_per_interval_reports_infeasible_boundary_velocity() -> None:
    traj = cubic_spline([0.0, 1.0, 2.0], [0.0, 1.0, 2.0], start_velocity=3.0)
    with pytest.raises(InfeasibleLimitsError, match="found no timing within the limits"):
        scale_to_limits(traj, Limits(max_velocity=1.0), method="per_interval",
                        max_iterations=30)
    # uniform scaling divides the boundary velocity too, so it can always succeed
    assert check_limits(scale_to_limits(traj, Limits(max_velocity=1.0)),
                        Limits(max_velocity=1.0)).ok


def test_register_replanner_for_a_new_producer() -> None:
    calls = []

    def planner(times: Any, positions: Any, **options: Any) -> Trajectory:
        calls.append(np.asarray(times).copy())
        tr = cubic_spline(times, positions, **options)
        return Trajectory(tr.breakpoints, tr.blocks, tr.segment_block, tr.segment_index,
                          via=tr.via_mask, method="mine",
                          info={"producer": "test_mine", "options": options},
                          scalar_joint=tr.scalar_joint)

    register_replanner("test_mine", planner)
    traj = planner([0.0, 1.0, 2.0], [0.0, 3.0, 0.0])
    out = scale_to_limits(traj, Limits(max_velocity=1.0), method="per_interval")
    assert out.method == "mine" and len(calls) > 2
    assert check_limits(out, Limits(max_velocity=1.0)).ok
    with pytest.raises(InputError, match="`function` must be callable"):
        register_replanner("x", 3)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("kwargs", "err", "match"),
    [
        ({"method": "fast"}, InputError, r"`method` must be one of 'uniform', 'per_interval'"),
        ({"tolerance": 0.7}, InputError, r"`tolerance` must be in \(0, 0.5\)"),
        ({"tolerance": 0.0}, InputError, r"`tolerance` must be > 0"),
        ({"max_iterations": 0}, InputError, r"`max_iterations` must be a positive integer"),
        ({"shrink": "yes"}, InputError, r"`shrink` must be a bool or None"),
        ({"polish": 1}, InputError, r"`polish` must be a bool or None"),
    ],
)
def test_scale_to_limits_rejects_bad_options(kwargs: dict[str, Any], err: type, match: str) -> None:
    traj = cubic_spline([0.0, 1.0], [0.0, 1.0])
    with pytest.raises(err, match=match):
        scale_to_limits(traj, Limits(max_velocity=1.0), **kwargs)


def test_scale_to_limits_needs_a_derivative_limit() -> None:
    traj = cubic_spline([0.0, 1.0], [0.0, 1.0])
    with pytest.raises(LimitsError, match="need at least one of `max_velocity`"):
        scale_to_limits(traj, Limits(min_position=-2.0, max_position=2.0))


# ------------------------------------------------------------------ properties
@st.composite
def problems(draw: Any) -> tuple[np.ndarray, np.ndarray, Limits, dict[str, Any]]:
    n = draw(st.integers(2, 6))
    nj = draw(st.integers(1, 3))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    t = np.concatenate([[0.0], np.cumsum(rng.uniform(0.05, 2.0, n - 1))])
    q = rng.uniform(-1.0, 1.0, (n, nj))
    vmax = rng.uniform(0.5, 3.0, nj)
    lim = Limits(
        max_velocity=vmax,
        min_velocity=-vmax * rng.uniform(0.5, 1.0, nj),
        max_acceleration=rng.uniform(1.0, 20.0, nj),
        max_jerk=draw(st.sampled_from([None, 30.0, 200.0])),
    )
    options = draw(st.sampled_from([
        {}, {"start_acceleration": 0.0, "end_acceleration": 0.0},
        {"start_acceleration": 0.0, "end_acceleration": 0.0, "acceleration_method": "extra_knots"},
    ]))
    return t, q, lim, options


def test_per_interval_refuses_what_stretching_the_violating_interval_cannot_fix() -> None:
    """Quintic ends, two intervals: only interval 1 violates, and no stretch of it
    alone brings it within the limits (stretching interval 0 would), so per_interval
    (which never stretches an interval that does not violate) must refuse. It used to
    return a trajectory beyond the limits: its repair stretched interval 1 until the
    extremes overflowed to NaN, which passed the check (found by hypothesis)."""
    t = np.array([0.0, 0.92704217, 2.85420086])
    q = np.array([[0.27814399], [0.67919599], [0.12974428]])
    lim = Limits(max_velocity=[1.17733708], max_acceleration=[9.99787137],
                 min_velocity=[-0.60070108])
    traj = cubic_spline(t, q, start_acceleration=0.0, end_acceleration=0.0)
    h = np.diff(t)
    for s1 in (1.0, 1.1, 1.3, 1.5, 1.7, 2.0, 4.0, 10.0, 100.0):
        stretched = cubic_spline(np.r_[0.0, np.cumsum(h * [1.0, s1])], q,
                                 start_acceleration=0.0, end_acceleration=0.0)
        assert not check_limits(stretched, lim).ok
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no overflow on the way either
        with pytest.raises(InfeasibleLimitsError, match="try method='uniform'"):
            scale_to_limits(traj, lim, method="per_interval")
    assert check_limits(scale_to_limits(traj, lim, method="uniform"), lim).ok


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(problems(), st.sampled_from(["uniform", "per_interval"]))
def test_scaled_trajectories_meet_every_limit_at_1khz(problem: Any, method: str) -> None:
    t, q, lim, options = problem
    traj = cubic_spline(t, q, **options)
    try:
        out = scale_to_limits(traj, lim, method=method, shrink=method == "uniform")
    except InfeasibleLimitsError as exc:
        # per_interval stretches only intervals that violate; re-planning can couple a
        # violation to an interval that never does (test_per_interval_refuses_...)
        assert method == "per_interval" and "try method='uniform'" in str(exc)
        assert check_limits(scale_to_limits(traj, lim, method="uniform"), lim).ok
        return
    assert check_limits(out, lim).ok
    ok, worst = sampled_ok(out, lim)
    assert ok, worst
    np.testing.assert_allclose(out.knot_positions, q, atol=1e-12)
    if method == "per_interval":
        info = out.info["limits_scaling"]
        h0, h1 = np.diff(t), np.diff(out.knot_times)
        never = ~np.array(info["ever_violated"])
        assert np.all(np.array(info["interval_factors"])[never] == 1.0)
        np.testing.assert_allclose(h1[never], h0[never], rtol=1e-13)
        assert np.all(h1 >= h0 * (1 - 1e-13))
    else:
        assert math.isclose(check_limits(out, lim).max_ratio(), 1.0, abs_tol=1e-12)


# ------------------------------------------------------------------ trigonometric and mixed
trig = pytest.importorskip("splinetraj.trig")


@pytest.mark.parametrize("order", [3, 4])
@pytest.mark.parametrize("optimize_with", ["equal", "actual"])
def test_trig_extremes_bound_dense_samples(order: int, optimize_with: str) -> None:
    rng = np.random.default_rng(order)
    t = np.concatenate([[0.0], np.cumsum(rng.uniform(0.5, 1.5, 5))])
    traj = trig.trig_spline(t, rng.uniform(-1, 1, (6, 2)), order=order,
                            optimize_with=optimize_with)
    rep = check_limits(traj, Limits(max_velocity=1.0, max_acceleration=1.0, max_jerk=1.0,
                                    min_position=-10.0, max_position=10.0))
    for r, name in enumerate(("position", "velocity", "acceleration", "jerk")):
        ext = rep.extremes[name]
        hi, lo = dense_extremes(traj, r, n=100001)
        scale = max(1.0, float(np.abs(hi).max()), float(np.abs(lo).max()))
        assert np.all(ext.max_value.max(axis=0) >= hi - 1e-12 * scale)
        assert np.all(ext.min_value.min(axis=0) <= lo + 1e-12 * scale)
        # 1e5 samples are within ~1e-8 of the true extreme for these smooth segments
        assert np.all(ext.max_value.max(axis=0) <= hi + 1e-7 * scale)
        assert np.all(ext.min_value.min(axis=0) >= lo - 1e-7 * scale)
        assert np.all(ext.accuracy >= 0)


@pytest.mark.parametrize("order", [3, 4])
@pytest.mark.parametrize("method", ["uniform", "per_interval"])
def test_trig_scaled_meets_limits_at_1khz_and_keeps_its_method(order: int, method: str) -> None:
    rng = np.random.default_rng(10 + order)
    t = np.concatenate([[0.0], np.cumsum(rng.uniform(0.3, 1.0, 4))])
    q = rng.uniform(-1, 1, (5, 3))
    traj = trig.trig_spline(t, q, order=order)
    lim = Limits(max_velocity=[1.0, 0.8, 1.2], max_acceleration=4.0, max_jerk=30.0)
    out = scale_to_limits(traj, lim, method=method)
    assert check_limits(out, lim).ok
    ok, worst = sampled_ok(out, lim)
    assert ok, worst
    assert set(out.segment_kinds) == {"trigonometric"}
    assert out.info["producer"] == "trig_spline" and out.info["options"] == traj.info["options"]
    np.testing.assert_allclose(out.knot_positions, q, atol=1e-9)
    if method == "per_interval":
        assert np.all(np.diff(out.knot_times) >= np.diff(t) * (1 - 1e-13))


def test_replanned_mixed_trajectory_scales_uniformly_only() -> None:
    online = pytest.importorskip("splinetraj.online")
    base = cubic_spline([0.0, 2.0, 3.0, 5.0, 8.0], np.radians([120, 60, 80, 120, 0]))
    mixed = online.replace_via_point(base, 2, np.radians(100.0), now=0.5)
    assert "trigonometric" in mixed.segment_kinds and "polynomial" in mixed.segment_kinds
    lim = Limits(max_velocity=0.3, max_acceleration=0.5, max_jerk=2.0)
    out = scale_to_limits(mixed, lim)
    assert check_limits(out, lim).ok and sampled_ok(out, lim)[0]
    assert math.isclose(check_limits(out, lim).max_ratio(), 1.0, rel_tol=1e-9)
    with pytest.raises(InputError, match="'replace_via_point'.*cannot|cannot be re-planned"):
        scale_to_limits(mixed, lim, method="per_interval")


def _random_trig_problem(seed: int, fewest_knots: int) -> tuple[Any, Any, Limits]:
    """Knot times, 2-joint positions and limits drawn from `seed` (up to 5 knots)."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(fewest_knots, 6))
    t = np.concatenate([[0.0], np.cumsum(rng.uniform(0.3, 1.0, n - 1))])
    q = rng.uniform(-1.0, 1.0, (n, 2))
    lim = Limits(max_velocity=rng.uniform(0.5, 2.0, 2), max_acceleration=rng.uniform(2.0, 10.0),
                 max_jerk=rng.uniform(10.0, 100.0))
    return t, q, lim


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 2**32 - 1), st.sampled_from([3, 4]),
       st.sampled_from(["uniform", "per_interval"]))
@example(319225, 3, "per_interval")  # per_interval refuses: its violations are coupled
def test_trig_scaled_meets_every_limit_at_1khz_property(seed: int, order: int,
                                                        method: str) -> None:
    t, q, lim = _random_trig_problem(seed, fewest_knots=2)
    traj = trig.trig_spline(t, q, order=order)
    try:
        out = scale_to_limits(traj, lim, method=method)
    except InfeasibleLimitsError as exc:
        # as in test_scaled_trajectories_meet_every_limit_at_1khz: per_interval stretches
        # only intervals that violate; hypothesis found seed 319225 (order 3, 4 intervals),
        # where stretching them leaves a violation the re-planned knot derivatives carry
        assert method == "per_interval" and "try method='uniform'" in str(exc)
        assert check_limits(scale_to_limits(traj, lim, method="uniform"), lim).ok
        return
    assert check_limits(out, lim).ok
    ok, worst = sampled_ok(out, lim)
    assert ok, worst


# ------------------------------------------------------------------ the local optimisation (polish)
def _sets(n_points: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.uniform(-2.0, 2.0, (n_points, 7))


def test_usage_points_reproduce_the_extremes_and_their_first_order_change() -> None:
    from splinetraj.limits.per_interval import _usage_at, _usage_points, _usage_vector

    q = _sets(6, 5)
    t = np.concatenate([[0.0], np.cumsum(np.random.default_rng(1).uniform(0.5, 1.5, 5))])
    make = lambda tt: cubic_spline(tt, q, start_acceleration=0.0, end_acceleration=0.0)  # noqa: E731
    traj = make(t)
    u, pts = _usage_points(traj, PANDA)
    np.testing.assert_allclose(_usage_at(traj, pts), u, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(u, _usage_vector(traj, PANDA), rtol=0, atol=0)
    # envelope theorem: the change at the fixed points equals the change of the
    # extremes to first order (oracle: the re-searched extremes, central differences)
    i, e = 2, 1e-6
    hp, hm = np.diff(t), np.diff(t)
    hp[i] *= np.exp(e)
    hm[i] *= np.exp(-e)
    cum = lambda h: np.concatenate([[0.0], np.cumsum(h)])  # noqa: E731
    d_full = (_usage_vector(make(cum(hp)), PANDA) - _usage_vector(make(cum(hm)), PANDA)) / (2 * e)
    d_pts = (_usage_at(make(cum(hp)), pts) - _usage_at(make(cum(hm)), pts)) / (2 * e)
    big = u > 0.1  # entries whose extreme is not at a tie between candidates
    np.testing.assert_allclose(d_pts[big], d_full[big], rtol=1e-4, atol=1e-6)


@pytest.mark.parametrize("options", [{}, {"start_acceleration": 0.0, "end_acceleration": 0.0}])
def test_polish_is_never_longer_than_the_fixed_point_or_uniform(options: dict[str, Any]) -> None:
    q = _sets(6, 7)
    traj = cubic_spline(np.arange(6.0), q, **options)
    fixed = scale_to_limits(traj, PANDA, method="per_interval", shrink=True, polish=False)
    out = scale_to_limits(traj, PANDA, method="per_interval", shrink=True)
    info = out.info["limits_scaling"]
    assert check_limits(out, PANDA).ok and sampled_ok(out, PANDA)[0]
    assert info["fixed_point_duration"] is not None
    assert out.duration <= info["fixed_point_duration"] * (1 + 1e-12)
    assert out.duration <= fixed.duration * (1 + 1e-12)
    assert out.duration <= scale_to_limits(traj, PANDA).duration * (1 + 1e-12)
    assert info["polish_replans"] > 0
    np.testing.assert_allclose(out.knot_positions, q, atol=1e-12)


def test_polish_finds_the_optimum_where_the_fixed_point_stalls() -> None:
    # a named hard case: at the shortest timing one interval is below its own
    # limits (shortening it would push its neighbour over), so the fixed point
    # "every interval at a limit" does not exist and the iteration stalls; the
    # constrained local optimisation finds a timing >= 10 % shorter
    rng = np.random.default_rng(2051)
    lo = np.array([-2.9, -1.7, -2.9, -3.0, -2.9, -0.0, -2.9]) * 0.9
    hi = np.array([2.9, 1.7, 2.9, -0.1, 2.9, 3.7, 2.9]) * 0.9
    q = rng.uniform(lo, hi, (5, 7))
    traj = cubic_spline(np.arange(5.0), q, start_acceleration=0.0, end_acceleration=0.0)
    fixed = scale_to_limits(traj, PANDA, method="per_interval", shrink=True, polish=False)
    out = scale_to_limits(traj, PANDA, method="per_interval", shrink=True)
    assert not fixed.info["limits_scaling"]["converged"]
    assert out.info["limits_scaling"]["polished"]
    assert out.duration <= 0.9 * fixed.duration
    rep = check_limits(out, PANDA)
    assert rep.ok and sampled_ok(out, PANDA)[0]
    own = np.maximum.reduce([rep.ratios["velocity"].max(axis=1),
                             np.sqrt(rep.ratios["acceleration"].max(axis=1)),
                             np.cbrt(rep.ratios["jerk"].max(axis=1))])
    assert own.max() == pytest.approx(1.0, rel=1e-9) and own.min() < 0.9


def test_tighten_brings_a_rest_to_rest_timing_to_its_limit() -> None:
    q = _sets(4, 3)
    traj = cubic_spline(np.arange(4.0), q)
    out = scale_to_limits(traj, PANDA, method="per_interval", shrink=True, polish=False,
                          tolerance=0.05)
    # the fixed point stops within 5 % of the limits; the final common factor
    # (exact for a rest-to-rest spline) puts the tightest limit at 1
    assert out.info["limits_scaling"]["tightened"]
    assert out.duration < out.info["limits_scaling"]["fixed_point_duration"]
    rep = check_limits(out, PANDA)
    tightest = max(rep.max_ratio("velocity"), math.sqrt(rep.max_ratio("acceleration")),
                   math.cbrt(rep.max_ratio("jerk")))
    assert rep.ok and math.isclose(tightest, 1.0, rel_tol=1e-11)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(problems())
def test_polished_per_interval_meets_limits_and_beats_its_start(problem: Any) -> None:
    t, q, lim, options = problem
    traj = cubic_spline(t, q, **options)
    out = scale_to_limits(traj, lim, method="per_interval", shrink=True, polish=True)
    fixed = scale_to_limits(traj, lim, method="per_interval", shrink=True, polish=False)
    assert out.duration <= fixed.duration * (1 + 1e-12)
    assert check_limits(out, lim).ok
    ok, worst = sampled_ok(out, lim)
    assert ok, worst
    fixed = out.info["limits_scaling"]["fixed_point_duration"]
    if fixed is not None:
        assert out.duration <= fixed * (1 + 1e-12)
    assert out.duration <= scale_to_limits(traj, lim).duration * (1 + 1e-12)
    np.testing.assert_allclose(out.knot_positions, q, atol=1e-12)


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 2**32 - 1), st.sampled_from(["equal", "actual"]))
@example(9702241, "equal")  # the fixed point ran out of re-plans 0.6 % short (now repaired)
@example(46984, "equal")  # the uniform start missed by rounding (issue 12)
def test_polished_trig_meets_limits_at_1khz(seed: int, optimize_with: str) -> None:
    t, q, lim = _random_trig_problem(seed, fewest_knots=3)
    traj = trig.trig_spline(t, q, order=4, optimize_with=optimize_with)
    out = scale_to_limits(traj, lim, method="per_interval", shrink=True)
    fixed = scale_to_limits(traj, lim, method="per_interval", shrink=True, polish=False)
    assert out.duration <= fixed.duration * (1 + 1e-12)
    assert check_limits(out, lim).ok
    ok, worst = sampled_ok(out, lim)
    assert ok, worst
    info = out.info["limits_scaling"]
    assert out.duration <= info["fixed_point_duration"] * (1 + 1e-12)
    assert out.duration <= scale_to_limits(traj, lim).duration * (1 + 1e-12)


@pytest.mark.parametrize("max_iterations", [1, 2, 3])
def test_shrink_is_never_longer_than_uniform_when_the_start_misses_by_its_bound(
        max_iterations: int) -> None:
    """Issue 12: re-planned at uniform scaling's timing, this trig spline's needed
    factor is 1 + 1e-8 (the sampled extremes' accuracy bound jumps), so the search did
    not count its start as feasible and returned a timing 9.4e-9 longer than uniform
    scaling's; the uniform fallback (padded by ulps until it meets the limits) bounds it."""
    t, q, lim = _random_trig_problem(9702241, fewest_knots=3)
    traj = trig.trig_spline(t, q, order=4, optimize_with="equal")
    uniform = scale_to_limits(traj, lim, shrink=True)
    out = scale_to_limits(traj, lim, method="per_interval", shrink=True,
                          max_iterations=max_iterations, polish=False)
    assert check_limits(out, lim).ok
    assert out.duration <= uniform.duration * (1 + 1e-12)


def test_polish_without_shrink_keeps_the_untouched_intervals() -> None:
    # two fast jumps separated by a slow interval: several free intervals, so the polish
    # runs, bounded below by the original lengths; never-violated intervals keep their bits
    t = [0.0, 4.0, 8.0, 8.5, 12.5, 16.5, 20.5, 21.0, 25.0, 29.0]
    q = [0.0, 0.2, 0.4, 1.4, 1.6, 1.8, 2.0, 1.0, 0.8, 0.6]
    traj = cubic_spline(t, q)
    lim = Limits(max_velocity=1.0, max_acceleration=3.0)
    out = scale_to_limits(traj, lim, method="per_interval")
    fixed = scale_to_limits(traj, lim, method="per_interval", polish=False)
    info = out.info["limits_scaling"]
    never = ~np.array(info["ever_violated"])
    assert info["ever_violated"][4] is False and never[0] and never[-1]
    assert int((~never).sum()) >= 2 and info["polish_replans"] > 0
    h0, h1 = np.diff(t), np.diff(out.knot_times)
    assert np.all(np.array(info["interval_factors"])[never] == 1.0)
    np.testing.assert_allclose(h1[never], h0[never], rtol=1e-14)
    assert np.all(h1 >= h0 * (1 - 1e-15))
    assert np.array_equal(out.knot_times[:2], np.array(t)[:2])
    assert out.duration <= fixed.duration * (1 + 1e-12)
    assert check_limits(out, lim).ok and sampled_ok(out, lim)[0]
