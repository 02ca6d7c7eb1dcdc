"""Actuator limits: exact limit checks, and time scaling that respects them.

The paper leaves the limits of the actuators to "a higher level of the
trajectory planner": if a limit is exceeded "it is necessary to increase some of
the spline times" (Section 5). This package is that level.

* :class:`Limits` (:mod:`~splinetraj.limits.spec`) holds per-joint (or common)
  limits on velocity, acceleration and jerk, optional position bounds and optional
  asymmetric minimums.
* :func:`check_limits` (:mod:`~splinetraj.limits.check`) finds the extreme values of
  position, velocity, acceleration and jerk of every joint on every segment
  (:mod:`~splinetraj.limits.extremes`) and lists every violation.
* :func:`scale_to_limits` (:mod:`~splinetraj.limits.scaling`) makes a trajectory
  respect the limits, either by one uniform time factor (exact, for any trajectory)
  or by stretching only the intervals that violate
  (:mod:`~splinetraj.limits.per_interval`), re-planning with the producer's own
  method and options (``info['producer']`` / ``info['options']``; the producers
  register their re-planners, :mod:`~splinetraj.limits.replan`).
"""

from __future__ import annotations

from .check import LimitsCheck, Violation, check_limits
from .extremes import Extremes
from .replan import register_replanner
from .scaling import SCALING_METHODS, scale_to_limits
from .spec import QUANTITIES, Limits

__all__ = [
    "Limits",
    "Extremes",
    "Violation",
    "LimitsCheck",
    "check_limits",
    "scale_to_limits",
    "register_replanner",
    "QUANTITIES",
    "SCALING_METHODS",
]
