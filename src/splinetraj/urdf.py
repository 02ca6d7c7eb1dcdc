"""Joint limits from a URDF file: position range and velocity limit per joint.

A URDF (``<robot>`` with ``<joint>`` children) gives, for each revolute and
prismatic joint, ``<limit lower= upper= velocity= effort=>`` (rad or m, rad/s or
m/s, N m or N); a continuous joint has no position range (its ``<limit>``, if any,
gives a velocity). URDF has no acceleration or jerk limits:
:meth:`splinetraj.limits.Limits.from_urdf` leaves them out unless given, and the
limit checks then say they are unchecked.

The parser is the standard library's expat, used without namespace processing
(as urdfdom's TinyXML reads URDF), so that a prefix that the file never declares
(``drake:``, ``gazebo:``, ...) is read as a plain element name instead of failing;
such extension elements are ignored. Why not a URDF library: the candidates
(``urdf-parser-py``, ``yourdfpy``) build the whole model (links, geometry,
meshes) where only a handful of joint attributes are needed, bring ``lxml`` (and
``trimesh``), and check less than is needed here: in a one-off trial
``urdf-parser-py`` 0.0.4 (last release 2021) refused an undeclared ``drake:``
prefix, and ``yourdfpy`` 0.0.60 accepted ``upper="nan"`` and kept only one of two
joints with the same name (its ``validate()`` returned True). This module
checks the file as untrusted input instead:

* malformed XML, a root other than ``<robot>``, entity declarations (refused, as
  defusedxml does: no entity expansion), files over 64 MiB;
* joints that are direct children of ``<robot>`` only (``<joint>`` elements inside
  ``<transmission>`` or ``<gazebo>`` blocks are references, not joints);
* a missing or empty ``name``, an unknown ``type``, two joints with one name, a
  ``<mimic>`` of a joint that does not exist;
* for the joints that are used: a revolute or prismatic joint without ``<limit>``
  or without ``lower``, ``upper`` or ``velocity`` (URDF's default of 0 for
  ``lower``/``upper`` is not applied silently), a value that is not a finite number
  (NaN, inf, a xacro expression such as ``${pi}``), ``lower >= upper``,
  ``velocity <= 0``; a requested joint that is fixed, floating, planar or mimics
  another (it is not commanded).

Every message names the file and the joint.
"""

from __future__ import annotations

import math
import os
import xml.parsers.expat
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .exceptions import FileFormatError, InputError

__all__ = ["URDFJoint", "JOINT_TYPES", "MOVABLE_TYPES", "read_urdf_joints", "read_urdf_limits"]

#: Joint types of the URDF specification.
JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")

#: Single-axis joint types that a joint trajectory commands.
MOVABLE_TYPES = ("revolute", "continuous", "prismatic")

#: Larger files are refused (a URDF is a few hundred kB; meshes are separate files).
MAX_BYTES = 64 * 1024 * 1024


@dataclass(frozen=True)
class URDFJoint:
    """One ``<joint>`` of a URDF, as written (values not checked yet, None if absent).

    Attributes
    ----------
    name, type : str
    lower, upper, velocity, effort : str or None
        The ``<limit>`` attributes as text; ``has_limit`` says whether the element exists.
    has_limit : bool
    mimic : str or None
        The joint named by ``<mimic joint=...>``.
    line : int
        Line of the ``<joint>`` element in the file.
    """

    name: str
    type: str
    lower: str | None
    upper: str | None
    velocity: str | None
    effort: str | None
    has_limit: bool
    mimic: str | None
    line: int


class _Collector:
    """Expat callbacks: joints directly under <robot>, their <limit> and <mimic>."""

    def __init__(self, where: str) -> None:
        self.where = where
        self.depth = 0
        self.root: str | None = None
        self.joints: list[dict[str, Any]] = []
        self.current: dict[str, Any] | None = None
        self.line = 0

    def start(self, tag: str, attrs: dict[str, str]) -> None:
        self.depth += 1
        if self.depth == 1:
            self.root = tag
        elif self.depth == 2 and tag == "joint" and self.root == "robot":
            self.current = {"attrs": attrs, "limit": None, "mimic": None, "line": self.line}
            self.joints.append(self.current)
        elif self.depth == 3 and self.current is not None:
            if tag == "limit":
                self.current["limit"] = attrs
            elif tag == "mimic":
                self.current["mimic"] = attrs

    def end(self, tag: str) -> None:
        if self.depth == 2:
            self.current = None
        self.depth -= 1


