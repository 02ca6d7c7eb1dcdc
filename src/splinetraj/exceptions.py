"""Exceptions raised by splinetraj.

Every error that a caller can provoke with bad input is a :class:`ValueError`
subclass, so ``except ValueError`` keeps working, and a subclass of
:class:`SplinetrajError`, so ``except SplinetrajError`` catches only ours.
Messages name the argument, the index and the offending value. Warnings are
:class:`SplinetrajWarning` subclasses.
"""

from __future__ import annotations

__all__ = [
    "SplinetrajError",
    "InputError",
    "TimeDomainError",
    "IllConditionedError",
    "ReplanError",
    "LimitsError",
    "InfeasibleLimitsError",
    "FileFormatError",
    "UnitError",
    "SplinetrajWarning",
    "UnlimitedQuantityWarning",
    "CompiledKernelsWarning",
    "OvershootWarning",
]


class SplinetrajError(Exception):
    """Base class of every exception raised on purpose by splinetraj."""


class InputError(SplinetrajError, ValueError):
    """An argument has the wrong shape, a non-finite value or breaks a rule."""


class TimeDomainError(InputError):
    """A requested time lies outside the trajectory's domain ``[t_0, t_n]``."""


class IllConditionedError(InputError):
    """A segment cannot be computed to the promised accuracy (e.g. a trigonometric
    segment whose normalised length is too close to 0 or to 2*pi)."""


class ReplanError(InputError):
    """A replanning request cannot be honoured (e.g. the knot is already passed)."""


class LimitsError(InputError):
    """Actuator limits are malformed (non-positive, non-finite, wrong shape)."""


class InfeasibleLimitsError(SplinetrajError, RuntimeError):
    """Valid limits that cannot be met (e.g. a position bound crossed by the path
    itself, fixed boundary velocities above the velocity limit, or knot times too short
    for the limits).

    Attributes
    ----------
    trajectory : Trajectory or None
        The rejected result, when there is one to inspect (e.g. the re-timed path of
        ``scale_to_limits(method='per_interval')`` that crosses the joint range).
    """

    def __init__(self, *args: object, trajectory: object = None) -> None:
        super().__init__(*args)
        self.trajectory = trajectory


class FileFormatError(InputError):
    """A file is malformed; the message names the file, the line or field and the rule."""


class UnitError(InputError):
    """Two declared position units that cannot be converted into each other (e.g. a
    trajectory in m checked against limits in rad), or a unit that is not one of
    :data:`splinetraj.units.UNITS`; the message names both units."""


class SplinetrajWarning(UserWarning):
    """Base class of the warnings splinetraj issues (filter them with
    ``warnings.simplefilter("error", SplinetrajWarning)`` to make them errors)."""


class UnlimitedQuantityWarning(SplinetrajWarning):
    """A derivative is left unlimited where the result may depend on it: e.g. time
    scaling against limits without an acceleration limit (the motion may get as
    violent as the remaining limits allow)."""


class CompiledKernelsWarning(SplinetrajWarning):
    """The ahead-of-time compiled kernels cannot be used (built from other sources); numba
    compiles the kernels on first use instead (slower first calls, same results)."""


class OvershootWarning(SplinetrajWarning):
    """A planned spline leaves the range of the two via points of an interval by more
    than the whole span of the joint's via points (``trig_spline``: the knot derivatives
    it chose carry the motion far past the via points, e.g. the paper's Example III
    intervals with ``optimize_with='actual'``). The message names the joint, the
    interval and how far, and what the other ``optimize_with`` gives there."""
