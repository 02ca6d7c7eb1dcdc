"""Tests of splinetraj.trig: trigonometric segments (Definition 1) and trig_spline.

Oracles: the raw basis of eq (5) solved in 50-digit arithmetic (mpmath), finite
differences, dense Gauss-Legendre quadrature, scipy's CubicSpline-free checks of
continuity. Tolerances are relative to the data's scale: derivative r is
compared after multiplying by ``(h/2)**r`` and dividing by the largest scaled
datum of the segment.
"""

from __future__ import annotations

import json
import math

import mpmath
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from splinetraj import cubic_spline, trig_segments, trig_spline
from splinetraj._quadrature import gauss_legendre
from splinetraj.exceptions import IllConditionedError, InputError
from splinetraj.knots import min_jerk_derivatives
from splinetraj.trajectory import Trajectory
from splinetraj.trig import ACCURACY, TrigonometricBlock, default_time_scale, theta_limits
from splinetraj.trig._gram_kernels import _nb_grams
from splinetraj.trig.block import _quadrature_size, _segment_grams

EXAMPLE_Q = np.array([120.0, 60.0, 80.0, 120.0, 0.0])  # degrees, the paper's Section 3


def _scaled_error(traj: Trajectory, kd: np.ndarray, times: np.ndarray, m: int) -> float:
    """Largest error of the knot constraints, relative to the data's scale."""
    worst = 0.0
    for i in range(times.size - 1):
        half = 0.5 * (times[i + 1] - times[i])
        sc = half ** np.arange(m)
        data = np.concatenate([kd[i] * sc[:, None], kd[i + 1] * sc[:, None]])
        scale = max(np.abs(data).max(), 1e-300)
        for r in range(m):
            left = traj.one_sided(times[i], r, side="right")
            right = traj.one_sided(times[i + 1], r, side="left")
            err = max(np.abs(left - kd[i, r]).max(), np.abs(right - kd[i + 1, r]).max())
            worst = max(worst, err * sc[r] / scale)
    return worst


def _raw_oracle(m: int, theta: float, left: np.ndarray, right: np.ndarray, taus):
    """Eq (5) in the raw basis, solved with 50 digits; values at normalised `taus`."""
    mpmath.mp.dps = 50
    th = mpmath.mpf(theta)
    gamma = th / 2

    def basis_derivative(k: int, r: int, tau):
        # k = 0: 1; 2j-1: cos j tau; 2j: sin j tau (j < m); 2m-1: sin m (tau - gamma)
        if k == 0:
            return mpmath.mpf(1) if r == 0 else mpmath.mpf(0)
        if k == 2 * m - 1:
            return m**r * mpmath.sin(m * (tau - gamma) + r * mpmath.pi / 2)
        j = (k + 1) // 2
        phase = 0 if k % 2 else -mpmath.pi / 2  # cos, or sin = cos(x - pi/2)
        return j**r * mpmath.cos(j * tau + phase + r * mpmath.pi / 2)

    rows = []
    rhs = []
    for tau, data in ((mpmath.mpf(0), left), (th, right)):
        for r in range(m):
            rows.append([basis_derivative(k, r, tau) for k in range(2 * m)])
            rhs.append(mpmath.mpf(float(data[r])))
    coef = mpmath.lu_solve(mpmath.matrix(rows), mpmath.matrix(rhs))
    return [
        float(sum(coef[k] * basis_derivative(k, 0, mpmath.mpf(float(tau))) for k in range(2 * m)))
        for tau in taus
    ]


def _jump_error(traj: Trajectory, kd: np.ndarray, times: np.ndarray, m: int) -> float:
    """Largest jump of derivatives 0..m-1 at interior knots, relative to the scale of
    the data of the two adjacent segments (in their own units ``(h/2)**r``)."""
    worst = 0.0
    for i in range(1, times.size - 1):
        allowed = np.zeros(m)
        for a, b in ((i - 1, i), (i, i + 1)):
            half = 0.5 * (times[b] - times[a])
            sc = half ** np.arange(m)
            scale = max(np.abs(kd[a] * sc[:, None]).max(), np.abs(kd[b] * sc[:, None]).max())
            allowed += scale / sc
        for r in range(m):
            jump = traj.one_sided(times[i], r, "left") - traj.one_sided(times[i], r, "right")
            worst = max(worst, float(np.abs(jump).max() / allowed[r]))
    return worst


