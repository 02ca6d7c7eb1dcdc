"""Trigonometric splines of order m (the paper's Definition 1, eqs 4-7).

The trigonometric segment family, in one folder:

* :mod:`~splinetraj.trig.block`: :class:`TrigonometricBlock` (the (E, O) form of
  the segments, its evaluation, bounds and costs) and the accuracy limits;
* :mod:`~splinetraj.trig.knots`: the knot derivatives minimising the squared jerk or
  acceleration in closed form (:func:`min_jerk_derivatives`);
* :mod:`~splinetraj.trig.spline`: the producers :func:`trig_segments` and
  :func:`trig_spline`;
* :mod:`~splinetraj.trig.limited`: knot derivatives within actuator limits at fixed
  times (one QP per joint, exact);
* :mod:`~splinetraj.trig.min_time`: the producer :func:`~splinetraj.min_time_spline`,
  the shortest spline within the limits;
* ``_kernels``, ``_eval_kernels``, ``_knot_kernels``: their compiled kernels.
"""

from __future__ import annotations

from ._kernels import MAX_ORDER, MIN_ORDER
from .block import ACCURACY, TrigonometricBlock, theta_limits
from .knots import min_jerk_derivatives
from .spline import default_time_scale, trig_segments, trig_spline

__all__ = [
    "TrigonometricBlock",
    "trig_segments",
    "trig_spline",
    "min_jerk_derivatives",
    "default_time_scale",
    "theta_limits",
    "ACCURACY",
    "MIN_ORDER",
    "MAX_ORDER",
]
