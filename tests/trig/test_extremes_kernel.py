"""The compiled extremes of trigonometric blocks (`TrigonometricBlock.extremes`,
`splinetraj.trig._extreme_kernels`) against the numpy computation they replace
(`splinetraj._sampled.sampled_extremes`, the protocol's default): the same bits, and
`check_limits` reports that do not change, NaN and inf included."""

from __future__ import annotations

import math
from unittest.mock import patch

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from splinetraj import Limits, Trajectory, check_limits, min_time_spline, trig_spline
from splinetraj.robots import FRANKA_PANDA
from splinetraj.segments import SegmentBlock
from splinetraj.trig.block import TrigonometricBlock


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    """Equal bits (NaN payloads aside: NaN where NaN)."""
    a, b = np.asarray(a), np.asarray(b)
    nan_a, nan_b = np.isnan(a), np.isnan(b)
    return bool(a.shape == b.shape and np.array_equal(nan_a, nan_b)
                and a[~nan_a].tobytes() == b[~nan_b].tobytes())


def _assert_same_extremes(block: TrigonometricBlock, rows: np.ndarray, h: np.ndarray,
                          orders: tuple[int, ...]) -> None:
    fast = block.extremes(rows, h, orders)
    ref = SegmentBlock.extremes(block, rows, h, orders)  # the numpy search
    assert list(fast) == list(ref)
    for r in orders:
        for name, got, want in zip(("max", "max_x", "min", "min_x", "max_acc", "min_acc"), fast[r],
                                   ref[r], strict=True):
            assert _same(got, want), (r, name, got, want)


def test_the_kernels_read_as_many_derivatives_at_a_rest() -> None:
    from splinetraj import _sampled
    from splinetraj.trig import _extreme_kernels

    assert _extreme_kernels.MONOTONE_ORDERS == _sampled.MONOTONE_ORDERS


@st.composite
def blocks(draw: st.DrawFn) -> tuple[TrigonometricBlock, np.ndarray, np.ndarray]:
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    big_m = draw(st.integers(2, 6))
    n = draw(st.integers(1, 5))
    nj = draw(st.integers(1, 9))  # the evaluation groups joints by four
    mode = draw(st.sampled_from(["dense", "sparse", "flat", "zero"]))
    theta = rng.uniform(0.02, 1.9 * math.pi, n)  # front and back segments
    s = 10.0 ** rng.uniform(-1.0, 1.0, n)
    order = rng.integers(1, big_m + 1, n)
    c = rng.standard_normal((n, 2 * big_m, nj)) * 10.0 ** rng.uniform(-3.0, 3.0)
    for i in range(n):  # zero-padded above each segment's order
        c[i, order[i]:big_m] = 0.0
        c[i, big_m + order[i]:] = 0.0
    if mode == "sparse":
        c *= rng.random(c.shape) < 0.3
    elif mode == "flat":  # near-constant derivatives: the sub-cell bounds' cells
        c[:, 1:] *= 1e-9 * (rng.random(c[:, 1:].shape) < 0.5)
    elif mode == "zero":
        c[:, 1:] = 0.0
    for _ in range(draw(st.integers(0, 2))):  # NaN and inf coefficients
        c[rng.integers(n), rng.integers(2 * big_m), rng.integers(nj)] = draw(
            st.sampled_from([math.nan, math.inf, -math.inf]))
    block = TrigonometricBlock(theta, s, order, c)
    rows = rng.integers(0, n, draw(st.integers(1, 6)))
    h = theta[rows] / s[rows] * rng.uniform(0.2, 1.0, rows.size)  # segments cut short too
    return block, rows, h


@settings(max_examples=300, deadline=None)
@given(blocks(), st.lists(st.integers(0, 3), min_size=1, max_size=4, unique=True))
def test_compiled_extremes_give_the_numpy_bits(case, orders) -> None:
    block, rows, h = case
    _assert_same_extremes(block, rows, h, tuple(orders))


def test_compiled_extremes_of_a_plan_at_the_limits() -> None:
    """A min_time_spline result rides its limits (flat extremes: many sub-cells)."""
    rng = np.random.default_rng(2031)
    lo, hi = np.asarray(FRANKA_PANDA.min_position), np.asarray(FRANKA_PANDA.max_position)
    q = rng.uniform(lo + 0.05 * (hi - lo), hi - 0.05 * (hi - lo), (5, 7))
    traj = min_time_spline(q, FRANKA_PANDA)
    (block,) = traj.blocks
    _assert_same_extremes(block, np.arange(traj.n_segments), np.diff(traj.breakpoints),
                          (0, 1, 2, 3))


