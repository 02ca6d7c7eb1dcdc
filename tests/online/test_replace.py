"""Tests of replace_via_point (the combined method, online).

Continuity tolerance: at every junction the one-sided derivatives 0..m-1 agree to
``RTOL`` relative to the largest magnitude of that derivative at the junction (and
at least 1 in the position unit / s**r), i.e. to rounding of the segment formulas.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from splinetraj import Trajectory, cubic_spline, replace_via_point
from splinetraj.exceptions import InputError, ReplanError
from splinetraj.knots import min_jerk_derivatives
from splinetraj.trig import trig_segments

RTOL = 1e-9
METHODS = ("quintic", "trig")
ORDERS = (3, 4)

T5 = np.array([0.0, 2.0, 3.0, 5.0, 8.0])  # the paper's Example V intervals h = [2, 1, 2, 3]
Q5 = np.array([120.0, 60.0, 80.0, 120.0, 0.0])


def example_v() -> Trajectory:
    return cubic_spline(T5, Q5)


def seven_joints(seed: int = 0) -> Trajectory:
    rng = np.random.default_rng(seed)
    return cubic_spline(np.cumsum(np.r_[0.0, rng.uniform(0.5, 2.0, 5)]), rng.normal(size=(6, 7)))


def _peaks(traj: Trajectory, i: int, m: int) -> np.ndarray:
    """Largest |derivative r| (r = 0..m-1) over the two segments meeting at breakpoint
    `i`, sampled at 65 points each, per joint."""
    b = traj.breakpoints
    x = np.concatenate([np.linspace(b[i - 1], b[i], 65), np.linspace(b[i], b[i + 1], 65)])
    return np.array([np.abs(np.asarray(traj.evaluate(x, r))).max(axis=0) for r in range(m)])


def check_continuity(traj: Trajectory, m: int, idx: list[int] | None = None) -> None:
    """Derivatives 0..m-1 continuous at breakpoints `idx` (default: every interior one),
    to `RTOL` relative to the derivative's magnitude there: the largest of 1, its values
    on both sides and its largest value on the two segments that meet (their
    coefficients carry rounding of that size; a window whose first segment is short,
    `now` just before the replaced knot, reaches a jerk of 1e7-1e13 while the junction's
    is ~1: `test_a_short_first_segment_matches_the_state_to_its_own_rounding`)."""
    idx = list(range(1, traj.n_segments)) if idx is None else idx
    for i in idx:
        left = traj.knot_state(i, "left", m - 1)
        right = traj.knot_state(i, "right", m - 1)
        peaks = _peaks(traj, i, m)
        for r in range(m):
            scale = max(1.0, float(np.abs(left[r]).max()), float(np.abs(right[r]).max()),
                        float(peaks[r].max()))
            err = float(np.abs(left[r] - right[r]).max())
            assert err <= RTOL * scale, (
                f"derivative {r} jumps by {err:g} (scale {scale:g}) at t={traj.breakpoints[i]}"
            )


def window_index(traj: Trajectory, t: float) -> int:
    return int(np.flatnonzero(traj.breakpoints == t)[0])


def window_junctions(new: Trajectory) -> list[int]:
    """Breakpoints of the last replacement's window ends and new knot (interior ones)."""
    a, b = new.info["window"]
    ts = [a, new.info["knot_time"], b]
    idx = [window_index(new, t) for t in ts]
    return sorted({i for i in idx if 0 < i < new.n_segments})


def assert_same_outside(old: Trajectory, new: Trajectory, a: float, b: float) -> None:
    """Bit-for-bit equal before `a` and from `b` on (evaluate and the scalar state path)."""
    x = np.linspace(old.t_start, old.t_end, 801)
    x = np.concatenate((x, old.breakpoints))
    out = x[(x < a) | ((x >= b) & (b < old.t_end))]  # b = t_end: the final knot moved
    for d in range(4):
        assert np.array_equal(new.evaluate(out, d), old.evaluate(out, d))
    for t in out[::7]:
        assert np.array_equal(new.state(t), old.state(t))
    right_ends = old.breakpoints[(old.breakpoints >= b) & (old.breakpoints < old.t_end)]
    for t in right_ends:
        i, j = window_index(old, t), window_index(new, t)
        assert np.array_equal(new.knot_state(j, "right"), old.knot_state(i, "right"))


