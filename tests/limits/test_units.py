"""Units and joint names on trajectories and limits (issue 16): declared units convert
rad <-> deg exactly or are refused naming both; joint names travel through every
transformation and name the joints in reports."""

from __future__ import annotations

import json
import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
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
    trig_spline,
)
from splinetraj.exceptions import (
    IllConditionedError,
    InputError,
    LimitsError,
    UnitError,
    UnlimitedQuantityWarning,
)
from splinetraj.robots import FRANKA_PANDA, UR5E
from splinetraj.units import conversion_factor

T = [0.0, 2.5, 5.0, 7.5]
Q_RAD = np.array([[0.0] * 6, [1.0, -1.0, 1.0, 0.5, 0.2, 0.0], [1.5, -0.5, 0.2, 0.0, 0.0, 1.0],
                  [0.0] * 6])
NAMES = list(UR5E.joint_names or ())


def test_robots_are_declared_in_rad() -> None:
    assert UR5E.unit == "rad" and FRANKA_PANDA.unit == "rad"


def test_degrees_are_converted_exactly_against_rad_limits() -> None:
    """The issue's case: a trajectory in degrees against robots.UR5E. Declared, it is
    checked in degrees against the converted limits: the same ratios as in radians."""
    rad = cubic_spline(T, Q_RAD, unit="rad")
    deg = cubic_spline(T, np.rad2deg(Q_RAD), unit="deg")
    r_rad, r_deg = check_limits(rad, UR5E), check_limits(deg, UR5E)
    assert r_rad.ok and r_deg.ok
    assert r_deg.limits.unit == "deg"
    np.testing.assert_allclose(r_deg.max_ratio(), r_rad.max_ratio(), rtol=1e-14)
    undeclared = check_limits(cubic_spline(T, np.rad2deg(Q_RAD)), UR5E)
    assert undeclared.max_ratio() > 50 * r_rad.max_ratio()  # taken as rad: why to declare
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnlimitedQuantityWarning)
        s_rad = scale_to_limits(rad, UR5E, shrink=True)
        s_deg = scale_to_limits(deg, UR5E, shrink=True)
        p_deg = scale_to_limits(deg, UR5E, method="per_interval")
    np.testing.assert_allclose(s_deg.duration, s_rad.duration, rtol=1e-13)
    assert s_deg.unit == "deg" and p_deg.unit == "deg"


@settings(max_examples=100, deadline=None)
@given(values=st.lists(st.floats(1e-12, 1e12), min_size=1, max_size=7))
def test_unit_conversion_round_trips(values: list[float]) -> None:
    lim = Limits(max_velocity=values, max_acceleration=values, min_position=[-v for v in values],
                 max_position=values, unit="rad")
    back = lim.in_unit("deg").in_unit("rad")
    for name in ("max_velocity", "max_acceleration", "min_position", "max_position"):
        np.testing.assert_allclose(getattr(back, name), getattr(lim, name), rtol=4.5e-16, atol=0)
    assert lim.in_unit("rad") is lim and lim.in_unit(None) is lim
    np.testing.assert_array_equal(lim.in_unit("deg").max_velocity, np.asarray(values) * (
        180.0 / math.pi))
    assert lim.to_degrees().unit == "deg" and lim.to_degrees().in_unit("rad").unit == "rad"


def test_conversion_factors() -> None:
    assert conversion_factor("rad", "deg", "x") == 180.0 / math.pi
    assert conversion_factor("deg", "rad", "x") == math.pi / 180.0
    assert conversion_factor("m", None, "x") == 1.0 == conversion_factor("m", "m", "x")
    with pytest.raises(UnitError, match=r"the x are in 'deg' but the trajectory is in 'm'"):
        conversion_factor("deg", "m", "x")


