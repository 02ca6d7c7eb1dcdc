"""Click parameter types and the command line's argument checks (per-joint values,
joint names, units, output suffixes); every message names the option."""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import click
import numpy as np

from ._validation import fmt
from .exceptions import SplinetrajError

if TYPE_CHECKING:  # the CLI loads io (and the numerics) only inside its commands
    from .io import SavedTrajectory, ViaPoints
    from .trajectory import Trajectory

__all__ = ["FLOATS", "NAMES", "LIMITS_SOURCE", "POSITIVE", "FINITE", "TRAJ_PATH", "OUT_PATH",
           "MAX_SAMPLES", "with_one_line_warnings"]

#: Most samples (or ROS points) one command computes and writes: a resource bound
#: (1e7 rows of a CSV with 7 joints are about 2.5 GB), reported as a bad option value.
MAX_SAMPLES = 10_000_000


def _show_warning(message: Warning | str, category: type[Warning], filename: str,
                  lineno: int, file: Any = None, line: str | None = None) -> None:
    """A warning as the CLI's users read it: one ``Warning:`` line on stderr (not
    Python's file, line number and source line); splinetraj's own warnings without
    their class name, which says nothing the message does not."""
    from .exceptions import SplinetrajWarning

    kind = "" if issubclass(category, SplinetrajWarning) else f"{category.__name__}: "
    click.echo(f"Warning: {kind}{message}", err=True)


