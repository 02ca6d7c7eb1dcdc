"""Tests of what the online path keeps between calls: window look-ups carried across
revisions (`online._knots.Lineage`), the splice's cache of the pieces around a window,
and `replace_via_point`'s per-thread replanners. None of it may change a result: every
comparison here is bit for bit against a replanner made for the one call.
"""

from __future__ import annotations

import gc
import threading
import weakref
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from splinetraj import Limits, Replanner, Trajectory, cubic_spline, replace_via_point
from splinetraj.exceptions import InfeasibleLimitsError, InputError, ReplanError
from splinetraj.online import _knots
from splinetraj.online.replace import _RECENT, RECENT_TRAJECTORIES


def base(n_knots: int = 14, nj: int = 3, seed: int = 0) -> Trajectory:
    rng = np.random.default_rng(seed)
    times = np.cumsum(np.r_[0.0, rng.uniform(0.5, 1.5, n_knots - 1)])
    return cubic_spline(times, rng.normal(size=(n_knots, nj)))


def assert_same(a: Trajectory, b: Trajectory) -> None:
    """The same trajectory, bit for bit: tables, every derivative, info."""
    assert np.array_equal(a.breakpoints, b.breakpoints)
    assert np.array_equal(a.via_mask, b.via_mask)
    t = np.unique(np.r_[np.linspace(a.t_start, a.t_end, 211), a.breakpoints])
    for x, y in zip(a.evaluate_all(t, 3), b.evaluate_all(t, 3), strict=True):
        assert np.array_equal(x, y)
    for i in range(1, a.n_segments):  # one-sided states at every breakpoint
        assert np.array_equal(a.knot_state(i, "left"), b.knot_state(i, "left"))
    assert a.info.keys() == b.info.keys()
    for key, val in a.info.items():
        assert np.array_equal(val, b.info[key]) if isinstance(val, np.ndarray) else (
            val == b.info[key]), key


@st.composite
def sequences(draw: st.DrawFn) -> tuple[Any, ...]:
    method = draw(st.sampled_from(("trig", "quintic")))
    order = draw(st.sampled_from((3, 4)))
    equalize = draw(st.booleans())
    limited = draw(st.booleans())
    steps = draw(st.lists(st.tuples(st.integers(1, 13), st.floats(0.0, 1.0),
                                    st.floats(-2.0, 2.0), st.booleans()),
                          min_size=4, max_size=14))
    return method, order, equalize, limited, steps


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(sequences())
def test_carried_look_ups_give_what_a_new_replanner_gives(seq: tuple[Any, ...]) -> None:
    """Successive replacements by a replanner moved on to each of its results (look-ups
    carried, splices cached) equal, bit for bit, those of a replanner made for each
    request; rejected requests change nothing; with limits the tail shifts and only
    the look-ups before the window are carried."""
    method, order, equalize, limited, steps = seq
    traj = base()
    limits = Limits(max_velocity=6.0, max_acceleration=30.0, max_jerk=400.0) if limited else None
    planner = Replanner(traj, order=order, equalize=equalize, method=method, limits=limits)
    now = 0.0
    for k, frac, move, before in steps:
        times = traj.knot_times
        if before:  # before the window (or exactly at its start)
            now = min(now, float(times[k - 1]))
        else:
            now = max(now, float(times[k - 1] + frac * (times[k] - times[k - 1])))
        pos = traj.knot_positions[k] + move
        fresh = Replanner(traj, order=order, equalize=equalize, method=method, limits=limits)
        try:
            ref = fresh.replace(k, pos, now=now)
        except (ReplanError, InfeasibleLimitsError) as exc:
            with pytest.raises(type(exc)):
                planner.replace(k, pos, now=now)
            continue
        new = planner.replace(k, pos, now=now)
        assert_same(new, ref)
        again = planner.replace(k, pos, now=now)  # the splice's cache at this place
        assert_same(again, ref)
        new = again
        planner = planner.with_trajectory(new)
        traj = new


def test_look_ups_are_carried_where_the_replacement_left_them() -> None:
    """After replacing via point 6, the look-ups of 1..3 and 8.. are carried (8 with a
    new state at t_7), those of 4..7 made anew; with added time only 1..3."""
    traj = base(16)
    planner = Replanner(traj, method="quintic")
    for k in range(1, 16):
        planner.replace(k, traj.knot_positions[k], now=0.0)
    new = planner.replace(6, traj.knot_positions[6] + 1.0, now=0.0)
    moved = planner.with_trajectory(new)
    carried = {j for j in range(1, 16) if moved._lineage.find(j) is not None}
    assert carried == {1, 2, 3} | set(range(8, 16))
    assert moved._lineage.find(8).before is None and moved._lineage.find(9).before is not None
    assert Replanner(traj).with_trajectory(new)._lineage is None  # not its result
    scaled = traj.time_scaled(2.0)
    peak = np.abs(scaled.evaluate(np.linspace(0.0, scaled.t_end, 4001), 1)).max()
    slow = Replanner(scaled, method="quintic", limits=Limits(max_velocity=1.2 * peak))
    for k in (2, 9):
        slow.replace(k, scaled.knot_positions[k], now=0.0)
    stretched = slow.replace(6, scaled.knot_positions[6] + 10.0, now=0.0)
    assert stretched.info["added_time"] > 0
    lineage = slow.with_trajectory(stretched)._lineage
    assert lineage.find(2) is not None and lineage.find(9) is None