#: Measured accuracy of the knot constraints per order (docs/trig.md), with margin.
TOL = {2: 1e-13, 3: 1e-13, 4: 1e-12, 5: 1e-11, 6: 1e-10}


# ----------------------------------------------------------------------- segments
@pytest.mark.parametrize("m", [2, 3, 4, 5, 6])
@pytest.mark.parametrize("theta", [0.05, 0.1, math.pi / 4, 2.0, 3.5, 5.0])
def test_segment_matches_raw_basis_in_high_precision(m: int, theta: float) -> None:
    if theta > theta_limits(m)[1]:
        pytest.skip("beyond the order's accuracy limit")
    rng = np.random.default_rng(m * 100 + int(theta * 10))
    s = 0.7  # rad/s
    h = theta / s
    scale = (h / 2) ** -np.arange(m)  # O(1) data in scaled units
    kd = np.stack([rng.standard_normal(m) * scale, rng.standard_normal(m) * scale])
    traj = trig_segments([0.0, h], kd, order=m, time_scale=s)
    taus = np.linspace(0.0, theta, 9)
    per_rad = s ** -np.arange(m)  # d^r/dtau^r = s**-r d^r/dt^r
    want = np.array(_raw_oracle(m, theta, kd[0] * per_rad, kd[1] * per_rad, taus))
    got = traj.evaluate(taus / s)
    assert np.abs(got - want).max() <= 1e-11 * max(np.abs(want).max(), 1.0)


@pytest.mark.parametrize("m", [2, 3, 4])
@pytest.mark.parametrize("theta", [0.05, 0.1, 0.5, math.pi / 4, 2.0, math.pi, 4.0, 5.0, 1.9 * math.pi])
def test_constraints_reproduced_over_theta_range(m: int, theta: float) -> None:
    """The issue's target: 1e-9 relative over theta in [0.1, 1.9 pi] for m <= 4."""
    rng = np.random.default_rng(7)
    s = 2.0
    h = theta / s
    sc = (h / 2) ** -np.arange(m)
    worst = 0.0
    for _ in range(5):
        kd = rng.standard_normal((2, m, 3)) * sc[None, :, None]
        traj = trig_segments([1.0, 1.0 + h], kd, order=m, time_scale=s)
        worst = max(worst, _scaled_error(traj, kd, np.array([1.0, 1.0 + h]), m))
    assert worst <= ACCURACY


@pytest.mark.parametrize("m", [2, 3, 4, 5, 6])
def test_constraints_continuity_and_finite_differences(m: int) -> None:
    rng = np.random.default_rng(m)
    times = np.cumsum(np.r_[0.0, rng.uniform(0.2, 2.0, 6)])
    kd = rng.standard_normal((7, m, 2)) * 10
    traj = trig_segments(times, kd, order=m)
    assert traj.method == f"trig{m}"
    assert _scaled_error(traj, kd, times, m) <= TOL[m]
    # continuity of derivatives 0..m-1 at interior knots, relative to the data's scale
    assert _jump_error(traj, kd, times, m) <= TOL[m]
    # derivatives 1..m+1 against central differences inside the segments
    x = np.sort(rng.uniform(times[0] + 0.01, times[-1] - 0.01, 40))
    step = 1e-5
    for r in range(m + 1):
        fd = (traj.evaluate(x + step, r) - traj.evaluate(x - step, r)) / (2 * step)
        exact = traj.evaluate(x, r + 1)
        assert np.abs(fd - exact).max() <= 1e-6 * (np.abs(exact).max() + 1.0)


