"""The combined method online: replace a via point of a running trajectory.

* :mod:`~splinetraj.online.replace`: :func:`replace_via_point` (the paper's
  Sections 4-5), the convenient call;
* :mod:`~splinetraj.online.replanner`: :class:`Replanner`, the real-time path (made
  once per trajectory; within actuator limits on request);
* :mod:`~splinetraj.online.hermite_window` and
  :mod:`~splinetraj.online.trig_window`: the window's two families of new segments;
* :mod:`~splinetraj.online.stream`: :class:`SetpointStream`, a thread-safe fixed-rate
  setpoint stream that accepts replacements while a control loop runs (also at
  :mod:`splinetraj.stream`).
"""

from __future__ import annotations

from .replace import REPLACE_METHODS, replace_via_point
from .replanner import Replanner

__all__ = ["replace_via_point", "Replanner", "REPLACE_METHODS"]
