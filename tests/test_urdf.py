"""Tests of splinetraj.urdf and Limits.from_urdf: small URDFs written here, MuJoCo's
URDF parser as an independent reader, malformed and hostile files."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from splinetraj import cubic_spline
from splinetraj.exceptions import FileFormatError, InputError, LimitsError
from splinetraj.limits import Limits, check_limits
from splinetraj.urdf import read_urdf_joints, read_urdf_limits

_INERTIAL = ('<inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" '
             'ixz="0" iyz="0"/></inertial>')


def _robot(joints: str, *, links: int = 8, head: str = '<robot name="r">') -> str:
    body = "".join(f'<link name="l{k}">{_INERTIAL}</link>' for k in range(links))
    return f'<?xml version="1.0"?>\n{head}\n{body}\n{joints}\n</robot>\n'


def _joint(name: str, kind: str, parent: int, child: int, inner: str = "") -> str:
    return (f'<joint name="{name}" type="{kind}"><parent link="l{parent}"/>'
            f'<child link="l{child}"/><axis xyz="0 0 1"/>{inner}</joint>\n')


def _limit(lower="-1.5", upper="2.0", velocity="3.0", effort="10") -> str:
    attrs = {"lower": lower, "upper": upper, "velocity": velocity, "effort": effort}
    return "<limit " + " ".join(f'{k}="{v}"' for k, v in attrs.items() if v is not None) + "/>"


#: Every kind of joint in one chain, in file (and tree) order.
MIXED = _robot(
    _joint("shoulder", "revolute", 0, 1, _limit("-2.5", "2.5", "2.0"))
    + _joint("flange", "fixed", 1, 2)
    + _joint("slide", "prismatic", 2, 3, _limit("0.0", "0.4", "0.25"))
    + _joint("wrist", "continuous", 3, 4, _limit(None, None, "5.0"))
    + _joint("spin", "continuous", 4, 5)
    + _joint("finger", "revolute", 5, 6, _limit("0", "0.8", "1.0")
             + '<mimic joint="shoulder" multiplier="0.5" offset="0"/>')
    + _joint("elbow", "revolute", 6, 7, _limit("-3.0", "0.5", "1.5"))
    # a ros_control transmission names joints too: not joints of the robot
    + '<transmission name="t"><joint name="shoulder"><hardwareInterface>x'
      '</hardwareInterface></joint><joint name="ghost"/></transmission>\n'
    + '<gazebo reference="l1"><joint name="ghost2" type="revolute"/></gazebo>\n'
)


def _write(tmp_path: Path, text: str, name: str = "r.urdf") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


# ============================================================ what is read
def test_joints_in_file_order_with_kinds(tmp_path: Path) -> None:
    joints = read_urdf_joints(_write(tmp_path, MIXED))
    assert [(j.name, j.type) for j in joints] == [
        ("shoulder", "revolute"), ("flange", "fixed"), ("slide", "prismatic"),
        ("wrist", "continuous"), ("spin", "continuous"), ("finger", "revolute"),
        ("elbow", "revolute")]
    assert joints[5].mimic == "shoulder" and joints[0].mimic is None
    assert joints[0].lower == "-2.5" and joints[1].has_limit is False


def test_default_selection_and_values(tmp_path: Path) -> None:
    lim = Limits.from_urdf(_write(tmp_path, MIXED))
    # fixed and mimic joints are not commanded; continuous ones have no range
    assert lim.joint_names == ("shoulder", "slide", "wrist", "spin", "elbow")
    assert lim.min_position.tolist() == [-2.5, 0.0, -math.inf, -math.inf, -3.0]
    assert lim.max_position.tolist() == [2.5, 0.4, math.inf, math.inf, 0.5]
    # 'spin' has no <limit>: no velocity limit, said by the check (below)
    assert lim.max_velocity.tolist() == [2.0, 0.25, 5.0, math.inf, 1.5]
    assert lim.max_acceleration is None and lim.max_jerk is None


def test_given_order_and_added_limits(tmp_path: Path) -> None:
    p = _write(tmp_path, MIXED)
    lim = Limits.from_urdf(p, ["elbow", "shoulder"], max_acceleration=[4.0, 8.0],
                           max_jerk=50.0)
    assert lim.joint_names == ("elbow", "shoulder")
    assert lim.max_velocity.tolist() == [1.5, 2.0]
    assert lim.min_position.tolist() == [-3.0, -2.5]
    assert lim.max_acceleration.tolist() == [4.0, 8.0] and float(lim.max_jerk) == 50.0
    same = Limits.from_urdf(p, ["elbow", "shoulder"]).with_limits(
        max_acceleration=[4.0, 8.0], max_jerk=50.0)
    for f in ("min_position", "max_position", "max_velocity", "max_acceleration", "max_jerk"):
        np.testing.assert_array_equal(getattr(same, f), getattr(lim, f))
    assert same.joint_names == lim.joint_names
    # the subset of the default selection, by name
    full = Limits.from_urdf(p).for_joints(["elbow", "shoulder"])
    np.testing.assert_array_equal(full.max_velocity, [1.5, 2.0])


def test_degrees_conversion_is_exactly_times_180_over_pi(tmp_path: Path) -> None:
    p = _write(tmp_path, MIXED)
    rad = Limits.from_urdf(p, ["shoulder", "wrist", "elbow"])
    deg = Limits.from_urdf(p, ["shoulder", "wrist", "elbow"], unit="deg")
    k = 180.0 / math.pi
    for f in ("min_position", "max_position", "max_velocity"):
        np.testing.assert_array_equal(getattr(deg, f), getattr(rad, f) * k)
    assert deg.max_position.tolist()[1] == math.inf
    with pytest.raises(InputError, match=r"r.urdf: joint 'slide' is prismatic .* `unit` is 'deg'"):
        Limits.from_urdf(p, ["slide"], unit="deg")
    with pytest.raises(InputError, match=r"`unit` must be 'rad' or 'deg'; got 'grad'"):
        Limits.from_urdf(p, unit="grad")


def test_namespaced_extensions_declared_or_not(tmp_path: Path) -> None:
    """Drake and xacro extensions: a declared namespace, and a prefix never declared
    (which an XML namespace parser rejects; URDF tools read it as a plain name)."""
    ext = ('<drake:rotor_inertia value="0.1"/><drake:gear_ratio value="100"/>'
           '<drake:joint name="fake" type="planar"/>')
    joints = (_joint("a", "revolute", 0, 1, _limit() + ext)
              + '<drake:joint name="b" type="revolute"><limit lower="-1" upper="1" '
                'velocity="1" effort="1"/></drake:joint>\n'
              + _joint("c", "continuous", 1, 2, "<drake:acceleration value='3'/>"))
    declared = _robot(joints, head='<robot name="r" xmlns:drake="http://drake.mit.edu" '
                                   'xmlns:xacro="http://www.ros.org/wiki/xacro">')
    undeclared = _robot(joints)
    for text in (declared, undeclared):
        lim = Limits.from_urdf(_write(tmp_path, text))
        assert lim.joint_names == ("a", "c")  # <drake:joint> is not a URDF joint
        assert lim.max_velocity.tolist() == [3.0, math.inf]


# ================================================== an independent reader
def test_agrees_with_mujocos_urdf_parser(tmp_path: Path) -> None:
    """MuJoCo compiles URDF itself (TinyXML-based): names, order, kinds and ranges of
    the movable joints agree (MuJoCo stores no velocity limits)."""
    mujoco = pytest.importorskip("mujoco")
    text = MIXED.replace("<transmission", "<!--").replace("</transmission>", "-->")
    text = text.replace("<gazebo", "<!--g").replace("</gazebo>", "-->")
    p = _write(tmp_path, text)
    m = mujoco.MjModel.from_xml_path(str(p))
    theirs = {}
    for j in range(m.njnt):
        name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j)
        kind = {int(mujoco.mjtJoint.mjJNT_HINGE): "hinge", int(mujoco.mjtJoint.mjJNT_SLIDE): "slide"}[
            m.jnt_type[j]]
        rng = tuple(m.jnt_range[j]) if m.jnt_limited[j] else (-math.inf, math.inf)
        theirs[name] = (kind, rng)
    ours = {}
    for j in read_urdf_joints(p):
        if j.type == "fixed":
            continue
        kind = "slide" if j.type == "prismatic" else "hinge"
        rng = (-math.inf, math.inf) if j.type == "continuous" else (float(j.lower),
                                                                     float(j.upper))
        ours[j.name] = (kind, rng)
    assert list(ours) == list(theirs) and ours == theirs
    assert m.neq == 1  # the mimic joint became an equality constraint there


def test_a_real_urdf_if_a_package_ships_one(tmp_path: Path) -> None:
    """Drake's Acrobot (continuous joints, drake: extensions) when pydrake is
    installed; no light package in the test extra ships a robot URDF offline
    (robot_descriptions downloads at run time, example-robot-data is 131 MB)."""
    pydrake = pytest.importorskip("pydrake", reason="pydrake (drake) not installed")
    p = Path(pydrake.__file__).parent / "share/drake/examples/acrobot/Acrobot.urdf"
    if not p.is_file():
        pytest.skip(f"{p} not shipped by this drake")
    lim = Limits.from_urdf(p)
    assert lim.joint_names == ("shoulder", "elbow")
    assert np.all(np.isinf(lim.max_position))


# ====================================================== untrusted content
BAD = {
    "malformed": ("<robot><joint name='a'></robot>", r"line 1, column \d+: malformed XML"),
    "empty": ("", r"malformed XML: no element found"),
    "not_a_robot": ("<sdf><joint name='a' type='revolute'/></sdf>",
                    r"not a URDF: the root element is <sdf>"),
    "entities": ('<?xml version="1.0"?><!DOCTYPE r [<!ENTITY a "aaaaaaaaaa">'
                 '<!ENTITY b "&a;&a;&a;&a;&a;">]><robot name="&b;"/>',
                 r"entity declaration 'a' refused"),
    "no_name": (_robot('<joint type="revolute"/>'), r"line \d+: a <joint> without a `name`"),
    "duplicate": (_robot(_joint("a", "fixed", 0, 1) + _joint("a", "revolute", 1, 2, _limit())),
                  r"joint 'a': two joints have this name \(lines \d+ and \d+\)"),
    "unknown_type": (_robot(_joint("a", "hinge", 0, 1)), r"joint 'a': unknown type 'hinge'"),
    "mimic_nothing": (_robot(_joint("a", "revolute", 0, 1, _limit() + '<mimic joint="zz"/>')),
                      r"joint 'a' mimics joint 'zz', which the file does not have"),
    "no_limit": (_robot(_joint("a", "revolute", 0, 1)),
                 r"joint 'a' \(revolute\) has no <limit>; URDF requires one"),
    "no_lower": (_robot(_joint("a", "prismatic", 0, 1, _limit(lower=None))),
                 r"joint 'a' \(prismatic\): <limit> has no `lower` \(URDF's default of 0"),
    "no_velocity": (_robot(_joint("a", "revolute", 0, 1, _limit(velocity=None))),
                    r"joint 'a' \(revolute\): <limit> has no `velocity` \(URDF requires it\)"),
    "nan": (_robot(_joint("a", "revolute", 0, 1, _limit(upper="nan"))),
            r"joint 'a': `upper`='nan' is not finite"),
    "inf": (_robot(_joint("a", "revolute", 0, 1, _limit(velocity="inf"))),
            r"joint 'a': `velocity`='inf' is not finite"),
    "xacro": (_robot(_joint("a", "revolute", 0, 1, _limit(lower="${-pi}"))),
              r"joint 'a': `lower`='\$\{-pi\}' is not a number \(a xacro expression"),
    "text": (_robot(_joint("a", "revolute", 0, 1, _limit(upper="two"))),
             r"joint 'a': `upper`='two' is not a number"),
    "empty_range": (_robot(_joint("a", "revolute", 0, 1, _limit("1", "1"))),
                    r"joint 'a': `lower`=1.0 must be < `upper`=1.0"),
    "zero_velocity": (_robot(_joint("a", "revolute", 0, 1, _limit(velocity="0"))),
                      r"joint 'a': `velocity`=0.0 must be > 0"),
    "continuous_nan": (_robot(_joint("a", "continuous", 0, 1, _limit(velocity="NaN"))),
                       r"joint 'a': `velocity`='NaN' is not finite"),
    "no_joints": (_robot(_joint("a", "fixed", 0, 1)), r"no revolute, continuous or prismatic"),
}


@pytest.mark.parametrize("case", list(BAD), ids=list(BAD))
def test_bad_urdfs_name_the_file_and_the_joint(tmp_path: Path, case: str) -> None:
    text, message = BAD[case]
    p = _write(tmp_path, text, f"{case}.urdf")
    with pytest.raises(FileFormatError, match=rf"{case}.urdf: .*{message}|{case}.urdf: {message}"):
        Limits.from_urdf(p)


def test_requested_joints_that_cannot_be_commanded(tmp_path: Path) -> None:
    p = _write(tmp_path, MIXED)
    with pytest.raises(FileFormatError, match=r"r.urdf: no joint 'knee' \(its commanded joints: "
                                              r"shoulder, slide, wrist, spin, elbow\)"):
        Limits.from_urdf(p, ["shoulder", "knee"])
    with pytest.raises(FileFormatError, match=r"joint 'flange' is fixed; only revolute"):
        Limits.from_urdf(p, ["flange"])
    with pytest.raises(FileFormatError, match=r"joint 'finger' mimics 'shoulder' .* leave it out"):
        Limits.from_urdf(p, ["finger"])
    with pytest.raises(InputError, match=r"`joints` names 'elbow' twice"):
        Limits.from_urdf(p, ["elbow", "elbow"])
    with pytest.raises(InputError, match=r"`joints` must be a sequence of names"):
        Limits.from_urdf(p, "elbow")
    with pytest.raises(LimitsError, match=r"`max_jerk` must be > 0"):
        Limits.from_urdf(p, ["elbow"], max_jerk=-1.0)


def test_bad_limits_in_unused_joints_do_not_matter(tmp_path: Path) -> None:
    text = _robot(_joint("good", "revolute", 0, 1, _limit())
                  + _joint("bad", "revolute", 1, 2, _limit(upper="nan")))
    p = _write(tmp_path, text)
    assert Limits.from_urdf(p, ["good"]).joint_names == ("good",)
    with pytest.raises(FileFormatError, match=r"joint 'bad'"):
        Limits.from_urdf(p)


def test_missing_file_is_an_os_error(tmp_path: Path) -> None:
    with pytest.raises(OSError):
        read_urdf_limits(tmp_path / "none.urdf")


@settings(max_examples=120, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_fuzzed_urdfs_load_or_fail_cleanly(tmp_path: Path, data: st.DataObject) -> None:
    """Mutated, truncated and random URDF text: a Limits whose values are finite (or
    the infinities that mean "none"), or a FileFormatError naming the file."""
    base = data.draw(st.sampled_from([MIXED, BAD["nan"][0], BAD["duplicate"][0]]))
    text = bytearray(base.encode())
    for _ in range(data.draw(st.integers(0, 6))):
        i = data.draw(st.integers(0, len(text) - 1))
        text[i] = data.draw(st.sampled_from(list(b'<>/"= \'&-.0123456789einfa;!x')))
    if data.draw(st.booleans()):
        text = text[: data.draw(st.integers(0, len(text)))]
    p = tmp_path / "f.urdf"
    p.write_bytes(bytes(text))
    try:
        lim = Limits.from_urdf(p)
    except FileFormatError as exc:
        assert str(p) in str(exc)
    else:
        assert not np.any(np.isnan(lim.max_velocity)) and np.all(lim.max_velocity > 0)
        assert np.all(lim.min_position < lim.max_position)
        assert np.array_equal(np.isinf(lim.min_position), np.isinf(lim.max_position))


# ================================================== limits without a value
def test_check_says_what_urdf_limits_leave_unchecked(tmp_path: Path) -> None:
    lim = Limits.from_urdf(_write(tmp_path, MIXED), ["shoulder", "spin"])
    traj = cubic_spline([0.0, 1.0, 2.0], [[0.0, 0.0], [1.0, 50.0], [0.0, 100.0]])
    report = check_limits(traj, lim)
    assert report.ok
    assert report.unchecked == ("position of joint 1 (spin)", "velocity of joint 1 (spin)",
                                "acceleration", "jerk")
    assert "not checked (no limit given): position of joint 1 (spin); velocity of joint 1 (spin); " \
           "acceleration; jerk" in report.summary()
    assert float(report.ratios["position"][:, 1].max()) == 0.0
    fast = cubic_spline([0.0, 0.2], [[0.0, 0.0], [3.0, 0.0]])
    bad = check_limits(fast, lim)
    assert not bad.ok and {v.quantity for v in bad.violations} == {"position", "velocity"}
    assert all(v.joint == 0 for v in bad.violations)