def with_one_line_warnings(func: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Any:
    """``func(*args, **kwargs)`` with every warning shown by `_show_warning` (the
    previous hook is restored afterwards; exceptions propagate)."""
    with warnings.catch_warnings():
        warnings.showwarning = _show_warning
        return func(*args, **kwargs)


class FloatList(click.ParamType):
    """``1.5`` or ``0,1.5,-2`` -> tuple of finite floats (one value or one per joint)."""

    name = "FLOAT[,FLOAT...]"

    def convert(self, value: Any, param: Any, ctx: Any) -> tuple[float, ...]:
        if isinstance(value, tuple):
            return value
        out = []
        for part in str(value).split(","):
            try:
                x = float(part)
            except ValueError:
                self.fail(f"{part.strip()!r} is not a number (in {value!r})", param, ctx)
            if not math.isfinite(x):
                self.fail(f"{part.strip()!r} is not finite", param, ctx)
            out.append(x)
        return tuple(out)


class FiniteFloat(click.ParamType):
    """A finite float (NaN and infinities refused), optionally bounded below."""

    name = "FLOAT"

    def __init__(self, minimum: float | None = None, *, min_open: bool = False) -> None:
        self.minimum = minimum
        self.min_open = min_open

    def convert(self, value: Any, param: Any, ctx: Any) -> float:
        try:
            x = float(value)
        except (TypeError, ValueError, OverflowError):
            self.fail(f"{value!r} is not a number", param, ctx)
        if not math.isfinite(x):
            self.fail(f"{value!r} is not a finite number", param, ctx)
        lo = self.minimum
        if lo is not None and (x < lo or (self.min_open and x == lo)):
            self.fail(f"{value!r} must be {'>' if self.min_open else '>='} {lo:g}", param, ctx)
        return x


class NameList(click.ParamType):
    """``shoulder,elbow`` -> tuple of distinct non-empty names."""

    name = "NAME[,NAME...]"

    def convert(self, value: Any, param: Any, ctx: Any) -> tuple[str, ...]:
        if isinstance(value, tuple):
            return value
        names = tuple(s.strip() for s in str(value).split(","))
        if any(not n for n in names):
            self.fail(f"empty joint name in {value!r}", param, ctx)
        if len(set(names)) != len(names):
            self.fail(f"a joint name appears twice in {value!r}", param, ctx)
        return names


class LimitsSource(click.ParamType):
    """``panda`` / ``ur5e`` (a built-in robot), or an existing limits file or URDF."""

    name = "FILE|URDF|panda|ur5e"

    def convert(self, value: Any, param: Any, ctx: Any) -> str | Path:
        from .robots import ROBOTS

        if isinstance(value, Path) or str(value) in ROBOTS:
            return value if isinstance(value, Path) else str(value)
        return cast(Path, TRAJ_PATH.convert(value, param, ctx))


FLOATS = FloatList()
NAMES = NameList()
LIMITS_SOURCE = LimitsSource()
POSITIVE = FiniteFloat(0.0, min_open=True)
FINITE = FiniteFloat()
TRAJ_PATH = click.Path(exists=True, dir_okay=False, path_type=Path)
OUT_PATH = click.Path(dir_okay=False, path_type=Path)


def _per_joint(values: tuple[float, ...] | None, n: int, option: str) -> np.ndarray | None:
    if values is None:
        return None
    if len(values) == 1:
        return np.full(n, values[0])
    if len(values) != n:
        expected = "1 value" if n == 1 else f"1 value (all joints) or {n} (one per joint)"
        raise click.BadParameter(
            f"expected {expected}; got {len(values)} (wrong number of joints)",
            param_hint=option,
        )
    return np.array(values)


def _check_suffix(path: Path, allowed: Sequence[str], option: str = "--out") -> str:
    ext = path.suffix.lower()
    if ext not in allowed:
        raise click.BadParameter(
            f"{str(path)!r} must end in {' or '.join(allowed)}", param_hint=option
        )
    return ext


def _names(saved: SavedTrajectory, override: tuple[str, ...] | None) -> list[str]:
    n = saved.trajectory.n_joints
    if override is not None:
        if len(override) != n:
            raise click.BadParameter(
                f"{len(override)} names for a trajectory with {n} joints "
                "(wrong number of joints)",
                param_hint="--joint-names",
            )
        return list(override)
    if saved.joint_names is not None:
        return list(saved.joint_names)
    return [f"joint{k + 1}" for k in range(n)]


def _unit(saved: SavedTrajectory, override: str | None) -> str:
    if override is not None and saved.unit is not None and override != saved.unit:
        raise click.BadParameter(
            f"the trajectory file records unit {saved.unit!r}; nothing is converted, so "
            f"--unit {override} contradicts it",
            param_hint="--unit",
        )
    unit = override or saved.unit
    if unit is None:
        raise click.UsageError(
            f"{saved.source} does not record its position unit; pass --unit rad|deg"
        )
    return unit


def _rest_step_note(traj: Trajectory, unit: str) -> list[str]:
    """The clamped cubic's acceleration step at an end where it is at rest, said aloud:
    the acceleration jumps from 0 (rest before the start) to a_0, and back at the end."""
    from .plotting import rest_acceleration_steps

    parts = []
    for label, tk, _ in rest_acceleration_steps(traj):
        a = np.ravel(traj.one_sided(tk, 2, side="right" if label == "start" else "left"))
        parts.append(f"{label} {fmt(a, 6)} {unit}/s^2")
    if not parts:
        return []
    return [
        "note: at rest at the ends, the clamped cubic's acceleration steps from 0 ("
        + ", ".join(parts) + "), a jerk impulse; --start-acceleration 0 --end-acceleration 0 "
        "(quintic ends) or --method trig3/trig4 start and end smoothly"
    ]


def _progress_enabled() -> bool:
    ctx = click.get_current_context()
    return bool(ctx.find_root().params.get("progress", True))


def _say(text: str) -> None:
    click.echo(text)


def _write_trajectory_output(
    out: Path, traj: Trajectory, names: Sequence[str], unit: str | None, rate: float | None
) -> None:
    from .io import save_trajectory, write_samples

    ext = out.suffix.lower()
    if ext == ".json":
        save_trajectory(out, traj, joint_names=names, unit=unit)
        _say(f"wrote trajectory (saved format) to {out}")
    else:
        _check_rate(traj, rate if rate is not None else 100.0)
        n = write_samples(
            out, traj, rate if rate is not None else 100.0, joint_names=names, unit=unit,
            progress=_progress_enabled(),
        )
        _say(f"wrote {n} samples at {rate if rate is not None else 100.0:g} Hz to {out}")


def _check_rate(traj: Trajectory, rate: float, option: str = "--rate") -> None:
    """Refuse a rate that gives more than MAX_SAMPLES samples over `traj` (exit 2)."""
    count = traj.duration * rate + 2.0
    if not count <= MAX_SAMPLES:
        raise click.BadParameter(
            f"{rate:g} Hz over {traj.duration:g} s gives {count:.3g} samples; at most "
            f"{MAX_SAMPLES:.0e} per command (lower the rate)",
            param_hint=option,
        )


def _check_via_index(traj: Trajectory, index: int) -> None:
    """Refuse a --index that is not a replaceable via point of `traj` (exit 2)."""
    n_knots = traj.knot_times.size
    if not (1 <= index <= n_knots - 1 or -(n_knots - 1) <= index <= -1):
        raise click.BadParameter(
            f"{index} is not a via point that can be replaced: TRAJ has {n_knots} via points "
            f"(use 1..{n_knots - 1}, or -1 for the final one)",
            param_hint="--index",
        )


def _load(path: Path) -> SavedTrajectory:
    """`io.load_trajectory`, imported on first use (the CLI's start-up stays light)."""
    from .io import load_trajectory

    return load_trajectory(path)


def _unit_for_plot(saved: SavedTrajectory, unit: str | None) -> str | None:
    if unit is not None and saved.unit is not None and unit != saved.unit:
        raise click.BadParameter(
            f"{saved.source} records unit {saved.unit!r}; nothing is converted",
            param_hint="--unit",
        )
    return unit or saved.unit


def _end_derivatives(
    v: np.ndarray | None, a: np.ndarray | None, order: int, nj: int
) -> np.ndarray | None:
    """End derivatives 1..order-1 as (order-1, n_joints); None when nothing is given."""
    if v is None and a is None:
        return None
    out = np.zeros((order - 1, nj))
    if v is not None:
        out[0] = v
    if a is not None:
        out[1] = a
    return out


def _knot_derivatives(vp: ViaPoints, order: int) -> np.ndarray:
    """Per-knot derivatives 1..order-1 from the file, (n_knots, order-1, n_joints)."""
    keys = ("velocities", "accelerations", "jerks")[: order - 1]
    missing = [k for k in keys if k not in vp.derivatives]
    if missing:
        raise SplinetrajError(
            f"{vp.source}: missing field `{missing[0]}`: a trig{order} spline with given knot "
            f"derivatives needs {', '.join(keys)}"
        )
    return np.stack([vp.derivatives[k] for k in keys], axis=1)
