"""Parsing of file content for :mod:`splinetraj.io`: via-point files (CSV, JSON, YAML)
and checked fields. Every value is untrusted: a number, a list per knot or per joint,
a unit; an error names the file, the line or field, and the rule.
"""

from __future__ import annotations

import csv
import json
import math
import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .exceptions import FileFormatError

__all__ = ["UNITS", "ViaPoints", "read_structured", "parse_json", "parse_yaml",
           "MAX_DEPTH", "MAX_FILE_BYTES"]

#: Deepest nesting of YAML sequences/mappings accepted in an input file (libyaml's
#: composer recurses in C: deeper input would crash the process).
MAX_DEPTH = 32

#: Largest input file (via points, limits, saved trajectory) read, bytes.
MAX_FILE_BYTES = 256 * 2**20

FloatArray = NDArray[np.float64]

#: Position units a file may declare. Times are always seconds.
UNITS = ("rad", "deg")

_TIME_NAMES = ("time", "t")
_TIME_UNITS = ("s",)
_HEADER_UNIT = re.compile(r"^(?P<name>.*?)\s*\[(?P<unit>[^\]]*)\]\s*$")
_DIRECTIVE = re.compile(r"^#\s*(?P<key>[A-Za-z_]+)\s*[:=]\s*(?P<value>.*?)\s*$")
_DERIVATIVE_FIELDS = ("velocities", "accelerations", "jerks")
_BOUNDARY_FIELDS = ("start_velocity", "end_velocity", "start_acceleration", "end_acceleration")


@dataclass(frozen=True)
class ViaPoints:
    """Via points read from a file, in the file's declared unit.

    Attributes
    ----------
    times : (n_knots,) array, seconds, strictly increasing.
    positions : (n_knots, n_joints) array, in `unit`.
    joint_names : tuple of str, one per joint.
    unit : {'rad', 'deg'}
    start_velocity, end_velocity : (n_joints,) array or None, unit/s.
    start_acceleration, end_acceleration : (n_joints,) array or None, unit/s**2.
    derivatives : dict
        Optional per-knot derivatives given in the file: ``'velocities'``,
        ``'accelerations'``, ``'jerks'``, each (n_knots, n_joints), unit/s**k.
    source : str
        The file they came from (for messages).
    """

    times: FloatArray
    positions: FloatArray
    joint_names: tuple[str, ...]
    unit: str
    start_velocity: FloatArray | None = None
    end_velocity: FloatArray | None = None
    start_acceleration: FloatArray | None = None
    end_acceleration: FloatArray | None = None
    derivatives: dict[str, FloatArray] = field(default_factory=dict)
    source: str = "<memory>"

    @property
    def n_joints(self) -> int:
        return int(self.positions.shape[1])


