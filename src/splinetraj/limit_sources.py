"""Limits for a trajectory from a limits file, a URDF or a known robot (``--limits``).

The command line accepts, wherever it takes limits:

* a limits file (``.yaml``/``.yml``/``.json``, :func:`splinetraj.io.read_limits`):
  in the trajectory's unit, one value per joint in the trajectory's joint order;
* a URDF (``.urdf``, :meth:`splinetraj.limits.Limits.from_urdf`): the trajectory's
  joints are found **by name** among the URDF's (a missing name is an error naming
  it);
* a robot name, exactly ``panda`` or ``ur5e`` (:data:`splinetraj.robots.ROBOTS`;
  a file of that name is ``./panda``): by name
  when every joint of the trajectory is one of the robot's, otherwise in order when
  the counts agree (and the notes say so).

URDF and robot limits are in radians. A trajectory in degrees gets them converted
(every bound times 180/pi, stated in the notes); one whose unit is not recorded is
refused (nothing is compared in an unknown unit), and so is a prismatic joint
(metres) in a trajectory in degrees. A prismatic joint in a trajectory in radians is
compared in metres and the notes say so.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .exceptions import FileFormatError
from .limits import Limits

__all__ = ["LIMITS_FILE_TYPES", "resolve_limits"]

#: Extensions of limits files; ``.urdf`` is a URDF; a robot name has no extension.
LIMITS_FILE_TYPES = (".yaml", ".yml", ".json")


def _unit_for(kind: str, unit: str | None) -> str:
    if unit is None:
        raise FileFormatError(
            f"the trajectory does not record its position unit; {kind} limits are in "
            "radians, so nothing can be compared (record the unit, e.g. plan from a file "
            "that declares it)"
        )
    return unit


def resolve_limits(
    source: str | Path, joint_names: Sequence[str], unit: str | None
) -> tuple[Limits, list[str]]:
    """Limits for a trajectory with `joint_names` in `unit`, and notes on how they were matched.

    Parameters
    ----------
    source : str or Path
        A limits file, a ``.urdf`` file or a robot name (see the module docstring).
    joint_names : sequence of str
        The trajectory's joints, in order.
    unit : {'rad', 'deg'} or None
        The trajectory's position unit (None: not recorded).

    Returns
    -------
    (Limits, list of str)
        The limits, one entry per trajectory joint in its order and unit, and lines
        that say where they came from and what was matched or converted.

    Raises
    ------
    FileFormatError, InputError, LimitsError
        A malformed file, a missing joint, a joint count that does not fit, a unit that
        is not recorded or cannot be converted; each naming the source.

    Examples
    --------
    >>> lim, notes = resolve_limits("ur5e", ["elbow_joint"], "deg")
    >>> lim.max_position.tolist(), notes[0]
    ([180.0], "limits: robot 'ur5e' (splinetraj.robots, rad); joints matched by name")
    """
    from .robots import ROBOTS

    names = list(joint_names)
    text = str(source)
    if text in ROBOTS:
        robot = ROBOTS[text]
        u = _unit_for(f"robot {text!r}", unit)
        known = list(robot.joint_names or ())
        if all(n in known for n in names):
            lim, how = robot.for_joints(names), "joints matched by name"
        elif len(names) == len(known):
            lim = robot.with_limits(joint_names=names)
            how = "joints matched in order (names differ): " + ", ".join(
                f"{a} -> {b}" for a, b in zip(names, known, strict=True)
            )
        else:
            raise FileFormatError(
                f"robot {text!r} has {len(known)} joints ({', '.join(known)}); the trajectory "
                f"has {len(names)} ({', '.join(names)}), not all of them the robot's"
            )
        notes = [f"limits: robot {text!r} (splinetraj.robots, rad); {how}"]
        return _in_unit(lim, u, notes)
    path = Path(source)
    if path.suffix.lower() == ".urdf":
        from .urdf import read_urdf_joints

        u = _unit_for(f"URDF ({path})", unit)
        lim = Limits.from_urdf(path, names, unit=u)
        notes = [f"limits: URDF {path}, joints matched by name"]
        if u == "deg":
            notes.append("converted URDF limits rad -> deg (x 180/pi)")
        kinds = {j.name: j.type for j in read_urdf_joints(path)}
        prismatic = [n for n in names if kinds[n] == "prismatic"]
        if prismatic:
            notes.append(
                f"prismatic joint(s) {', '.join(prismatic)}: limits in m, m/s; their positions "
                "are compared as metres"
            )
        return lim, notes
    from .io import read_limits

    fields: dict[str, Any] = dict(read_limits(path, len(names), unit))
    return Limits(**fields, unit=unit), []  # in the trajectory's unit (read_limits checks)


def _in_unit(lim: Limits, unit: str, notes: list[str]) -> tuple[Limits, list[str]]:
    if unit == "deg":
        notes.append("converted limits rad -> deg (x 180/pi)")
        return lim.to_degrees(), notes
    return lim, notes
