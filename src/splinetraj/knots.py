"""Knot derivatives of trigonometric splines in closed form (public path kept).

The implementation is :mod:`splinetraj.trig.knots`; this module re-exports its public
names so that ``splinetraj.knots.min_jerk_derivatives`` keeps working.
"""

from __future__ import annotations

from .trig.knots import OBJECTIVES, OPTIMIZE_WITH, min_jerk_derivatives

__all__ = ["min_jerk_derivatives", "OBJECTIVES", "OPTIMIZE_WITH"]
