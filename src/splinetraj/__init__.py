"""splinetraj: joint-space trajectory planning with algebraic and trigonometric splines.

Every planner returns a :class:`Trajectory`; evaluate it at any time for
position, velocity, acceleration and jerk. Arrays are time-major; times are in
seconds, positions in the unit you give (radians or degrees).
"""

from __future__ import annotations

from . import exceptions
from .cubic import cubic_spline
from .limits import Limits, LimitsCheck, check_limits, scale_to_limits
from .limits.min_time import min_time_spline
from .online import replace_via_point
from .online.stream import ReplaceResult, Setpoint, SetpointStream
from .trajectory import Samples, Trajectory
from .trig import min_jerk_derivatives, trig_segments, trig_spline

__version__ = "0.1.0"

__all__ = [
    "Trajectory",
    "Samples",
    "cubic_spline",
    "trig_spline",
    "trig_segments",
    "min_jerk_derivatives",
    "replace_via_point",
    "Limits",
    "LimitsCheck",
    "check_limits",
    "scale_to_limits",
    "min_time_spline",
    "SetpointStream",
    "Setpoint",
    "ReplaceResult",
    "exceptions",
    "__version__",
]
