"""Files in and out: via points, saved trajectories, samples; all writes atomic.

Formats
-------
Via points, CSV (one knot per line)::

    # unit: deg
    time,shoulder,elbow
    0,120,10
    2,60,20

  The first column is the time in seconds (header ``time`` or ``t``, optionally
  ``time [s]``); every other column is a joint, its header the joint name. The
  position unit is declared once, by a ``# unit: rad|deg`` comment line, or per
  column as ``shoulder [deg]`` (all columns must agree), or by the caller
  (``unit=`` / ``splinetraj plan --unit``). Blank lines and ``#`` comments are
  skipped.

Via points, JSON or YAML (a mapping)::

    unit: deg                    # required: rad or deg
    joint_names: [shoulder, elbow]
    times: [0, 2, 4]             # seconds
    positions: [[120, 10], [60, 20], [80, 0]]   # one row per knot (a flat list for one joint)
    start_velocity: 0            # optional: scalar or one per joint (unit/s)
    end_velocity: [0, 0]
    start_acceleration: 0        # optional, unit/s^2 (both ends or neither)
    end_acceleration: 0
    velocities: ...              # optional per-knot derivatives, (n_knots, n_joints),
    accelerations: ...           # for trigonometric splines with given knot data
    jerks: ...

Saved trajectory (JSON): :meth:`Trajectory.to_dict` plus ``joint_names`` and
``unit``. Loading gives a trajectory whose evaluation is bit-for-bit identical.

Samples: CSV with header ``time [s],<joint>.q [unit],<joint>.qd [unit/s],...``
(time-major, per joint q, qd, qdd, qddd) or JSON (``time``, ``position``,
``velocity``, ``acceleration``, ``jerk`` as time-major lists). Floats are written
with :func:`repr`, so reading them back gives the same doubles.

Units are never converted here: positions stay in the declared unit.

Every writer goes through :func:`atomic_open`: the data goes to a temporary
file in the destination directory, which replaces the destination with
:func:`os.replace` only once it is complete, so a failed or interrupted run
never leaves a half-written file and never destroys an existing one.
"""

from __future__ import annotations

import contextlib
import csv
import errno
import io as _stdio
import json
import math
import os
import stat
import sys
import tempfile
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

import numpy as np
from numpy.typing import NDArray

from ._parse import (
    _HEADER_UNIT,
    UNITS,
    ViaPoints,
    _check_unit,
    _field_array,
    _field_scalar,
    _parse_float,
    _parse_via_csv,
    _read_text,
    _via_from_mapping,
    read_structured,
)
from ._validation import as_time_in_domain
from .exceptions import FileFormatError, InputError, LimitsError
from .limits import Limits
from .trajectory import Samples, Trajectory

__all__ = [
    "UNITS",
    "ViaPoints",
    "SavedTrajectory",
    "read_via_points",
    "save_trajectory",
    "load_trajectory",
    "write_samples",
    "read_samples",
    "sample_times",
    "atomic_open",
    "read_structured",
    "read_limits",
    "LIMIT_FIELDS",
]

FloatArray = NDArray[np.float64]


#: Rows per chunk when sampling/writing large outputs (progress bar granularity).
_CHUNK = 50_000


# ============================================================== data classes


@dataclass(frozen=True)
class SavedTrajectory:
    """A trajectory loaded from the saved format, with its joint names and unit.

    `unit` and `joint_names` are None when the file did not record them
    (e.g. a trajectory saved from Python without them).
    """

    trajectory: Trajectory
    joint_names: tuple[str, ...] | None
    unit: str | None
    source: str = "<memory>"


# ============================================================ atomic writes
def _default_mode() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


