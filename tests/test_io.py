"""Tests of splinetraj.io: via-point readers, saved trajectories, samples, atomic writes."""

from __future__ import annotations

import json
import os
import stat
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from splinetraj import cubic_spline
from splinetraj import io as sio
from splinetraj.exceptions import FileFormatError, InputError, TimeDomainError
from splinetraj.io import (
    atomic_open,
    load_trajectory,
    read_limits,
    read_samples,
    read_via_points,
    sample_times,
    save_trajectory,
    write_samples,
)

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
Q1 = [120.0, 60.0, 80.0, 120.0, 0.0]
T1 = [0.0, 2.0, 4.0, 6.0, 8.0]


def _write(tmp_path: Path, name: str, text: str | bytes) -> Path:
    p = tmp_path / name
    if isinstance(text, bytes):
        p.write_bytes(text)
    else:
        p.write_text(text)
    return p


def _traj_variants() -> dict[str, object]:
    q2 = np.column_stack([Q1, np.array(Q1) * -0.5 + 3.0])
    return {
        "cubic_1joint": cubic_spline(T1, np.array(Q1)[:, None]),
        "cubic_scalar": cubic_spline(T1, Q1),
        "cubic_2joints": cubic_spline([0.0, 1.0, 3.5, 4.0, 9.0], q2, [1.0, -2.0], 0.5),
        "quintic_ends": cubic_spline(T1, q2, start_acceleration=0.0, end_acceleration=[1.0, 2.0]),
        "extra_knots": cubic_spline(
            T1, q2, start_acceleration=0.0, end_acceleration=0.0, acceleration_method="extra_knots"
        ),
    }


# ================================================================ via points: CSV
def test_example_files_read() -> None:
    vp = read_via_points(EXAMPLES / "example1.csv")
    assert vp.unit == "deg" and vp.joint_names == ("joint1",)
    np.testing.assert_array_equal(vp.times, T1)
    np.testing.assert_array_equal(vp.positions[:, 0], Q1)
    vp2 = read_via_points(EXAMPLES / "two_joints.yaml")
    assert vp2.n_joints == 2 and vp2.unit == "deg"
    assert vp2.joint_names == ("shoulder_pan_joint", "elbow_joint")
    np.testing.assert_array_equal(vp2.start_velocity, [0.0, 0.0])


@pytest.mark.parametrize(
    "text",
    [
        "# unit: rad\ntime,a,b\n0,1,2\n1,3,4\n",
        "time [s],a [rad],b [rad]\n0,1,2\n1,3,4\n",
        "t,a,b\n\n0, 1, 2\n# a comment\n1,3,4\n",
    ],
    ids=["directive", "header-units", "blank-and-comment-lines"],
)
def test_csv_forms(tmp_path: Path, text: str) -> None:
    p = _write(tmp_path, "v.csv", text)
    vp = read_via_points(p, unit="rad") if "rad" not in text else read_via_points(p)
    assert vp.unit == "rad" and vp.joint_names == ("a", "b")
    np.testing.assert_array_equal(vp.positions, [[1.0, 2.0], [3.0, 4.0]])
    np.testing.assert_array_equal(vp.times, [0.0, 1.0])


def test_csv_exact_floats(tmp_path: Path) -> None:
    x = 0.1 + 0.2
    p = _write(tmp_path, "v.csv", f"# unit: rad\ntime,a\n0,{x!r}\n1,{1 / 3!r}\n")
    vp = read_via_points(p)
    assert vp.positions[0, 0] == x and vp.positions[1, 0] == 1 / 3