def _reference_check(traj: Trajectory, lim: Limits):
    with patch.object(TrigonometricBlock, "extremes", SegmentBlock.extremes):
        return check_limits(traj, lim)


def _assert_same_report(traj: Trajectory, lim: Limits) -> bool:
    fast, ref = check_limits(traj, lim), _reference_check(traj, lim)
    assert fast.ok == ref.ok
    assert [repr(v) for v in fast.violations] == [repr(v) for v in ref.violations]
    assert list(fast.extremes) == list(ref.extremes) and list(fast.ratios) == list(ref.ratios)
    for q, e in fast.extremes.items():
        for field in ("max_value", "max_time", "min_value", "min_time", "max_accuracy",
                      "min_accuracy"):
            assert _same(getattr(e, field), getattr(ref.extremes[q], field)), (q, field)
        assert _same(fast.ratios[q], ref.ratios[q])
    assert fast.summary() == ref.summary()
    return fast.ok


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(2, 7), st.integers(1, 8), st.sampled_from([3, 4, 5]),
       st.floats(0.2, 5.0))
def test_check_limits_reports_do_not_change(seed, n_knots, nj, order, speed) -> None:
    rng = np.random.default_rng(seed)
    t = np.concatenate([[0.0], np.cumsum(rng.uniform(0.3, 2.0, n_knots - 1))])
    q = rng.uniform(-1.0, 1.0, (n_knots, nj))
    traj = trig_spline(t / speed, q, order=order)
    lim = Limits(max_velocity=rng.uniform(0.5, 3.0, nj), max_acceleration=4.0, max_jerk=30.0,
                 min_position=-1.05, max_position=1.05)
    _assert_same_report(traj, lim)


@settings(max_examples=60, deadline=None)
@given(blocks(), st.integers(0, 3))
def test_non_finite_values_still_fail_the_check(case, where) -> None:
    """A trajectory whose coefficients hold NaN or inf (made without the producers'
    checks) fails wherever its extremes are not finite, with the report unchanged."""
    block, _, _ = case
    n = block.n_segments
    c = np.array(block.coefficients)
    c[where % n, 0, 0] = math.nan  # position of joint 0 on one segment: never finite
    bad = TrigonometricBlock(block.theta, block.time_scale, block.order, c)
    breaks = np.concatenate([[0.0], np.cumsum(block.theta / block.time_scale)])
    traj = Trajectory._trusted(breaks, bad, method="trig", info=None, scalar_joint=False)
    lim = Limits(max_velocity=1e300, max_acceleration=1e300, max_jerk=1e300,
                 min_position=-1e300, max_position=1e300)
    assert not _assert_same_report(traj, lim)
    report = check_limits(traj, lim)
    assert any(v.quantity == "position" and v.joint == 0 and v.ratio == math.inf
               for v in report.violations)
    assert [repr(v) for v in report.violations] == _violations_one_by_one(report)


def _violations_one_by_one(report) -> list[str]:
    """check_limits' violations as it listed them before they were gathered as arrays:
    one (segment, joint) at a time, then sorted by (time, quantity, joint)."""
    from splinetraj.limits.check import Violation
    from splinetraj.limits.spec import QUANTITIES

    lim, rtol, found = report.limits, report.rtol, []
    for q, e in report.extremes.items():
        r = QUANTITIES.index(q)
        n_j = e.max_value.shape[1]
        lo, hi = lim.lower(q, n_j), lim.upper(q, n_j)
        top, bottom = e.max_value + e.max_accuracy, e.min_value - e.min_accuracy
        bad_hi, bad_lo = ~np.isfinite(top), ~np.isfinite(bottom)
        if r == 0:
            slack = rtol * 0.5 * (hi - lo)
            up = (top > hi + slack) | bad_hi
            down = (bottom < lo - slack) | bad_lo
        else:
            up = (top > hi * (1.0 + rtol)) | bad_hi
            down = (bottom < lo * (1.0 + rtol)) | bad_lo
        for side_mask, val, tim, lim_arr, acc in ((up, top, e.max_time, hi, e.max_accuracy),
                                                  (down, bottom, e.min_time, lo,
                                                   e.min_accuracy)):
            for s, j in zip(*np.nonzero(side_mask), strict=True):
                if not np.isfinite(val[s, j]):
                    ratio = np.inf
                elif r == 0:
                    ratio = abs(val[s, j] - 0.5 * (hi[j] + lo[j])) / (0.5 * (hi[j] - lo[j]))
                else:
                    ratio = val[s, j] / lim_arr[j]
                found.append(Violation(q, int(j), int(s), float(tim[s, j]), float(val[s, j]),
                                       float(lim_arr[j]), float(ratio),
                                       lim.joint_names[int(j)] if lim.joint_names else None,
                                       float(acc[s, j])))
    found.sort(key=lambda v: (v.time, QUANTITIES.index(v.quantity), v.joint))
    return [repr(v) for v in found]


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(2, 30), st.integers(1, 7), st.booleans(),
       st.booleans())