def test_state_matches_evaluate_all() -> None:
    rng = np.random.default_rng(3)
    times = np.array([0.0, 0.5, 2.0, 2.5])
    kd = rng.standard_normal((4, 4, 7))
    traj = trig_segments(times, kd, order=4, time_scale=2.5)  # theta up to 3.75 (> pi)
    for t in [0.0, 0.3, 0.5, 1.7, 2.5]:
        st_ = traj.state(t, 5)
        ev = np.array(traj.evaluate_all(t, 5))
        assert np.allclose(st_, ev, rtol=1e-12, atol=1e-10)


def test_one_joint_shapes_and_equal_intervals() -> None:
    kd = np.zeros((3, 3))
    kd[:, 0] = [0.0, 2.0, 1.0]
    traj = trig_segments([0, 1, 2], kd, order=3)
    assert traj.scalar_joint and traj.evaluate([0.0, 1.5]).shape == (2,)
    assert traj.info["time_scale"] == pytest.approx(2 * math.pi / 6)
    assert np.allclose(traj.evaluate([0.0, 1.0, 2.0]), [0.0, 2.0, 1.0], atol=1e-14)


# ------------------------------------------------------------------ block protocol
def _block(traj: Trajectory) -> TrigonometricBlock:
    (blk,) = traj._blocks
    assert isinstance(blk, TrigonometricBlock)
    return blk


def test_save_load_round_trip_is_bit_identical() -> None:
    rng = np.random.default_rng(11)
    traj = trig_spline(np.cumsum(np.r_[0, rng.uniform(0.5, 2, 5)]), rng.standard_normal((6, 3)))
    back = Trajectory.from_json(traj.to_json())
    x = np.linspace(traj.t_start, traj.t_end, 333)
    for a, b in zip(traj.evaluate_all(x, 4), back.evaluate_all(x, 4), strict=True):
        assert np.array_equal(a, b)
    assert np.array_equal(traj.state(1.234, 3), back.state(1.234, 3))
    assert back.method == "trig4"


def test_take_concatenate_and_cut_are_bit_identical() -> None:
    rng = np.random.default_rng(5)
    t4 = np.array([0.0, 1.0, 2.5, 3.0])
    a = trig_segments(t4, rng.standard_normal((4, 4, 2)), order=4)
    b = trig_segments([3.0, 4.0, 6.0], rng.standard_normal((3, 3, 2)), order=3)
    ba, bb = _block(a), _block(b)
    merged = TrigonometricBlock.concatenate([ba, bb])  # pads order 3 to 4
    assert merged.n_segments == 5 and merged.order.tolist() == [4, 4, 4, 3, 3]
    rng_x = rng.uniform(0, 1, 50)
    for src, off in ((ba, 0), (bb, 3)):
        for i in range(src.n_segments):
            seg = np.full(50, i, dtype=np.intp)
            one = src.evaluate(seg, rng_x, [0, 1, 2, 3])
            two = merged.evaluate(seg + off, rng_x, [0, 1, 2, 3])
            three = src.take([i]).evaluate(np.zeros(50, dtype=np.intp), rng_x, [0, 1, 2, 3])
            for u, v, w in zip(one, two, three, strict=True):
                assert np.array_equal(u, v) and np.array_equal(u, w)
    # a segment cut short (new breakpoint inside it) evaluates exactly as before
    cut = Trajectory(
        [0.0, 1.0, 1.7], a.blocks, a.segment_block[:2], a.segment_index[:2],
        via=[True, True, False], method="cut",
    )
    x = np.linspace(0.0, 1.7, 101)
    assert np.array_equal(cut.evaluate(x, 2), a.evaluate(x, 2))
    # the one-pass path (locate + evaluate) and the grouped path agree bit for bit
    seg = np.clip(np.searchsorted(t4, x, side="right") - 1, 0, 2)
    grouped = ba.evaluate(seg, x - t4[seg], [0, 1, 3])
    fused, bad = ba.evaluate_times(t4, x, [0, 1, 3])
    assert bad == -1
    for u, v in zip(grouped, fused, strict=True):
        assert np.array_equal(u, v)
    assert np.array_equal(ba.state_at(t4, 1.2, 3), ba.state(1, 1.2 - 1.0, 3))
    assert ba.state_at(t4, 3.5, 3).shape == (0, 2)


