"""Tests of splinetraj.rosbag: rosbag2 bags read back point for point, by two readers."""

from __future__ import annotations

import math
import sqlite3
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from splinetraj import cubic_spline
from splinetraj.exceptions import FileFormatError, InputError
from splinetraj.ros import to_joint_trajectory

rosbags = pytest.importorskip("rosbags")

from splinetraj.rosbag import (  # noqa: E402
    BAG_VERSION,
    DEFAULT_TOPIC,
    MESSAGE_TYPE,
    MissingRosbagsError,
    read_joint_trajectory_bag,
    write_joint_trajectory_bag,
)

Q1 = np.array([120.0, 60.0, 80.0, 120.0, 0.0])


def _traj():
    q = np.column_stack([Q1, 0.5 * Q1 - 30.0, -0.2 * Q1])
    return cubic_spline([0.0, 1.3, 2.0, 4.7, 6.1], q, start_velocity=[5.0, -3.0, 1.0])


def _message(rate=50.0, **kw):
    return to_joint_trajectory(_traj(), rate, ["a", "b", "c"], "deg", frame_id="base", **kw)


def _ns(p):
    return p["time_from_start"]["sec"] * 1_000_000_000 + p["time_from_start"]["nanosec"]


def _mcap_decoder():
    pytest.importorskip("mcap_ros2")
    from mcap_ros2.decoder import DecoderFactory

    return DecoderFactory()


# ================================================================== round trip
@pytest.mark.parametrize("storage, ext", [("mcap", ".mcap"), ("sqlite3", ".db3")])
def test_bag_reads_back_point_for_point(tmp_path: Path, storage: str, ext: str) -> None:
    traj = _traj()
    msg = _message()
    bag = tmp_path / "traj_bag"
    written = write_joint_trajectory_bag(bag, msg, storage=storage, log_time_ns=123)
    assert written == bag / f"traj_bag{ext}" and written.stat().st_size > 0
    (back,) = read_joint_trajectory_bag(bag)
    assert back == msg  # every float bit for bit, every time, names, header
    # and against the trajectory itself: point k is the state at its time_from_start
    t = np.minimum(np.array([_ns(p) for p in back["points"]]) * 1e-9, traj.t_end)
    for key, r in (("positions", 0), ("velocities", 1), ("accelerations", 2)):
        got = np.array([p[key] for p in back["points"]])
        np.testing.assert_array_equal(got, np.radians(traj.evaluate(t, r)))
    # nothing else in the directory: no temporary left behind
    assert sorted(f.name for f in bag.iterdir()) == sorted(["metadata.yaml", written.name])
    assert [f.name for f in tmp_path.iterdir()] == ["traj_bag"]


def test_metadata_is_version_8_with_qos_as_a_string(tmp_path: Path) -> None:
    """Version 8 with the QoS field as a string: the format Humble (bag format 5) and
    Jazzy both parse (version 9 writes the QoS as a YAML list, which Humble cannot)."""
    bag = tmp_path / "b"
    write_joint_trajectory_bag(bag, _message(), topic="/arm/follow", log_time_ns=5)
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == BAG_VERSION == 8
    assert meta["storage_identifier"] == "mcap" and meta["message_count"] == 1
    assert meta["starting_time"]["nanoseconds_since_epoch"] == 5
    (topic,) = meta["topics_with_message_count"]
    tm = topic["topic_metadata"]
    assert tm["name"] == "/arm/follow" and tm["type"] == MESSAGE_TYPE
    assert tm["serialization_format"] == "cdr" and isinstance(tm["offered_qos_profiles"], str)
    assert tm["type_description_hash"].startswith("RIHS01_")


def test_message_definition_is_the_same_in_every_ros2_lts() -> None:
    """The Jazzy type store is used; Humble's and Kilted's JointTrajectory (and
    everything it contains) have the same definition text and RIHS01 hash."""
    from rosbags.typesys import Stores, get_typestore

    defs = set()
    for store in (Stores.ROS2_HUMBLE, Stores.ROS2_JAZZY, Stores.ROS2_KILTED):
        ts = get_typestore(store)
        text, _ = ts.generate_msgdef(MESSAGE_TYPE, ros_version=2)
        defs.add((text, ts.hash_rihs01(MESSAGE_TYPE)))
    assert len(defs) == 1
    text = defs.pop()[0]
    assert text.startswith("std_msgs/Header header\nstring[] joint_names\n")
    assert "builtin_interfaces/Duration time_from_start" in text
    assert "MSG: builtin_interfaces/Duration\nint32 sec\nuint32 nanosec" in text