def _parse(path: Path) -> _Collector:
    where = str(path)
    size = path.stat().st_size
    if size > MAX_BYTES:
        raise FileFormatError(f"{where}: {size} bytes; a URDF over {MAX_BYTES} bytes is refused")
    data = path.read_bytes()
    col = _Collector(where)
    parser = xml.parsers.expat.ParserCreate()  # no namespace processing: prefixes are names

    def start(tag: str, attrs: dict[str, str]) -> None:
        col.line = parser.CurrentLineNumber
        col.start(tag, attrs)

    def no_entities(name: str, *args: Any) -> None:
        raise FileFormatError(
            f"{where}: line {parser.CurrentLineNumber}: entity declaration {name!r} refused "
            "(a URDF needs none; entities can expand without bound)"
        )

    parser.StartElementHandler = start
    parser.EndElementHandler = col.end
    parser.EntityDeclHandler = no_entities
    try:
        parser.Parse(data, True)
    except xml.parsers.expat.ExpatError as exc:
        raise FileFormatError(
            f"{where}: line {exc.lineno}, column {exc.offset + 1}: malformed XML: "
            f"{xml.parsers.expat.errors.messages[exc.code]}"
        ) from None
    if col.root != "robot":
        raise FileFormatError(f"{where}: not a URDF: the root element is <{col.root}>, not <robot>")
    return col


def read_urdf_joints(path: str | os.PathLike[str]) -> tuple[URDFJoint, ...]:
    """The joints of a URDF file, in file order, with their names and types checked.

    Parameters
    ----------
    path : path-like
        A ``.urdf`` file (XML; xacro files must be expanded first).

    Returns
    -------
    tuple of URDFJoint
        Limit values as text (checked by :func:`read_urdf_limits` for the joints used).

    Raises
    ------
    FileFormatError
        Malformed XML, not a ``<robot>``, an entity declaration, a joint without a
        name, an unknown type, two joints with one name, a ``<mimic>`` naming no
        joint; each naming the file (and line or joint).
    OSError
        The file cannot be read.
    """
    p = Path(path)
    col = _parse(p)
    out: list[URDFJoint] = []
    seen: dict[str, int] = {}
    for raw in col.joints:
        attrs, line = raw["attrs"], raw["line"]
        name = attrs.get("name", "").strip()
        if not name:
            raise FileFormatError(f"{p}: line {line}: a <joint> without a `name`")
        if name in seen:
            raise FileFormatError(
                f"{p}: joint {name!r}: two joints have this name (lines {seen[name]} and {line})"
            )
        seen[name] = line
        kind = attrs.get("type", "")
        if kind not in JOINT_TYPES:
            raise FileFormatError(
                f"{p}: joint {name!r}: unknown type {kind!r} (URDF types: {', '.join(JOINT_TYPES)})"
            )
        lim = raw["limit"]
        mimic = raw["mimic"]
        mimicked = None
        if mimic is not None:
            mimicked = mimic.get("joint", "").strip()
            if not mimicked:
                raise FileFormatError(f"{p}: joint {name!r}: <mimic> without a `joint`")
        out.append(URDFJoint(
            name=name, type=kind,
            lower=None if lim is None else lim.get("lower"),
            upper=None if lim is None else lim.get("upper"),
            velocity=None if lim is None else lim.get("velocity"),
            effort=None if lim is None else lim.get("effort"),
            has_limit=lim is not None, mimic=mimicked, line=line,
        ))
    for j in out:
        if j.mimic is not None and j.mimic not in seen:
            raise FileFormatError(
                f"{p}: joint {j.name!r} mimics joint {j.mimic!r}, which the file does not have"
            )
    return tuple(out)


def _number(p: Path, joint: URDFJoint, attr: str) -> float:
    text = getattr(joint, attr)
    if text is None:
        why = "URDF requires it" if attr == "velocity" else "URDF's default of 0 is not assumed"
        raise FileFormatError(
            f"{p}: joint {joint.name!r} ({joint.type}): <limit> has no `{attr}` ({why})"
        )
    try:
        x = float(text)
    except ValueError:
        hint = " (a xacro expression: run xacro first)" if "$" in text else ""
        raise FileFormatError(
            f"{p}: joint {joint.name!r}: `{attr}`={text!r} is not a number{hint}"
        ) from None
    if not math.isfinite(x):
        raise FileFormatError(f"{p}: joint {joint.name!r}: `{attr}`={text!r} is not finite")
    return x


