"""The Trajectory type: shapes, domain, half-open segments, immutability, fast paths, save/load."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from splinetraj import Samples, Trajectory, cubic_spline
from splinetraj.exceptions import FileFormatError, InputError, TimeDomainError
from splinetraj.segments import PolynomialBlock

T = np.array([0.0, 2.0, 3.0, 5.0, 8.0])
Q = np.array([120.0, 60.0, 80.0, 120.0, 0.0])


@pytest.fixture
def one_joint():
    return cubic_spline(T, Q)


@pytest.fixture
def three_joints():
    return cubic_spline(T, np.stack([Q, -Q, 0.5 * Q], axis=1))


def test_shapes_follow_the_knots(one_joint, three_joints):
    x = np.linspace(0, 8, 11)
    assert one_joint.evaluate(x).shape == (11,)
    assert one_joint.evaluate(1.0).shape == ()
    assert three_joints.evaluate(x, 2).shape == (11, 3)
    assert three_joints.evaluate(1.0, 3).shape == (3,)
    assert three_joints.evaluate([1.0]).shape == (1, 3)
    assert three_joints.evaluate(np.array([]), 1).shape == (0, 3)
    q, qd, qdd, qddd = three_joints.evaluate_all(x)
    assert q.shape == qd.shape == qdd.shape == qddd.shape == (11, 3)
    assert three_joints.state(1.0).shape == (4, 3)
    assert one_joint.state(1.0).shape == (4,)
    assert one_joint.n_joints == 1 and three_joints.n_joints == 3
    # A single joint given as (n, 1) keeps its joint axis: shapes are never squeezed by data.
    col = cubic_spline(T, Q[:, None])
    assert col.evaluate(x).shape == (11, 1) and col.evaluate(2.0).shape == (1,)


def test_properties(three_joints):
    tr = three_joints
    np.testing.assert_array_equal(tr.knot_times, T)
    np.testing.assert_allclose(tr.knot_positions[:, 0], Q, atol=1e-12)
    assert tr.duration == 8.0 and tr.t_start == 0.0 and tr.t_end == 8.0
    assert tr.n_segments == 4
    assert tr.segment_kinds == ("polynomial",) * 4
    assert repr(tr) == "Trajectory(method='cubic', n_joints=3, n_segments=4, t=[0, 8] s)"


def test_arrays_are_read_only(three_joints):
    tr = three_joints
    for arr in (tr.breakpoints, tr.knot_times, tr.knot_positions, tr.via_mask,
                tr.info["knot_velocities"], tr.blocks[0].coefficients):
        with pytest.raises(ValueError, match="read-only"):
            arr[0] = 1.0
    with pytest.raises(AttributeError):
        tr.method = "other"  # type: ignore[misc]
    with pytest.raises(TypeError):
        tr.info["producer"] = "x"  # type: ignore[index]


def test_half_open_segments_and_one_sided_limits(one_joint):
    tr = one_joint
    # Jerk of a cubic is constant per segment: at a knot, evaluate() gives the right segment's.
    for i in range(1, 4):
        t = T[i]
        right = tr.one_sided(t, 3, side="right")
        left = tr.one_sided(t, 3, side="left")
        assert tr.evaluate(t, 3) == right
        assert tr.evaluate(np.nextafter(t, -np.inf), 3) == left
        assert left != right
        np.testing.assert_array_equal(tr.knot_state(i, "left")[3], np.atleast_1d(left))
        np.testing.assert_array_equal(tr.knot_state(i, "right")[3], np.atleast_1d(right))
    # The last segment is closed.
    assert tr.evaluate(8.0, 3) == tr.one_sided(8.0, 3, side="left")
    with pytest.raises(TimeDomainError, match="no right limit"):
        tr.one_sided(8.0, side="right")
    with pytest.raises(TimeDomainError, match="no left limit"):
        tr.one_sided(0.0, side="left")


@pytest.mark.parametrize("bad", [-1e-9, 8.0 + 1e-9, np.inf, -np.inf])
def test_outside_domain_raises(one_joint, bad):
    with pytest.raises(TimeDomainError, match=r"`t` must lie in the trajectory's domain \[0.0, 8.0\] s"):
        one_joint.evaluate(bad)
    with pytest.raises(TimeDomainError, match=r"t\[2\]="):
        one_joint.evaluate([1.0, 2.0, bad])
    with pytest.raises(TimeDomainError):
        one_joint.evaluate_all([bad])
    with pytest.raises(TimeDomainError):
        one_joint.state(bad)


def test_nan_time_raises(one_joint):
    with pytest.raises(InputError, match=r"`t` must not contain NaN; t\[1\]=nan"):
        one_joint.evaluate([1.0, np.nan])
    with pytest.raises(InputError):
        one_joint.state(float("nan"))


def test_hold_outside(one_joint):
    tr = one_joint
    assert tr.evaluate(-1.0, outside="hold") == tr.evaluate(0.0)
    assert tr.evaluate(9.0, outside="hold") == tr.evaluate(8.0)
    np.testing.assert_array_equal(tr.evaluate([-1.0, 9.0], 1, outside="hold"), [0.0, 0.0])
    with pytest.raises(InputError, match="`outside` must be one of"):
        tr.evaluate(1.0, outside="extrapolate")


@pytest.mark.parametrize("bad", [-1, 1.5, "1", True])
def test_bad_derivative(one_joint, bad):
    with pytest.raises(InputError, match="`derivative` must be a non-negative integer"):
        one_joint.evaluate(1.0, bad)


def test_high_derivatives_are_zero_for_cubics(one_joint):
    assert np.all(one_joint.evaluate(np.linspace(0, 8, 9), 4) == 0.0)
    assert np.all(one_joint.evaluate(np.linspace(0, 8, 9), 7) == 0.0)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31), n=st.integers(1, 40), n_samples=st.integers(1, 300))
def test_fast_paths_agree_with_each_other(seed, n, n_samples):
    """Sorted and unsorted times, fused and single derivatives, scalar state: same values."""
    rng = np.random.default_rng(seed)
    t = np.concatenate([[0.0], np.cumsum(rng.uniform(0.01, 2.0, n))])
    tr = cubic_spline(t, rng.standard_normal((n + 1, 2)))
    x = rng.uniform(t[0], t[-1], n_samples)
    x[: min(3, n_samples)] = t[rng.integers(0, n + 1, min(3, n_samples))]  # include knots
    fused = tr.evaluate_all(x, 3)
    order = np.argsort(x)
    fused_sorted = tr.evaluate_all(x[order], 3)
    for r in range(4):
        single = tr.evaluate(x, r)
        np.testing.assert_array_equal(single, fused[r])
        np.testing.assert_array_equal(fused_sorted[r], fused[r][order])
    k = int(rng.integers(0, n_samples))
    state = tr.state(x[k])
    np.testing.assert_allclose(state, np.stack([f[k] for f in fused]), rtol=1e-13, atol=1e-13)


def test_sample_at_control_rate(three_joints):
    s = three_joints.sample(rate=1000)
    assert isinstance(s, Samples)
    assert s.time.shape == (8001,) and s.position.shape == (8001, 3)
    np.testing.assert_allclose(np.diff(s.time), 1e-3, rtol=1e-9)
    assert s.time[0] == 0.0 and s.time[-1] == 8.0
    np.testing.assert_array_equal(s.jerk, three_joints.evaluate(s.time, 3))
    s2 = three_joints.sample(period=0.3)
    assert s2.time[-1] == 8.0 and s2.time[-2] == pytest.approx(7.8)
    s3 = three_joints.sample(period=0.3, include_end=False)
    assert s3.time[-1] == pytest.approx(7.8)
    with pytest.raises(InputError, match="exactly one of `rate`"):
        three_joints.sample()
    with pytest.raises(InputError, match="`rate` must be > 0"):
        three_joints.sample(rate=-5)


def test_to_ppoly_agrees(three_joints):
    pp = three_joints.to_ppoly()
    x = np.linspace(0, 8, 101)
    for r in range(4):
        np.testing.assert_allclose(pp(x, r), three_joints.evaluate(x, r), rtol=1e-13, atol=1e-10)


def test_save_load_is_bit_identical(three_joints):
    text = three_joints.to_json()
    back = Trajectory.from_json(text)
    x = np.linspace(0, 8, 1001)
    for r in range(4):
        np.testing.assert_array_equal(back.evaluate(x, r), three_joints.evaluate(x, r))
    assert back.method == "cubic" and back.n_joints == 3
    data = json.loads(text)
    data["version"] = 99
    with pytest.raises(FileFormatError, match="field `version`"):
        Trajectory.from_dict(data)
    with pytest.raises(FileFormatError, match="field `format`"):
        Trajectory.from_dict({"format": "other"})
    with pytest.raises(FileFormatError, match="not valid JSON"):
        Trajectory.from_json("{")


def test_time_scaled_laws(three_joints):
    k = 1.7
    slow = three_joints.time_scaled(k)
    x = np.linspace(0, 8, 77)
    for r in range(4):
        np.testing.assert_allclose(slow.evaluate(k * x, r), three_joints.evaluate(x, r) / k**r,
                                   rtol=1e-12, atol=1e-9)
    assert slow.duration == pytest.approx(k * 8.0)
    assert slow.info["time_stretch"] == k and "knot_velocities" not in slow.info
    assert slow.info["producer"] == "cubic_spline"
    assert slow.time_scaled(2.0).info["time_stretch"] == pytest.approx(2 * k)


def test_mixed_blocks_and_from_polynomials():
    """Two polynomial trajectories of different degree, their blocks concatenated into
    one zero-padded block (several blocks: the next test)."""
    a = Trajectory.from_polynomials([0.0, 1.0, 2.0], [[0.0, 1.0], [1.0, 1.0]])  # linear pieces
    b = Trajectory.from_polynomials([2.0, 3.0], [[2.0, 1.0, 0.0, 0.5]])  # a cubic
    merged = PolynomialBlock.concatenate(a.blocks + b.blocks)
    mixed = Trajectory([0.0, 1.0, 2.0, 3.0], [merged], [0, 0, 0], [0, 1, 2],
                       method="mixed", scalar_joint=True)
    x = np.array([0.5, 1.5, 2.5, 3.0])
    np.testing.assert_allclose(mixed.evaluate(x), [0.5, 1.5, 2.5 + 0.5 * 0.125, 3.5])
    np.testing.assert_allclose(mixed.evaluate(x, 3), [0.0, 0.0, 3.0, 3.0])
    np.testing.assert_allclose(mixed.state(2.5), [2.5625, 1.375, 1.5, 3.0])
    assert mixed.to_ppoly()(2.5) == pytest.approx(2.5625)
    back = Trajectory.from_json(mixed.to_json())
    np.testing.assert_array_equal(back.evaluate(x, 1), mixed.evaluate(x, 1))


def test_several_blocks_every_evaluation_path():
    """Two blocks of different degree alternating over 80 segments: sorted times take the
    run-by-run path, shuffled ones (more than 64 block changes) the gather path; both
    agree with `state`, `evaluate_segment`, `to_ppoly` and the JSON round trip."""
    n = 80
    lin = PolynomialBlock(np.stack([np.arange(n // 2, dtype=float), np.ones(n // 2)], 1)[:, :, None])
    cub = PolynomialBlock(np.tile([0.0, 1.0, 0.0, 0.5], (n // 2, 1))[:, :, None])
    seg_block = np.arange(n) % 2
    seg_index = np.arange(n) // 2
    traj = Trajectory(np.arange(n + 1.0), [lin, cub], seg_block, seg_index, scalar_joint=True)
    assert len(traj.blocks) == 2 and not traj._single
    t = np.linspace(0.0, n, 4001)
    i = np.minimum(np.floor(t).astype(int), n - 1)
    x = t - i
    expected = np.where(i % 2 == 0, i // 2 + x, x + 0.5 * x**3)
    for d, exp in enumerate([expected, np.where(i % 2 == 0, 1.0, 1.0 + 1.5 * x**2)]):
        got = traj.evaluate(t, d)
        np.testing.assert_allclose(got, exp, rtol=0, atol=1e-12)
        perm = np.random.default_rng(0).permutation(t.size)
        assert np.array_equal(traj.evaluate(t[perm], d), got[perm])
    for k in (0, 1234, 2500, 4000):
        assert np.array_equal(traj.state(t[k], 1), [traj.evaluate(t[k]), traj.evaluate(t[k], 1)])
    np.testing.assert_allclose(traj.evaluate_segment(3, [0.0, 0.5, 1.0])[:, 0], [0.0, 0.5625, 1.5])
    np.testing.assert_allclose(traj.to_ppoly()(t), expected, rtol=0, atol=1e-12)
    back = Trajectory.from_json(traj.to_json())
    assert np.array_equal(back.evaluate(t), traj.evaluate(t))


def test_constructor_validation():
    blk = PolynomialBlock(np.zeros((2, 4, 1)))
    with pytest.raises(InputError, match="strictly increasing"):
        Trajectory([0.0, 1.0, 1.0], [blk], [0, 0], [0, 1])
    with pytest.raises(InputError, match="one per segment"):
        Trajectory([0.0, 1.0, 2.0], [blk], [0], [0])
    with pytest.raises(InputError, match="out of range"):
        Trajectory([0.0, 1.0, 2.0], [blk], [0, 0], [0, 5])
    with pytest.raises(InputError, match=r"`coefficients` must have shape \(2, degree\+1"):
        Trajectory.from_polynomials([0.0, 1.0, 2.0], [[1.0, 2.0]])


def test_evaluate_segment_closed_intervals(one_joint):
    tr = one_joint
    # Both one-sided jerks at every interior knot, by segment formula.
    left = tr.evaluate_segment(np.arange(3), np.diff(T)[:3], 3)[:, 0]
    right = tr.evaluate_segment(np.arange(1, 4), 0.0, 3)[:, 0]
    np.testing.assert_array_equal(left, tr.one_sided(T[1:4], 3, side="left"))
    np.testing.assert_array_equal(right, tr.one_sided(T[1:4], 3, side="right"))
    assert tr.evaluate_segment(3, 3.0).shape == (1,)
    with pytest.raises(InputError, match=r"`segment` must be in 0..3; segment\[0\]=4"):
        tr.evaluate_segment(4, 0.0)
    with pytest.raises(TimeDomainError, match=r"local_time\[0\]=2.5 for segment 0 with h=2.0"):
        tr.evaluate_segment(0, 2.5)


def test_from_polynomials_leaves_the_callers_arrays_alone() -> None:
    coeffs = np.array([[0.0, 1.0, 0.5], [1.5, 2.0, -0.5]])
    breaks = np.array([0.0, 1.0, 2.0])
    traj = Trajectory.from_polynomials(breaks, coeffs)
    assert coeffs.flags.writeable and breaks.flags.writeable
    coeffs[:] = 0.0  # the trajectory holds its own copy
    assert float(traj.evaluate(1.5)) == 1.5 + 2.0 * 0.5 - 0.5 * 0.25


# ------------------------------------------------------------------ splice
def test_splice_keeps_every_other_segment_bit_for_bit() -> None:
    rng = np.random.default_rng(4)
    tr = cubic_spline(T, rng.standard_normal((5, 2)))
    hold = PolynomialBlock(np.stack([rng.standard_normal((2, 2)), np.zeros((2, 2))], axis=1))
    # at breakpoints: the window [2, 5] becomes two segments with a new via point at 4
    new = tr.splice(hold, [2.0, 4.0, 5.0], method="mine", info={"k": 1})
    assert new.breakpoints.tolist() == [0.0, 2.0, 4.0, 5.0, 8.0]
    assert new.via_mask.tolist() == [True, True, True, True, True]
    assert new.method == "mine" and new.info["k"] == 1
    outside = np.array([0.0, 0.7, 1.99, 5.0, 6.5, 8.0])
    assert np.array_equal(new.evaluate(outside, 3), tr.evaluate(outside, 3))
    assert np.array_equal(new.evaluate([2.5, 4.5]), hold.coefficients[:, 0, :])
    # inside a segment: the segment is kept up to the cut, which is not a via point
    cut = tr.splice(hold.take([0]), [2.6, 5.0])
    assert cut.breakpoints.tolist() == [0.0, 2.0, 2.6, 5.0, 8.0]
    assert cut.via_mask.tolist() == [True, True, False, True, True]
    before = np.linspace(0.0, 2.6, 53)[:-1]
    assert np.array_equal(cut.evaluate(before, 2), tr.evaluate(before, 2))
    assert np.array_equal(cut.one_sided(2.6, 1, side="left"), tr.evaluate(2.6, 1))
    assert len(cut.blocks) == 2 and cut.segment_kinds == ("polynomial",) * 4


def test_splice_rejects_bad_windows() -> None:
    tr = cubic_spline(T, np.arange(5.0))
    one = PolynomialBlock(np.zeros((1, 2, 1)))
    two = PolynomialBlock(np.zeros((1, 2, 2)))
    for times, err, match in (
        ([2.0, 4.0], InputError, r"`times\[-1\]`=4.0 s must be a breakpoint"),
        ([2.0, 3.0, 5.0], InputError, r"must hold block.n_segments \+ 1 = 2 breakpoints; got 3"),
        ([5.0, 5.0], InputError, r"strictly increasing; times\[1\]=5.0 <= times\[0\]=5.0"),
        ([-1.0, 2.0], TimeDomainError, r"`times\[0\]` must lie in \[0.0, 8.0\) s; got -1.0"),
    ):
        with pytest.raises(err, match=match):
            tr.splice(one, times)
    with pytest.raises(InputError, match="`block` has 2 joints but the trajectory has 1"):
        tr.splice(two, [2.0, 3.0])


def test_successive_splices_stay_compact() -> None:
    tr = cubic_spline(np.arange(12.0), np.sin(np.arange(12.0)))
    ref = tr
    for k in range(30):
        t0 = 1.0 + (k % 9)
        blk = PolynomialBlock(np.full((1, 2 + k % 3, 1), 0.01 * k))
        tr = tr.splice(blk, [t0 + 0.25, t0 + 1.0])
        assert len(tr.blocks) <= 8
    assert np.array_equal(tr.evaluate([0.0, 0.5, 11.0]), ref.evaluate([0.0, 0.5, 11.0]))


# ------------------------------------------------ pieces: splice, queries (issue 14)
def _spliced(seed: int = 0):
    from splinetraj import Replanner

    rng = np.random.default_rng(seed)
    traj = cubic_spline(np.cumsum(np.r_[0.0, rng.uniform(0.5, 1.5, 9)]), rng.normal(size=(10, 2)))
    planner = Replanner(traj, method="trig")
    now = 0.0
    for _ in range(12):  # successive replacements: a trajectory of many pieces
        now += 0.3
        k = int(rng.integers(1, 10))
        if traj.knot_times[k] <= now:
            continue
        traj = planner.replace(k, rng.normal(size=2), now=now)
        planner = planner.with_trajectory(traj)
    return traj


def test_pieces_answer_as_the_flattened_table() -> None:
    """Every query of a spliced trajectory (pieces) equals the same query of its
    flattened copy (the saved format rebuilds one), bit for bit."""
    traj = _spliced()
    flat = Trajectory.from_dict(traj.to_dict())
    assert traj.n_segments == flat.n_segments and traj.n_knots == flat.n_knots
    assert (traj.t_start, traj.t_end, traj.duration) == (flat.t_start, flat.t_end, flat.duration)
    for k in range(traj.n_knots):
        assert traj.knot_breakpoint(k) == flat.knot_breakpoint(k)
        assert traj.knot_breakpoint(k - traj.n_knots) == flat.knot_breakpoint(k)
    for i in range(traj.n_segments + 1):
        assert traj.breakpoint_time(i) == flat.breakpoint_time(i) == flat.breakpoints[i]
    for i in range(traj.n_segments):
        (b1, r1, s1), (b2, r2, s2) = traj.segment(i), flat.segment(i)
        assert s1 == s2 and np.array_equal(b1.state(r1, 0.01, 3), b2.state(r2, 0.01, 3))
        for side, j in (("right", i), ("left", i + 1)):
            assert np.array_equal(traj.knot_state(j, side), flat.knot_state(j, side))
    for t in np.r_[np.linspace(traj.t_start, traj.t_end, 257), flat.breakpoints]:
        for side in ("right", "left"):
            assert np.array_equal(traj.state(t, 3, side=side), flat.state(t, 3, side=side))
    out = np.empty((4, 2))
    got = traj.state(1.0, 3, out=out)
    assert got is out and np.array_equal(out, flat.state(1.0, 3))


def test_splice_with_a_shift_and_the_new_query_errors() -> None:
    traj = cubic_spline([0.0, 1.0, 2.0, 3.0], [0.0, 1.0, 0.0, 1.0])
    hold = PolynomialBlock(np.array([[[0.5], [0.0]]]))
    shifted = traj.splice(hold, [1.0, 2.0 + 0.25], shift=0.25)
    assert shifted.t_end == 3.25 and shifted.breakpoints.tolist() == [0.0, 1.0, 2.25, 3.25]
    x = np.linspace(0.0, 1.0, 5)
    assert np.array_equal(shifted.evaluate_segment(2, x, 2), traj.evaluate_segment(2, x, 2))
    with pytest.raises(InputError, match=r"`shift` must be >= 0 s; got -1.0"):
        traj.splice(hold, [1.0, 2.0], shift=-1.0)
    with pytest.raises(InputError, match="`shift` must be finite"):
        traj.splice(hold, [1.0, 2.0], shift=float("nan"))
    with pytest.raises(InputError, match=r"`times\[-1\]`=2.3 s must be a breakpoint"):
        traj.splice(hold, [1.0, 2.3], shift=0.25)
    with pytest.raises(InputError, match="`side` must be one of"):
        traj.state(0.5, 3, side="middle")
    with pytest.raises(InputError, match=r"`out` must be a writable C-contiguous float64 array "
                                         r"of shape \(4, 1\)"):
        traj.state(0.5, 3, out=np.empty((3, 1)))
    frozen = np.empty((4, 1))
    frozen.setflags(write=False)
    with pytest.raises(InputError, match="`out` must be a writable"):
        traj.state(0.5, 3, out=frozen)
    with pytest.raises(InputError, match="`index`"):
        traj.knot_breakpoint(4)
    with pytest.raises(InputError, match="`index`"):
        traj.knot_breakpoint(1.5)
    with pytest.raises(InputError, match="`index`"):
        traj.breakpoint_time(4)
    with pytest.raises(InputError, match="`index`"):
        traj.segment(-1)
    assert traj.knot_breakpoint(-1) == 3 and traj.breakpoint_time(2) == 2.0
