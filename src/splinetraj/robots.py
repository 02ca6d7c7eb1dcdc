"""Published joint limits of common arms, as :class:`~splinetraj.limits.Limits` declared in
radians (``unit="rad"``: a trajectory declared in degrees is checked against them converted
exactly, one declared in metres is refused; one without a declared unit is taken to be in
radians).

Values are copied from the manufacturers' documents named next to each constant;
check them against the documentation of your robot's firmware version before
relying on them (manufacturers revise them, and controllers often enforce tighter
limits). Each carries the joint names of the robot's usual ROS description, so that
``limits.for_joints(names)`` matches a trajectory's joints by name. ``splinetraj check
TRAJ --limits panda`` (or ``ur5e``) uses them from the command line.
"""

from __future__ import annotations

import math
from types import MappingProxyType

from .limits import Limits

__all__ = ["FRANKA_PANDA", "UR5E", "ROBOTS"]

#: Franka Emika Panda (FER), 7 joints. Source: Franka Control Interface (FCI)
#: documentation, "Robot and interface specifications", joint-space limits table
#: (q_min/q_max rad, dq_max rad/s, ddq_max rad/s^2, dddq_max rad/s^3); the same
#: numbers are libfranka's ``franka::kMaxJoint{Velocity,Acceleration,Jerk}``
#: (``include/franka/rate_limiting.h``). Joint names ``panda_joint1`` ..
#: ``panda_joint7`` as in franka_ros's ``panda.urdf`` (whose ``<limit>`` ranges and
#: velocities are these).
FRANKA_PANDA = Limits(
    min_position=[-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973],
    max_position=[2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973],
    max_velocity=[2.1750, 2.1750, 2.1750, 2.1750, 2.6100, 2.6100, 2.6100],
    max_acceleration=[15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0],
    max_jerk=[7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0],
    joint_names=[f"panda_joint{k}" for k in range(1, 8)],
    unit="rad",
)

#: Universal Robots UR5e, 6 joints. Sources: Universal Robots, "UR5e Technical
#: Specifications" (product data sheet): working range +-360 deg for all joints,
#: maximum speed 180 deg/s for every joint; and Universal Robots'
#: ``Universal_Robots_ROS2_Description``, ``config/ur5e/joint_limits.yaml``, which
#: keeps +-360 deg and 180 deg/s for every joint except ``elbow_joint``, limited to
#: +-180 deg: "due to the physical construction of the robot, it's impossible to
#: rotate the 'elbow_joint' over more than approx +- 1 pi (the shoulder lift joint
#: gets in the way)" (ros-industrial/universal_robot#265). The elbow here follows
#: that file (+-pi): a range the arm can actually reach; the data sheet's +-360 deg is
#: the drive's, not the arm's. Universal Robots publishes no joint acceleration or
#: jerk limits for the UR5e (the 180 deg/s^2 in that file is a placeholder for MoveIt's
#: time parametrisation, "not publicly available"), so none are set here: add your
#: own with ``UR5E.with_limits(max_acceleration=...)``.
UR5E = Limits(
    min_position=[-2.0 * math.pi, -2.0 * math.pi, -math.pi, -2.0 * math.pi, -2.0 * math.pi,
                  -2.0 * math.pi],
    max_position=[2.0 * math.pi, 2.0 * math.pi, math.pi, 2.0 * math.pi, 2.0 * math.pi,
                  2.0 * math.pi],
    max_velocity=[math.pi] * 6,
    joint_names=["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
                 "wrist_2_joint", "wrist_3_joint"],
    unit="rad",
)

#: The robots by the names ``--limits`` accepts.
ROBOTS = MappingProxyType({"panda": FRANKA_PANDA, "ur5e": UR5E})