# (file text, regex the message must match); every message names the file.
CSV_BAD = {
    "missing-time-column": ("# unit: deg\nangle,b\n0,1\n1,2\n", r"line 2: missing column `time`"),
    "no-joint-columns": ("# unit: deg\ntime\n0\n1\n", r"line 2: missing joint columns"),
    "missing-value": (
        "# unit: deg\ntime,a,b\n0,1,2\n1,3\n",
        r"line 4: missing value in column `b`.*wrong number of joints",
    ),
    "extra-value": (
        "# unit: deg\ntime,a\n0,1\n1,3,4\n",
        r"line 4: more values than columns.*wrong number of joints",
    ),
    "non-numeric": (
        "# unit: deg\ntime,a\n0,1\n1,abc\n", r"line 4, column `a`: non-numeric value 'abc'"
    ),
    "non-numeric-time": ("# unit: deg\ntime,a\n0,1\nx,3\n", r"line 4, column `time`: non-numeric"),
    "nan": ("# unit: deg\ntime,a\n0,nan\n1,3\n", r"line 3, column `a`: non-finite value 'nan'"),
    "inf-time": ("# unit: deg\ntime,a\n0,1\ninf,3\n", r"line 4, column `time`: non-finite"),
    "non-increasing-time": (
        "# unit: deg\ntime,a\n0,1\n2,3\n1.5,4\n",
        r"line 5: non-increasing time: 1.5 s is not after 2.0 s \(line 4\)",
    ),
    "repeated-time": ("# unit: deg\ntime,a\n0,1\n0,3\n", r"line 4: non-increasing time"),
    "unknown-unit-directive": ("# unit: grad\ntime,a\n0,1\n1,3\n", r"line 1: unknown unit 'grad'"),
    "unknown-unit-header": (
        "time,a [mm]\n0,1\n1,3\n", r"line 1, column `a \[mm\]`: unknown unit 'mm'"
    ),
    "unknown-time-unit": ("# unit: deg\ntime [ms],a\n0,1\n1,3\n", r"unknown time unit 'ms'"),
    "mixed-units": ("time,a [deg],b [rad]\n0,1,2\n1,3,4\n", r"mix units"),
    "contradicting-units": ("# unit: rad\ntime,a [deg]\n0,1\n1,3\n", r"contradicts"),
    "undeclared-unit": ("time,a\n0,1\n1,3\n", r"unit is not declared"),
    "duplicate-joint": ("# unit: deg\ntime,a,a\n0,1,2\n1,3,4\n", r"joint name 'a' appears twice"),
    "empty-file": ("# unit: deg\n\n", r"empty file"),
    "one-knot": ("# unit: deg\ntime,a\n0,1\n", r"need at least 2 via points"),
}


@pytest.mark.parametrize("case", list(CSV_BAD), ids=list(CSV_BAD))
def test_csv_malformed(tmp_path: Path, case: str) -> None:
    text, pattern = CSV_BAD[case]
    p = _write(tmp_path, "bad.csv", text)
    with pytest.raises(FileFormatError, match=pattern) as info:
        read_via_points(p)
    assert str(p) in str(info.value)


def test_csv_unit_given_must_agree(tmp_path: Path) -> None:
    p = _write(tmp_path, "v.csv", "# unit: deg\ntime,a\n0,1\n1,2\n")
    assert read_via_points(p, unit="deg").unit == "deg"
    with pytest.raises(FileFormatError, match=r"declares unit 'deg' but 'rad' was given"):
        read_via_points(p, unit="rad")
    with pytest.raises(FileFormatError, match=r"unknown unit 'mm' given"):
        read_via_points(p, unit="mm")


def test_not_utf8(tmp_path: Path) -> None:
    p = _write(tmp_path, "v.csv", b"time,a\n0,\xff\n")
    with pytest.raises(FileFormatError, match=r"v.csv: not UTF-8"):
        read_via_points(p)


def test_unknown_extension(tmp_path: Path) -> None:
    p = _write(tmp_path, "v.txt", "time,a\n")
    with pytest.raises(FileFormatError, match=r"unknown via-point file type '.txt'"):
        read_via_points(p)


# ========================================================= via points: JSON/YAML
GOOD = {
    "unit": "rad",
    "joint_names": ["a", "b"],
    "times": [0, 1, 2],
    "positions": [[0, 1], [1, 2], [0, 3]],
    "start_velocity": [0.5, 0],
    "end_velocity": 0,
    "start_acceleration": 0,
    "end_acceleration": [1, 2],
    "velocities": [[0, 0], [1, 1], [0, 0]],
}


