"""Position units: which ones a trajectory or a limit set may declare, and the only
exact conversion between them (radians <-> degrees).

A unit is declared once for all joints: ``"rad"`` or ``"deg"`` for revolute joints,
``"m"`` for prismatic ones, or ``None`` (not declared). Time is always seconds, and a
derivative of order r is in the position unit per s**r. Nothing is converted unless
both sides declare their units: between rad and deg the values are multiplied by the
correctly rounded ``180/pi`` or ``pi/180`` (:func:`numpy.rad2deg`,
:func:`numpy.deg2rad`: a round trip is within 2 ulp); any other pair of different
declared units is refused, naming both.

Examples
--------
>>> conversion_factor("rad", "deg", "limits") == 180 / 3.141592653589793
True
>>> conversion_factor("deg", "deg", "limits"), conversion_factor(None, "deg", "limits")
(1.0, 1.0)
>>> try:
...     conversion_factor("m", "rad", "limits")
... except ValueError as exc:
...     print(exc)
the limits are in 'm' but the trajectory is in 'rad'; only rad <-> deg is converted
"""

from __future__ import annotations

import math

from .exceptions import UnitError

__all__ = ["UNITS", "ANGLE_UNITS", "conversion_factor"]

#: Position units a trajectory, a limit set or a file may declare.
UNITS = ("rad", "deg", "m")

#: The units between which values are converted (exactly: x 180/pi, x pi/180).
ANGLE_UNITS = ("rad", "deg")

_FACTORS = {("rad", "deg"): 180.0 / math.pi, ("deg", "rad"): math.pi / 180.0}


def conversion_factor(source: str | None, target: str | None, what: str) -> float:
    """The factor that takes values of `what` from `source` to `target` units.

    1.0 when the units agree or either is undeclared (None); 180/pi or pi/180 between
    rad and deg.

    Raises
    ------
    UnitError
        Two different declared units other than rad/deg, naming both.
    """
    if source is None or target is None or source == target:
        return 1.0
    factor = _FACTORS.get((source, target))
    if factor is None:
        raise UnitError(
            f"the {what} are in {source!r} but the trajectory is in {target!r}; only "
            "rad <-> deg is converted"
        )
    return factor