def test_lineage_is_bounded() -> None:
    """A chain of revisions keeps at most MAX_LINEAGE of them."""
    traj = base(30)
    planner = Replanner(traj, method="quintic")
    for _ in range(3 * _knots.MAX_LINEAGE):
        new = planner.replace(20, traj.knot_positions[20], now=0.0)
        planner = planner.with_trajectory(new)
        assert planner._lineage.depth <= _knots.MAX_LINEAGE


# ------------------------------------------------------ replace_via_point's replanners
def test_replace_via_point_keeps_recent_replanners_weakly() -> None:
    """Repeated and successive calls give a new replanner's results; at most
    RECENT_TRAJECTORIES trajectories are kept per thread, none of them alive."""
    traj = base()
    rng = np.random.default_rng(3)
    cur = traj
    for step in range(30):
        k = int(rng.integers(1, 14))
        pos = rng.normal(size=3)
        source = traj if step % 3 == 0 else cur  # the same one again, or the last result
        new = replace_via_point(source, k, pos, now=0.0, method="trig")
        assert_same(new, Replanner(source, method="trig").replace(k, pos, now=0.0))
        cur = new
        assert len(_RECENT.planners) <= RECENT_TRAJECTORIES
    ref = weakref.ref(cur)
    del cur, new, source
    gc.collect()
    assert ref() is None


def test_options_of_other_types_are_still_checked() -> None:
    traj = base()
    replace_via_point(traj, 2, np.zeros(3), now=0.0, equalize=True)
    with pytest.raises(InputError, match="`equalize` must be True or False"):
        replace_via_point(traj, 2, np.zeros(3), now=0.0, equalize=1)  # type: ignore[arg-type]
    with pytest.raises(InputError, match="`order` must be 3 or 4"):
        replace_via_point(traj, 2, np.zeros(3), now=0.0, order=True)
    got = replace_via_point(traj, 2, np.zeros(3), now=0.0, order=np.int64(4),
                            method=np.str_("trig"))
    assert_same(got, replace_via_point(traj, 2, np.zeros(3), now=0.0))
    with pytest.raises(InputError, match="`trajectory` must be a splinetraj Trajectory"):
        replace_via_point([1.0, 2.0], 1, 0.0, now=0.0)  # type: ignore[arg-type]


def test_replace_via_point_from_threads() -> None:
    """Threads calling it on one trajectory each get their own replanners: every
    result equals the one made alone."""
    traj = base(20, nj=7)
    rng = np.random.default_rng(8)
    reqs = [(int(rng.integers(1, 20)), rng.normal(size=7), float(rng.uniform(0.0, 3.0)))
            for _ in range(200)]
    expected = {}
    for n, (k, pos, now) in enumerate(reqs):
        try:
            expected[n] = Replanner(traj, method="quintic").replace(k, pos, now=now)
        except ReplanError:
            expected[n] = None
    errors: list[str] = []

    def work(offset: int) -> None:
        for n in list(range(offset, len(reqs))) + list(range(offset)):
            k, pos, now = reqs[n]
            try:
                got = replace_via_point(traj, k, pos, now=now, method="quintic")
            except ReplanError:
                got = None
            want = expected[n]
            if (got is None) != (want is None) or (got is not None and not np.array_equal(
                    got.evaluate(np.linspace(0.0, traj.t_end, 50), 2),
                    want.evaluate(np.linspace(0.0, traj.t_end, 50), 2))):
                errors.append(f"request {n} differs")

    threads = [threading.Thread(target=work, args=(37 * i,)) for i in range(4)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert not errors, errors[:3]


def test_window_look_up_agrees_with_the_public_queries() -> None:
    """What a replanner looks up for a via point (one walk over the pieces) equals
    what the trajectory's public queries give, on trajectories of many pieces, with
    shifted tails, extra knots and the final knot."""
    rng = np.random.default_rng(11)
    trajs = [cubic_spline(np.arange(9.0), rng.normal(size=(9, 2)),
                          acceleration_method="extra_knots")]
    cur = base(12, nj=2)
    lim = Limits(max_velocity=4.0)
    for i in range(30):
        k = int(rng.integers(1, 12)) if i % 5 else -1
        try:
            cur = replace_via_point(cur, k, rng.normal(size=2) * 2.0, now=float(
                rng.uniform(0.0, 0.7 * cur.t_end)) if i % 3 else 0.0,
                method=("trig", "quintic")[i % 2], limits=lim if i % 4 == 0 else None)
        except (ReplanError, InfeasibleLimitsError):
            continue
        trajs.append(cur)
    assert max(len(t._pieces().parts) for t in trajs) >= 5
    for tr in trajs:
        for k in range(1, tr.n_knots):
            (final, a, b, c, t_prev, t_knot, t_end, inner, segs, flat,
             end) = tr._knot_window(k, 4)
            assert flat == (len(tr._pieces().parts) == 1)
            assert final == (k == tr.n_knots - 1)
            assert (a, b) == (tr.knot_breakpoint(k - 1), tr.knot_breakpoint(k))
            assert c == (b if final else tr.knot_breakpoint(k + 1))
            assert (t_prev, t_knot, t_end) == tuple(tr.breakpoint_time(i) for i in (a, b, c))
            assert inner == tuple(tr.breakpoint_time(i) for i in range(a + 1, b))
            assert segs == tuple(tr.segment(i) for i in range(a, b))
            side = "left" if final or c == tr.n_segments else "right"
            assert np.array_equal(end, tr.knot_state(c, side, 3))