# ------------------------------------------------------------------ basics
@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("order", ORDERS)
@pytest.mark.parametrize("equalize", [False, True])
def test_window_continuity_and_untouched_parts(method: str, order: int, equalize: bool) -> None:
    old = example_v()
    new = replace_via_point(old, 2, 100.0, now=0.0, order=order, method=method, equalize=equalize)
    assert new.n_segments == 4 and new.via_mask.all()
    tk = 3.5 if equalize else 3.0
    assert new.knot_times.tolist() == [0.0, 2.0, tk, 5.0, 8.0]
    assert float(new.evaluate(tk)) == pytest.approx(100.0, abs=RTOL * 120.0)
    check_continuity(new, order, [1, 2, 3])
    assert_same_outside(old, new, 2.0, 5.0)
    assert new.segment_kinds[1:3] == (("trigonometric",) * 2 if method == "trig" else
                                      ("polynomial",) * 2)
    assert new.info["window"] == (2.0, 5.0) and new.info["replaced_index"] == 2
    assert new.info["knot_derivatives"].shape == (order, 1)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("order", ORDERS)
def test_jerk_continuous_at_window_ends_even_where_the_cubic_was_not(method: str, order: int) -> None:
    old = example_v()
    i1 = 1  # t_1 = 2: the cubic's jerk jumps there
    jump = old.knot_state(i1, "left")[3] - old.knot_state(i1, "right")[3]
    assert abs(float(jump[0])) > 1.0
    new = replace_via_point(old, 2, 100.0, now=0.0, order=order, method=method)
    # The new segment starts with the *left* limit at t_1 (the executed side).
    left_new = new.knot_state(1, "right", order - 1)
    assert np.allclose(left_new, old.knot_state(1, "left", order - 1), rtol=1e-12, atol=1e-9)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("order", ORDERS)
def test_many_joints_equal_per_joint_results(method: str, order: int) -> None:
    old = seven_joints()
    pos = np.linspace(-1.0, 1.0, 7)
    new = replace_via_point(old, 3, pos, now=0.3, order=order, method=method)
    x = np.linspace(old.t_start, old.t_end, 333)
    vals = new.evaluate(x, 2)
    for j in range(7):
        single = cubic_spline(old.knot_times, old.knot_positions[:, j])
        one = replace_via_point(single, 3, pos[j], now=0.3, order=order, method=method)
        assert one.scalar_joint
        np.testing.assert_allclose(one.evaluate(x, 2), vals[:, j], rtol=1e-10, atol=1e-9)
    check_continuity(new, order, window_junctions(new))


def test_saved_and_loaded_bit_for_bit() -> None:
    traj = seven_joints(9)
    for k, method in enumerate(METHODS * 2):
        traj = replace_via_point(traj, 2 + k, np.full(7, 0.1 * k), now=0.2 * k, method=method)
    back = Trajectory.from_json(traj.to_json())
    x = np.linspace(traj.t_start, traj.t_end, 257)
    for d in range(4):
        assert np.array_equal(back.evaluate(x, d), traj.evaluate(x, d))
    assert back.knot_times.tolist() == traj.knot_times.tolist()


def test_input_unchanged() -> None:
    old = example_v()
    before = old.to_json()
    replace_via_point(old, 2, 100.0, now=0.0, method="quintic")
    replace_via_point(old, 2, 100.0, now=2.5, method="trig")
    assert old.to_json() == before


