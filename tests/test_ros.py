"""Tests of splinetraj.ros: the JointTrajectory export and the controller-style reconstruction."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from splinetraj import Trajectory, cubic_spline
from splinetraj.exceptions import FileFormatError, InputError, TimeDomainError
from splinetraj.ros import (
    DEFAULT_TOLERANCE,
    joint_trajectory_state,
    read_joint_trajectory,
    reconstruction_error,
    to_joint_trajectory,
    write_joint_trajectory,
)

T1 = [0.0, 2.0, 4.0, 6.0, 8.0]
Q1 = np.array([120.0, 60.0, 80.0, 120.0, 0.0])

#: Stated tolerance of the reconstruction for polynomial trajectories (knots exported as
#: points): a rounding-level bound, rad, relative to the largest position.
POLY_RTOL = 1e-12


def _two_joint() -> Trajectory:
    q = np.column_stack([Q1, 0.5 * Q1 - 30.0])
    return cubic_spline([0.0, 1.3, 2.0, 4.7, 6.1], q, start_velocity=[5.0, -3.0])


def _ns(p: dict) -> int:
    return p["time_from_start"]["sec"] * 1_000_000_000 + p["time_from_start"]["nanosec"]


# ================================================================ fields, types
def test_message_fields_and_types() -> None:
    traj = _two_joint()
    msg = to_joint_trajectory(traj, 50.0, ["a", "b"], "deg", frame_id="base")
    assert list(msg) == ["header", "joint_names", "points"]
    assert msg["header"] == {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": "base"}
    assert msg["joint_names"] == ["a", "b"]
    last = -1
    for p in msg["points"]:
        assert set(p) == {"positions", "velocities", "accelerations", "effort", "time_from_start"}
        for key in ("positions", "velocities", "accelerations"):
            assert isinstance(p[key], list) and len(p[key]) == 2
            assert all(type(v) is float for v in p[key])
        assert p["effort"] == []
        tfs = p["time_from_start"]
        assert set(tfs) == {"sec", "nanosec"}
        assert type(tfs["sec"]) is int and type(tfs["nanosec"]) is int
        assert 0 <= tfs["nanosec"] < 1_000_000_000 and 0 <= tfs["sec"] < 2**31
        assert _ns(p) > last
        last = _ns(p)
    assert _ns(msg["points"][0]) == 0
    assert _ns(msg["points"][-1]) == round(traj.duration * 1e9)


def test_points_are_grid_plus_breakpoints() -> None:
    traj = _two_joint()
    msg = to_joint_trajectory(traj, 10.0, ["a", "b"], "rad")
    times = {_ns(p) for p in msg["points"]}
    grid = {round(k * 1e8) for k in range(62)}  # 0 .. 6.1 s every 0.1 s
    knots = {round(t * 1e9) for t in traj.breakpoints}
    assert knots <= times and grid <= times and times == grid | knots
    no_knots = to_joint_trajectory(traj, 10.0, ["a", "b"], "rad", include_breakpoints=False)
    assert {_ns(p) for p in no_knots["points"]} == grid | {6_100_000_000}


def test_grid_points_next_to_a_breakpoint_are_dropped() -> None:
    traj = cubic_spline([0.0, 1.0005, 2.0], [0.0, 1.0, 0.0])
    msg = to_joint_trajectory(traj, 10.0, ["a"], "rad")
    times = [_ns(p) for p in msg["points"]]
    assert 1_000_500_000 in times and 1_000_000_000 not in times  # 0.5 ms < 1 % of 0.1 s


def test_deg_converted_to_rad_explicitly() -> None:
    traj = _two_joint()
    deg = to_joint_trajectory(traj, 20.0, ["a", "b"], "deg")
    t = np.minimum(np.array([_ns(p) for p in deg["points"]]) * 1e-9, traj.t_end)
    q, qd, qdd = traj.evaluate_all(t, 2)
    np.testing.assert_allclose([p["positions"] for p in deg["points"]], np.radians(q), rtol=1e-15)
    np.testing.assert_allclose([p["velocities"] for p in deg["points"]], np.radians(qd),
                               rtol=1e-15, atol=1e-15)
    np.testing.assert_allclose([p["accelerations"] for p in deg["points"]], np.radians(qdd),
                               rtol=1e-15, atol=1e-15)
    rad = to_joint_trajectory(traj, 20.0, ["a", "b"], "rad")  # no conversion at all
    np.testing.assert_array_equal([p["positions"] for p in rad["points"]], q)


def test_nanosecond_rounding_of_awkward_times() -> None:
    traj = cubic_spline([0.0, 1 / 3, 2 / 3, 1.0], [0.0, 1.0, -1.0, 0.0])
    msg = to_joint_trajectory(traj, 7.0, ["a"], "rad")
    times = [_ns(p) for p in msg["points"]]
    assert 333_333_333 in times and 666_666_667 in times and times[-1] == 1_000_000_000
    assert all(b > a for a, b in zip(times, times[1:], strict=False))


def test_offset_start_time() -> None:
    traj = cubic_spline([10.0, 11.0, 12.5], [0.0, 1.0, 0.0])
    msg = to_joint_trajectory(traj, 4.0, ["a"], "rad")
    assert _ns(msg["points"][0]) == 0 and _ns(msg["points"][-1]) == 2_500_000_000
    assert msg["points"][0]["positions"] == [0.0]
    assert reconstruction_error(traj, msg, "rad")["position"] < 1e-14


def test_remaining_part_from_a_time() -> None:
    """--from T: first point = the state at T (absolute time of the trajectory), times
    from T, every later breakpoint a point, the reconstruction as exact as the whole."""
    traj = cubic_spline([10.0, 11.0, 12.5, 14.0], [0.0, 1.0, -0.5, 0.0])
    whole = to_joint_trajectory(traj, 4.0, ["a"], "rad")
    assert to_joint_trajectory(traj, 4.0, ["a"], "rad", from_time=10.0) == whole
    rest = to_joint_trajectory(traj, 4.0, ["a"], "rad", from_time=11.3)
    times = [_ns(p) for p in rest["points"]]
    # the end: 14.0 - 11.3 = 2.6999999999999993 s, floored to whole ns (inside the domain)
    assert times[0] == 0 and times[-1] == 2_699_999_999
    assert 1_200_000_000 in times  # the knot at 12.5 s
    assert times[:4] == [0, 250_000_000, 500_000_000, 750_000_000]
    state = traj.state(11.3, 2)
    assert rest["points"][0]["positions"] == [float(state[0])]
    assert rest["points"][0]["velocities"] == [float(state[1])]
    assert rest["points"][0]["accelerations"] == [float(state[2])]
    err = reconstruction_error(traj, rest, "rad", from_time=11.3)
    assert err["position"] < 1e-14 and err["n_points"] == len(times)
    # compared from the wrong origin the same message is far off: from_time matters
    assert reconstruction_error(traj, rest, "rad")["position"] > 0.1
    with pytest.raises(TimeDomainError, match=r"`from_time` must lie in \[10.0, 14.0\) s"):
        to_joint_trajectory(traj, 4.0, ["a"], "rad", from_time=14.0)
    with pytest.raises(TimeDomainError, match=r"`from_time` must lie in .*; got 9.5"):
        to_joint_trajectory(traj, 4.0, ["a"], "rad", from_time=9.5)
    for bad in (math.nan, math.inf, "x", [1.0]):
        with pytest.raises(InputError, match=r"`from_time` must be"):
            to_joint_trajectory(traj, 4.0, ["a"], "rad", from_time=bad)
    with pytest.raises(TimeDomainError, match=r"`from_time`"):
        reconstruction_error(traj, rest, "rad", from_time=20.0)


@settings(max_examples=40, deadline=None)
@given(frac=st.floats(0.0, 0.9999), rate=st.floats(1.0, 400.0))
def test_remaining_part_property(frac: float, rate: float) -> None:
    traj = _two_joint()
    t_from = traj.t_start + frac * traj.duration
    msg = to_joint_trajectory(traj, rate, ["a", "b"], "deg", from_time=t_from)
    assert msg["points"][0]["positions"] == np.radians(traj.evaluate(t_from)).tolist()
    times = [_ns(p) for p in msg["points"]]
    assert times[0] == 0 and all(b > a for a, b in zip(times, times[1:], strict=False))
    # breakpoints after an arbitrary T are not whole ns from it: each lies up to 0.5 ns
    # inside a quintic interval (at most 1/rate long), adding |jerk jump| 0.5 ns h^2 / 8
    scale = float(np.radians(np.abs(traj.knot_positions).max()))
    jerk = float(np.radians(np.abs(traj.sample(rate=1000.0).jerk).max()))
    tol = POLY_RTOL * scale + 2.0 * jerk * 0.5e-9 / rate**2 / 8.0 * 1.01
    assert reconstruction_error(traj, msg, "deg", from_time=t_from)["position"] <= tol


def test_export_errors() -> None:
    traj = _two_joint()
    with pytest.raises(InputError, match=r"`joint_names` must have one name per joint \(2\)"):
        to_joint_trajectory(traj, 10.0, ["a"], "deg")
    with pytest.raises(InputError, match=r"`joint_names` must be distinct"):
        to_joint_trajectory(traj, 10.0, ["a", "a"], "deg")
    with pytest.raises(InputError, match=r"`unit` must be one of"):
        to_joint_trajectory(traj, 10.0, ["a", "b"], "grad")
    with pytest.raises(InputError, match=r"`rate` must be a finite number > 0"):
        to_joint_trajectory(traj, 0.0, ["a", "b"], "deg")
    msg = to_joint_trajectory(traj, 10.0, ["a", "b"], "deg")
    with pytest.raises(InputError, match=r"`oversample` must be an integer >= 1"):
        reconstruction_error(traj, msg, "deg", oversample=0)


# ============================================== controller-style reconstruction
def test_quintic_reconstruction_oracle_single_quintic() -> None:
    """A degree-5 polynomial is reproduced exactly by the controller's quintic,
    whatever the point times: an independent oracle for the interpolation formula."""
    rng = np.random.default_rng(7)
    c = rng.normal(size=(1, 6, 2))
    traj = Trajectory.from_polynomials([0.0, 3.0], c)
    msg = to_joint_trajectory(traj, 2.7, ["a", "b"], "rad")
    tt = np.linspace(0.0, 3.0, 997)
    p, v, a, j = joint_trajectory_state(msg, tt)
    ref = traj.evaluate_all(tt, 3)
    for got, want, tol in zip((p, v, a, j), ref, (1e-13, 1e-12, 1e-11, 1e-9), strict=True):
        np.testing.assert_allclose(got, want, atol=tol)


def test_reconstruction_matches_points_and_holds_outside() -> None:
    traj = _two_joint()
    msg = to_joint_trajectory(traj, 10.0, ["a", "b"], "rad")
    t = np.array([_ns(p) for p in msg["points"]]) * 1e-9
    p, v, a, _ = joint_trajectory_state(msg, t)
    np.testing.assert_allclose(p, [q["positions"] for q in msg["points"]], atol=1e-12)
    np.testing.assert_allclose(v, [q["velocities"] for q in msg["points"]], atol=1e-9)
    np.testing.assert_allclose(a, [q["accelerations"] for q in msg["points"]], atol=1e-7)
    p, v, a, j = joint_trajectory_state(msg, [-1.0, 100.0])
    for got, key in ((p, "positions"), (v, "velocities"), (a, "accelerations")):
        np.testing.assert_array_equal(got[0], msg["points"][0][key])
        np.testing.assert_array_equal(got[1], msg["points"][-1][key])
    assert not j.any()


METHODS = {
    "cubic": lambda: cubic_spline(T1, Q1[:, None]),
    "cubic_2joints": _two_joint,
    "quintic_ends": lambda: cubic_spline(T1, Q1[:, None], start_acceleration=0.0,
                                         end_acceleration=0.0),
    "extra_knots": lambda: cubic_spline(
        [0.0, 1.3, 2.0, 4.7, 6.1], Q1[:, None], start_acceleration=0.0, end_acceleration=0.0,
        acceleration_method="extra_knots",
    ),
}


@pytest.mark.parametrize("rate", [1.0, 7.3, 100.0, 500.0])
@pytest.mark.parametrize("name", list(METHODS))
def test_reconstruction_tolerance_polynomial(name: str, rate: float) -> None:
    """Stated tolerance: with the breakpoints exported, every piece between two points
    is a polynomial of degree <= 5, so the controller reproduces the trajectory to
    rounding (POLY_RTOL relative to the largest position), far below DEFAULT_TOLERANCE."""
    traj = METHODS[name]()
    names = [f"j{k}" for k in range(traj.n_joints)]
    msg = to_joint_trajectory(traj, rate, names, "deg")
    err = reconstruction_error(traj, msg, "deg")
    scale = math.radians(float(np.max(np.abs(traj.evaluate(traj.breakpoints)))))
    assert err["position"] <= POLY_RTOL * scale
    assert err["position"] < DEFAULT_TOLERANCE
    assert err["n_points"] == len(msg["points"])


def test_without_breakpoints_the_error_is_visible() -> None:
    """Why breakpoints are exported: a cubic's jerk jumps there, which a single
    quintic across the breakpoint cannot follow."""
    traj = cubic_spline([0.0, 1.05, 2.0, 3.0], [0.0, 40.0, -10.0, 0.0])
    with_knots = to_joint_trajectory(traj, 10.0, ["a"], "deg")
    without = to_joint_trajectory(traj, 10.0, ["a"], "deg", include_breakpoints=False)
    e1 = reconstruction_error(traj, with_knots, "deg")["position"]
    e2 = reconstruction_error(traj, without, "deg")["position"]
    assert e1 < 1e-13 and e2 > 1e3 * e1 and e2 < DEFAULT_TOLERANCE * 100


@settings(max_examples=30, deadline=None)
@given(
    h=st.lists(st.floats(0.02, 10.0), min_size=1, max_size=6),
    rate=st.floats(1.0, 400.0),
    data=st.data(),
)
def test_reconstruction_property(h: list[float], rate: float, data: st.DataObject) -> None:
    """Knot times with microsecond resolution (as in files): exact to rounding."""
    t = np.round(np.concatenate([[0.0], np.cumsum(h)]), 6)
    q = np.array(data.draw(st.lists(st.floats(-3.0, 3.0), min_size=t.size, max_size=t.size)))
    traj = cubic_spline(t, q[:, None])
    msg = to_joint_trajectory(traj, rate, ["a"], "rad")
    err = reconstruction_error(traj, msg, "rad", oversample=4)
    scale = max(1.0, float(np.max(np.abs(traj.sample(rate=50.0).position))))
    assert err["position"] <= 1e-11 * scale


def test_breakpoint_between_nanoseconds() -> None:
    """A breakpoint inside a nanosecond: the documented |jerk jump| * 0.5 ns * T**2 / 8."""
    traj = cubic_spline([0.0, 0.36234494345430046, 1.3623449434543005], [0.0, 0.0, 1.0])
    msg = to_joint_trajectory(traj, 1.0, ["a"], "rad")
    err = reconstruction_error(traj, msg, "rad")["position"]
    jump = abs(float(traj.one_sided(traj.breakpoints[1], 3, "right")
                     - traj.one_sided(traj.breakpoints[1], 3, "left")))
    longest = float(np.max(np.diff([_ns(p) for p in msg["points"]]))) * 1e-9
    assert 1e-14 < err <= jump * 0.5e-9 * longest**2 / 8 * 1.5


def test_reconstruction_trig() -> None:
    trig = pytest.importorskip("splinetraj.trig")
    if not hasattr(trig, "trig_spline"):
        pytest.skip("trig_spline not built yet")
    traj = trig.trig_spline(T1, Q1[:, None], order=4)
    for rate, tol in ((10.0, 1e-8), (100.0, 1e-11)):
        msg = to_joint_trajectory(traj, rate, ["a"], "deg")
        assert reconstruction_error(traj, msg, "deg")["position"] < tol


# ================================================================== files
@pytest.mark.parametrize("ext", [".yaml", ".yml", ".json"])
def test_write_read_round_trip(tmp_path: Path, ext: str) -> None:
    traj = _two_joint()
    msg = to_joint_trajectory(traj, 25.0, ["shoulder", "elbow"], "deg")
    p = tmp_path / ("traj" + ext)
    write_joint_trajectory(p, msg)
    back = read_joint_trajectory(p)
    assert back == msg  # floats, ints and strings survive exactly
    raw = yaml.safe_load(p.read_text()) if ext != ".json" else json.loads(p.read_text())
    assert raw["points"][0]["time_from_start"] == {"sec": 0, "nanosec": 0}


def test_write_errors_and_read_validation(tmp_path: Path) -> None:
    msg = to_joint_trajectory(_two_joint(), 5.0, ["a", "b"], "deg")
    with pytest.raises(FileFormatError, match=r"r.txt: a ROS trajectory is written as"):
        write_joint_trajectory(tmp_path / "r.txt", msg)
    bad = json.loads(json.dumps(msg))
    bad["points"][2]["time_from_start"] = bad["points"][1]["time_from_start"]
    p = tmp_path / "bad.json"
    p.write_text(json.dumps(bad))
    with pytest.raises(FileFormatError, match=r"points\[2\].time_from_start`: not after"):
        read_joint_trajectory(p)
    bad = json.loads(json.dumps(msg))
    bad["points"][1]["velocities"] = [1.0]
    p.write_text(json.dumps(bad))
    with pytest.raises(FileFormatError, match=r"points\[1\].velocities`: need 2 finite floats"):
        read_joint_trajectory(p)


@pytest.mark.parametrize("ext", [".yaml", ".json"])
def test_awkward_floats_survive_exactly(tmp_path: Path, ext: str) -> None:
    vals = [1e-05, 1e20, -0.0, 5e-324, 1.7976931348623157e308, -2.5e-7, 0.1 + 0.2]
    msg = {
        "header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": "x: y"},
        "joint_names": ["a: b", "#c"] + [f"j{k}" for k in range(len(vals) - 2)],
        "points": [
            {"positions": vals, "velocities": vals[::-1], "accelerations": vals,
             "effort": [], "time_from_start": {"sec": k, "nanosec": 5}}
            for k in range(3)
        ],
    }
    p = tmp_path / ("m" + ext)
    write_joint_trajectory(p, msg, progress=True)
    back = yaml.safe_load(p.read_text()) if ext == ".yaml" else json.loads(p.read_text())
    assert back == msg
    assert all(type(v) is float for v in back["points"][1]["positions"])
    assert read_joint_trajectory(p) == msg


@pytest.mark.parametrize(("knot", "early"), [(0.7123456784, True), (0.7123456789012, False),
                                              (0.75, None)])
def test_reconstruction_report_separates_off_grid_knots(knot: float, early: bool | None) -> None:
    """Rounded down, a knot between two nanoseconds makes the controller's jerk step up
    to 0.5 ns early: the jerk jump shows within 1 ns of it only, positions stay exact at
    the points; rounded up or on the grid nothing stands out."""
    from splinetraj.ros import off_grid_breakpoints

    traj = cubic_spline([0.0, knot, 1.5, 3.0], [[0.0, 0.2], [0.7, 0.5], [0.3, -0.2], [1.0, 0.0]])
    msg = to_joint_trajectory(traj, 100.0, ["a", "b"], "rad")
    err = reconstruction_error(traj, msg, "rad")
    assert off_grid_breakpoints(traj).tolist() == ([] if early is None else [knot])
    assert err["off_grid_knots"] == (0 if early is None else 1)
    for q in ("position", "velocity", "acceleration"):
        assert err[f"{q}_at_points"] <= 1e-13 and err[q] < 1e-6
        assert err[q] == max(err[f"{q}_elsewhere"], err[f"{q}_off_grid"])
    jump = float(np.max(np.abs(traj.one_sided(knot, 3, "right") - traj.one_sided(knot, 3, "left"))))
    assert err["jerk_elsewhere"] < 1e-4
    if early:
        assert err["jerk_off_grid"] == pytest.approx(jump, rel=1e-6)
    else:
        assert err["jerk_off_grid"] < 1e-4
