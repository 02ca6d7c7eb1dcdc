"""ROS 2 bags without ROS: a JointTrajectory message in a rosbag2 directory.

``ros2 bag play DIR`` publishes what :func:`write_joint_trajectory_bag` writes to
a running ``joint_trajectory_controller`` (no file to paste on a command line,
whatever its size). The message is the one :func:`splinetraj.ros.to_joint_trajectory`
builds (radians), CDR-serialised with the official
``trajectory_msgs/msg/JointTrajectory`` definition.

How, and why this way:

* **Library.** `rosbags <https://gitlab.com/ternaris/rosbags>`_ (pure Python,
  Apache-2.0; the ``ros`` extra) writes rosbag2 directories (``metadata.yaml`` plus
  one MCAP or SQLite3 file) and serialises messages from its built-in type stores,
  which hold the message definitions of each ROS 2 distribution.
* **Type store.** ``Stores.ROS2_JAZZY`` (the current LTS distribution, whose default
  bag storage is MCAP). ``JointTrajectory`` and everything it contains
  (``std_msgs/Header``, ``builtin_interfaces/Time``/``Duration``,
  ``JointTrajectoryPoint``) are the same in Humble, Jazzy and Kilted: the
  definition text and its RIHS01 type hash agree (tested), so the bytes are
  valid for each.
* **Bag format version 8.** rosbags writes version 8 or 9; version 9 stores the
  QoS profiles as a YAML list, which Humble's reader (bag format 5, QoS as a
  string) cannot parse, while version 8 is read by Humble and by Jazzy (each
  ignores the fields it does not know).
* **Storage.** MCAP by default (``rosbag2_storage_mcap``, built into Jazzy; on
  Humble install ``ros-humble-rosbag2-storage-mcap``), SQLite3 (``.db3``, Humble's
  default) on request.
* **Timestamps.** One message, logged at the time of writing (``log_time_ns``);
  ``header.stamp`` stays zero, which the controller reads as "start on arrival".

Writes are atomic: the bag is written into a temporary directory next to the
destination and renamed into place when complete; an existing destination is
never overwritten (as ``ros2 bag record`` refuses to).
"""

from __future__ import annotations

import os
import shutil
import tempfile
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ._validation import as_choice, as_ros_topic
from .exceptions import FileFormatError, InputError, SplinetrajError
from .ros import check_joint_trajectory

__all__ = [
    "DEFAULT_TOPIC",
    "MESSAGE_TYPE",
    "STORAGES",
    "BAG_VERSION",
    "write_joint_trajectory_bag",
    "read_joint_trajectory_bag",
]

#: The topic ``joint_trajectory_controller`` (ros2_controllers) subscribes to when the
#: controller is named ``joint_trajectory_controller`` (its ``~/joint_trajectory``).
DEFAULT_TOPIC = "/joint_trajectory_controller/joint_trajectory"

#: The ROS 2 message type written.
MESSAGE_TYPE = "trajectory_msgs/msg/JointTrajectory"

#: Storage plugins: ``'mcap'`` (default) or ``'sqlite3'``.
STORAGES = ("mcap", "sqlite3")

#: rosbag2 format version written (read by Humble and later; see the module docstring).
BAG_VERSION = 8


class MissingRosbagsError(SplinetrajError):
    """The optional dependency ``rosbags`` is not installed."""


def _rosbags() -> Any:
    try:
        import rosbags.rosbag2 as rosbag2
        from rosbags.typesys import Stores, get_typestore
    except ImportError:
        raise MissingRosbagsError(
            "ROS 2 bags need the `rosbags` package: pip install 'splinetraj[ros]'"
        ) from None
    return rosbag2, get_typestore(Stores.ROS2_JAZZY)