# ------------------------------------------------------------------ min jerk oracle
def _jerk_cost(traj: Trajectory, a: float, b: float, breaks: list[float]) -> float:
    x, w = np.polynomial.legendre.leggauss(24)
    total = 0.0
    for lo, hi in zip(breaks[:-1], breaks[1:], strict=True):
        lo, hi = max(lo, a), min(hi, b)
        if hi <= lo:
            continue
        tt = 0.5 * (hi - lo) * (x + 1.0) + lo
        total += 0.5 * (hi - lo) * float(np.sum(w * traj.evaluate(tt, 3) ** 2))
    return total


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("order", ORDERS)
@pytest.mark.parametrize("now", [0.0, 2.4])
def test_free_derivatives_minimise_the_jerk(method: str, order: int, now: float) -> None:
    """Oracle: the cost is quadratic in the knot derivatives; recover its Hessian and
    gradient from quadrature of trajectories built with given derivatives."""
    old = example_v()
    new = replace_via_point(old, 2, 100.0, now=now, order=order, method=method)
    a, b = new.info["window"]
    brk = [a, 3.0, b]
    d0 = np.asarray(new.info["knot_derivatives"])[1:, 0]
    k = order - 1
    scale = np.array([10.0, 30.0, 100.0][:k])

    def cost(d: np.ndarray) -> float:
        traj = replace_via_point(old, 2, 100.0, now=now, order=order, method=method,
                                 derivatives=d)
        return _jerk_cost(traj, a, b, brk)

    c0 = cost(d0)
    grad = np.array([(cost(d0 + scale[i] * np.eye(k)[i]) - cost(d0 - scale[i] * np.eye(k)[i]))
                     / 2 for i in range(k)])
    curv = np.array([cost(d0 + scale[i] * np.eye(k)[i]) + cost(d0 - scale[i] * np.eye(k)[i])
                     - 2 * c0 for i in range(k)])
    assert np.all(curv > 0)
    assert np.all(np.abs(grad) <= 1e-7 * curv.max())
    rng = np.random.default_rng(1)
    for _ in range(5):
        assert cost(d0 + rng.normal(size=k) * scale) > c0


@pytest.mark.parametrize("order", ORDERS)
def test_trig_window_matches_knots_module(order: int) -> None:
    """The fast trig path equals min_jerk_derivatives + trig_segments on the window."""
    old = seven_joints(3)
    pos = np.arange(7.0)
    now = 0.5 * (old.knot_times[1] + old.knot_times[2])
    new = replace_via_point(old, 2, pos, now=now, order=order, method="trig")
    a, b = new.info["window"]
    tk = new.info["knot_time"]
    kd = np.zeros((3, order, 7))
    kd[0] = old.state(now, order - 1)
    kd[2] = old.knot_state(window_index(old, b), "right", order - 1)
    kd[1, 0] = pos
    mask = np.ones_like(kd, dtype=bool)
    mask[1, 1:] = False
    ref_kd, _ = min_jerk_derivatives([a, tk, b], kd[:, 0], order, optimize_with="actual",
                                     fixed=(mask, kd))
    np.testing.assert_allclose(new.info["knot_derivatives"], ref_kd[1], rtol=1e-9, atol=1e-9)
    ref = trig_segments([a, tk, b], ref_kd, order)
    x = np.linspace(a, b, 97)
    np.testing.assert_allclose(new.evaluate(x), ref.evaluate(x), rtol=1e-9, atol=1e-9)


def test_quintic_order3_is_two_quintics_order4_two_septics() -> None:
    old = example_v()
    for order, degree in ((3, 5), (4, 7)):
        new = replace_via_point(old, 2, 100.0, now=0.0, order=order, method="quintic")
        x = np.linspace(2.0, 4.99, 50)
        assert np.abs(new.evaluate(x, degree + 1)).max() == 0.0
        assert np.abs(new.evaluate(x, degree)).max() > 0.0


# ------------------------------------------------------------------ now
@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("order", ORDERS)
def test_now_before_previous_knot(method: str, order: int) -> None:
    old = example_v()
    for now in (-1.0, 1.0, 2.0):  # now <= t_{i-1} = 2: the paper's case
        new = replace_via_point(old, 2, 100.0, now=now, order=order, method=method)
        assert new.breakpoints.tolist() == T5.tolist()
        assert new.info["window"] == (2.0, 5.0)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("order", ORDERS)
