"""splinetraj: joint-space trajectory planning with algebraic and trigonometric splines.

Every planner returns a :class:`Trajectory`; evaluate it at any time for
position, velocity, acceleration and jerk. Arrays are time-major; times are in
seconds, positions in the unit you give (radians or degrees).

After A. Visioli, "Trajectory planning of robot manipulators by using algebraic and
trigonometric splines", Robotica, 2000.

``import splinetraj`` loads nothing heavy: each public name imports its module on
first use (PEP 562), so that the command line and a plain import start at once.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from . import exceptions

__version__ = "0.1.0"

#: Public name -> the module that defines it.
_WHERE = {
    "Trajectory": "trajectory",
    "Samples": "trajectory",
    "cubic_spline": "cubic",
    "trig_spline": "trig",
    "trig_segments": "trig",
    "min_jerk_derivatives": "trig",
    "replace_via_point": "online",
    "Replanner": "online",
    "Limits": "limits",
    "LimitsCheck": "limits",
    "check_limits": "limits",
    "scale_to_limits": "limits",
    "min_time_spline": "trig.min_time",
    "SetpointStream": "online.stream",
    "Setpoint": "online.stream",
    "ReplaceResult": "online.stream",
}

__all__ = [
    "Trajectory",
    "Samples",
    "cubic_spline",
    "trig_spline",
    "trig_segments",
    "min_jerk_derivatives",
    "replace_via_point",
    "Replanner",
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

if TYPE_CHECKING:  # the names as static tools see them
    from .cubic import cubic_spline
    from .limits import Limits, LimitsCheck, check_limits, scale_to_limits
    from .online import Replanner, replace_via_point
    from .online.stream import ReplaceResult, Setpoint, SetpointStream
    from .trajectory import Samples, Trajectory
    from .trig import min_jerk_derivatives, trig_segments, trig_spline
    from .trig.min_time import min_time_spline


def __getattr__(name: str) -> Any:
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError(f"module 'splinetraj' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value  # later look-ups skip this function
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