def _to_ros(message: Mapping[str, Any], store: Any) -> Any:
    """The plain-data message as a rosbags message object (float64 arrays)."""
    types = store.types
    duration = types["builtin_interfaces/msg/Duration"]
    point = types["trajectory_msgs/msg/JointTrajectoryPoint"]
    header = message.get("header", {})
    stamp = header.get("stamp", {"sec": 0, "nanosec": 0})

    def arr(values: Any) -> np.ndarray:
        return np.asarray(values, dtype=np.float64).reshape(-1)

    return types[MESSAGE_TYPE](
        header=types["std_msgs/msg/Header"](
            stamp=types["builtin_interfaces/msg/Time"](
                sec=int(stamp["sec"]), nanosec=int(stamp["nanosec"])
            ),
            frame_id=str(header.get("frame_id", "")),
        ),
        joint_names=list(message["joint_names"]),
        points=[
            point(
                positions=arr(p["positions"]),
                velocities=arr(p["velocities"]),
                accelerations=arr(p["accelerations"]),
                effort=arr(p.get("effort", [])),
                time_from_start=duration(
                    sec=int(p["time_from_start"]["sec"]),
                    nanosec=int(p["time_from_start"]["nanosec"]),
                ),
            )
            for p in message["points"]
        ],
    )


def _from_ros(msg: Any) -> dict[str, Any]:
    """A deserialised message as the plain data of :func:`splinetraj.ros.to_joint_trajectory`."""
    return {
        "header": {
            "stamp": {"sec": int(msg.header.stamp.sec), "nanosec": int(msg.header.stamp.nanosec)},
            "frame_id": str(msg.header.frame_id),
        },
        "joint_names": [str(n) for n in msg.joint_names],
        "points": [
            {
                "positions": p.positions.tolist(),
                "velocities": p.velocities.tolist(),
                "accelerations": p.accelerations.tolist(),
                "effort": p.effort.tolist(),
                "time_from_start": {
                    "sec": int(p.time_from_start.sec),
                    "nanosec": int(p.time_from_start.nanosec),
                },
            }
            for p in msg.points
        ],
    }


def write_joint_trajectory_bag(
    path: str | os.PathLike[str],
    message: Mapping[str, Any],
    *,
    topic: str = DEFAULT_TOPIC,
    storage: str = "mcap",
    log_time_ns: int | None = None,
) -> Path:
    """Write one JointTrajectory message as a rosbag2 bag (a new directory), atomically.

    Parameters
    ----------
    path : path-like
        The bag directory to create; it must not exist, its parent must.
    message : mapping
        A JointTrajectory as plain data (from :func:`splinetraj.ros.to_joint_trajectory`),
        checked by :func:`splinetraj.ros.check_joint_trajectory` first.
    topic : str
        Fully qualified topic name; default :data:`DEFAULT_TOPIC`.
    storage : {'mcap', 'sqlite3'}
        Storage plugin of the bag.
    log_time_ns : int, optional
        Log (receive) time of the message in the bag, nanoseconds since the epoch;
        default: now.

    Returns
    -------
    Path
        The storage file inside the bag (``DIR/DIR.mcap`` or ``DIR/DIR.db3``). Before
        the bag is moved into place it is read back (:func:`read_joint_trajectory_bag`)
        and every point compared with `message`, exactly.

    Raises
    ------
    InputError
        Bad `topic`, `storage` or `log_time_ns`; `path` exists already.
    FileFormatError
        A malformed `message`.
    MissingRosbagsError
        ``rosbags`` is not installed.
    OSError
        The parent directory is missing or not writable (nothing is left behind).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from splinetraj import cubic_spline
    >>> from splinetraj.ros import to_joint_trajectory
    >>> msg = to_joint_trajectory(cubic_spline([0, 1], [[0.0], [1.0]]), 4, ["j1"], "rad")
    >>> bag = pathlib.Path(tempfile.mkdtemp()) / "bag"
    >>> write_joint_trajectory_bag(bag, msg, log_time_ns=0).name
    'bag.mcap'
    >>> read_joint_trajectory_bag(bag) == [msg]
    True
    """
    topic = as_ros_topic(topic, "topic")
    storage = as_choice(storage, "storage", STORAGES)
    if log_time_ns is None:
        log_time_ns = time.time_ns()
    elif isinstance(log_time_ns, bool) or not isinstance(log_time_ns, (int, np.integer)) or not (
        0 <= log_time_ns < 2**63
    ):
        raise InputError(
            f"`log_time_ns` must be an integer in [0, 2**63) (ns since the epoch); "
            f"got {log_time_ns!r}"
        )
    check_joint_trajectory(message, "message")
    target = Path(path)
    if target.exists() or target.is_symlink():
        raise InputError(
            f"`path` {str(target)!r} exists already; a bag is a new directory (nothing is "
            "overwritten)"
        )
    rosbag2, store = _rosbags()
    plugin = rosbag2.StoragePlugin.MCAP if storage == "mcap" else rosbag2.StoragePlugin.SQLITE3
    data = store.serialize_cdr(_to_ros(message, store), MESSAGE_TYPE)
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.", dir=target.parent))
    try:
        staged = tmp / target.name
        with rosbag2.Writer(staged, version=BAG_VERSION, storage_plugin=plugin) as writer:
            conn = writer.add_connection(topic, MESSAGE_TYPE, typestore=store)
            writer.write(conn, int(log_time_ns), data)
        files = [f.name for f in staged.iterdir() if f.name != "metadata.yaml"]
        # read back before it is in place: the bag must hold exactly this message
        if read_joint_trajectory_bag(staged, topic=topic) != [_plain(message)]:
            raise SplinetrajError(f"{target}: the bag does not read back as written")
        os.rename(staged, target)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return target / files[0]