@pytest.mark.parametrize("equalize", [False, True])
def test_now_inside_the_first_interval(method: str, order: int, equalize: bool) -> None:
    old = example_v()
    now = 2.37
    new = replace_via_point(old, 2, 100.0, now=now, order=order, method=method,
                            equalize=equalize)
    tk = 0.5 * (now + 5.0) if equalize else 3.0
    assert new.breakpoints.tolist() == [0.0, 2.0, now, tk, 5.0, 8.0]
    assert new.via_mask.tolist() == [True, True, False, True, True, True]
    assert new.knot_times.tolist() == [0.0, 2.0, tk, 5.0, 8.0]
    # The old segment is kept up to now (bit for bit) and the new one starts from its state.
    assert_same_outside(old, new, now, 5.0)
    assert np.allclose(new.knot_state(2, "right", order - 1),
                       old.state(now, order - 1)[:, None], rtol=1e-12, atol=1e-10)
    check_continuity(new, order, [2, 3, 4])


@pytest.mark.parametrize("method", METHODS)
def test_now_exactly_on_a_non_via_breakpoint(method: str) -> None:
    """Replanning twice: the second `now` falls on the first one's cut."""
    old = example_v()
    first = replace_via_point(old, 2, 100.0, now=2.4, method=method)
    second = replace_via_point(first, 2, 90.0, now=2.4, method=method)
    assert second.breakpoints.tolist() == [0.0, 2.0, 2.4, 3.0, 5.0, 8.0]
    assert_same_outside(first, second, 2.4, 5.0)
    check_continuity(second, 4, window_junctions(second))


@pytest.mark.parametrize("method", METHODS)
def test_knot_already_passed_raises_and_changes_nothing(method: str) -> None:
    old = example_v()
    before = old.to_json()
    for now in (3.0, 3.5, 10.0):
        with pytest.raises(ReplanError, match=r"`index`=2: it is already passed \(t_2=3\.0 s"):
            replace_via_point(old, 2, 100.0, now=now, method=method)
    assert old.to_json() == before


# ------------------------------------------------------------------ final knot
@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("order", ORDERS)
def test_final_knot_keeps_end_conditions(method: str, order: int) -> None:
    old = cubic_spline(T5, Q5, 0.0, 0.0)
    for now, start in ((0.0, 5.0), (6.0, 6.0)):
        new = replace_via_point(old, -1, 10.0, now=now, order=order, method=method)
        assert new.knot_times.tolist() == T5.tolist()
        end = new.knot_state(new.n_segments, "left", order - 1)
        old_end = old.knot_state(old.n_segments, "left", order - 1)
        assert float(end[0, 0]) == pytest.approx(10.0, abs=RTOL * 120.0)
        assert np.allclose(end[1:], old_end[1:], atol=1e-9)  # velocity 0 etc. kept
        assert_same_outside(old, new, start, 8.0 + 1.0)
        check_continuity(new, order, window_junctions(new))
        assert new.info["window"] == (start, 8.0)


def test_final_knot_with_given_end_derivatives() -> None:
    old = example_v()
    new = replace_via_point(old, 4, 10.0, now=0.0, order=3, method="quintic",
                            derivatives=[5.0, -1.0])
    end = new.knot_state(4, "left", 2)[:, 0]
    np.testing.assert_allclose(end, [10.0, 5.0, -1.0], rtol=1e-12, atol=1e-10)


# ------------------------------------------------------------------ other trajectories
@pytest.mark.parametrize("method", METHODS)
def test_index_counts_via_points_not_extra_knots(method: str) -> None:
    old = cubic_spline(T5, Q5, start_acceleration=0.0, end_acceleration=0.0,
                       acceleration_method="extra_knots")
    assert old.n_segments == 6 and old.knot_times.tolist() == T5.tolist()
    # Knot 1 (t=2): the window [t_0, t_2] swallows the extra knot at t=1.
    new = replace_via_point(old, 1, 70.0, now=0.0, method=method)
    assert new.breakpoints.tolist() == [0.0, 2.0, 3.0, 5.0, 6.5, 8.0]
    assert float(new.evaluate(2.0)) == pytest.approx(70.0, abs=RTOL * 120.0)
    # The start state (right limit at t_0) is kept: rest with zero acceleration.
    np.testing.assert_allclose(new.knot_state(0, "right", 3)[:3, 0], [120.0, 0.0, 0.0],
                               atol=1e-9)
    check_continuity(new, 4, [1, 2])
    assert_same_outside(old, new, 0.0, 3.0)