def test_other_units_are_refused_naming_both() -> None:
    traj = cubic_spline(T, Q_RAD, unit="m")
    with pytest.raises(UnitError, match=r"the limits are in 'rad' but the trajectory is in 'm'"):
        check_limits(traj, UR5E)
    with pytest.raises(UnitError, match=r"'rad' but the trajectory is in 'm'"):
        scale_to_limits(traj, Limits(max_velocity=1.0, max_acceleration=1.0, unit="rad"))
    with pytest.raises(UnitError, match=r"'deg' but the trajectory is in 'm'"):
        Replanner(traj, limits=Limits(max_velocity=1.0, unit="deg"))
    with pytest.raises(LimitsError, match=r"`unit` must be one of"):
        Limits(max_velocity=1.0, unit="grad")
    with pytest.raises(UnitError, match=r"`unit` must be one of 'rad', 'deg', 'm'"):
        cubic_spline(T, Q_RAD, unit="radians")
    with pytest.raises(UnitError, match=r"in 'm' and nothing is converted"):
        traj.labelled(unit="rad")
    assert issubclass(UnitError, InputError)


def test_planners_within_limits_convert_too() -> None:
    """trig_spline(limits=) and min_time_spline take limits in rad for a plan in deg."""
    from splinetraj import min_time_spline

    q = np.rad2deg(Q_RAD[:, :2])
    lim = Limits(max_velocity=[1.2, 1.2], max_acceleration=[2.0, 2.0], max_jerk=[10.0, 10.0],
                 unit="rad")
    planned = trig_spline(T, q, limits=lim, unit="deg", joint_names=["a", "b"])
    assert planned.unit == "deg" and planned.joint_names == ("a", "b")
    assert check_limits(planned, lim).ok
    fastest = min_time_spline(q, lim, unit="deg", extra_knots=0, max_iterations=5)
    assert fastest.unit == "deg"
    report = check_limits(fastest, lim)
    assert report.ok and report.max_ratio() > 0.99  # at the limit, in degrees
    with pytest.raises(UnitError):
        trig_spline(T, q, limits=lim, unit="m")


def test_min_jerk_derivatives_limits_take_unit_and_names() -> None:
    """min_jerk_derivatives(limits=, unit=, joint_names=) converts and matches as
    trig_spline does: its derivatives are the ones trig_spline(limits=) builds on."""
    from splinetraj.trig import min_jerk_derivatives

    q = np.rad2deg(Q_RAD[:, :2])
    lim = Limits(max_velocity=[0.9, 0.6], max_acceleration=[2.0, 1.0], max_jerk=[10.0, 6.0],
                 unit="rad", joint_names=["a", "b"])
    kd, _ = min_jerk_derivatives(T, q, limits=lim, unit="deg", joint_names=["a", "b"])
    planned = trig_spline(T, q, limits=lim, unit="deg", joint_names=["a", "b"])
    np.testing.assert_array_equal(kd, planned.info["knot_derivatives"])
    free, _ = min_jerk_derivatives(T, q)
    assert not np.array_equal(kd, free)  # the limits are active, in degrees
    # joints matched by name: the same plan with the joints given in the other order
    swapped, _ = min_jerk_derivatives(T, q[:, ::-1], limits=lim, unit="deg",
                                      joint_names=["b", "a"])
    np.testing.assert_allclose(swapped[:, :, ::-1], kd, rtol=1e-9, atol=1e-9)
    with pytest.raises(UnitError):
        min_jerk_derivatives(T, q, limits=lim, unit="m")
    with pytest.raises(InputError, match="unit"):
        min_jerk_derivatives(T, q, limits=lim, unit="degrees")
    with pytest.raises(InputError, match="joint_names"):
        min_jerk_derivatives(T, q, limits=lim, joint_names=["a"])
    with pytest.raises(LimitsError, match=r"no limits for joint\(s\) 'c'"):
        min_jerk_derivatives(T, q, limits=lim, joint_names=["a", "c"])