def _dump(tmp_path: Path, data: object, ext: str) -> Path:
    import yaml

    text = json.dumps(data) if ext == ".json" else yaml.safe_dump(data)
    return _write(tmp_path, "v" + ext, text)


@pytest.mark.parametrize("ext", [".json", ".yaml", ".yml"])
def test_structured_good(tmp_path: Path, ext: str) -> None:
    vp = read_via_points(_dump(tmp_path, GOOD, ext))
    assert vp.unit == "rad" and vp.joint_names == ("a", "b")
    np.testing.assert_array_equal(vp.positions, GOOD["positions"])
    np.testing.assert_array_equal(vp.start_velocity, [0.5, 0.0])
    np.testing.assert_array_equal(vp.end_velocity, [0.0, 0.0])
    np.testing.assert_array_equal(vp.end_acceleration, [1.0, 2.0])
    np.testing.assert_array_equal(vp.derivatives["velocities"], GOOD["velocities"])


def test_structured_one_joint_flat(tmp_path: Path) -> None:
    vp = read_via_points(_dump(tmp_path, {"unit": "deg", "times": T1, "positions": Q1}, ".yaml"))
    assert vp.positions.shape == (5, 1) and vp.joint_names == ("joint1",)
    np.testing.assert_array_equal(vp.positions[:, 0], Q1)


def _bad(**changes: object) -> dict[str, object]:
    data = {k: v for k, v in GOOD.items() if k != "velocities"}
    for k, v in changes.items():
        if v is _DROP:
            data.pop(k)
        else:
            data[k] = v
    return data


_DROP = object()

STRUCT_BAD = {
    "missing-times": (_bad(times=_DROP), r"missing field `times`"),
    "missing-positions": (_bad(positions=_DROP), r"missing field `positions`"),
    "missing-unit": (_bad(unit=_DROP), r"unit is not declared"),
    "unknown-unit": (_bad(unit="grad"), r"field `unit`: unknown unit 'grad'"),
    "unknown-time-unit": (_bad(time_unit="ms"), r"field `time_unit`: unknown time unit 'ms'"),
    "non-numeric-position": (
        _bad(positions=[[0, 1], [1, "x"], [0, 3]]),
        r"field `positions\[1\]\[1\]`: non-numeric value 'x'",
    ),
    "bool-position": (
        _bad(positions=[[0, 1], [1, True], [0, 3]]), r"positions\[1\]\[1\]`: non-numeric"
    ),
    "null-time": (_bad(times=[0, None, 2]), r"field `times\[1\]`: non-numeric value None"),
    "non-increasing-time": (_bad(times=[0, 2, 1]), r"field `times\[2\]`: non-increasing time"),
    "wrong-joints-row": (
        _bad(positions=[[0, 1], [1, 2, 3], [0, 3]]),
        r"field `positions\[1\]`: expected 2 values.*wrong number of joints",
    ),
    "wrong-joint-names": (
        _bad(joint_names=["a", "b", "c"]),
        r"positions\[0\]`: expected 3 values.*wrong number of joints",
    ),
    "too-few-rows": (_bad(positions=[[0, 1], [1, 2]]), r"field `positions`: expected 3 rows"),
    "boundary-wrong-joints": (
        _bad(start_velocity=[1, 2, 3]), r"field `start_velocity`: expected 2 values.*wrong number"
    ),
    "boundary-non-numeric": (_bad(end_velocity="fast"), r"field `end_velocity`: non-numeric"),
    "one-end-acceleration": (
        _bad(end_acceleration=_DROP), r"missing field `end_acceleration`: give both"
    ),
    "unknown-field": (_bad(speed=3), r"unknown field `speed`"),
    "duplicate-names": (_bad(joint_names=["a", "a"]), r"field `joint_names`: a name appears twice"),
    "top-level-list": ([1, 2, 3], r"expected a mapping"),
    "saved-trajectory": ({"format": "splinetraj.trajectory"}, r"this is a saved trajectory"),
    "one-knot": (_bad(times=[0], positions=[[0, 1]]), r"need at least 2 via points"),
}