@pytest.mark.parametrize("method", METHODS)
def test_on_a_trig_trajectory(method: str) -> None:
    kd, _ = min_jerk_derivatives(T5, Q5, 4)
    old = trig_segments(T5, kd, 4)
    new = replace_via_point(old, 3, 100.0, now=2.5, method=method)
    check_continuity(new, 4, window_junctions(new))
    assert_same_outside(old, new, 2.5, 8.0 + 1.0)


@pytest.mark.parametrize("first", METHODS)
@pytest.mark.parametrize("second", METHODS)
def test_successive_replacements_same_and_neighbouring_knots(first: str, second: str) -> None:
    old = seven_joints(5)
    tk = old.knot_times
    rng = np.random.default_rng(2)
    traj = old
    history = [traj]
    for index, now in ((2, 0.0), (2, 0.5 * (tk[1] + tk[2])), (3, tk[2] - 0.01), (2, tk[2] - 0.2),
                       (4, tk[3]), (5, tk[3] + 0.1), (4, tk[3] + 0.05)):
        method = first if len(history) % 2 else second
        try:
            new = replace_via_point(traj, index, rng.normal(size=7), now=now, method=method)
        except ReplanError:
            assert now >= traj.knot_times[index]
            continue
        check_continuity(new, 4, window_junctions(new))
        a, b = new.info["window"]
        assert_same_outside(traj, new, a, b)
        assert new.knot_times.shape == tk.shape
        assert len(new.blocks) <= 8
        traj = new
        history.append(new)
    assert len(history) >= 6


