"""Fixed-rate setpoint streaming with via-point replacements (public path kept).

The implementation is :mod:`splinetraj.online.stream`; this module re-exports it.
"""

from __future__ import annotations

from .online.stream import ReplaceResult, Setpoint, SetpointStream, warm_up

__all__ = ["SetpointStream", "Setpoint", "ReplaceResult", "warm_up"]