def _joint_limits(p: Path, joint: URDFJoint) -> tuple[float, float, float | None]:
    """(lower, upper, velocity) of one used joint; +-inf range for continuous joints."""
    if joint.type == "continuous":
        vel = _number(p, joint, "velocity") if joint.has_limit and (
            joint.velocity is not None
        ) else None
        lower, upper = -math.inf, math.inf
    else:
        if not joint.has_limit:
            raise FileFormatError(
                f"{p}: joint {joint.name!r} ({joint.type}) has no <limit>; URDF requires one "
                "for revolute and prismatic joints"
            )
        lower, upper = _number(p, joint, "lower"), _number(p, joint, "upper")
        vel = _number(p, joint, "velocity")
        if not lower < upper:
            raise FileFormatError(
                f"{p}: joint {joint.name!r}: `lower`={lower!r} must be < `upper`={upper!r}"
            )
    if vel is not None and not vel > 0:
        raise FileFormatError(f"{p}: joint {joint.name!r}: `velocity`={vel!r} must be > 0")
    return lower, upper, vel


def _select(p: Path, joints: tuple[URDFJoint, ...], names: Sequence[str] | None
            ) -> list[URDFJoint]:
    if names is None:
        return [j for j in joints if j.type in MOVABLE_TYPES and j.mimic is None]
    by_name = {j.name: j for j in joints}
    movable = [j.name for j in joints if j.type in MOVABLE_TYPES and j.mimic is None]
    out = []
    for k, name in enumerate(names):
        if not isinstance(name, str):
            raise InputError(f"`joints[{k}]` must be a joint name (str); got {name!r}")
        if name in names[:k]:
            raise InputError(f"`joints` names {name!r} twice")
        j = by_name.get(name)
        if j is None:
            raise FileFormatError(
                f"{p}: no joint {name!r} (its commanded joints: {', '.join(movable) or 'none'})"
            )
        if j.type not in MOVABLE_TYPES:
            raise FileFormatError(
                f"{p}: joint {name!r} is {j.type}; only revolute, continuous and prismatic "
                "joints take a joint trajectory"
            )
        if j.mimic is not None:
            raise FileFormatError(
                f"{p}: joint {name!r} mimics {j.mimic!r} (it follows that joint and is not "
                "commanded); leave it out"
            )
        out.append(j)
    return out


def read_urdf_limits(
    path: str | os.PathLike[str],
    joints: Sequence[str] | None = None,
    *,
    unit: str = "rad",
) -> dict[str, Any]:
    """Range and velocity limit of each used joint of a URDF, in SI units (rad, m).

    The fields of :meth:`splinetraj.limits.Limits.from_urdf`, which is the public way
    in (it converts to degrees and adds acceleration and jerk limits).

    Parameters
    ----------
    path : path-like
        The URDF file.
    joints : sequence of str, optional
        Joint names, in the order of the trajectory's joints. Default: every
        revolute, continuous and prismatic joint that does not mimic another, in
        file order.
    unit : {'rad', 'deg'}
        The unit the caller will convert to: ``'deg'`` refuses prismatic joints
        (their metres have no degrees). The values returned are always SI.

    Returns
    -------
    dict
        ``joint_names`` (list of str), ``min_position``, ``max_position`` (lists;
        ``-inf``/``inf`` for continuous joints), ``max_velocity`` (list; ``inf`` for a
        continuous joint without one).

    Raises
    ------
    FileFormatError
        See :func:`read_urdf_joints` and the module docstring; naming file and joint.
    InputError
        A bad `unit`, a name given twice, a prismatic joint with ``unit='deg'``.
    """
    if unit not in ("rad", "deg"):
        raise InputError(f"`unit` must be 'rad' or 'deg'; got {unit!r}")
    p = Path(path)
    if joints is not None and isinstance(joints, str):
        raise InputError(f"`joints` must be a sequence of names, not one string; got {joints!r}")
    selected = _select(p, read_urdf_joints(p), None if joints is None else list(joints))
    if not selected:
        raise FileFormatError(f"{p}: no revolute, continuous or prismatic joint")
    if unit == "deg":
        for j in selected:
            if j.type == "prismatic":
                raise InputError(
                    f"{p}: joint {j.name!r} is prismatic (limits in m, m/s) but `unit` is 'deg'; "
                    "nothing is converted for it"
                )
    values = [_joint_limits(p, j) for j in selected]
    kinds = {j.type == "prismatic" for j in selected}
    return {  # one declared unit when the joints share one (rad, or m for prismatic)
        "unit": None if len(kinds) > 1 else ("m" if True in kinds else "rad"),
        "joint_names": [j.name for j in selected],
        "min_position": [v[0] for v in values],
        "max_position": [v[1] for v in values],
        "max_velocity": [math.inf if v[2] is None else v[2] for v in values],
    }
