"""The re-planners of per-interval time scaling: producers register themselves.

A producer records ``info['producer']`` and ``info['options']`` and registers a
function that plans again through the same via points at new times
(:func:`register_replanner`); ``scale_to_limits(method='per_interval')`` looks it up.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from typing import Any

from ..exceptions import InputError
from ..trajectory import Trajectory

__all__ = ["register_replanner", "Replanner"]


Replanner = Callable[..., Trajectory]

#: producer name -> function(times, positions, **options); each producer registers
#: its own (cubic.py, trig/spline.py, trig/min_time.py).
_REPLANNERS: dict[str, Replanner] = {}

#: The package's own producers and the module that registers each. ``import
#: splinetraj`` imports none of them (start-up time), and a trajectory loaded from a
#: file in a new process has not run its producer, so they are imported on demand.
_BUILTIN_PRODUCER_MODULES = {
    "cubic_spline": "splinetraj.cubic",
    "trig_spline": "splinetraj.trig.spline",
    "min_time_spline": "splinetraj.trig.min_time",
}


def register_replanner(producer: str, function: Replanner) -> None:
    """Let ``scale_to_limits(method='per_interval')`` re-plan trajectories of `producer`.

    Parameters
    ----------
    producer : str
        The value a producer writes to ``info['producer']``.
    function : callable
        ``function(times, positions, **info['options']) -> Trajectory``; it must
        reproduce the trajectory when called with its own knot times.

    Examples
    --------
    >>> from splinetraj import cubic_spline
    >>> register_replanner("cubic_spline", cubic_spline)
    """
    if not isinstance(producer, str) or not producer:
        raise InputError(f"`producer` must be a non-empty string; got {producer!r}")
    if not callable(function):
        raise InputError(f"`function` must be callable; got {function!r}")
    _REPLANNERS[producer] = function


def replanner_of(traj: Trajectory) -> tuple[Replanner, dict[str, Any]]:
    """The registered re-planner of `traj`'s producer and its options (a copy)."""
    producer = traj.info.get("producer")
    entry = _REPLANNERS.get(producer) if isinstance(producer, str) else None
    if entry is None and producer in _BUILTIN_PRODUCER_MODULES:
        importlib.import_module(_BUILTIN_PRODUCER_MODULES[producer])
        entry = _REPLANNERS.get(producer)
    if entry is None:
        known = sorted(set(_REPLANNERS) | set(_BUILTIN_PRODUCER_MODULES))
        raise InputError(
            f"`trajectory` cannot be re-planned with new interval times: its producer "
            f"info['producer']={producer!r} is not one of {known} (mixed or "
            "replanned trajectories have no single method); use method='uniform', which "
            "works for every trajectory, or register_replanner()"
        )
    options = traj.info.get("options", {})
    if not isinstance(options, Mapping):
        raise InputError(f"`trajectory.info['options']` must be a mapping; got {options!r}")
    return entry, dict(options)