def _read_text(p: Path) -> str:
    size = p.stat().st_size
    if size > MAX_FILE_BYTES:
        raise FileFormatError(
            f"{p}: the file is {size / 2**20:.0f} MiB; input files are limited to "
            f"{MAX_FILE_BYTES // 2**20} MiB"
        )
    try:
        return p.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as exc:
        raise FileFormatError(f"{p}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None


def read_structured(path: str | os.PathLike[str]) -> Any:
    """Parse a JSON (``.json``) or YAML (``.yaml``/``.yml``, safe loader) file.

    Raises
    ------
    FileFormatError
        A syntax error, naming the file and line; a file over :data:`MAX_FILE_BYTES`,
        nesting deeper than :data:`MAX_DEPTH` (YAML) or than the JSON parser's stack,
        YAML aliases, integers over 4300 digits.
    """
    p = Path(path)
    text = _read_text(p)
    if p.suffix.lower() == ".json":
        return parse_json(text, str(p))
    return parse_yaml(text, str(p))


def parse_json(text: str | bytes | bytearray, where: str) -> Any:
    """Parse untrusted JSON text: syntax errors name the line and column; nesting
    beyond the parser's stack and integers of over 4300 digits are refused."""
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise FileFormatError(
            f"{where}: line {exc.lineno}, column {exc.colno}: invalid JSON: {exc.msg}"
        ) from None
    except RecursionError:
        raise FileFormatError(f"{where}: invalid JSON: nested too deeply") from None
    except ValueError as exc:  # e.g. an integer literal over Python's 4300-digit limit
        raise FileFormatError(f"{where}: invalid JSON: {str(exc).split(';')[0]}") from None


def parse_yaml(text: str, where: str) -> Any:
    """Parse untrusted YAML text with the safe loader, after a pass over its events
    that refuses nesting deeper than :data:`MAX_DEPTH` (libyaml's composer recurses
    in C and crashes the process on deep input) and aliases (``*name``: a few lines
    can expand to billions of values)."""
    import yaml

    loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # libyaml when available
    try:
        depth = 0
        for event in yaml.parse(text, Loader=loader):
            if isinstance(event, (yaml.SequenceStartEvent, yaml.MappingStartEvent)):
                depth += 1
                if depth > MAX_DEPTH:
                    raise FileFormatError(
                        f"{where}: {_yaml_where(event)}invalid YAML: nested deeper than "
                        f"{MAX_DEPTH} levels"
                    )
            elif isinstance(event, (yaml.SequenceEndEvent, yaml.MappingEndEvent)):
                depth -= 1
            elif isinstance(event, yaml.AliasEvent):
                raise FileFormatError(
                    f"{where}: {_yaml_where(event)}invalid YAML: aliases (*{event.anchor}) are "
                    "not accepted in splinetraj files; write the values out"
                )
        return yaml.load(text, Loader=loader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc)
        if "maximum nesting depth" in str(problem):  # libyaml's own limit (PyYAML >= 6.0.5
            problem = f"nested deeper than {MAX_DEPTH} levels"  # with it) may come first
        raise FileFormatError(f"{where}: {at}invalid YAML: {problem}") from None
    except ValueError as exc:  # e.g. an integer over Python's 4300-digit limit
        raise FileFormatError(f"{where}: invalid YAML: {str(exc).split(';')[0]}") from None


def _yaml_where(event: Any) -> str:
    mark = getattr(event, "start_mark", None)
    return f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""


def _check_unit(value: Any, where: str) -> str:
    if not isinstance(value, str) or value.strip() not in UNITS:
        raise FileFormatError(f"{where}: unknown unit {value!r} (use rad or deg)")
    return value.strip()


def _merge_unit(declared: str | None, given: str | None, p: Path) -> str:
    if declared is not None and given is not None and declared != given:
        raise FileFormatError(
            f"{p}: the file declares unit {declared!r} but {given!r} was given; "
            "nothing is converted, so they must agree"
        )
    unit = declared or given
    if unit is None:
        raise FileFormatError(
            f"{p}: the position unit is not declared (add a line '# unit: rad' or "
            "'# unit: deg', write headers like 'joint [deg]', or pass --unit)"
        )
    return unit


def _parse_float(text: str, where: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise FileFormatError(f"{where}: non-numeric value {text.strip()!r}") from None
    if not math.isfinite(value):
        raise FileFormatError(f"{where}: non-finite value {text.strip()!r}")
    return value


def _parse_via_csv(p: Path, unit: str | None, lines: list[str], bar: Any) -> ViaPoints:
    declared: str | None = None
    header: list[str] | None = None
    header_line = 0
    names: list[str] = []
    times: list[float] = []
    rows: list[list[float]] = []
    last_line = 0
    for lineno, raw in enumerate(lines, start=1):
        if lineno % 10_000 == 0:
            bar.update(10_000)
        line = raw.strip()
        if not line:
            continue
        if line.startswith("#"):
            m = _DIRECTIVE.match(line)
            if m and m["key"].lower() == "unit":
                u = _check_unit(m["value"], f"{p}: line {lineno}")
                if declared is not None and u != declared:
                    raise FileFormatError(
                        f"{p}: line {lineno}: unit {u!r} contradicts the earlier {declared!r}"
                    )
                declared = u
            continue
        try:
            cells = next(csv.reader([raw]))
        except csv.Error as exc:  # e.g. a field over csv.field_size_limit() characters
            raise FileFormatError(f"{p}: line {lineno}: malformed CSV: {exc}") from None
        if header is None:
            header, header_line = [c.strip() for c in cells], lineno
            declared = _csv_header(header, p, lineno, declared, names)
            continue
        if len(cells) != len(header):
            problem = (
                f"missing value in column `{header[len(cells)]}`"
                if len(cells) < len(header)
                else "more values than columns"
            )
            raise FileFormatError(
                f"{p}: line {lineno}: {problem}: expected {len(header)} values (time + "
                f"{len(header) - 1} joints), got {len(cells)} (wrong number of joints)"
            )
        t = _parse_float(cells[0], f"{p}: line {lineno}, column `{header[0]}`")
        if times and not t > times[-1]:
            raise FileFormatError(
                f"{p}: line {lineno}: non-increasing time: {t!r} s is not after "
                f"{times[-1]!r} s (line {last_line}); times must be strictly increasing"
            )
        rows.append(
            [
                _parse_float(c, f"{p}: line {lineno}, column `{header[k + 1]}`")
                for k, c in enumerate(cells[1:])
            ]
        )
        times.append(t)
        last_line = lineno
    if header is None:
        raise FileFormatError(f"{p}: empty file: missing header line 'time,<joint>,...'")
    if len(times) < 2:
        raise FileFormatError(
            f"{p}: need at least 2 via points (data lines after the header on line "
            f"{header_line}); got {len(times)}"
        )
    return ViaPoints(
        times=np.array(times),
        positions=np.array(rows),
        joint_names=tuple(names),
        unit=_merge_unit(declared, unit, p),
        source=str(p),
    )


def _csv_header(
    header: list[str], p: Path, lineno: int, declared: str | None, names: list[str]
) -> str | None:
    """Validate the header; fill `names`; return the (possibly) declared unit."""
    where = f"{p}: line {lineno}"
    first = header[0]
    m = _HEADER_UNIT.match(first)
    tname, tunit = (m["name"], m["unit"].strip()) if m else (first, None)
    if tname.strip().lower() not in _TIME_NAMES:
        raise FileFormatError(
            f"{where}: missing column `time`: the first column must be the time in "
            f"seconds (header 'time' or 'time [s]'); got {first!r}"
        )
    if tunit is not None and tunit not in _TIME_UNITS:
        raise FileFormatError(
            f"{where}, column `{first}`: unknown time unit {tunit!r} (times are in s)"
        )
    if len(header) < 2:
        raise FileFormatError(f"{where}: missing joint columns: only {first!r} in the header")
    units: set[str] = set()
    for k, cell in enumerate(header[1:], start=1):
        m = _HEADER_UNIT.match(cell)
        name = m["name"].strip() if m else cell
        if m:
            units.add(_check_unit(m["unit"], f"{where}, column `{cell}`"))
        if not name:
            raise FileFormatError(f"{where}: column {k + 1} has no joint name")
        if name in names:
            raise FileFormatError(f"{where}: joint name {name!r} appears twice")
        names.append(name)
    if len(units) > 1:
        raise FileFormatError(f"{where}: the columns mix units {sorted(units)}; use one unit")
    if units:
        u = units.pop()
        if declared is not None and u != declared:
            raise FileFormatError(f"{where}: header unit {u!r} contradicts '# unit: {declared}'")
        return u
    return declared


def _field_array(
    value: Any, name: str, p: Path, shape: tuple[int, ...], what: str, *, inf: float = 0.0
) -> FloatArray:
    """Convert a nested list to a float array of `shape`, naming the field (`inf`: see
    `_field_scalar`)."""
    where = f"{p}: field `{name}`"
    if isinstance(value, (str, bytes, Mapping)):
        raise FileFormatError(f"{where}: expected {what}; got {type(value).__name__} {value!r}")
    if len(shape) == 2 and isinstance(value, Sequence):
        if len(value) != shape[0]:
            raise FileFormatError(
                f"{where}: expected {shape[0]} rows (one per knot); got {len(value)}"
            )
        out = np.empty(shape)
        for i, row in enumerate(value):
            out[i] = _field_array(row, f"{name}[{i}]", p, shape[1:], f"{shape[1]} values")
        return out
    if len(shape) == 1:
        if not isinstance(value, Sequence):
            raise FileFormatError(f"{where}: expected a list of {what}; got {value!r}")
        if len(value) != shape[0]:
            raise FileFormatError(
                f"{where}: expected {shape[0]} values ({what}); got {len(value)} "
                "(wrong number of joints)"
            )
        return np.array([_field_scalar(v, f"{name}[{i}]", p, inf=inf)
                         for i, v in enumerate(value)])
    return np.array(_field_scalar(value, name, p, inf=inf))


def _field_scalar(value: Any, name: str, p: Path, *, inf: float = 0.0) -> float:
    """A finite number, naming the field; `inf` (``+inf``) is accepted too when given
    (a limit that means "none")."""
    where = f"{p}: field `{name}`"
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise FileFormatError(f"{where}: non-numeric value {value!r}")
    try:
        x = float(value)
    except OverflowError:
        raise FileFormatError(
            f"{where}: a {len(str(abs(value)))}-digit integer is out of range"
        ) from None
    if not math.isfinite(x) and not (inf != 0.0 and x == inf):
        raise FileFormatError(f"{where}: non-finite value {value!r}")
    return x


def _via_from_mapping(data: Any, p: Path, unit: str | None) -> ViaPoints:
    if not isinstance(data, Mapping):
        raise FileFormatError(
            f"{p}: expected a mapping with fields `unit`, `times`, `positions`; got "
            f"{type(data).__name__}"
        )
    if data.get("format") == "splinetraj.trajectory":
        raise FileFormatError(
            f"{p}: this is a saved trajectory, not via points (use it as TRAJ with "
            "sample/export-ros/plot/check)"
        )
    for key in ("times", "positions"):
        if key not in data:
            raise FileFormatError(f"{p}: missing field `{key}`")
    declared = _check_unit(data["unit"], f"{p}: field `unit`") if "unit" in data else None
    if "time_unit" in data and data["time_unit"] not in _TIME_UNITS:
        raise FileFormatError(
            f"{p}: field `time_unit`: unknown time unit {data['time_unit']!r} (times are in s)"
        )
    raw_t = data["times"]
    if not isinstance(raw_t, Sequence) or isinstance(raw_t, (str, bytes)):
        raise FileFormatError(f"{p}: field `times`: expected a list of seconds; got {raw_t!r}")
    t = np.array([_field_scalar(v, f"times[{i}]", p) for i, v in enumerate(raw_t)])
    if t.size < 2:
        raise FileFormatError(f"{p}: field `times`: need at least 2 via points; got {t.size}")
    bad = np.flatnonzero(np.diff(t) <= 0)
    if bad.size:
        i = int(bad[0]) + 1
        raise FileFormatError(
            f"{p}: field `times[{i}]`: non-increasing time: {t[i]!r} s is not after "
            f"times[{i - 1}]={t[i - 1]!r} s; times must be strictly increasing"
        )
    raw_q = data["positions"]
    names_given = data.get("joint_names")
    if names_given is not None:
        if (
            not isinstance(names_given, Sequence)
            or isinstance(names_given, (str, bytes))
            or not all(isinstance(n, str) and n for n in names_given)
        ):
            raise FileFormatError(
                f"{p}: field `joint_names`: expected a list of non-empty strings; got "
                f"{names_given!r}"
            )
        if len(set(names_given)) != len(names_given):
            raise FileFormatError(f"{p}: field `joint_names`: a name appears twice")
    if not isinstance(raw_q, Sequence) or isinstance(raw_q, (str, bytes)):
        raise FileFormatError(f"{p}: field `positions`: expected a list of rows; got {raw_q!r}")
    if len(raw_q) != t.size:
        raise FileFormatError(
            f"{p}: field `positions`: expected {t.size} rows (one per entry of `times`); "
            f"got {len(raw_q)}"
        )
    flat = all(not isinstance(r, (Sequence, Mapping)) or isinstance(r, str) for r in raw_q)
    if flat:
        n_joints = 1
        rows = [[r] for r in raw_q]
        q = np.array(
            [[_field_scalar(r[0], f"positions[{i}]", p)] for i, r in enumerate(rows)]
        )
    else:
        first = raw_q[0]
        n_joints = len(names_given) if names_given is not None else (
            len(first) if isinstance(first, Sequence) and not isinstance(first, str) else 1
        )
        q = _field_array(raw_q, "positions", p, (t.size, n_joints), "one row per knot")
    if n_joints == 0:
        raise FileFormatError(f"{p}: field `positions`: no joints")
    if names_given is not None and len(names_given) != n_joints:
        raise FileFormatError(
            f"{p}: field `joint_names`: {len(names_given)} names for {n_joints} joints "
            "(wrong number of joints)"
        )
    names = tuple(names_given) if names_given is not None else tuple(
        f"joint{k + 1}" for k in range(n_joints)
    )
    bounds: dict[str, FloatArray | None] = {}
    for key in _BOUNDARY_FIELDS:
        val = data.get(key)
        if val is None:
            bounds[key] = None
        elif isinstance(val, Sequence) and not isinstance(val, str):
            bounds[key] = _field_array(val, key, p, (n_joints,), "one per joint")
        else:
            bounds[key] = np.full(n_joints, _field_scalar(val, key, p))
    if (bounds["start_acceleration"] is None) != (bounds["end_acceleration"] is None):
        missing = "end_acceleration" if bounds["end_acceleration"] is None else "start_acceleration"
        raise FileFormatError(
            f"{p}: missing field `{missing}`: give both end accelerations or neither"
        )
    derivs: dict[str, FloatArray] = {}
    for key in _DERIVATIVE_FIELDS:
        if data.get(key) is not None:
            val = data[key]
            if n_joints == 1 and isinstance(val, Sequence) and all(
                not isinstance(v, Sequence) for v in val
            ):
                val = [[v] for v in val]
            derivs[key] = _field_array(val, key, p, (t.size, n_joints), "one row per knot")
    known = {"format", "unit", "time_unit", "joint_names", "times", "positions", "description",
             "name", *_BOUNDARY_FIELDS, *_DERIVATIVE_FIELDS}
    unknown = sorted(str(k) for k in data if k not in known)
    if unknown:
        raise FileFormatError(
            f"{p}: unknown field `{unknown[0]}` (known: {', '.join(sorted(known))})"
        )
    return ViaPoints(
        times=t,
        positions=q,
        joint_names=names,
        unit=_merge_unit(declared, unit, p),
        start_velocity=bounds["start_velocity"],
        end_velocity=bounds["end_velocity"],
        start_acceleration=bounds["start_acceleration"],
        end_acceleration=bounds["end_acceleration"],
        derivatives=derivs,
        source=str(p),
    )