def test_joint_names_travel_and_are_matched_by_name() -> None:
    traj = cubic_spline([0.0, 0.5, 1.0, 1.5], Q_RAD * 3, unit="rad", joint_names=NAMES)
    report = check_limits(traj, UR5E)
    assert not report.ok
    assert all(v.joint_name == NAMES[v.joint] for v in report.violations)
    first = report.violations[0]
    assert f"joint {first.joint} ({first.joint_name})" in str(first)
    assert NAMES[2] in report.summary()
    # joints matched by name: the trajectory's two joints out of the robot's six
    two = cubic_spline(T, Q_RAD[:, [2, 0]], unit="rad", joint_names=[NAMES[2], NAMES[0]])
    matched = check_limits(two, UR5E)
    assert matched.limits.joint_names == (NAMES[2], NAMES[0])
    np.testing.assert_array_equal(matched.limits.max_position, [math.pi, 2 * math.pi])
    lim = Limits(max_velocity=[1.0] * 6, joint_names=[f"j{i}" for i in range(6)])
    with pytest.raises(LimitsError, match=r"no limits for joint\(s\) 'shoulder_pan_joint'"):
        check_limits(traj, lim)
    named = Limits(max_velocity=[1.0] * 6, max_acceleration=2.0, joint_names=NAMES)
    out = scale_to_limits(traj, named, method="per_interval")
    assert out.joint_names == tuple(NAMES) and out.unit == "rad"


def test_transformations_keep_unit_and_names() -> None:
    names = ["a", "b"]
    for traj in (cubic_spline(T, Q_RAD[:, :2], unit="deg", joint_names=names),
                 trig_spline(T, Q_RAD[:, :2], unit="deg", joint_names=names)):
        outs = [
            traj.time_scaled(2.0),
            replace_via_point(traj, 1, [0.3, 0.2], now=0.5),
            Replanner(traj).replace(2, [0.1, 0.1], now=1.0),
            Trajectory.from_dict(traj.to_dict()),
            Trajectory.from_json(traj.to_json()),
            traj.splice(traj.blocks[0], [traj.t_start, traj.breakpoint_time(1)])
            if traj.blocks[0].n_segments == 1 else traj.time_scaled(1.0),
        ]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UnlimitedQuantityWarning)
            outs.append(scale_to_limits(traj, Limits(max_velocity=0.1), shrink=True))
        for out in outs:
            assert (out.unit, out.joint_names) == ("deg", tuple(names)), out
        assert "unit='deg'" in repr(traj)
        assert json.loads(traj.to_json())["joint_names"] == names
    stream = SetpointStream(cubic_spline(T, Q_RAD[:, :2], unit="deg", joint_names=names),
                            rate=10)
    stream.tick()
    assert stream.request_replace(2, [0.1, 0.1]).accepted
    assert stream.trajectory.unit == "deg" and stream.trajectory.joint_names == tuple(names)


def test_labels_are_validated() -> None:
    with pytest.raises(InputError, match=r"`joint_names` must have one name per joint \(6\)"):
        cubic_spline(T, Q_RAD, joint_names=["a"])
    with pytest.raises(InputError, match=r"`joint_names` must be distinct; 'a' appears twice"):
        cubic_spline(T, Q_RAD[:, :2], joint_names=["a", "a"])
    with pytest.raises(InputError, match=r"`joint_names\[1\]` must be a non-empty string"):
        cubic_spline(T, Q_RAD[:, :2], joint_names=["a", ""])
    with pytest.raises(InputError, match=r"`joint_names` must be a sequence of strings"):
        cubic_spline(T, Q_RAD[:, :2], joint_names="ab")
    relabelled = cubic_spline(T, Q_RAD[:, :2]).labelled(unit="rad", joint_names=["x", "y"])
    assert relabelled.labelled(joint_names=["u", "v"]).joint_names == ("u", "v")
    assert relabelled.labelled(unit="rad").unit == "rad"


def test_unlimited_acceleration_warning_names_joints() -> None:
    traj = cubic_spline(T, Q_RAD * 0.1, unit="rad", joint_names=NAMES)
    with pytest.warns(UnlimitedQuantityWarning, match=r"joint 0 \(shoulder_pan_joint\)"):
        scale_to_limits(traj, UR5E)


def test_limits_beyond_double_precision_refuse_instead_of_nan() -> None:
    traj = cubic_spline([0.0, 1.0, 2.0], [0.0, 1.0, 0.0])
    with pytest.raises(IllConditionedError, match=r"uniform scaling needs the factor"):
        scale_to_limits(traj, Limits(max_velocity=1e300, max_acceleration=1e300), shrink=True)