@pytest.mark.parametrize("ext", [".json", ".yaml"])
@pytest.mark.parametrize("case", list(STRUCT_BAD), ids=list(STRUCT_BAD))
def test_structured_malformed(tmp_path: Path, case: str, ext: str) -> None:
    data, pattern = STRUCT_BAD[case]
    p = _dump(tmp_path, data, ext)
    with pytest.raises(FileFormatError, match=pattern) as info:
        read_via_points(p)
    assert str(p) in str(info.value)


def test_json_syntax_error_names_line(tmp_path: Path) -> None:
    p = _write(tmp_path, "v.json", '{"unit": "deg",\n "times": [0, 1\n}')
    with pytest.raises(FileFormatError, match=r"v.json: line 3, column 1: invalid JSON"):
        read_via_points(p)


def test_yaml_syntax_error_names_line(tmp_path: Path) -> None:
    p = _write(tmp_path, "v.yaml", "unit: deg\ntimes: [0, 1\npositions: [1, 2]\n")
    with pytest.raises(FileFormatError, match=r"v.yaml: line \d+, column \d+: invalid YAML"):
        read_via_points(p)


def test_yaml_is_read_safely(tmp_path: Path) -> None:
    p = _write(tmp_path, "v.yaml", "unit: !!python/object/apply:os.system ['echo pwned']\n")
    with pytest.raises(FileFormatError, match=r"invalid YAML"):
        read_via_points(p)


# ============================================================ saved trajectory
@pytest.mark.parametrize("name", list(_traj_variants()))
def test_saved_round_trip_bit_identical(tmp_path: Path, name: str) -> None:
    traj = _traj_variants()[name]
    p = tmp_path / "traj.json"
    names = [f"j{k}" for k in range(traj.n_joints)]
    save_trajectory(p, traj, joint_names=names, unit="deg")
    loaded = load_trajectory(p)
    assert loaded.joint_names == tuple(names) and loaded.unit == "deg"
    t2 = loaded.trajectory
    assert t2.method == traj.method and t2.scalar_joint == traj.scalar_joint
    for a, b in zip(traj.sample(rate=97.0), t2.sample(rate=97.0), strict=True):
        np.testing.assert_array_equal(a, b)
    t = np.linspace(traj.t_start, traj.t_end, 1001)
    for d in range(5):
        np.testing.assert_array_equal(traj.evaluate(t, d), t2.evaluate(t, d))
    np.testing.assert_array_equal(traj.knot_times, t2.knot_times)


@settings(max_examples=30, deadline=None)
@given(
    h=st.lists(st.floats(0.05, 20.0), min_size=1, max_size=8),
    data=st.data(),
)
def test_saved_round_trip_property(tmp_path_factory: pytest.TempPathFactory, h: list[float],
                                   data: st.DataObject) -> None:
    t = np.concatenate([[0.0], np.cumsum(h)])
    nj = data.draw(st.integers(1, 3))
    q = np.array(
        data.draw(st.lists(st.lists(st.floats(-1e3, 1e3), min_size=nj, max_size=nj),
                           min_size=t.size, max_size=t.size))
    )
    traj = cubic_spline(t, q)
    p = tmp_path_factory.mktemp("rt") / "t.json"
    save_trajectory(p, traj)
    t2 = load_trajectory(p).trajectory
    s1, s2 = traj.sample(rate=20.0), t2.sample(rate=20.0)
    for a, b in zip(s1, s2, strict=True):
        np.testing.assert_array_equal(a, b)


def test_trig_round_trip(tmp_path: Path) -> None:
    trig = pytest.importorskip("splinetraj.trig")
    if not hasattr(trig, "trig_spline"):
        pytest.skip("trig_spline not built yet")
    traj = trig.trig_spline(T1, np.array(Q1)[:, None], order=4)
    p = tmp_path / "trig.json"
    save_trajectory(p, traj, unit="deg")
    t2 = load_trajectory(p).trajectory
    for a, b in zip(traj.sample(rate=50.0), t2.sample(rate=50.0), strict=True):
        np.testing.assert_array_equal(a, b)