def test_time_scaled_block() -> None:
    rng = np.random.default_rng(2)
    traj = trig_segments([0.0, 1.0, 3.0], rng.standard_normal((3, 4, 1)), order=4)
    slow = traj.time_scaled(2.0)
    x = np.linspace(0.0, 3.0, 31)
    for r in range(4):
        assert np.allclose(slow.evaluate(2 * x, r), traj.evaluate(x, r) / 2.0**r, rtol=1e-12,
                           atol=1e-12)


def test_block_rejects_malformed_data() -> None:
    with pytest.raises(ValueError, match="coefficients must be"):
        TrigonometricBlock([1.0], [1.0], [2], np.zeros((1, 3, 1)))
    with pytest.raises(ValueError, match="theta must lie"):
        TrigonometricBlock([7.0], [1.0], [2], np.zeros((1, 4, 1)))


# -------------------------------------------------------------------- quadrature
@pytest.mark.parametrize("m", [2, 4, 6])
@pytest.mark.parametrize("theta", [0.1, 1.0, 3.0, 4.4])
def test_gram_quadrature_is_exact_to_rounding(m: int, theta: float) -> None:
    ref = np.empty((1, 2 * m, 2 * m))
    glx, glw = gauss_legendre(3 * _quadrature_size(m, theta))
    _nb_grams(m, 3, np.array([theta]), glx, glw, ref)
    got = _segment_grams(m, 3, np.array([theta]))
    assert np.abs(got - ref).max() <= 1e-13 * np.abs(ref).max()


def test_cost_exact_against_dense_quadrature() -> None:
    rng = np.random.default_rng(8)
    times = np.cumsum(np.r_[0.0, rng.uniform(0.3, 3.0, 5)])
    q = rng.standard_normal((6, 2)) * 30
    for objective, p in (("min_jerk", 3), ("min_acceleration", 2)):
        traj = trig_spline(times, q, objective=objective)
        x, w = np.polynomial.legendre.leggauss(80)
        dense = np.zeros(2)
        for a, b in zip(times[:-1], times[1:], strict=True):
            tt = 0.5 * (b - a) * (x + 1) + a
            dense += 0.5 * (b - a) * (w[:, None] * traj.evaluate(tt, p) ** 2).sum(axis=0)
        assert np.allclose(traj.info["cost"], dense, rtol=1e-11)


# ------------------------------------------------------------------- trig_spline
def test_example_one_sanity() -> None:
    """The paper's Example I: q = [120, 60, 80, 120, 0] deg, h = 2 s each, rest to rest."""
    t = [0.0, 2.0, 4.0, 6.0, 8.0]
    tr4 = trig_spline(t, EXAMPLE_Q)
    tr3 = trig_spline(t, EXAMPLE_Q, order=3, optimize_order=4)
    cub = cubic_spline(t, EXAMPLE_Q)
    assert tr4.info["time_scale"] == pytest.approx(math.pi / 8)  # theta = pi/4, eq (7)
    assert np.allclose(tr4.evaluate(t), EXAMPLE_Q, atol=1e-12)
    assert np.allclose(tr4.state(0.0)[1:], 0.0, atol=1e-12)
    assert np.allclose(tr4.state(8.0)[1:], 0.0, atol=1e-10)
    # the order-3 spline uses the velocities and accelerations of the order-4 optimum
    assert np.array_equal(tr3.info["knot_derivatives"], tr4.info["knot_derivatives"][:, :3])
    x = np.linspace(0, 8, 8001)
    # Section 3: the cubic overshoots less than both trigonometric splines
    def overshoot(tr: Trajectory) -> float:
        y = tr.evaluate(x)
        return float(max(y.max() - 120.0, 0.0 - y.min()))

    assert overshoot(cub) < overshoot(tr3) and overshoot(cub) < overshoot(tr4)
    # equal intervals: 'equal' and 'actual' coincide
    act = trig_spline(t, EXAMPLE_Q, optimize_with="actual")
    assert np.allclose(act.info["knot_derivatives"], tr4.info["knot_derivatives"], atol=1e-9)
    # magnitudes seen in the paper's figures 2-4 (tens of deg/s, ~1e2 deg/s^2)
    assert 20 < np.abs(tr4.evaluate(x, 1)).max() < 150
    assert 50 < np.abs(tr4.evaluate(x, 2)).max() < 300


