"""The combined method online: replace a via point of a running trajectory.

* :mod:`~splinetraj.online.replace`: :func:`replace_via_point` (the paper's
  Sections 4-5): the window's end states, the new segments, the splice;
* :mod:`~splinetraj.online.hermite_window` and
  :mod:`~splinetraj.online.trig_window`: the window's two families of new segments;
* :mod:`~splinetraj.online.stream`: :class:`SetpointStream`, a thread-safe fixed-rate
  setpoint stream that accepts replacements while a control loop runs (also at
  :mod:`splinetraj.stream`).
"""

from __future__ import annotations

from .replace import REPLACE_METHODS, replace_via_point

__all__ = ["replace_via_point", "REPLACE_METHODS"]
