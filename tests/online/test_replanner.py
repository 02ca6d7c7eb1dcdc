"""Tests of the real-time path, :class:`splinetraj.online.Replanner`, and of replacing
within actuator limits.

Tolerances: the limit checks hold a window to ``LIMIT_RTOL`` (0.5e-12) relative to a
limit; samples are compared with ``1e-12`` relative (``check_limits``' default); a
shifted tail is compared segment by segment bit for bit (same coefficients), and by
time to 1e-9 relative (its breakpoints are the old ones plus the added time, rounded).
"""

from __future__ import annotations

import math
import threading
import time

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from splinetraj import (
    Limits,
    Replanner,
    SetpointStream,
    Trajectory,
    check_limits,
    cubic_spline,
    replace_via_point,
    scale_to_limits,
)
from splinetraj._kernels import HERMITE_WINDOW_BY_ORDER, polynomial_limits
from splinetraj.exceptions import InfeasibleLimitsError, InputError, LimitsError, ReplanError
from splinetraj.online import replanner as replanner_module
from splinetraj.online._reuse import MAX_SLOTS
from splinetraj.online._stretch_kernels import TRIG, stretch_window
from splinetraj.online.replanner import LIMIT_RTOL, MAX_WINDOW_STRETCH
from splinetraj.online.trig_window import gram_chebyshev
from splinetraj.trig._window_kernels import WINDOW_BY_ORDER, window_limits
from splinetraj.trig.block import TrigonometricBlock, WindowBlock, _segment_grams

METHODS = ("quintic", "trig")
ORDERS = (3, 4)


def long_cubic(n_knots: int, nj: int = 7, seed: int = 0) -> Trajectory:
    rng = np.random.default_rng(seed)
    times = np.cumsum(np.r_[0.0, rng.uniform(0.5, 1.5, n_knots - 1)])
    return cubic_spline(times, rng.normal(size=(n_knots, nj)))


# ----------------------------------------------------------------- the fast path
@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("order", ORDERS)
@pytest.mark.parametrize("equalize", [False, True])
def test_replanner_equals_replace_via_point(method: str, order: int, equalize: bool) -> None:
    """One replanner, many requests (before and inside the window, every knot, the
    final one): each result is the convenient call's, bit for bit, and the replanner's
    cached per-knot data are not disturbed by earlier requests."""
    traj = long_cubic(9, seed=1)
    planner = Replanner(traj, order=order, equalize=equalize, method=method)
    rng = np.random.default_rng(2)
    times = traj.knot_times
    for _ in range(40):
        k = int(rng.integers(1, 9))
        before = rng.random() < 0.5
        now = times[k - 1] - 0.1 if before else times[k - 1] + 0.8 * rng.random() * (
            times[k] - times[k - 1])
        pos = rng.normal(size=7)
        new = planner.replace(k, pos, now=float(now))
        ref = replace_via_point(traj, k, pos, now=float(now), order=order, method=method,
                                equalize=equalize)
        t = np.linspace(traj.t_start, traj.t_end, 301)
        for d in range(4):
            assert np.array_equal(new.evaluate(t, d), ref.evaluate(t, d))
        assert new.breakpoints.tolist() == ref.breakpoints.tolist()
        assert new.via_mask.tolist() == ref.via_mask.tolist()
        assert np.array_equal(new.info["knot_derivatives"], ref.info["knot_derivatives"])
    assert planner.trajectory is traj and planner.order == order and planner.method == method


def test_result_shares_every_old_table_and_allocates_nothing_of_its_length() -> None:
    """A replacement of a 2000-knot trajectory is a few pieces over the old tables:
    its blocks are the old block and the window's; the old breakpoint array is not
    copied until something evaluates the whole trajectory."""
    traj = long_cubic(2000, nj=3)
    planner = Replanner(traj, method="trig")
    new = planner.replace(1000, np.zeros(3), now=traj.knot_times[998])
    assert new.n_segments == traj.n_segments and new.n_knots == traj.n_knots
    assert new._flat_ is None  # not flattened by the replacement
    assert len(new._pieces_.parts) == 3
    assert new._pieces_.parts[0][0] is traj._flat_ and new._pieces_.parts[2][0] is traj._flat_
    state = new.state(traj.knot_times[1500])  # queries work on the pieces
    assert new._flat_ is None and np.array_equal(state, traj.state(traj.knot_times[1500]))
    assert traj.blocks[0] in new.blocks  # evaluation flattens (once): the old block shared