def test_example_two_equal_beats_actual_on_overshoot() -> None:
    """Section 3, Examples II/III (h = [1, 3, 5, 1]): optimising with the actual
    intervals gives huge overshoots, treating them as equal does not."""
    t = np.r_[0.0, np.cumsum([1.0, 3.0, 5.0, 1.0])]
    x = np.linspace(0, 10, 20001)
    over = {}
    for mode in ("equal", "actual"):
        y = trig_spline(t, EXAMPLE_Q, optimize_with=mode).evaluate(x)
        over[mode] = max(y.max() - 120.0, -y.min())
    assert over["equal"] < 50 < 300 < over["actual"]


def test_info_options_replan_and_json() -> None:
    rng = np.random.default_rng(4)
    t = np.cumsum(np.r_[0, rng.uniform(0.5, 1.5, 4)])
    q = rng.standard_normal((5, 2))
    traj = trig_spline(t, q, order=3, optimize_order=4, start_derivatives=[[1.0, 0.0], [0.0, 0.0]])
    info = traj.info
    assert info["producer"] == "trig_spline"
    assert info["knot_derivatives"].shape == (5, 3, 2) and info["cost"].shape == (2,)
    json.dumps(info["options"])
    again = trig_spline(t, q, **info["options"])
    assert np.array_equal(again.evaluate(t), traj.evaluate(t))
    assert np.allclose(traj.state(t[0])[1], [1.0, 0.0])


def test_given_derivatives_and_per_joint_ends() -> None:
    rng = np.random.default_rng(9)
    t = np.array([0.0, 1.0, 2.0, 4.0])
    q = rng.standard_normal((4, 2))
    d = rng.standard_normal((4, 3, 2))
    traj = trig_spline(t, q, 4, d)
    for r in (1, 2, 3):
        assert np.allclose(traj.one_sided(t[:-1], r, "right"), d[:-1, r - 1], atol=1e-11)
    ends = trig_spline(t, q, 4, start_derivatives=[[1.0, -1.0], [0, 0], [0, 0]],
                       end_derivatives=[0.5, 0.0, 0.0])
    assert np.allclose(ends.state(0.0)[1], [1.0, -1.0], atol=1e-12)
    assert np.allclose(ends.state(4.0)[1], [0.5, 0.5], atol=1e-10)


def test_direct_order_three_optimum_differs_from_papers_procedure() -> None:
    t = np.r_[0.0, np.cumsum([2.0, 1.0, 2.0, 3.0])]
    direct = trig_spline(t, EXAMPLE_Q, order=3)
    paper = trig_spline(t, EXAMPLE_Q, order=3, optimize_order=4)
    kd4, _ = min_jerk_derivatives(t, EXAMPLE_Q, 4)
    assert np.array_equal(paper.info["knot_derivatives"], np.asarray(kd4)[:, :3])
    # the direct optimum of the order-3 problem (equal intervals) has the lower cost there
    same = trig_spline(np.linspace(0, 8, 5), EXAMPLE_Q, order=3)
    via4 = trig_spline(np.linspace(0, 8, 5), EXAMPLE_Q, order=3, optimize_order=4)
    assert same.info["cost"][0] < via4.info["cost"][0]
    assert direct.method == paper.method == "trig3"