def _plain(message: Mapping[str, Any]) -> dict[str, Any]:
    """`message` as :func:`read_joint_trajectory_bag` returns it (lists of floats, ints)."""
    header = message.get("header", {})
    stamp = header.get("stamp", {"sec": 0, "nanosec": 0})
    return {
        "header": {"stamp": {"sec": int(stamp["sec"]), "nanosec": int(stamp["nanosec"])},
                   "frame_id": str(header.get("frame_id", ""))},
        "joint_names": [str(n) for n in message["joint_names"]],
        "points": [
            {
                "positions": [float(v) for v in p["positions"]],
                "velocities": [float(v) for v in p["velocities"]],
                "accelerations": [float(v) for v in p["accelerations"]],
                "effort": [float(v) for v in p.get("effort", [])],
                "time_from_start": {"sec": int(p["time_from_start"]["sec"]),
                                    "nanosec": int(p["time_from_start"]["nanosec"])},
            }
            for p in message["points"]
        ],
    }


def read_joint_trajectory_bag(
    path: str | os.PathLike[str], *, topic: str | None = None
) -> list[dict[str, Any]]:
    """The JointTrajectory messages of a rosbag2 bag, as plain data, in log-time order.

    Parameters
    ----------
    path : path-like
        The bag directory (MCAP or SQLite3 storage).
    topic : str, optional
        Only messages on this topic; default: every ``trajectory_msgs/msg/JointTrajectory``
        topic.

    Returns
    -------
    list of dict
        Each as :func:`splinetraj.ros.to_joint_trajectory` builds it (and checked by
        :func:`splinetraj.ros.check_joint_trajectory`); at least one.

    Raises
    ------
    FileFormatError
        Not a readable bag, no JointTrajectory message on `topic`, a message that
        does not deserialise or breaks the message's rules (naming the bag).
    MissingRosbagsError
        ``rosbags`` is not installed.
    """
    p = Path(path)
    if topic is not None:
        topic = as_ros_topic(topic, "topic")
    rosbag2, store = _rosbags()
    out: list[dict[str, Any]] = []
    try:
        with rosbag2.Reader(p) as reader:
            conns = [
                c for c in reader.connections
                if c.msgtype == MESSAGE_TYPE and (topic is None or c.topic == topic)
            ]
            if not conns:
                found = sorted(f"{c.topic} ({c.msgtype})" for c in reader.connections)
                raise FileFormatError(
                    f"{p}: no {MESSAGE_TYPE} message"
                    f"{'' if topic is None else f' on topic {topic}'}; the bag holds: "
                    f"{', '.join(found) or 'nothing'}"
                )
            for k, (conn, _, raw) in enumerate(reader.messages(connections=conns)):
                msg = _from_ros(store.deserialize_cdr(raw, conn.msgtype))
                check_joint_trajectory(msg, f"{p}: message {k} on {conn.topic}")
                out.append(msg)
            if not out:
                raise FileFormatError(
                    f"{p}: the bag lists {', '.join(c.topic for c in conns)} but holds no "
                    "message there"
                )
    except FileFormatError:
        raise
    except Exception as exc:  # rosbags' ReaderError, SerdeError, decoding errors
        raise FileFormatError(f"{p}: not a readable rosbag2 bag: {exc}") from None
    return out