@contextlib.contextmanager
def atomic_open(
    path: str | os.PathLike[str], mode: str = "w", *, encoding: str | None = "utf-8"
) -> Iterator[IO[Any]]:
    """Open `path` for writing so that it is replaced only when writing succeeds.

    Writes go to a temporary file in the same directory; on a clean exit of
    the ``with`` block the file is flushed, fsync'ed, given the permissions of
    the file it replaces (or the umask default) and renamed over `path` with
    :func:`os.replace` (atomic on POSIX and Windows). On any exception,
    including ``KeyboardInterrupt``, the temporary file is removed and `path`
    is left untouched.

    Parameters
    ----------
    path : path-like
        Destination file.
    mode : {'w', 'wb'}
        Text or binary.
    encoding : str or None
        Text encoding (ignored in binary mode).

    Raises
    ------
    OSError
        The directory does not exist or is not writable (``filename`` is `path`).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> with atomic_open(d / "a.txt") as f:
    ...     _ = f.write("hello")
    >>> (d / "a.txt").read_text()
    'hello'
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"`mode` must be 'w' or 'wb'; got {mode!r}")
    target = Path(path)
    directory = target.parent if str(target.parent) else Path(".")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=directory)
    except OSError as exc:
        reason = exc.strerror
        if exc.errno == errno.ENOENT:
            reason = f"cannot write here: the directory {str(directory)!r} does not exist"
        raise OSError(exc.errno, reason, str(target)) from None
    try:
        if mode == "wb":
            fobj: IO[Any] = os.fdopen(fd, "wb")
        else:
            fobj = os.fdopen(fd, "w", encoding=encoding, newline="")
        with fobj:
            yield fobj
            fobj.flush()
            os.fsync(fobj.fileno())
        try:
            perm = stat.S_IMODE(os.stat(target).st_mode)
        except OSError:
            perm = _default_mode()
        os.chmod(tmp, perm)
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def _progress(total: int, desc: str, enabled: bool) -> Any:
    """A tqdm bar on stderr that appears only if the work lasts over a second."""
    from tqdm import tqdm

    return tqdm(
        total=total, desc=desc, unit="rows", delay=1.0, disable=not enabled, file=sys.stderr,
        leave=False,
    )


# ================================================================ via points
def read_via_points(
    path: str | os.PathLike[str], *, unit: str | None = None, progress: bool = False
) -> ViaPoints:
    """Read via points from a CSV, JSON or YAML file (chosen by extension).

    Parameters
    ----------
    path : path-like
        ``.csv``, ``.json``, ``.yaml`` or ``.yml`` (formats in the module docstring).
    unit : {'rad', 'deg'}, optional
        The position unit, for files that do not declare it. If the file also
        declares one, they must agree (nothing is converted).
    progress : bool
        Show a tqdm bar on stderr while reading a large CSV (after one second).

    Returns
    -------
    ViaPoints

    Raises
    ------
    FileFormatError
        Naming the file, the line (CSV, or JSON/YAML syntax) or the field, and the
        problem: missing column or field, non-numeric or non-finite value,
        non-increasing time, unknown or undeclared unit, wrong number of joints,
        fewer than two knots.
    OSError
        The file cannot be read.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "v.csv"
    >>> _ = p.write_text("# unit: deg\\ntime,j1\\n0,120\\n2,60\\n")
    >>> vp = read_via_points(p)
    >>> vp.times.tolist(), vp.positions.tolist(), vp.joint_names, vp.unit
    ([0.0, 2.0], [[120.0], [60.0]], ('j1',), 'deg')
    """
    p = Path(path)
    if unit is not None and unit not in UNITS:
        raise FileFormatError(f"{p}: unknown unit {unit!r} given by the caller (use rad or deg)")
    ext = p.suffix.lower()
    if ext == ".csv":
        return _read_via_csv(p, unit, progress)
    if ext in (".json", ".yaml", ".yml"):
        data = read_structured(p)
        return _via_from_mapping(data, p, unit)
    raise FileFormatError(
        f"{p}: unknown via-point file type {p.suffix!r} (use .csv, .json, .yaml or .yml)"
    )




def _read_via_csv(p: Path, unit: str | None, progress: bool = False) -> ViaPoints:
    text = _read_text(p)
    lines = text.splitlines()
    with _progress(len(lines), f"reading {p.name}", progress) as bar:
        return _parse_via_csv(p, unit, lines, bar)


# =================================================================== limits
#: Fields of a limits file; each a scalar (all joints) or one value per joint.
LIMIT_FIELDS = (
    "max_velocity", "max_acceleration", "max_jerk",
    "min_velocity", "min_acceleration", "min_jerk",
    "min_position", "max_position",
)


def read_limits(
    path: str | os.PathLike[str], n_joints: int, unit: str | None
) -> dict[str, FloatArray]:
    """Read a limits file (YAML/JSON) for a trajectory with `n_joints` joints.

    The file is a mapping with ``unit`` (rad or deg; must match `unit` when both
    are known, nothing is converted) and any of :data:`LIMIT_FIELDS`, each a
    scalar for all joints or a list with one value per joint, under the rules of
    :class:`~splinetraj.Limits`: the ``max_*`` rates > 0 (``.inf`` in YAML for no
    limit), the optional asymmetric ``min_*`` rates < 0 (``-.inf``: none) and only
    with their maximum, both position bounds or neither, ``min < max``::

        unit: deg
        max_velocity: [60, 90]       # deg/s
        max_acceleration: 120        # deg/s^2, all joints
        max_jerk: 600                # deg/s^3

    Returns
    -------
    dict
        Field name -> (n_joints,) array, only the fields present, plus nothing else.

    Raises
    ------
    FileFormatError
        Naming the file and field: unknown field or unit, unit mismatch,
        non-numeric value, wrong number of joints, or a value that breaks a rule of
        :class:`~splinetraj.Limits` (its message, after the file name).
    """
    p = Path(path)
    if p.suffix.lower() not in (".json", ".yaml", ".yml"):
        raise FileFormatError(f"{p}: a limits file is .yaml, .yml or .json; got {p.suffix!r}")
    data = read_structured(p)
    if not isinstance(data, Mapping):
        raise FileFormatError(f"{p}: expected a mapping of limits; got {type(data).__name__}")
    declared = _check_unit(data["unit"], f"{p}: field `unit`") if "unit" in data else None
    if declared is not None and unit is not None and declared != unit:
        raise FileFormatError(
            f"{p}: field `unit`: the limits are in {declared!r} but the trajectory is in "
            f"{unit!r}; nothing is converted, so they must agree"
        )
    out: dict[str, FloatArray] = {}
    for key, val in data.items():
        if key == "unit":
            continue
        if key not in LIMIT_FIELDS:
            raise FileFormatError(
                f"{p}: unknown field `{key}` (known: unit, {', '.join(LIMIT_FIELDS)})"
            )
        # .inf: no limit (rate maxima; -.inf for rate minima; bounds are finite)
        inf = 0.0 if key.endswith("_position") else (np.inf if key[:3] == "max" else -np.inf)
        if isinstance(val, Sequence) and not isinstance(val, str):
            arr = _field_array(val, key, p, (n_joints,), "one per joint", inf=inf)
        else:
            arr = np.full(n_joints, _field_scalar(val, key, p, inf=inf))
        out[key] = arr
    if not out:
        raise FileFormatError(f"{p}: no limits given (fields: {', '.join(LIMIT_FIELDS)})")
    checked: dict[str, Any] = dict(out)
    try:
        Limits(**checked)  # the rules of the limits themselves (signs, pairs, order)
    except LimitsError as exc:
        raise FileFormatError(f"{p}: {exc}") from None
    return out


# ========================================================= saved trajectory
def save_trajectory(
    path: str | os.PathLike[str],
    trajectory: Trajectory,
    *,
    joint_names: Sequence[str] | None = None,
    unit: str | None = None,
) -> None:
    """Write `trajectory` (plus joint names and unit) in the saved JSON format, atomically.

    Parameters
    ----------
    path : path-like
        Destination, conventionally ``*.json``.
    trajectory : Trajectory
    joint_names : sequence of str, optional
        One per joint. Default: the trajectory's own (``trajectory.joint_names``).
    unit : {'rad', 'deg', 'm'}, optional
        The position unit. Default: the trajectory's own (``trajectory.unit``); a
        different one is refused (nothing is converted).

    Raises
    ------
    FileFormatError
        Wrong number of joint names, an unknown unit or one that differs from the
        trajectory's.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from splinetraj import cubic_spline
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "traj.json"
    >>> traj = cubic_spline([0, 1, 2], [[0.0], [1.0], [0.0]])
    >>> save_trajectory(p, traj, joint_names=["j1"], unit="rad")
    >>> loaded = load_trajectory(p)
    >>> loaded.joint_names, loaded.unit, bool((loaded.trajectory.sample(rate=50).position
    ...                                        == traj.sample(rate=50).position).all())
    (('j1',), 'rad', True)
    """
    try:  # the trajectory's own labels, or these (a declared unit is never changed)
        labelled = trajectory.labelled(unit=unit, joint_names=joint_names)
    except InputError as exc:
        raise FileFormatError(f"{path}: {exc}") from None
    data = labelled.to_dict()
    # One top-level field per line: readable and diff-able, and fast to write
    # (json.dumps with indent is several times slower on long trajectories).
    text = "{\n" + ",\n".join(f" {json.dumps(k)}: {json.dumps(v)}" for k, v in data.items())
    with atomic_open(path, "w") as f:
        f.write(text)
        f.write("\n}\n")


def load_trajectory(path: str | os.PathLike[str]) -> SavedTrajectory:
    """Load a trajectory written by :func:`save_trajectory` (or ``Trajectory.to_json``).

    Raises
    ------
    FileFormatError
        Not JSON, not a saved trajectory, or malformed (naming the file and field).
    """
    p = Path(path)
    if p.suffix.lower() != ".json":
        raise FileFormatError(f"{p}: a saved trajectory is a .json file; got {p.suffix!r}")
    data = read_structured(p)
    if isinstance(data, Mapping) and "format" not in data and "times" in data:
        raise FileFormatError(
            f"{p}: this looks like a via-point file, not a saved trajectory "
            "(run `splinetraj plan` on it first)"
        )
    try:
        traj = Trajectory.from_dict(data)
    except FileFormatError as exc:
        raise FileFormatError(f"{p}: {exc}") from None
    return SavedTrajectory(traj, traj.joint_names, traj.unit, str(p))


# ================================================================== samples
def sample_times(trajectory: Trajectory, rate: float, start: float | None = None) -> FloatArray:
    """The sample times of ``trajectory.sample(rate=rate)`` without evaluating.

    ``t_0 + k / rate`` for ``k = 0, 1, ...`` up to ``t_n``, plus ``t_n`` itself;
    ``start + k / rate`` with `start` (the remaining part from a time in
    ``[t_0, t_n)``).

    Raises
    ------
    InputError
        A non-positive or non-finite `rate`; a `start` that is not finite.
    TimeDomainError
        A `start` outside ``[t_0, t_n)``.
    """
    if not (isinstance(rate, (int, float)) and math.isfinite(rate) and rate > 0):
        raise InputError(f"`rate` must be a finite number > 0 Hz; got {rate!r}")
    if start is not None:
        start = as_time_in_domain(start, "start", trajectory.t_start, trajectory.t_end)
    return trajectory._sample_grid(1.0 / float(rate), include_end=True, start=start)


def _iter_samples(
    trajectory: Trajectory, times: FloatArray, progress: bool, desc: str
) -> Iterator[tuple[FloatArray, ...]]:
    """Evaluate (t, q, qd, qdd, qddd) chunk by chunk, joint axis kept."""
    with _progress(times.size, desc, progress) as bar:
        for start in range(0, times.size, _CHUNK):
            t = times[start : start + _CHUNK]
            vals = trajectory.evaluate_all(t, 3)
            if trajectory.scalar_joint:
                vals = tuple(v[:, None] for v in vals)
            yield (t, *vals)
            bar.update(t.size)


def _column_names(joint_names: Sequence[str], unit: str | None) -> list[str]:
    u = unit or "unit"
    cols = ["time [s]"]
    for name in joint_names:
        cols += [f"{name}.q [{u}]", f"{name}.qd [{u}/s]", f"{name}.qdd [{u}/s^2]",
                 f"{name}.qddd [{u}/s^3]"]
    return cols


def write_samples(
    path: str | os.PathLike[str],
    trajectory: Trajectory,
    rate: float,
    *,
    joint_names: Sequence[str] | None = None,
    unit: str | None = None,
    progress: bool = False,
    start: float | None = None,
) -> int:
    """Sample `trajectory` at `rate` Hz and write CSV or JSON (by extension), atomically.

    The samples are exactly those of ``trajectory.sample(rate=rate)``, computed
    in chunks (so memory stays bounded) with a progress bar for long runs.
    With `start`, only the remaining part is written: samples at
    ``start + k / rate`` (and ``t_n``), the first being the state at `start`, and
    the time column is measured from `start` (``t - start``), as a controller that
    starts now would count it.

    Parameters
    ----------
    path : path-like
        ``*.csv`` or ``*.json``.
    trajectory : Trajectory
    rate : float
        Hz.
    joint_names : sequence of str, optional
        Column names; default ``joint1, joint2, ...``.
    unit : {'rad', 'deg'}, optional
        Recorded in the headers (nothing is converted).
    progress : bool
        Show a tqdm bar on stderr if writing lasts more than a second.
    start : float, optional
        Write the remaining part from this time (s, in ``[t_0, t_n)``); see above.
        JSON records it as ``from_time``.

    Returns
    -------
    int
        Number of samples written.

    Raises
    ------
    FileFormatError
        Unknown extension, wrong number of joint names.
    InputError
        A non-positive or non-finite `rate`; `start` not finite.
    TimeDomainError
        `start` outside ``[t_0, t_n)``.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from splinetraj import cubic_spline
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "s.csv"
    >>> write_samples(p, cubic_spline([0, 1], [[0.0], [1.0]]), 4, joint_names=["j1"], unit="rad")
    5
    >>> for line in p.read_text().splitlines()[:3]:
    ...     print(line)
    time [s],j1.q [rad],j1.qd [rad/s],j1.qdd [rad/s^2],j1.qddd [rad/s^3]
    0.0,0.0,0.0,6.0,-12.0
    0.25,0.15625,1.125,3.0,-12.0
    >>> samples, names, unit = read_samples(p)
    >>> samples.position[:, 0].tolist(), names, unit
    ([0.0, 0.15625, 0.5, 0.84375, 1.0], ('j1',), 'rad')
    """
    p = Path(path)
    ext = p.suffix.lower()
    if ext not in (".csv", ".json"):
        raise FileFormatError(f"{p}: samples are written as .csv or .json; got {p.suffix!r}")
    names = _names_for(trajectory, joint_names, p)
    times = sample_times(trajectory, rate, start)
    origin = 0.0 if start is None else float(times[0])  # times[0] is `start`, validated
    if ext == ".csv":
        with atomic_open(p, "w") as f:
            f.write(",".join(_csv_cell(c) for c in _column_names(names, unit)) + "\n")
            for t, *vals in _iter_samples(trajectory, times, progress, f"writing {p.name}"):
                block = np.empty((t.size, 1 + 4 * len(names)))
                block[:, 0] = t - origin
                for r, v in enumerate(vals):
                    block[:, 1 + r :: 4] = v
                buf = _stdio.StringIO()
                for row in block.tolist():
                    buf.write(",".join(map(repr, row)))
                    buf.write("\n")
                f.write(buf.getvalue())
    else:
        parts: list[list[Any]] = [[], [], [], [], []]
        for chunk in _iter_samples(trajectory, times, progress, f"sampling {p.name}"):
            for lst, arr in zip(parts, (chunk[0] - origin, *chunk[1:]), strict=True):
                lst.extend(arr.tolist())
        data = {
            "format": "splinetraj.samples",
            "version": 1,
            "unit": unit,
            "joint_names": list(names),
            "rate": float(rate),
            "from_time": start if start is None else float(times[0]),
            "time": parts[0],
            "position": parts[1],
            "velocity": parts[2],
            "acceleration": parts[3],
            "jerk": parts[4],
        }
        with atomic_open(p, "w") as f:
            json.dump(data, f)
            f.write("\n")
    return int(times.size)


def _csv_cell(text: str) -> str:
    buf = _stdio.StringIO()
    csv.writer(buf, lineterminator="").writerow([text])
    return buf.getvalue()


def _names_for(trajectory: Trajectory, joint_names: Sequence[str] | None, p: Path) -> list[str]:
    if joint_names is None:
        return [f"joint{k + 1}" for k in range(trajectory.n_joints)]
    names = [str(n) for n in joint_names]
    if len(names) != trajectory.n_joints:
        raise FileFormatError(
            f"{p}: {len(names)} joint names for a trajectory with {trajectory.n_joints} "
            "joints (wrong number of joints)"
        )
    return names


def read_samples(path: str | os.PathLike[str]) -> tuple[Samples, tuple[str, ...], str | None]:
    """Read samples written by :func:`write_samples`.

    Returns
    -------
    (Samples, joint_names, unit)
        Arrays are ``(n_samples, n_joints)`` (joint axis always kept).

    Raises
    ------
    FileFormatError
        Malformed file (naming the file and line or field).
    """
    p = Path(path)
    ext = p.suffix.lower()
    if ext == ".json":
        data = read_structured(p)
        if not isinstance(data, Mapping) or data.get("format") != "splinetraj.samples":
            raise FileFormatError(f"{p}: field `format` must be 'splinetraj.samples'")
        try:
            arrays = [np.array(data[k], dtype=np.float64) for k in
                      ("time", "position", "velocity", "acceleration", "jerk")]
        except KeyError as exc:
            raise FileFormatError(f"{p}: missing field `{exc.args[0]}`") from None
        except (TypeError, ValueError) as exc:
            raise FileFormatError(f"{p}: malformed sample arrays: {exc}") from None
        return Samples(*arrays), tuple(data.get("joint_names") or ()), data.get("unit")
    if ext != ".csv":
        raise FileFormatError(f"{p}: samples are .csv or .json; got {p.suffix!r}")
    lines = _read_text(p).splitlines()
    if not lines:
        raise FileFormatError(f"{p}: empty file")
    header = next(csv.reader([lines[0]]))
    if (len(header) - 1) % 4 or len(header) < 5 or not header[0].startswith("time"):
        raise FileFormatError(
            f"{p}: line 1: expected 'time [s]' then 4 columns per joint; got {len(header)} columns"
        )
    names = tuple(h.split(".q")[0] for h in header[1::4])
    m = _HEADER_UNIT.match(header[1])
    unit = m["unit"] if m and m["unit"] in UNITS else None
    rows = []
    for lineno, line in enumerate(lines[1:], start=2):
        cells = line.split(",")
        if len(cells) != len(header):
            raise FileFormatError(
                f"{p}: line {lineno}: expected {len(header)} values; got {len(cells)}"
            )
        rows.append([_parse_float(c, f"{p}: line {lineno}, column {k + 1}")
                     for k, c in enumerate(cells)])
    block = np.array(rows).reshape(len(rows), len(header))
    body = block[:, 1:].reshape(len(rows), len(names), 4)
    return (
        Samples(block[:, 0], *(np.ascontiguousarray(body[:, :, r]) for r in range(4))),
        names,
        unit,
    )