@settings(max_examples=30, deadline=None)
@given(
    m=st.integers(2, 6),
    h=st.lists(st.floats(0.05, 5.0), min_size=1, max_size=7),
    seed=st.integers(0, 2**31 - 1),
    mode=st.sampled_from(["equal", "actual"]),
)
def test_property_passes_knots_continuous_rest_to_rest(m, h, seed, mode) -> None:
    rng = np.random.default_rng(seed)
    t = np.r_[0.0, np.cumsum(h)]
    q = rng.uniform(-100, 100, (t.size, 2))
    try:
        traj = trig_spline(t, q, m, optimize_with=mode)
    except InputError:  # IllConditionedError (near 2 pi) or theta >= 2 pi
        s = default_time_scale(t, m)
        assert (s * np.diff(t)).max() > theta_limits(m)[1]
        return
    kd = traj.info["knot_derivatives"]
    assert _scaled_error(traj, kd, t, m) <= 1e-9
    assert np.allclose(kd[0, 1:], 0.0) and np.allclose(kd[-1, 1:], 0.0)
    assert _jump_error(traj, kd, t, m) <= 1e-9


# ------------------------------------------------------------------------ errors
@pytest.mark.parametrize(
    ("kwargs", "err", "match"),
    [
        (dict(order=7), InputError, r"`order` must be an integer in 2\.\.6; got 7"),
        (dict(order=True), InputError, r"`order` must be an integer"),
        (dict(objective="fast"), InputError, r"`objective` must be one of"),
        (dict(derivatives=np.zeros((5, 2))), InputError, r"`derivatives` must be .*shape"),
        (dict(optimize_with="mean"), InputError, r"`optimize_with` must be one of"),
        (dict(optimize_order=3), InputError, r"`optimize_order` must be >= `order`=4"),
        (dict(start_derivatives=[1.0, 2.0]), InputError, r"`start_derivatives` must have shape"),
        (dict(end_derivatives=[np.nan, 0, 0]), InputError, r"`end_derivatives` must be finite"),
        (dict(time_scale=-1.0), InputError, r"`time_scale` must be a finite scalar > 0"),
        (dict(derivatives=np.zeros((5, 3)), start_derivatives=[0, 0, 0]), InputError,
         r"`start_derivatives` applies only to an objective"),
    ],
)
def test_trig_spline_bad_input(kwargs, err, match) -> None:
    with pytest.raises(err, match=match):
        trig_spline([0, 2, 4, 6, 8], EXAMPLE_Q, **kwargs)


def test_bad_times_and_positions() -> None:
    with pytest.raises(InputError, match=r"`times` must be strictly increasing; times\[2\]"):
        trig_spline([0, 1, 1, 2], [0, 1, 2, 3])
    with pytest.raises(InputError, match=r"`positions` must be finite; positions\[1\]"):
        trig_spline([0, 1, 2], [0, np.nan, 2])
    with pytest.raises(InputError, match=r"`knot_derivatives` must have shape \(3, 4, n_joints\)"):
        trig_segments([0, 1, 2], np.zeros((3, 3)), order=4)
    with pytest.raises(InputError, match=r"`knot_derivatives` must be finite"):
        trig_segments([0, 1, 2], np.full((3, 4), np.inf), order=4)


def test_theta_errors_name_segment_and_theta() -> None:
    # one long interval among many: eq (7) puts theta_1 beyond 2 pi
    t = np.r_[0.0, 0.1, 30.0, np.arange(31.0, 60.0)]
    with pytest.raises(InputError, match=r"segment 1 has normalised length theta=.* outside"):
        trig_spline(t, np.zeros(t.size))
    with pytest.raises(IllConditionedError, match=r"segment 0 has normalised length theta=6\.1 rad"):
        trig_segments([0.0, 6.1], np.zeros((2, 4)), order=4, time_scale=1.0)
    with pytest.raises(IllConditionedError, match=r"segment 1 .* order-6"):
        trig_segments([0.0, 1.0, 6.0], np.zeros((3, 6)), order=6, time_scale=1.0)
    lo, hi = theta_limits(4)
    assert lo == 0.0 and hi == pytest.approx(1.9 * math.pi)