def test_violations_as_listed_one_by_one(seed, n_knots, nj, named, quintic_ends) -> None:
    """Many violations (limits far below the motion, asymmetric, per joint, names)."""
    from splinetraj import cubic_spline

    rng = np.random.default_rng(seed)
    t = np.concatenate([[0.0], np.cumsum(rng.uniform(0.05, 1.0, n_knots - 1))])
    q = rng.uniform(-2.0, 2.0, (n_knots, nj))
    ends = {"start_acceleration": 0.0, "end_acceleration": 0.0} if quintic_ends else {}
    names = [f"j{k}" for k in range(nj)] if named else None
    traj = cubic_spline(t, q, joint_names=names, **ends)
    lim = Limits(max_velocity=rng.uniform(0.5, 3.0, nj), min_velocity=-rng.uniform(0.5, 3.0, nj),
                 max_acceleration=rng.uniform(1.0, 20.0, nj), max_jerk=50.0,
                 min_position=rng.uniform(-2.0, -1.0, nj), max_position=rng.uniform(1.0, 2.0, nj))
    report = check_limits(traj, lim)
    assert [repr(v) for v in report.violations] == _violations_one_by_one(report)
    for seg in (trig_spline(t, q, order=4), ):  # and a sampled family
        rep = check_limits(seg, lim)
        assert [repr(v) for v in rep.violations] == _violations_one_by_one(rep)


@settings(max_examples=300, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(0, 3), st.integers(1, 6), st.integers(1, 8),
       st.sampled_from(["dense", "sparse", "tiny", "double", "zero"]),
       st.lists(st.integers(0, 3), min_size=1, max_size=4, unique=True), st.booleans(),
       st.integers(0, 2))
def test_compiled_cubic_extremes_give_the_numpy_bits(seed, degree, n, nj, mode, orders, times,
                                                     n_bad) -> None:
    """Polynomial blocks of degree <= 3 (`_root_kernels.cubic_extremes`) against
    `_polynomial_extremes`: coefficients that vanish (the effective degree), double roots,
    lengths whose powers underflow (numpy's own path), NaN and inf."""
    from splinetraj.segments import PolynomialBlock, _polynomial_extremes

    rng = np.random.default_rng(seed)
    c = rng.standard_normal((n, degree + 1, nj)) * 10.0 ** rng.uniform(-3.0, 3.0)
    h = 10.0 ** rng.uniform(-2.0, 1.0, n)
    if mode == "sparse":
        c *= rng.random(c.shape) < 0.4
    elif mode == "tiny":
        h[rng.integers(n)] = 1e-120
    elif mode == "double" and degree == 3:  # velocity (x - x0)**2: a double root
        x0 = rng.uniform(0.0, 1.0, (n, nj)) * h[:, None]
        c[:, 3], c[:, 2], c[:, 1] = 1.0 / 3.0, -x0, x0 * x0
    elif mode == "zero":
        c[:, 1:] *= 1e-15
    for _ in range(n_bad):
        c[rng.integers(n), rng.integers(degree + 1), rng.integers(nj)] = rng.choice(
            [math.nan, math.inf, -math.inf])
    block = PolynomialBlock._trusted(c)  # unchecked: NaN and inf reach the search
    rows = rng.integers(0, n, rng.integers(1, 7))
    fast = block.extremes(rows, h[rows], tuple(orders), times=times)
    with np.errstate(invalid="ignore", over="ignore"):  # NaN/inf drawn on purpose
        ref = _polynomial_extremes(c[rows], h[rows], tuple(orders), times)
    assert list(fast) == list(ref)
    for r in orders:
        for k, (got, want) in enumerate(zip(fast[r][:4], ref[r], strict=True)):
            if times:
                assert _same(got, want), (r, k, got, want)
            else:  # numpy's min/max reductions may return -0.0 for a tie of zeros
                assert np.array_equal(got, want, equal_nan=True), (r, k, got, want)