def test_second_reader_mcap_ros2_decodes_the_mcap_bag(tmp_path: Path) -> None:
    """mcap + mcap-ros2-support (the MCAP project's own reader, which parses the
    message definition stored in the file) decode what rosbags wrote."""
    factory = _mcap_decoder()
    from mcap.reader import make_reader

    msg = _message(rate=37.0, from_time=1.7)
    bag = tmp_path / "b"
    path = write_joint_trajectory_bag(bag, msg, topic="/x/joint_trajectory", log_time_ns=42)
    with path.open("rb") as fh:
        decoded = list(make_reader(fh, decoder_factories=[factory]).iter_decoded_messages())
    assert len(decoded) == 1
    schema, channel, record, m = decoded[0]
    assert schema.name == MESSAGE_TYPE and schema.encoding == "ros2msg"
    assert channel.topic == "/x/joint_trajectory" and channel.message_encoding == "cdr"
    assert record.log_time == 42
    assert list(m.joint_names) == msg["joint_names"]
    assert m.header.frame_id == "base" and m.header.stamp.sec == 0
    assert len(m.points) == len(msg["points"])
    for got, ref in zip(m.points, msg["points"], strict=True):
        for key in ("positions", "velocities", "accelerations", "effort"):
            assert list(getattr(got, key)) == ref[key]
        assert (got.time_from_start.sec, got.time_from_start.nanosec) == (
            ref["time_from_start"]["sec"], ref["time_from_start"]["nanosec"])


def test_second_reader_sqlite3_bag_by_hand(tmp_path: Path) -> None:
    """The SQLite3 bag read with the standard library's sqlite3 and decoded by
    mcap-ros2-support from the definition the bag stores: independent of rosbags."""
    factory = _mcap_decoder()
    from mcap.records import Schema

    msg = _message(rate=20.0)
    bag = tmp_path / "b"
    path = write_joint_trajectory_bag(bag, msg, storage="sqlite3", log_time_ns=7)
    with sqlite3.connect(f"file:{path}?mode=ro", uri=True) as db:
        (name, topic_type, fmt), = db.execute(
            "select name, type, serialization_format from topics").fetchall()
        (enc, definition), = db.execute(
            "select encoding, encoded_message_definition from message_definitions").fetchall()
        (stamp, data), = db.execute("select timestamp, data from messages").fetchall()
    assert (name, topic_type, fmt, enc, stamp) == (DEFAULT_TOPIC, MESSAGE_TYPE, "cdr",
                                                   "ros2msg", 7)
    decode = factory.decoder_for("cdr", Schema(id=1, name=topic_type, encoding=enc,
                                               data=definition.encode()))
    m = decode(bytes(data))
    assert [list(p.positions) for p in m.points] == [p["positions"] for p in msg["points"]]
    assert [p.time_from_start.nanosec for p in m.points] == [
        p["time_from_start"]["nanosec"] for p in msg["points"]]


# ========================================================= the remaining part
@settings(max_examples=25, deadline=None)
@given(frac=st.floats(0.0, 0.999), rate=st.sampled_from([7.3, 50.0, 250.0]))
def test_remaining_part_starts_at_the_state_at_t(tmp_path_factory, frac: float,
                                                 rate: float) -> None:
    traj = _traj()
    t_from = traj.t_start + frac * traj.duration
    msg = to_joint_trajectory(traj, rate, ["a", "b", "c"], "rad", from_time=t_from)
    bag = tmp_path_factory.mktemp("rest") / "bag"
    write_joint_trajectory_bag(bag, msg, log_time_ns=0)
    (back,) = read_joint_trajectory_bag(bag)
    first = back["points"][0]
    assert _ns(first) == 0
    state = traj.state(t_from, 2)
    assert first["positions"] == state[0].tolist()
    assert first["velocities"] == state[1].tolist()
    assert first["accelerations"] == state[2].tolist()
    # every later point is the trajectory at t_from + time_from_start; the last is the end
    t = t_from + np.array([_ns(p) for p in back["points"]]) * 1e-9
    np.testing.assert_array_equal(np.array([p["positions"] for p in back["points"]]),
                                  traj.evaluate(np.minimum(t, traj.t_end)))
    assert abs(traj.t_end - t[-1]) <= 1.5e-9  # whole ns, floored (and rounding)
    later = traj.breakpoints[traj.breakpoints > t_from]
    ns = {_ns(p) for p in back["points"]}
    assert {round((b - t_from) * 1e9) for b in later[:-1]} <= ns