def test_many_successive_replacements_stay_compact() -> None:
    """Sixty replacements mixing methods and orders: the block count stays bounded
    (blocks are merged per family and layout) and untouched parts stay bit-identical."""
    traj = seven_joints(7)
    rng = np.random.default_rng(0)
    for k in range(60):
        index = 1 + k % (traj.knot_times.size - 1)
        new = replace_via_point(traj, index, rng.normal(size=7), now=0.0,
                                method=METHODS[k % 2], order=ORDERS[(k // 2) % 2])
        check_continuity(new, ORDERS[(k // 2) % 2], window_junctions(new))
        a, b = new.info["window"]
        assert_same_outside(traj, new, a, b)
        assert len(new.blocks) <= 8
        assert sum(blk.n_segments for blk in new.blocks) <= 3 * new.n_segments + 8
        traj = new


# ------------------------------------------------------------------ errors
@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"index": 0}, r"`index`=0 is the start knot"),
        ({"index": 5}, r"`index` must be in 1\.\.4 .* got 5"),
        ({"index": -5}, r"`index`=-5 is the start knot"),
        ({"index": -6}, r"`index` must be in 1\.\.4 .* got -6"),
        ({"index": 1.0}, r"`index` must be an integer"),
        ({"index": True}, r"`index` must be an integer"),
        ({"position": [1.0, 2.0]}, r"`position` must have shape \(1,\).*got shape \(2,\)"),
        ({"position": float("nan")}, r"`position` must be finite; position\[0\]=nan"),
        ({"position": "abc"}, r"`position` must be numeric"),
        ({"now": float("nan")}, r"`now` must be a finite time"),
        ({"now": None}, r"`now` must be a finite time"),
        ({"method": "cubic"}, r"`method` must be one of 'trig', 'quintic'; got 'cubic'"),
        ({"order": 5}, r"`order` must be 3 or 4; got 5"),
        ({"order": 3.0}, r"`order` must be 3 or 4"),
        ({"derivatives": [1.0, 2.0]}, r"`derivatives` must have shape \(3, 1\)"),
        ({"equalize": "yes"}, r"`equalize` must be True or False; got 'yes'"),
        ({"derivatives": [1.0, np.inf, 0.0]}, r"`derivatives` must be finite; derivatives\[1, 0\]"),
    ],
)
def test_errors(kwargs: dict, match: str) -> None:
    args = {"index": 2, "position": 100.0, "now": 0.0, "method": "quintic", "order": 4} | kwargs
    with pytest.raises(InputError, match=match):
        replace_via_point(example_v(), **args)


def test_errors_many_joints_and_bad_trajectory() -> None:
    old = seven_joints()
    with pytest.raises(InputError, match=r"`position` must have shape \(7,\).*got shape \(\)"):
        replace_via_point(old, 2, 1.0, now=0.0)
    with pytest.raises(InputError, match=r"`position` must have shape \(7,\).*\(3,\)"):
        replace_via_point(old, 2, np.zeros(3), now=0.0)
    frozen = np.zeros(3)
    frozen.setflags(write=False)  # a read-only array is checked like any other
    with pytest.raises(InputError, match=r"`position` must have shape \(7,\).*\(3,\)"):
        replace_via_point(old, 2, frozen, now=0.0)
    good = np.zeros(7)
    good.setflags(write=False)
    assert replace_via_point(old, 2, good, now=0.0).evaluate(0.0).shape == (7,)
    with pytest.raises(InputError, match=r"`position` must be finite; position\[4\]=nan"):
        replace_via_point(old, 2, np.r_[np.zeros(4), np.nan, np.zeros(2)], now=0.0)
    with pytest.raises(InputError, match=r"`trajectory` must be a splinetraj Trajectory"):
        replace_via_point(np.zeros(3), 1, 1.0, now=0.0)  # type: ignore[arg-type]
    with pytest.raises(ReplanError, match="already passed"):
        replace_via_point(old, 1, np.zeros(7), now=old.knot_times[1])


# ------------------------------------------------------------------ hypothesis
@st.composite
def requests(draw: st.DrawFn) -> tuple:
    n_knots = draw(st.integers(3, 7))
    h = draw(st.lists(st.floats(0.2, 3.0), min_size=n_knots - 1, max_size=n_knots - 1))
    times = np.cumsum([0.0] + h)
    nj = draw(st.integers(1, 3))
    seed = draw(st.integers(0, 2**31))
    rng = np.random.default_rng(seed)
    q = rng.uniform(-2.0, 2.0, size=(n_knots, nj))
    index = draw(st.integers(1, n_knots - 1))
    frac = draw(st.floats(0.0, 0.95))
    before = draw(st.booleans())
    t_prev, t_i = times[index - 1], times[index]
    now = t_prev - 1.0 if before else t_prev + frac * (t_i - t_prev)
    pos = rng.uniform(-3.0, 3.0, size=nj)
    method = draw(st.sampled_from(METHODS))
    order = draw(st.sampled_from(ORDERS))
    equalize = draw(st.booleans())
    return times, q, index, now, pos, method, order, equalize


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(requests())
def test_random_requests(req: tuple) -> None:
    times, q, index, now, pos, method, order, equalize = req
    old = cubic_spline(times, q)
    new = replace_via_point(old, index, pos, now=now, order=order, method=method,
                            equalize=equalize)
    a, b = new.info["window"]
    check_continuity(new, order, window_junctions(new))
    assert_same_outside(old, new, a, b if index < times.size - 1 else b + 1.0)
    tk = new.info["knot_time"]
    np.testing.assert_allclose(new.evaluate(np.array([tk]))[0], pos, rtol=1e-10, atol=1e-10)
    assert new.knot_times.size == times.size


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(requests(), st.lists(st.tuples(st.integers(1, 6), st.sampled_from(METHODS),
                                      st.sampled_from(ORDERS), st.booleans()),
                            min_size=1, max_size=3))
def test_random_requests_on_replanned_trajectories(req: tuple, earlier: list) -> None:
    """Any trajectory of the library: first apply up to three random replacements
    (methods, orders, equalize mixed), then the random request."""
    times, q, index, now, pos, method, order, equalize = req
    traj = cubic_spline(times, q)
    rng = np.random.default_rng(len(earlier))
    for k, meth, m, eq in earlier:
        k = 1 + (k - 1) % (times.size - 1)
        traj = replace_via_point(traj, k, rng.normal(size=q.shape[1]), now=-1.0, method=meth,
                                 order=m, equalize=eq)
    t_i = traj.knot_times[index]
    if now >= t_i:  # an earlier equalize moved the knot before `now`: must be refused
        with pytest.raises(ReplanError, match="already passed"):
            replace_via_point(traj, index, pos, now=now, order=order, method=method)
        return
    new = replace_via_point(traj, index, pos, now=now, order=order, method=method,
                            equalize=equalize)
    a, b = new.info["window"]
    check_continuity(new, order, window_junctions(new))
    assert_same_outside(traj, new, a, b)
    assert new.knot_times.size == times.size


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_long_replanning_chain_keeps_the_executed_part_bit_for_bit(seed: int) -> None:
    """Many successive replacements (mixed methods and orders, `now` advancing, blocks
    merged beyond the block limit): each new trajectory reproduces the previous one
    exactly before its window, for every derivative."""
    rng = np.random.default_rng(seed)
    traj = cubic_spline(np.linspace(0.0, 4.0, 9), rng.normal(size=(9, 7)))
    now = 0.0
    checked = 0
    for _ in range(50):
        now += rng.uniform(0.0, 0.06)
        k = int(rng.integers(1, 9))
        try:
            new = replace_via_point(traj, k, rng.normal(size=7), now=now,
                                    method=("quintic", "trig")[k % 2],
                                    order=int(rng.integers(3, 5)))
        except ReplanError:
            continue
        start = new.info["window"][0]
        for t in np.linspace(0.0, start, 12, endpoint=False):
            assert np.array_equal(new.state(t, 3), traj.state(t, 3))
            checked += 1
        traj = new
    assert checked > 100


def test_replanned_trajectory_evaluates_the_same_sorted_or_shuffled() -> None:
    """Sorted samples take the run-by-run path of a multi-block trajectory, shuffled
    ones the gather path: the same bits, and the same as evaluating one time at a time."""
    rng = np.random.default_rng(11)
    traj = cubic_spline(np.linspace(0.0, 7.0, 8), rng.normal(size=(8, 3)))
    traj = replace_via_point(traj, 3, rng.normal(size=3), now=1.0, method="trig", order=4)
    traj = replace_via_point(traj, 5, rng.normal(size=3), now=3.5, method="quintic", order=4)
    assert len(traj.blocks) >= 2
    t = np.linspace(0.0, 7.0, 2001)
    perm = rng.permutation(t.size)
    for d in range(4):
        sorted_vals = traj.evaluate(t, d)
        shuffled = traj.evaluate(t[perm], d)
        assert np.array_equal(shuffled, sorted_vals[perm])
        for k in (0, 700, 1500, 2000):
            assert np.array_equal(traj.evaluate(t[k], d), sorted_vals[k])
    allv = traj.evaluate_all(t, 3)
    assert all(np.array_equal(a, traj.evaluate(t, d)) for d, a in enumerate(allv))
    assert traj.evaluate(np.empty(0)).shape == (0, 3)  # no samples, no runs


@pytest.mark.parametrize("gap", [0.2, 0.0117, 0.003, 1e-4])
def test_a_short_first_segment_matches_the_state_to_its_own_rounding(gap: float) -> None:
    """Found by hypothesis (test_random_requests_on_replanned_trajectories): `now` just
    before the replaced knot makes the window's first segment `gap` long, and the new
    position 2 rad away makes its jerk reach 1e7 (gap 0.0117 s) to 2e13 (1e-4 s). The
    jerk then jumps at the window's start by 5e-8 .. 0.12 against the old trajectory's
    1.34, i.e. 4-7e-15 of the segment's own largest jerk: the rounding of its
    coefficients, not a wrong segment. check_continuity measures jumps against that."""
    traj = cubic_spline([0.0, 1.6875, 3.375], [[0.5], [-0.9], [-1.8]])
    new = replace_via_point(traj, 1, [-2.9], now=1.6875 - gap, method="trig", order=4)
    i = window_index(new, new.info["window"][0])
    jump = np.abs(new.knot_state(i, "left", 3)[3] - new.knot_state(i, "right", 3)[3]).max()
    assert jump <= 1e-13 * _peaks(new, i, 4)[3].max()
    for r in range(3):  # position, velocity, acceleration: to the junction's own scale too
        left, right = new.knot_state(i, "left", 3)[r], new.knot_state(i, "right", 3)[r]
        assert np.abs(left - right).max() <= 1e-9 * _peaks(new, i, 4)[r].max()
    check_continuity(new, 4, window_junctions(new))