def test_half_angle_sine_cosine_kernel_is_correct_to_about_an_ulp() -> None:
    """The evaluation kernel's sin/cos of the half angle (|x| <= pi/4: a degree-13
    minimax polynomial and sqrt(1 - sin^2)) against 50-digit mpmath. Run as Python: the
    same IEEE operations as the compiled kernels (no fast-math, so no fused multiply-add)."""
    from splinetraj.trig._kernels import _nb_sincos

    sincos = getattr(_nb_sincos, "py_func", _nb_sincos)  # numba's dispatcher or the function
    xs = np.r_[np.linspace(-np.pi / 4, np.pi / 4, 4001), np.pi / 4 * (1 + 4e-16), 1e-300, 0.0]
    s_got, c_got = np.array([sincos(float(x)) for x in xs]).T
    mpmath.mp.dps = 50
    s_ref = np.array([float(mpmath.sin(mpmath.mpf(float(x)))) for x in xs])
    c_ref = np.array([float(mpmath.cos(mpmath.mpf(float(x)))) for x in xs])
    tiny = np.finfo(float).tiny
    s_ulp = np.abs(s_got - s_ref) / np.spacing(np.maximum(np.abs(s_ref), tiny))
    c_ulp = np.abs(c_got - c_ref) / np.spacing(c_ref)
    assert s_ulp.max() <= 1.0
    assert c_ulp.max() <= 2.0
    assert s_got[-1] == 0.0 and c_got[-1] == 1.0


@settings(max_examples=40, deadline=None)
@given(
    m=st.integers(2, 6),
    r=st.integers(0, 7),
    theta=st.floats(0.1, 5.0),
    seed=st.integers(0, 2**31 - 1),
)
def test_property_derivative_bound_holds_on_the_whole_segment(m, r, theta, seed) -> None:
    """`derivative_bound` (used by the limit checks) is at least the dense-sampled
    maximum of |derivative r| over each closed segment, front (theta <= pi) and back
    (theta > pi) segments alike."""
    theta = min(theta, float(theta_limits(m)[1]))
    rng = np.random.default_rng(seed)
    n = 3
    times = np.arange(n + 1.0)
    kd = rng.standard_normal((n + 1, m, 2)) * 0.5 ** np.arange(m)[None, :, None]
    traj = trig_segments(times, kd, order=m, time_scale=theta)
    block = traj._blocks[0]
    bound = block.derivative_bound(np.arange(n), r)
    x = np.linspace(0.0, 1.0, 801)
    for i in range(n):
        (vals,) = block.evaluate(np.full(x.size, i), x, [r])
        assert (np.abs(vals).max(axis=0) <= bound[i]).all()


@pytest.mark.parametrize("m", [2, 3, 4, 5, 6])
@pytest.mark.parametrize("nj", [1, 2, 3, 4, 7])
def test_every_evaluation_path_gives_the_same_bits(m, nj) -> None:
    """One derivative (the hoisted loop for fewer than four joints), several derivatives
    fused, the scalar control-loop call and per-segment evaluation agree bit for bit."""
    rng = np.random.default_rng(10 * m + nj)
    times = np.r_[0.0, np.cumsum(rng.uniform(0.5, 1.5, 5))]
    traj = trig_spline(times, rng.normal(size=(6, nj)), order=m)
    t = np.linspace(times[0], times[-1], 501)
    fused = traj.evaluate_all(t, 3)
    for d in range(4):
        alone = traj.evaluate(t, d)
        assert np.array_equal(alone, fused[d])
        for k in (0, 123, 250, 500):
            assert np.array_equal(traj.state(t[k], 3)[d], alone[k])
