"""Tests of splinetraj.limit_sources (``--limits FILE|URDF|panda|ur5e``) and splinetraj.robots."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from splinetraj.exceptions import FileFormatError, InputError
from splinetraj.limit_sources import resolve_limits
from splinetraj.robots import FRANKA_PANDA, ROBOTS, UR5E

UR_NAMES = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
            "wrist_2_joint", "wrist_3_joint"]


def test_robots_carry_names_and_the_ur5e_elbow_is_half_the_others() -> None:
    assert set(ROBOTS) == {"panda", "ur5e"}
    assert FRANKA_PANDA.joint_names == tuple(f"panda_joint{k}" for k in range(1, 8))
    assert UR5E.joint_names == tuple(UR_NAMES)
    # ur_description's joint_limits.yaml (ur5e): +-360 deg, elbow +-180 deg, 180 deg/s
    np.testing.assert_array_equal(np.degrees(UR5E.max_position), [360, 360, 180, 360, 360, 360])
    np.testing.assert_array_equal(UR5E.min_position, -UR5E.max_position)
    np.testing.assert_array_equal(np.degrees(UR5E.max_velocity), [180.0] * 6)
    assert UR5E.max_acceleration is None and UR5E.max_jerk is None


def test_robot_by_name_subset_and_order() -> None:
    lim, notes = resolve_limits("ur5e", ["elbow_joint", "shoulder_pan_joint"], "rad")
    assert lim.joint_names == ("elbow_joint", "shoulder_pan_joint")
    assert lim.max_position.tolist() == [math.pi, 2 * math.pi]
    assert notes == ["limits: robot 'ur5e' (splinetraj.robots, rad); joints matched by name"]


def test_robot_in_order_when_names_differ_and_counts_agree() -> None:
    names = [f"joint{k}" for k in range(1, 8)]
    lim, notes = resolve_limits("panda", names, "rad")
    assert lim.joint_names == tuple(names)
    np.testing.assert_array_equal(lim.max_jerk, FRANKA_PANDA.max_jerk)
    assert "joints matched in order (names differ): joint1 -> panda_joint1" in notes[0]


def test_robot_count_mismatch_and_unknown_unit() -> None:
    with pytest.raises(FileFormatError, match=r"robot 'panda' has 7 joints .*; the trajectory "
                                              r"has 2 \(a, b\), not all of them the robot's"):
        resolve_limits("panda", ["a", "b"], "rad")
    with pytest.raises(FileFormatError, match=r"does not record its position unit; robot 'ur5e' "
                                              r"limits are in radians"):
        resolve_limits("ur5e", UR_NAMES, None)


def test_degrees_are_converted_and_said() -> None:
    rad, _ = resolve_limits("panda", list(FRANKA_PANDA.joint_names), "rad")
    deg, notes = resolve_limits("panda", list(FRANKA_PANDA.joint_names), "deg")
    assert notes[-1] == "converted limits rad -> deg (x 180/pi)"
    for f in ("min_position", "max_position", "max_velocity", "max_acceleration", "max_jerk"):
        np.testing.assert_array_equal(getattr(deg, f), getattr(rad, f) * (180.0 / math.pi))


def _urdf(tmp_path: Path) -> Path:
    p = tmp_path / "arm.urdf"
    p.write_text(
        '<robot name="arm">'
        '<joint name="base" type="revolute"><limit lower="-1" upper="1" velocity="2" '
        'effort="1"/></joint>'
        '<joint name="lift" type="prismatic"><limit lower="0" upper="0.5" velocity="0.1" '
        'effort="1"/></joint>'
        '<joint name="tool" type="continuous"/>'
        "</robot>"
    )
    return p


def test_urdf_by_name_with_notes(tmp_path: Path) -> None:
    p = _urdf(tmp_path)
    lim, notes = resolve_limits(p, ["tool", "base"], "deg")
    assert lim.joint_names == ("tool", "base")
    assert lim.max_position.tolist() == [math.inf, 180.0 / math.pi]
    assert notes == [f"limits: URDF {p}, joints matched by name",
                     "converted URDF limits rad -> deg (x 180/pi)"]
    lim, notes = resolve_limits(p, ["lift"], "rad")
    assert lim.max_position.tolist() == [0.5]
    assert "prismatic joint(s) lift: limits in m, m/s" in notes[-1]
    with pytest.raises(FileFormatError, match=r"arm.urdf: no joint 'joint1'"):
        resolve_limits(p, ["joint1"], "rad")
    with pytest.raises(InputError, match=r"joint 'lift' is prismatic .* 'deg'"):
        resolve_limits(p, ["lift"], "deg")
    with pytest.raises(FileFormatError, match=r"URDF \(.*arm.urdf\) limits are in radians"):
        resolve_limits(p, ["base"], None)


def test_limits_file_stays_positional(tmp_path: Path) -> None:
    p = tmp_path / "l.yaml"
    p.write_text("unit: deg\nmax_velocity: [10, 20]\n")
    lim, notes = resolve_limits(p, ["x", "y"], "deg")
    assert lim.max_velocity.tolist() == [10.0, 20.0] and lim.joint_names is None
    assert notes == []
    with pytest.raises(FileFormatError, match=r"the limits are in 'deg' but the trajectory is "
                                              r"in 'rad'"):
        resolve_limits(p, ["x", "y"], "rad")
