"""Tests of SetpointStream: fixed-period setpoints and thread-safe replacement."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from splinetraj import ReplaceResult, Setpoint, SetpointStream, Trajectory, cubic_spline
from splinetraj.exceptions import InputError, ReplanError

T = np.array([0.0, 0.4, 0.7, 1.1, 1.5, 2.0])


def seven_joints(seed: int = 0) -> Trajectory:
    rng = np.random.default_rng(seed)
    return cubic_spline(T, rng.normal(size=(T.size, 7)))


def test_setpoints_are_samples_at_the_period() -> None:
    traj = seven_joints()
    stream = SetpointStream(traj, rate=100)
    sps = list(stream)
    assert len(sps) == 201 == stream.n_ticks and stream.finished
    assert [sp.tick for sp in sps] == list(range(201))
    np.testing.assert_allclose([sp.t for sp in sps], np.arange(201) * 0.01, rtol=0, atol=1e-15)
    for sp in sps[::17]:
        assert isinstance(sp, Setpoint) and sp.revision == 0
        st = traj.state(sp.t, 3)
        for k, v in enumerate((sp.q, sp.qd, sp.qdd, sp.qddd)):
            assert np.array_equal(v, st[k])
    with pytest.raises(StopIteration):
        stream.tick()


def test_one_joint_and_start_time() -> None:
    traj = cubic_spline([0.0, 1.0, 2.0], [0.0, 1.0, 0.0])
    stream = SetpointStream(traj, period=0.25, start_time=1.0)
    sps = list(stream)
    assert [sp.t for sp in sps] == [1.0, 1.25, 1.5, 1.75, 2.0]
    assert float(sps[0].q) == 1.0 and np.ndim(sps[0].q) == 0


@pytest.mark.parametrize("method", ["quintic", "trig"])
def test_request_takes_effect_at_the_next_tick(method: str) -> None:
    traj = seven_joints(1)
    stream = SetpointStream(traj, period=0.01)
    first = [stream.tick() for _ in range(50)]  # up to t = 0.49 (past t_1 = 0.4)
    res = stream.request_replace(2, np.zeros(7), method=method)
    assert isinstance(res, ReplaceResult) and res.accepted and bool(res)
    assert res.revision == 1 == stream.revision and res.effective_tick == 50
    assert res.effective_time == pytest.approx(0.5)
    new = res.unwrap()
    assert stream.trajectory is new
    assert new.info["window"][0] == pytest.approx(0.5)  # now = the next tick
    rest = list(stream)
    assert rest[0].revision == 1 and rest[0].tick == 50
    # Every setpoint is a sample of its revision's trajectory; the old part is unchanged.
    for sp in first:
        assert np.array_equal(sp.q, new.state(sp.t)[0])
    for sp in rest:
        st = new.state(sp.t, 3)
        assert np.array_equal(sp.q, st[0]) and np.array_equal(sp.qddd, st[3])
    # Continuity across the swap: the first new setpoint continues the old motion.
    np.testing.assert_allclose(rest[0].qdd, traj.state(0.5, 2)[2], rtol=1e-9, atol=1e-9)


def test_rejections_leave_the_stream_unchanged() -> None:
    traj = seven_joints(2)
    stream = SetpointStream(traj, period=0.01)
    for _ in range(45):
        stream.tick()  # next tick at 0.45 > t_1 = 0.4
    res = stream.request_replace(1, np.zeros(7), method="quintic")
    assert not res.accepted and not res
    assert isinstance(res.error, ReplanError) and "already passed" in res.reason
    assert res.trajectory is traj and stream.trajectory is traj and stream.revision == 0
    assert res.effective_tick == -1 and np.isnan(res.effective_time)
    with pytest.raises(ReplanError, match="already passed"):
        res.unwrap()
    bad = stream.request_replace(2, np.zeros(3), method="quintic")
    assert not bad.accepted and isinstance(bad.error, InputError)
    assert "`position` must have shape (7,)" in bad.reason
    assert stream.trajectory is traj and stream.next_tick == 45
    list(stream)
    done = stream.request_replace(4, np.zeros(7))
    assert not done.accepted and "finished" in done.reason


def test_constructor_errors() -> None:
    traj = seven_joints()
    with pytest.raises(InputError, match="exactly one of `period`"):
        SetpointStream(traj)
    with pytest.raises(InputError, match="exactly one of `period`"):
        SetpointStream(traj, 0.01, rate=100)
    with pytest.raises(InputError, match="`period` must be > 0"):
        SetpointStream(traj, period=-1.0)
    with pytest.raises(InputError, match="`start_time`=5.0 must lie"):
        SetpointStream(traj, period=0.01, start_time=5.0)
    with pytest.raises(InputError, match="`trajectory` must be a splinetraj Trajectory"):
        SetpointStream(None, period=0.01)  # type: ignore[arg-type]
    with pytest.raises(InputError, match="`max_retries`"):
        SetpointStream(traj, period=0.01, max_retries=-1)


def test_threaded_replacements_while_sampling() -> None:
    """A control thread ticks while a planning thread moves knots; every setpoint is
    exactly a sample of the trajectory of its revision, revisions never go back,
    and consecutive revisions agree wherever setpoints were taken from both."""
    traj = cubic_spline(np.linspace(0.0, 4.0, 9), np.random.default_rng(3).normal(size=(9, 7)))
    stream = SetpointStream(traj, period=1e-3)
    versions: dict[int, Trajectory] = {0: traj}
    setpoints: list[Setpoint] = []
    stop = threading.Event()

    def control() -> None:
        for sp in stream:
            setpoints.append(sp)
        stop.set()

    rng = np.random.default_rng(4)
    thread = threading.Thread(target=control)
    thread.start()
    accepted = rejected = 0
    while not stop.is_set():
        k = int(rng.integers(1, 9))
        res = stream.request_replace(k, rng.normal(size=7), method=("quintic", "trig")[k % 2],
                                     order=int(rng.integers(3, 5)))
        if res.accepted:
            accepted += 1
            versions[res.revision] = res.trajectory
        else:
            rejected += 1
            assert isinstance(res.error, ReplanError)
    thread.join()
    assert len(setpoints) == stream.n_ticks == 4001
    assert accepted >= 3
    revs = [sp.revision for sp in setpoints]
    assert revs == sorted(revs)
    for sp in setpoints:
        st = versions[sp.revision].state(sp.t, 3)
        assert np.array_equal(sp.q, st[0]) and np.array_equal(sp.qd, st[1])
        assert np.array_equal(sp.qdd, st[2]) and np.array_equal(sp.qddd, st[3])
    # A setpoint sent under revision r lies before the window of every later revision
    # (that is the publishing rule), so every later trajectory reproduces it exactly.
    for sp in setpoints[::7]:
        for r in range(sp.revision + 1, max(versions) + 1):
            if r in versions:
                assert versions[r].info["window"][0] > sp.t
                assert np.array_equal(versions[r].state(sp.t, 3), versions[sp.revision].state(
                    sp.t, 3))


@pytest.mark.parametrize("retries", [0, 2])
def test_tick_overtaking_the_planner_forces_a_replan(retries: int,
                                                    monkeypatch: pytest.MonkeyPatch) -> None:
    """If a tick at or after the window start is reserved while the planner computes,
    the plan is stale: it is not published; the planner retries from the new state."""
    from splinetraj.online import Replanner

    traj = seven_joints(6)
    stream = SetpointStream(traj, period=0.01, max_retries=retries)
    for _ in range(45):
        stream.tick()  # next tick 0.45 s, inside (t_1, t_2) = (0.4, 0.7): window starts at now
    real = Replanner.replace
    calls = []

    def planner_interrupted(self, *args, **kwargs):
        calls.append(kwargs["now"])
        if len(calls) == 1:
            stream.tick()  # the control thread overtakes the first attempt
        return real(self, *args, **kwargs)

    monkeypatch.setattr(Replanner, "replace", planner_interrupted)
    res = stream.request_replace(2, np.zeros(7), method="quintic")
    if retries == 0:
        assert not res.accepted and "advanced past `now`=0.45" in res.reason
        assert stream.trajectory is traj and stream.revision == 0
    else:
        assert res.accepted and calls == [pytest.approx(0.45), pytest.approx(0.46)]
        assert res.effective_tick == 46 and res.trajectory.info["window"][0] == pytest.approx(0.46)


def test_published_trajectories_have_every_evaluation_table_built() -> None:
    """A replacement builds the tables of its new (trigonometric) blocks before it is
    published, and does not rebuild the shared old ones."""
    traj = cubic_spline(np.linspace(0.0, 7.0, 8), np.random.default_rng(3).normal(size=(8, 2)))
    stream = SetpointStream(traj, rate=100)
    shared = stream.trajectory.blocks[0]
    res = stream.request_replace(3, np.array([0.5, -0.5]), method="trig", order=4)
    assert res.accepted and shared in res.trajectory.blocks
    trig_blocks = [b for b in res.trajectory.blocks if b.kind == "trigonometric"]
    assert trig_blocks and all(b._stack_cache is not None for b in trig_blocks)
    res = stream.request_replace(5, np.array([0.1, 0.2]), method="trig", order=3)
    assert res.accepted
    assert all(b._stack_cache is not None for b in res.trajectory.blocks
               if b.kind == "trigonometric")