# ======================================================================= errors
def test_write_errors(tmp_path: Path) -> None:
    msg = _message()
    bag = tmp_path / "b"
    write_joint_trajectory_bag(bag, msg, log_time_ns=1)
    with pytest.raises(InputError, match=r"`path` '.*/b' exists already"):
        write_joint_trajectory_bag(bag, msg)
    for topic in ("relative/topic", "/a//b", "/a/", "/1a", "/a b", "", 5):
        with pytest.raises(InputError, match=r"`topic` must be a fully qualified ROS 2 topic"):
            write_joint_trajectory_bag(tmp_path / "t", msg, topic=topic)
    with pytest.raises(InputError, match=r"`storage` must be one of 'mcap', 'sqlite3'"):
        write_joint_trajectory_bag(tmp_path / "s", msg, storage="db3")
    for bad in (-1, 2**63, 1.5, True):
        with pytest.raises(InputError, match=r"`log_time_ns` must be an integer"):
            write_joint_trajectory_bag(tmp_path / "l", msg, log_time_ns=bad)
    broken = dict(msg, points=[dict(p) for p in msg["points"]])
    broken["points"][3]["positions"] = [1.0, math.nan, 0.0]
    with pytest.raises(FileFormatError, match=r"points\[3\].positions`: need 3 finite floats"):
        write_joint_trajectory_bag(tmp_path / "n", broken)
    with pytest.raises(OSError):
        write_joint_trajectory_bag(tmp_path / "missing" / "b", msg)
    assert sorted(f.name for f in tmp_path.iterdir()) == ["b"]  # nothing half-written


def test_missing_rosbags_is_named(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "rosbags.rosbag2", None)
    with pytest.raises(MissingRosbagsError, match=r"pip install 'splinetraj\[ros\]'"):
        write_joint_trajectory_bag(tmp_path / "b", _message())
    assert not (tmp_path / "b").exists()


def test_read_errors(tmp_path: Path) -> None:
    with pytest.raises(FileFormatError, match=r"nope: not a readable rosbag2 bag"):
        read_joint_trajectory_bag(tmp_path / "nope")
    bag = tmp_path / "b"
    write_joint_trajectory_bag(bag, _message(), log_time_ns=1)
    with pytest.raises(FileFormatError, match=r"no trajectory_msgs/msg/JointTrajectory message "
                                              r"on topic /other; the bag holds: /joint_traj"):
        read_joint_trajectory_bag(bag, topic="/other")
    with pytest.raises(InputError, match=r"`topic` must be"):
        read_joint_trajectory_bag(bag, topic="other")


@settings(max_examples=40, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_corrupted_bags_give_a_file_format_error(tmp_path: Path, data: st.DataObject) -> None:
    """Flipped bytes in the storage file or metadata: a FileFormatError naming the bag,
    or (when the damage misses everything that matters) the original message."""
    msg = _message(rate=5.0)
    storage = data.draw(st.sampled_from(["mcap", "sqlite3"]))
    bag = Path(tempfile.mkdtemp(dir=tmp_path)) / "b"
    path = write_joint_trajectory_bag(bag, msg, storage=storage, log_time_ns=1)
    target = data.draw(st.sampled_from([path, bag / "metadata.yaml"]))
    raw = bytearray(target.read_bytes())
    for _ in range(data.draw(st.integers(1, 8))):
        i = data.draw(st.integers(0, len(raw) - 1))
        raw[i] = data.draw(st.integers(0, 255))
    if data.draw(st.booleans()):
        raw = raw[: data.draw(st.integers(0, len(raw)))]
    target.write_bytes(bytes(raw))
    try:
        back = read_joint_trajectory_bag(bag)
    except FileFormatError as exc:
        assert str(bag) in str(exc)
    else:
        assert len(back) == 1  # damage that missed the structure (floats may differ)