def test_load_errors(tmp_path: Path) -> None:
    traj = cubic_spline(T1, Q1)
    with pytest.raises(FileFormatError, match=r"t.yaml: a saved trajectory is a .json file"):
        load_trajectory(_write(tmp_path, "t.yaml", "a: 1"))
    via = _dump(tmp_path, GOOD, ".json")
    with pytest.raises(FileFormatError, match=r"looks like a via-point file"):
        load_trajectory(via)
    bad = _write(tmp_path, "b.json", json.dumps({"format": "other"}))
    with pytest.raises(FileFormatError, match=r"b.json: field `format` must be"):
        load_trajectory(bad)
    d = traj.to_dict()
    d["joint_names"] = ["a", "b"]
    p = _write(tmp_path, "n.json", json.dumps(d))
    with pytest.raises(FileFormatError,
                       match=r"n.json: .*field `joint_names`: .*one name per joint \(1\)"):
        load_trajectory(p)
    d = traj.to_dict()
    d["unit"] = "mm"
    p = _write(tmp_path, "u.json", json.dumps(d))
    with pytest.raises(FileFormatError, match=r"u.json: .*field `unit`: .*'mm'"):
        load_trajectory(p)
    with pytest.raises(FileFormatError, match=r"x.json: .*one name per joint \(1\); got 2"):
        save_trajectory(tmp_path / "x.json", traj, joint_names=["a", "b"])


def test_load_plain_to_json(tmp_path: Path) -> None:
    """A file written by Trajectory.to_json (no names, no unit) loads too."""
    traj = cubic_spline(T1, Q1)
    p = _write(tmp_path, "plain.json", traj.to_json())
    saved = load_trajectory(p)
    assert saved.joint_names is None and saved.unit is None
    np.testing.assert_array_equal(saved.trajectory.evaluate(T1), traj.evaluate(T1))


# ===================================================================== samples
@settings(max_examples=40, deadline=None)
@given(rate=st.floats(0.3, 5000.0), t0=st.floats(-100, 100), span=st.floats(0.01, 50.0))
def test_sample_times_match_trajectory_sample(rate: float, t0: float, span: float) -> None:
    traj = cubic_spline([t0, t0 + span], [0.0, 1.0])
    np.testing.assert_array_equal(sample_times(traj, rate), traj.sample(rate=rate).time)


@pytest.mark.parametrize("ext", [".csv", ".json"])
@pytest.mark.parametrize("name", ["cubic_scalar", "cubic_2joints", "quintic_ends"])
def test_samples_round_trip_exact(tmp_path: Path, ext: str, name: str) -> None:
    traj = _traj_variants()[name]
    p = tmp_path / ("s" + ext)
    names = [f"j{k}" for k in range(traj.n_joints)]
    n = write_samples(p, traj, 33.0, joint_names=names, unit="rad")
    s, rnames, unit = read_samples(p)
    ref = traj.sample(rate=33.0)
    assert n == ref.time.size and rnames == tuple(names) and unit == "rad"
    np.testing.assert_array_equal(s.time, ref.time)
    for a, b in zip(s[1:], ref[1:], strict=True):
        np.testing.assert_array_equal(a, np.asarray(b).reshape(ref.time.size, -1))


def test_samples_csv_layout(tmp_path: Path) -> None:
    traj = _traj_variants()["cubic_2joints"]
    p = tmp_path / "s.csv"
    write_samples(p, traj, 10.0, joint_names=["a", "b"], unit="deg")
    header = p.read_text().splitlines()[0].split(",")
    assert header == [
        "time [s]", "a.q [deg]", "a.qd [deg/s]", "a.qdd [deg/s^2]", "a.qddd [deg/s^3]",
        "b.q [deg]", "b.qd [deg/s]", "b.qdd [deg/s^2]", "b.qddd [deg/s^3]",
    ]