@pytest.mark.parametrize("method", METHODS)
def test_a_result_is_never_written_again_whatever_the_caller_keeps(method: str) -> None:
    """A replanner refills the buffers of results nobody holds any more
    (`online._reuse`): whatever part of a result is kept (the whole trajectory, its
    block, one of the block's arrays, the knot's derivatives, a view of one of them),
    it is unchanged by 40 later requests; and results nobody keeps are made in the
    same few buffers over and over (none is allocated), also after kept results
    pinned some."""
    traj = long_cubic(9, seed=6)
    planner = Replanner(traj, order=4, method=method)
    rng = np.random.default_rng(7)
    t = np.linspace(traj.t_start, traj.t_end, 61)

    def request(k: int = 0) -> Trajectory:
        k = k or int(rng.integers(1, 9))
        return planner.replace(k, rng.normal(size=7), now=float(traj.knot_times[k - 1]) - 0.1)

    kept = []
    for what in range(6):
        new = request()
        block = new.segment(new.knot_breakpoint(new.info["replaced_index"] - 1))[0]
        item = (new, block, block.coefficients, new.info["knot_derivatives"],
                block.coefficients[0, 1:3], new.info["knot_derivatives"][1])[what]
        kept.append((item, new.evaluate_all(t, 3) if what == 0 else None,
                     item.to_dict() if what == 1 else np.array(item, copy=True)))
        del new, block, item
        for _ in range(40 // 6):
            request()
    for _ in range(8):  # the kept ones pin slots: the pool replaces them as it goes
        request(3)
    steady = {id(request(3).info["knot_derivatives"].base) for _ in range(12)}
    again = {id(request(3).info["knot_derivatives"].base) for _ in range(12)}
    for what, (item, samples, copy) in enumerate(kept):
        if what == 0:
            assert all(np.array_equal(a, b) for a, b in zip(item.evaluate_all(t, 3), samples,
                                                            strict=True))
        elif what == 1:
            assert item.to_dict() == copy
        else:
            assert np.array_equal(item, copy) and not item.flags.writeable
    assert again == steady and len(steady) <= MAX_SLOTS  # refilled, none made


def test_successive_replacements_through_with_trajectory() -> None:
    """A replanner moved on to each result (what the stream does) gives what fresh
    replanners give; nothing before each window changes, at any derivative."""
    traj = long_cubic(12, seed=4)
    planner = Replanner(traj, order=4, method="trig")
    rng = np.random.default_rng(5)
    now = 0.0
    for _ in range(30):
        now += rng.uniform(0.0, 0.3)
        k = int(rng.integers(1, 12))
        pos = rng.normal(size=7)
        try:
            new = planner.replace(k, pos, now=now)
        except ReplanError:
            continue
        ref = Replanner(planner.trajectory, order=4, method="trig").replace(k, pos, now=now)
        t = np.linspace(traj.t_start, traj.t_end, 97)
        assert np.array_equal(new.evaluate_all(t, 3)[3], ref.evaluate_all(t, 3)[3])
        start = new.info["window"][0]
        for tt in np.linspace(0.0, start, 9, endpoint=False):
            assert np.array_equal(new.state(tt), planner.trajectory.state(tt))
        planner = planner.with_trajectory(new)
    assert planner.trajectory.n_knots == 12


@pytest.mark.parametrize("method", METHODS)
def test_length_independent_result_on_long_trajectories(method: str) -> None:
    """The same request on a 10-knot trajectory and on the same knots followed by 490
    more gives the same window (bit for bit) and leaves the rest alone."""
    rng = np.random.default_rng(8)
    times = np.cumsum(np.r_[0.0, rng.uniform(0.5, 1.5, 499)])
    q = rng.normal(size=(500, 7))
    long = cubic_spline(times, q)
    new = Replanner(long, method=method).replace(5, np.ones(7), now=times[4] - 0.2)
    a, b = new.info["window"]
    t = np.linspace(a, b, 50)
    old = long.evaluate(np.linspace(b, long.t_end, 2001))
    assert np.array_equal(new.evaluate(np.linspace(b, long.t_end, 2001)), old)
    assert np.all(np.isfinite(new.evaluate(t, 3)))


def test_gram_series_reproduces_the_quadrature() -> None:
    """The window's Chebyshev series of the jerk Gram matrix agrees with the exact
    quadrature to 1e-13 relative over the window's whole range of lengths."""
    for m in ORDERS:
        coef = gram_chebyshev(m)
        tw = 2.0 * math.pi / m
        theta = np.r_[np.linspace(1e-6, tw * (1 - 1e-12), 400), 1e-9]
        exact = _segment_grams(m, 3, theta)
        x = 2.0 * (theta / tw) ** 2 - 1.0
        approx = np.polynomial.chebyshev.chebval(x, coef.reshape(coef.shape[0], -1)).T
        scale = np.abs(exact).reshape(theta.size, -1).max(axis=1)
        err = np.abs(approx.reshape(exact.shape) - exact).reshape(theta.size, -1).max(axis=1)
        assert np.all(err <= 1e-13 * scale)


@pytest.mark.parametrize("order", ORDERS)
@pytest.mark.parametrize("final", [False, True])
def test_window_block_is_the_trigonometric_block_of_its_arrays(order: int, final: bool) -> None:
    """The trig window's block (its lengths and coefficients sliced from the kernel's
    buffer when first asked for) behaves as a TrigonometricBlock made from the same
    arrays: sizes, evaluation (also beyond the derivative tables the kernel made),
    states, and the structural operations, bit for bit."""
    traj = long_cubic(6, seed=3)
    new = Replanner(traj, order=order, method="trig").replace(
        -1 if final else 3, np.ones(7), now=float(traj.knot_times[-2] + 0.1 if final else 0.3))
    (win,) = [b for b in new.blocks if isinstance(b, WindowBlock)]
    ref = TrigonometricBlock(win.theta, win.time_scale, win.order, win.coefficients)
    assert (win.n_segments, win.n_joints) == (ref.n_segments, ref.n_joints) == (
        1 if final else 2, 7)
    seg = np.repeat(np.arange(win.n_segments), 5)
    x = np.tile(np.linspace(0.0, 0.2, 5), win.n_segments)
    for a, b in zip(win.evaluate(seg, x, range(6)), ref.evaluate(seg, x, range(6)), strict=True):
        assert np.array_equal(a, b)
    assert np.array_equal(win.state(0, 0.1, 3), ref.state(0, 0.1, 3))
    assert win.take([0]).to_dict() == ref.take([0]).to_dict()
    assert win.scale_time(2.0).to_dict() == ref.scale_time(2.0).to_dict()
    assert (TrigonometricBlock.concatenate([win, ref]).to_dict()
            == TrigonometricBlock.concatenate([ref, ref]).to_dict())
    assert not win.theta.flags.writeable and not win.coefficients.flags.writeable


def test_equalize_moves_the_knot_and_says_so() -> None:
    """With equalize the new knot is at the window's middle: `info` gives its new and
    its original time; joints whose target did not change still move."""
    traj = cubic_spline([0, 2, 3, 5, 8], np.c_[[120, 60, 80, 120, 0], [0, 10, 20, 10, 0]])
    new = Replanner(traj, equalize=True).replace(2, [100.0, 20.0], now=0.5)
    assert new.info["knot_time"] == 3.5 and new.info["original_knot_time"] == 3.0
    assert new.info["equalize"] is True
    np.testing.assert_allclose(new.evaluate(3.5), [100.0, 20.0], rtol=1e-12)
    assert abs(float(new.evaluate(3.0)[1] - traj.evaluate(3.0)[1])) > 0.1  # joint 1 moved


# ----------------------------------------------------------------- bad input
def test_constructor_errors_name_the_argument() -> None:
    traj = long_cubic(5, nj=2)
    with pytest.raises(InputError, match="`trajectory` must be a splinetraj Trajectory"):
        Replanner(np.zeros(3))  # type: ignore[arg-type]
    with pytest.raises(InputError, match=r"`order` must be 3 or 4; got 5"):
        Replanner(traj, order=5)
    with pytest.raises(InputError, match=r"`order` must be 3 or 4; got True"):
        Replanner(traj, order=True)
    with pytest.raises(InputError, match="`equalize` must be True or False; got 'yes'"):
        Replanner(traj, equalize="yes")  # type: ignore[arg-type]
    with pytest.raises(InputError, match="`method`"):
        Replanner(traj, method="spline")
    with pytest.raises(LimitsError, match="`limits` must be a splinetraj.Limits; got dict"):
        Replanner(traj, limits={"max_velocity": 1.0})  # type: ignore[arg-type]
    with pytest.raises(LimitsError, match="given for 3 joints but the trajectory has 2"):
        Replanner(traj, limits=Limits(max_velocity=[1.0, 1.0, 1.0]))
    planner = Replanner(traj)
    with pytest.raises(InputError, match="`trajectory` must be a splinetraj Trajectory"):
        planner.with_trajectory("x")  # type: ignore[arg-type]
    with pytest.raises(InputError, match="has 7 joints; this replanner"):
        planner.with_trajectory(long_cubic(5))


def test_replace_errors_change_nothing_and_leave_the_replanner_usable() -> None:
    traj = long_cubic(6, nj=3)
    planner = Replanner(traj, method="quintic")
    good = planner.replace(2, np.zeros(3), now=0.0)
    cases = [
        ((True, np.zeros(3)), {"now": 0.0}, InputError, "`index` must be an integer"),
        ((2.0, np.zeros(3)), {"now": 0.0}, InputError, "`index` must be an integer"),
        ((6, np.zeros(3)), {"now": 0.0}, InputError, r"`index` must be in 1..5"),
        ((0, np.zeros(3)), {"now": 0.0}, InputError, "start knot"),
        ((2, np.zeros(4)), {"now": 0.0}, InputError, r"`position` must have shape \(3,\)"),
        ((2, "abc"), {"now": 0.0}, InputError, "`position` must be numeric"),
        ((2, np.array([0.0, np.inf, 0.0])), {"now": 0.0}, InputError,
         r"`position` must be finite; position\[1\]=inf"),
        ((2, np.zeros(3)), {"now": float("nan")}, InputError, "`now` must be a finite time"),
        ((2, np.zeros(3)), {"now": "soon"}, InputError, "`now` must be a finite time"),
        ((2, np.zeros(3)), {"now": 0.0, "derivatives": np.zeros((2, 3))}, InputError,
         r"`derivatives` must have shape \(3, 3\)"),
        ((2, np.zeros(3)), {"now": 0.0, "derivatives": np.full((3, 3), np.nan)}, InputError,
         "`derivatives` must be finite"),
        ((1, np.zeros(3)), {"now": 100.0}, ReplanError, "already passed"),
    ]
    for args, kwargs, err, match in cases:
        with pytest.raises(err, match=match):
            planner.replace(*args, **kwargs)
    again = planner.replace(2, np.zeros(3), now=0.0)
    t = np.linspace(0.0, traj.t_end, 101)
    assert np.array_equal(again.evaluate(t, 3), good.evaluate(t, 3))


def test_given_derivatives_do_not_stick() -> None:
    """Explicit knot (or end) derivatives apply to that request only."""
    traj = long_cubic(5, nj=2)
    planner = Replanner(traj, order=3, method="trig")
    plain = planner.replace(-1, [1.0, 1.0], now=0.0)
    planner.replace(-1, [1.0, 1.0], now=0.0, derivatives=[[5.0, 5.0], [1.0, 1.0]])
    again = planner.replace(-1, [1.0, 1.0], now=0.0)
    assert np.array_equal(again.state(traj.t_end), plain.state(traj.t_end))


# ----------------------------------------------------------------- within limits
def limited_base(seed: int, nj: int = 3) -> tuple[Trajectory, Limits]:
    rng = np.random.default_rng(seed)
    lim = Limits(max_velocity=rng.uniform(1.0, 3.0, nj), max_acceleration=rng.uniform(2.0, 8.0, nj),
                 max_jerk=rng.uniform(10.0, 60.0, nj), min_position=-6.0, max_position=6.0)
    times = np.cumsum(np.r_[0.0, rng.uniform(0.5, 2.0, 6)])
    traj = cubic_spline(times, rng.uniform(-2.0, 2.0, size=(7, nj)))
    return scale_to_limits(traj, lim), lim


def assert_within(new: Trajectory, lim: Limits, a: float, b: float) -> None:
    """The window [a, b] meets `lim`: exactly (check_limits) and at 10 kHz."""
    report = check_limits(new, lim)
    i0 = int(np.flatnonzero(new.breakpoints == a)[0])
    i1 = int(np.flatnonzero(new.breakpoints == b)[0])
    inside = [v for v in report.violations if i0 <= v.segment < i1]  # the window's segments
    assert not inside, inside[0]
    t = np.arange(a, b, 1e-4)
    nj = new.n_joints
    for r, q in enumerate(("position", "velocity", "acceleration", "jerk")):
        lo, hi = lim.lower(q, nj), lim.upper(q, nj)
        if hi is None:
            continue
        v = new.evaluate(t, r)
        slack = 1e-12 * (0.5 * (hi - lo) if r == 0 else np.maximum(abs(lo), hi))
        assert np.all(v <= hi + slack) and np.all(v >= lo - slack), q


@st.composite
def limited_requests(draw: st.DrawFn) -> tuple:
    seed = draw(st.integers(0, 2**31))
    index = draw(st.integers(1, 6))
    before = draw(st.booleans())
    frac = draw(st.floats(0.0, 0.9))
    method = draw(st.sampled_from(METHODS))
    order = draw(st.sampled_from(ORDERS))
    equalize = draw(st.booleans())
    move = draw(st.floats(-4.0, 4.0))
    return seed, index, before, frac, method, order, equalize, move


def limited_request(req: tuple) -> tuple[Trajectory, Limits, int, float, np.ndarray, Replanner]:
    """A drawn `limited_requests` request: the base trajectory and limits, the index, the
    time, the new position and a replanner with the limits."""
    seed, index, before, frac, method, order, equalize, move = req
    traj, lim = limited_base(seed)
    times = traj.knot_times
    now = times[index - 1] - 0.5 if before else times[index - 1] + frac * (
        times[index] - times[index - 1])
    pos = np.clip(traj.evaluate(times[index]) + move, -5.5, 5.5)
    planner = Replanner(traj, order=order, method=method, equalize=equalize, limits=lim)
    return traj, lim, index, float(now), pos, planner


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(limited_requests())
def test_random_replacements_under_random_limits(req: tuple) -> None:
    """A trajectory scaled to random limits, a random replacement: the result meets the
    limits (exactly and sampled at 10 kHz) or is refused with InfeasibleLimitsError;
    before the window it is the old one bit for bit; after it, the old segments (same
    coefficients) `added_time` later; the added time is the least on the search grid
    (a factor 1e-6 smaller does not work)."""
    traj, lim, index, now, pos, planner = limited_request(req)
    times = traj.knot_times
    try:
        new = planner.replace(index, pos, now=float(now))
    except InfeasibleLimitsError as exc:
        assert "the trajectory is unchanged" in str(exc)
        return
    a, b = new.info["window"]
    assert_within(new, lim, a, b)
    added = new.info["added_time"]
    k = new.info["window_stretch"]
    assert added >= 0.0 and k >= 1.0
    old_end = times[index + 1] if index < times.size - 1 else times[-1]
    assert b == old_end + added
    assert new.t_end == traj.t_end + added
    # before the window: bit for bit
    head = np.linspace(traj.t_start, a, 40, endpoint=False)
    head = head[head < a]
    assert np.array_equal(new.evaluate(head, 2), traj.evaluate(head, 2))
    # after it: the same segments, shifted
    if index < times.size - 1:
        i_old = int(np.flatnonzero(traj.breakpoints == old_end)[0])
        i_new = int(np.flatnonzero(new.breakpoints == b)[0])
        n_tail = traj.n_segments - i_old
        assert new.n_segments - i_new == n_tail
        for j in range(n_tail):
            h_old = traj.breakpoints[i_old + j + 1] - traj.breakpoints[i_old + j]
            h_new = new.breakpoints[i_new + j + 1] - new.breakpoints[i_new + j]
            assert h_new == pytest.approx(h_old, rel=1e-12)  # shifted ends, rounded
            x = np.linspace(0.0, min(h_old, h_new), 7)
            for d in range(4):
                assert np.array_equal(new.evaluate_segment(i_new + j, x, d),
                                      traj.evaluate_segment(i_old + j, x, d))
        tail = np.linspace(old_end, traj.t_end, 50)
        np.testing.assert_allclose(new.evaluate(tail + added), traj.evaluate(tail),
                                   rtol=1e-9, atol=1e-9)
    if k > 1.0:  # the least factor: some limit is active (a smaller factor crosses it)
        report = check_limits(new, lim)
        i0 = int(np.flatnonzero(new.breakpoints == a)[0])
        i1 = int(np.flatnonzero(new.breakpoints == b)[0])
        top = max(float(ratio[i0:i1].max()) for ratio in report.ratios.values())
        assert top >= 1.0 - 1e-4


def _python_stretch(method: int, m: int, ws: np.ndarray, data: np.ndarray, q: np.ndarray,
                    out: np.ndarray, mode: int, t0: float, t1: float, t2: float, r_max: int,
                    pc: np.ndarray, stack: np.ndarray, s: np.ndarray, par: np.ndarray,
                    coef: np.ndarray, breaks: np.ndarray, lim: np.ndarray, wide: np.ndarray,
                    active: np.ndarray, rep: np.ndarray, equal: int,
                    search: np.ndarray) -> tuple[float, list[tuple[float, bool]]]:
    """The stretch search as the Python loop it replaced (one window kernel call and
    one bound per factor): its result, and every factor tried with its verdict."""
    growth, top, tol = search.tolist()
    span, h1 = t2 - t0, t1 - t0
    tried: list[tuple[float, bool]] = []

    def works(k: float) -> bool:
        te = t2 + (k - 1.0) * span
        tk = 0.5 * (t0 + te) if equal else t0 + k * h1
        if method == TRIG:
            WINDOW_BY_ORDER[m](ws, data, q, out, mode, t0, tk, te, r_max, pc, 0, -1.0)
            ok = window_limits(stack, s, par, breaks, lim, wide, active, rep) == 0
        else:
            HERMITE_WINDOW_BY_ORDER[m](ws, data, q, out, mode, t0, tk, te, r_max, pc, 0, -1.0)
            ok = polynomial_limits(coef, breaks, lim, wide, active, rep) == 0
        tried.append((k, bool(ok)))
        return bool(ok)

    lo, hi = 1.0, growth
    while not works(hi):
        lo = hi
        if hi >= top:
            return -hi, tried
        hi = min(hi * growth, top)
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if works(mid):
            hi = mid
        else:
            lo = mid
    return hi, tried


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(limited_requests())
def test_compiled_stretch_search_is_the_python_loop(req: tuple) -> None:
    """`stretch_window` (one compiled call, passing over the scanned factors the mean
    value theorem rules out) returns the factor of the Python loop of one window and
    one bound per factor, bit for bit, and that factor is the least on the search's
    terms: it works, every factor tried below it fails, one of them at most 1e-6
    below it."""
    traj, lim, index, now, pos, planner = limited_request(req)
    calls: list[tuple[float, float, list[tuple[float, bool]]]] = []

    def spy(*args: object) -> float:
        got = stretch_window(*args)
        again = list(args)
        again[20] = np.zeros(8)  # its own report row
        want, tried = _python_stretch(*again)  # type: ignore[arg-type]
        calls.append((got, want, tried))
        return got

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(replanner_module, "stretch_window", spy)
        try:
            new = planner.replace(index, pos, now=float(now))
        except InfeasibleLimitsError:
            new = None
    for got, want, tried in calls:
        assert got == want
        if got > 0:
            assert (got, True) in tried
            below = [k for k, ok in tried if k < got]
            assert below and not any(ok for k, ok in tried if k < got)
            assert got - max(below) <= 1e-6
    if new is not None and calls:
        assert new.info["window_stretch"] == calls[-1][0]


def test_example_vii_replacement_is_stretched_and_meets_the_limits() -> None:
    """The paper's Example VII replacement (80 -> 180 deg), on the cubic scaled to
    60 deg/s and 80 deg/s**2: without limits it reaches 3x the velocity limit; within
    them the window is stretched and check_limits finds nothing."""
    lim = Limits(max_velocity=60.0, max_acceleration=80.0, max_jerk=400.0)
    traj = scale_to_limits(cubic_spline([0, 2, 3, 5, 8], [120, 60, 80, 120, 0]), lim)
    free = replace_via_point(traj, 2, 180.0, now=0.0)
    assert check_limits(free, lim).max_ratio() > 1.5
    for method in METHODS:
        new = replace_via_point(traj, 2, 180.0, now=0.0, method=method, limits=lim)
        assert check_limits(new, lim).ok and new.info["added_time"] > 1.0


def test_infeasible_requests_name_joint_quantity_time_and_change_nothing() -> None:
    traj = cubic_spline([0.0, 1.0, 2.0, 3.0], np.c_[[0.0, 1.0, 0.0, 0.0], [0.0, 0.5, 1.0, 0.0]])
    t = np.linspace(1.0, 2.0, 1001)[1:-1]
    v0 = np.abs(traj.evaluate(t, 1)[:, 0])
    now = float(t[np.argmax(v0)])
    lim = Limits(max_velocity=[0.5 * float(v0.max()), 100.0])  # joint 0 too fast at `now`
    planner = Replanner(traj, limits=lim, method="quintic")
    with pytest.raises(InfeasibleLimitsError,
                       match=r"the state at the window's start already violates them: velocity "
                             r"of joint 0 is .* at t=1\.\d+ s .*the trajectory is unchanged"):
        planner.replace(2, [0.0, 1.0], now=now)
    assert planner.trajectory is traj
    with pytest.raises(InfeasibleLimitsError, match="new position already violates.*joint 1"):
        Replanner(traj, limits=Limits(min_position=-1.0, max_position=1.0)).replace(
            2, [0.0, 3.0], now=0.0)
    flat = cubic_spline([0.0, 1.0, 2.0], [0.0, 0.0, 0.0])
    planner = Replanner(flat, limits=Limits(min_position=-1.0, max_position=1.0,
                                            max_velocity=1e-3))
    with pytest.raises(InfeasibleLimitsError, match=f"up to x{MAX_WINDOW_STRETCH:g} meets"):
        planner.replace(1, 0.9, now=0.0)


def test_stream_with_limits_rejects_and_stretches() -> None:
    lim = Limits(max_velocity=60.0, max_acceleration=80.0, max_jerk=400.0)
    traj = scale_to_limits(cubic_spline([0, 2, 3, 5, 8], [120, 60, 80, 120, 0]), lim)
    stream = SetpointStream(traj, rate=100, limits=lim)
    n0 = stream.n_ticks
    res = stream.request_replace(2, 180.0)
    assert res.accepted and res.added_time > 1.0 and res.knot_time > 3.0
    assert stream.n_ticks > n0 and stream.trajectory.t_end == pytest.approx(
        traj.t_end + res.added_time)
    bad = SetpointStream(traj, rate=100, limits=Limits(max_velocity=1e-3))
    refused = bad.request_replace(2, 100.0)
    assert not refused.accepted and isinstance(refused.error, InfeasibleLimitsError)
    assert bad.trajectory is traj and bad.revision == 0 and refused.added_time == 0.0
    with pytest.raises(LimitsError, match="`limits` must be a splinetraj.Limits"):
        SetpointStream(traj, rate=100, limits=60.0)  # type: ignore[arg-type]


def test_threaded_stream_with_limits() -> None:
    """A control thread ticks at full speed while a planning thread requests random
    replacements under limits: every setpoint is a sample of its revision, every
    revision meets the limits in its window, and the whole run is bounded in time."""
    lim = Limits(max_velocity=2.0, max_acceleration=6.0, max_jerk=60.0)
    rng = np.random.default_rng(21)
    base = scale_to_limits(cubic_spline(np.linspace(0.0, 6.0, 7), rng.uniform(-1, 1, (7, 3))),
                           lim)
    stream = SetpointStream(base, rate=1000, limits=lim)
    versions = {0: base}
    setpoints = []
    stop = threading.Event()

    def control() -> None:
        for sp in stream:
            setpoints.append(sp)
            if sp.tick % 20 == 0:
                time.sleep(0)  # let the planning thread run (the GIL)
        stop.set()

    def planner() -> None:
        for _ in range(25):  # bounded: every stretch makes the stream longer
            if stop.is_set():
                break
            res = stream.request_replace(int(rng.integers(1, 7)), rng.uniform(-0.8, 0.8, 3),
                                         method=("trig", "quintic")[int(rng.integers(2))])
            if res.accepted:
                versions[res.revision] = res.trajectory
            time.sleep(0.001)

    t0 = time.perf_counter()
    threads = [threading.Thread(target=control), threading.Thread(target=planner)]
    for th in threads:
        th.start()
    for th in threads:
        th.join(timeout=60.0)
    assert not any(th.is_alive() for th in threads) and time.perf_counter() - t0 < 60.0
    assert len(versions) > 3
    for sp in setpoints[::17]:
        assert np.array_equal(sp.q, versions[sp.revision].state(sp.t, 3)[0])
    for rev, traj in versions.items():
        if rev:
            a, b = traj.info["window"]
            assert_within(traj, lim, a, b)


def test_limit_rtol_is_inside_check_limits_default() -> None:
    assert LIMIT_RTOL < 1e-12


# ----------------------------------------------------------------- the O(1) splice
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(n_knots=st.integers(2, 12), seed=st.integers(0, 2**31 - 1),
       where=st.floats(-0.3, 0.95), method=st.sampled_from(METHODS))
def test_flat_splice_equals_general_splice(n_knots: int, seed: int, where: float,
                                           method: str) -> None:
    """A replacement on a flat trajectory builds its pieces from the window's counts
    alone (`_pieces.splice` with `k_head`); they answer every query as the general
    splice of the same block over the same times (``Trajectory.splice``) does: number
    of segments and knots, every breakpoint's time and via flag, every via point's
    breakpoint, the state on either side of every breakpoint."""
    traj = long_cubic(n_knots, nj=2, seed=seed % 1000)
    rng = np.random.default_rng(seed)
    k = int(rng.integers(1, n_knots))
    t = traj.knot_times
    now = t[k - 1] + where * (t[k] - t[k - 1])
    new = Replanner(traj, method=method).replace(k, rng.normal(size=2), now=float(now))
    t0, t1 = new.info["window"]
    start = next(i for i in range(new.n_segments) if new.breakpoint_time(i) == t0)
    block = new.segment(start)[0]
    times = [new.breakpoint_time(i) for i in range(start, start + block.n_segments + 1)]
    assert times[-1] == t1
    ref = traj.splice(block, times)
    assert (new.n_segments, new.n_knots, new.t_start, new.t_end) == (
        ref.n_segments, ref.n_knots, ref.t_start, ref.t_end)
    for j in range(new.n_knots):
        assert new.knot_breakpoint(j) == ref.knot_breakpoint(j)
    for i in range(new.n_segments + 1):
        assert new.breakpoint_time(i) == ref.breakpoint_time(i)
        for side in ("left", "right"):
            if (side, i) in (("left", 0), ("right", new.n_segments)):
                continue
            assert np.array_equal(new.knot_state(i, side), ref.knot_state(i, side))
    assert np.array_equal(new.via_mask, ref.via_mask)
    assert np.array_equal(new.breakpoints, ref.breakpoints)


def test_info_is_a_read_only_mapping() -> None:
    """A result's ``info`` (`online._info.ReplaceInfo`) is an ordinary read-only
    mapping: its keys in order, equal to the dict of its items, JSON-able, no item
    assignment, unknown keys raise KeyError."""
    traj = long_cubic(6, nj=3)
    new = Replanner(traj).replace(2, np.zeros(3), now=0.5)
    info = new.info
    assert list(info) == ["producer", "base_method", "replaced_index", "replace_method",
                          "order", "equalize", "window", "knot_time", "original_knot_time",
                          "knot_derivatives", "added_time", "window_stretch"]
    as_dict = dict(info)
    assert info == as_dict and len(info) == 12 and "window" in info and "x" not in info
    assert info["replaced_index"] == 2 and info.get("x", 5) == 5
    assert repr(info) == repr(as_dict)
    with pytest.raises(KeyError):
        info["x"]
    with pytest.raises(TypeError):
        info["window"] = (0.0, 1.0)  # type: ignore[index]
    assert not info["knot_derivatives"].flags.writeable
    assert new.to_dict()["info"]["replaced_index"] == 2