def test_samples_chunked_identical(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    traj = _traj_variants()["extra_knots"]
    monkeypatch.setattr(sio, "_CHUNK", 7)
    p = tmp_path / "s.csv"
    write_samples(p, traj, 100.0, progress=True)
    s, _, _ = read_samples(p)
    ref = traj.sample(rate=100.0)
    np.testing.assert_array_equal(s.position, ref.position)
    np.testing.assert_array_equal(s.jerk, ref.jerk)


def test_samples_errors(tmp_path: Path) -> None:
    traj = cubic_spline(T1, Q1)
    with pytest.raises(FileFormatError, match=r"s.txt: samples are written as .csv or .json"):
        write_samples(tmp_path / "s.txt", traj, 10.0)
    with pytest.raises(FileFormatError, match=r"2 joint names for a trajectory with 1"):
        write_samples(tmp_path / "s.csv", traj, 10.0, joint_names=["a", "b"])
    with pytest.raises(InputError, match=r"`rate` must be a finite number > 0"):
        write_samples(tmp_path / "s.csv", traj, -1.0)


@pytest.mark.parametrize("ext", [".csv", ".json"])
def test_samples_from_a_time(tmp_path: Path, ext: str) -> None:
    """start=T: samples at T + k/rate (and the end), the first the state at T, the
    time column measured from T; JSON records from_time."""
    traj = _traj_variants()["cubic_2joints"]
    t_from = traj.t_start + 0.37 * traj.duration
    p = tmp_path / ("s" + ext)
    n = write_samples(p, traj, 20.0, joint_names=["a", "b"], unit="deg", start=t_from)
    s, _, _ = read_samples(p)
    times = t_from + np.arange(n - 1) / 20.0
    times = np.append(times, traj.t_end) if times[-1] < traj.t_end else times
    assert n == times.size and s.time[0] == 0.0
    np.testing.assert_allclose(s.time, times - t_from, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(s.position[0], traj.evaluate(t_from))
    np.testing.assert_array_equal(s.jerk[0], traj.evaluate(t_from, 3))
    np.testing.assert_array_equal(s.position[-1], traj.evaluate(traj.t_end))
    if ext == ".json":
        assert json.loads(p.read_text())["from_time"] == t_from
    with pytest.raises(TimeDomainError, match=r"`start` must lie in"):
        write_samples(p, traj, 20.0, start=traj.t_end)
    with pytest.raises(InputError, match=r"`start` must be finite"):
        write_samples(p, traj, 20.0, start=float("nan"))


# ====================================================================== limits
def test_limits_file(tmp_path: Path) -> None:
    lim = read_limits(EXAMPLES / "limits.yaml", 2, "deg")
    np.testing.assert_array_equal(lim["max_velocity"], [60.0, 90.0])
    np.testing.assert_array_equal(lim["max_acceleration"], [150.0, 150.0])
    p = _write(tmp_path, "l.yaml", "max_velocity: .inf\n")
    assert np.isinf(read_limits(p, 1, None)["max_velocity"][0])
    # per joint too (docs/limits.md: inf means "no limit for this joint")
    p = _write(tmp_path, "l2.yaml", "max_velocity: [.inf, 2]\nmax_jerk: .inf\n")
    lim = read_limits(p, 2, None)
    np.testing.assert_array_equal(lim["max_velocity"], [np.inf, 2.0])
    np.testing.assert_array_equal(lim["max_jerk"], [np.inf, np.inf])
    # asymmetric minimums (docs/limits.md), -.inf for none
    p = _write(tmp_path, "l4.yaml", "max_velocity: 2\nmin_velocity: [-1, -.inf]\n")
    lim = read_limits(p, 2, None)
    np.testing.assert_array_equal(lim["min_velocity"], [-1.0, -np.inf])
    for text in ("max_position: [.inf, 1]\nmin_position: [0, 0]\n", "max_velocity: -.inf\n",
                 "max_velocity: [.nan, 1]\n"):
        with pytest.raises(FileFormatError, match="non-finite"):
            read_limits(_write(tmp_path, "l3.yaml", text), 2, None)


LIMITS_BAD = {
    "unit-mismatch": ("unit: rad\nmax_velocity: 1\n", r"limits are in 'rad' but the trajectory"),
    "unknown-field": ("max_speed: 1\n", r"unknown field `max_speed`"),
    "non-positive": ("max_jerk: [1, 0]\n", r"`max_jerk` must be > 0.*max_jerk\[1\]=0.0"),
    "positive-minimum": ("max_jerk: 1\nmin_jerk: [-1, 2]\n", r"`min_jerk` must be < 0.*min_jerk\[1\]=2.0"),
    "minimum-alone": ("max_jerk: 1\nmin_velocity: -1\n", r"`min_velocity` needs `max_velocity`"),
    "one-bound": ("min_position: 0\n", r"give both position bounds"),
    "wrong-joints": ("max_velocity: [1, 2, 3]\n", r"max_velocity`: expected 2 values.*joints"),
    "non-numeric": ("max_velocity: fast\n", r"max_velocity`: non-numeric"),
    "empty": ("unit: deg\n", r"no limits given"),
    "bounds-order": ("min_position: 1\nmax_position: 0\n", r"`max_position` must be > `min_position`; joint 0"),
}


@pytest.mark.parametrize("case", list(LIMITS_BAD), ids=list(LIMITS_BAD))
def test_limits_malformed(tmp_path: Path, case: str) -> None:
    text, pattern = LIMITS_BAD[case]
    p = _write(tmp_path, "lim.yaml", text)
    with pytest.raises(FileFormatError, match=pattern):
        read_limits(p, 2, "deg")


# ==================================================================== atomicity
def _leftovers(directory: Path) -> list[str]:
    return sorted(p.name for p in directory.iterdir() if p.name.endswith(".tmp"))


def test_atomic_failure_mid_write_keeps_old_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    traj = _traj_variants()["cubic_2joints"]
    p = tmp_path / "s.csv"
    p.write_text("old content\n")
    monkeypatch.setattr(sio, "_CHUNK", 5)
    real = sio._iter_samples

    def failing(*args: object, **kwargs: object):  # yields two chunks, then fails
        gen = real(*args, **kwargs)
        yield next(gen)
        yield next(gen)
        raise RuntimeError("disk on fire")

    monkeypatch.setattr(sio, "_iter_samples", failing)
    with pytest.raises(RuntimeError, match="disk on fire"):
        write_samples(p, traj, 100.0)
    assert p.read_text() == "old content\n"
    assert _leftovers(tmp_path) == []


def test_atomic_failed_rename_keeps_old_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    p = tmp_path / "t.json"
    p.write_text("old")

    def no_replace(src: str, dst: str) -> None:
        raise OSError(28, "No space left on device", str(dst))

    monkeypatch.setattr(sio.os, "replace", no_replace)
    with pytest.raises(OSError, match="No space left"):
        save_trajectory(p, cubic_spline(T1, Q1))
    assert p.read_text() == "old"
    assert _leftovers(tmp_path) == []


def test_atomic_keyboard_interrupt(tmp_path: Path) -> None:
    p = tmp_path / "a.txt"
    p.write_text("old")
    with pytest.raises(KeyboardInterrupt), atomic_open(p) as f:
        f.write("half")
        raise KeyboardInterrupt
    assert p.read_text() == "old" and _leftovers(tmp_path) == []


def test_atomic_new_file_and_permissions(tmp_path: Path) -> None:
    p = tmp_path / "a.bin"
    with atomic_open(p, "wb") as f:
        f.write(b"\x00\x01")
    assert p.read_bytes() == b"\x00\x01"
    mask = os.umask(0)
    os.umask(mask)
    assert stat.S_IMODE(p.stat().st_mode) == 0o666 & ~mask
    os.chmod(p, 0o640)
    with atomic_open(p) as f:
        f.write("new")
    assert stat.S_IMODE(p.stat().st_mode) == 0o640 and p.read_text() == "new"


def test_atomic_missing_directory_names_target(tmp_path: Path) -> None:
    target = tmp_path / "nodir" / "x.json"
    with pytest.raises(FileNotFoundError) as info, atomic_open(target) as f:
        f.write("x")
    assert info.value.filename == str(target)
    with pytest.raises(ValueError, match="mode"), atomic_open(tmp_path / "y", "a"):
        pass
