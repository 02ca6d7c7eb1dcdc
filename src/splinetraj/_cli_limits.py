"""The limits part of the command line: ``plan --limits/--fastest`` and ``scale``.

Argument checks and calls only; the numerics are :func:`~splinetraj.trig_spline`
(``limits=``), :func:`~splinetraj.min_time_spline` and
:func:`~splinetraj.scale_to_limits`. Exit codes as in :mod:`splinetraj.cli`.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click
import numpy as np

from ._cli_params import (
    LIMITS_SOURCE,
    OUT_PATH,
    POSITIVE,
    TRAJ_PATH,
    _check_suffix,
    _names,
    _say,
    _write_trajectory_output,
)
from ._validation import fmt
from .exceptions import SplinetrajError

if TYPE_CHECKING:  # io and the numerics load inside the commands (`--help` stays light)
    from .io import ViaPoints
    from .trajectory import Trajectory


__all__ = ["check_limit_options", "plan_fastest", "check_line", "scale_command"]


def check_limit_options(method: str, limits_file: str | Path | None, fastest: bool,
                         extra_knots: int | None, boundary: Sequence[Any]) -> None:
    """Usage errors (exit 2) of --limits / --fastest / --extra-knots."""
    if limits_file is not None and method == "cubic":
        raise click.BadParameter(
            "only with --method trig3 or trig4 (a cubic's knot velocities are not chosen by "
            "an objective); check a cubic against limits with `splinetraj check`",
            param_hint="--limits",
        )
    if fastest and limits_file is None:
        raise click.UsageError("--fastest needs --limits FILE (the limits to be fast within)")
    if extra_knots is not None and not fastest:
        raise click.BadParameter("only with --fastest", param_hint="--extra-knots")
    if fastest and any(v is not None for v in boundary):
        raise click.UsageError(
            "--fastest plans rest to rest with knot derivatives of its own choice; drop "
            "--start-/--end-velocity/-acceleration, --optimize-with and --optimize-order"
        )


def read_limits_for(source: str | Path, vp: ViaPoints) -> Any:
    """``--limits FILE|URDF|panda|ur5e`` for the via points `vp` (their joints and unit),
    printing how they were matched."""
    from .limit_sources import resolve_limits

    limits, notes = resolve_limits(source, list(vp.joint_names), vp.unit)
    for line in notes:
        click.echo(line)
    return limits


def planned_line(traj: Trajectory, fastest_within: str | Path | None) -> str:
    """What `plan` says about its result."""
    span = f"t = [{traj.t_start:g}, {traj.t_end:g}] s"
    if fastest_within is None:
        return f"planned {traj.method}: {traj.n_segments} segments, {span}"
    n_via = int(np.count_nonzero(traj.via_mask)) - 1
    return (f"planned the fastest {traj.method} within {fastest_within}: {traj.n_segments} "
            f"segments ({n_via} intervals, {traj.n_segments - n_via} free knots), {span}")


def plan_fastest(vp: ViaPoints, order: int, limits: Any, extra_knots: int | None) -> Trajectory:
    """:func:`~splinetraj.min_time_spline` through the via points of `vp` (rest to rest;
    the file's times are the search's start)."""
    from . import min_time_spline

    for key in ("start_velocity", "end_velocity", "start_acceleration", "end_acceleration"):
        val = getattr(vp, key)
        if val is not None and np.any(val != 0):
            raise SplinetrajError(
                f"{vp.source}: field `{key}` is {fmt(val, 6)}, but --fastest plans rest to rest "
                "(zero velocity and acceleration at both ends)"
            )
    if vp.derivatives:
        raise SplinetrajError(
            f"{vp.source}: per-knot derivatives ({', '.join(sorted(vp.derivatives))}) are "
            "given, but --fastest chooses them"
        )
    return min_time_spline(vp.positions, limits, order=order,
                           extra_knots=1 if extra_knots is None else extra_knots,
                           times=vp.times)


def replanned_lines(new: Trajectory, index: int, pos: Any, now: float, order: int,
                    equalize: bool, limited: bool) -> list[str]:
    """What ``replan`` says about its result: the replacement (and the knot's move, with
    equalize or a stretch), and with --limits the added time."""
    info = new.info
    moved = ""
    if info["knot_time"] != info["original_knot_time"]:
        moved = (f"; the knot moved from t={fmt(info['original_knot_time'], 6)} to "
                 f"{fmt(info['knot_time'], 6)} s")
    lines = [f"replaced via point {index} by {fmt(pos, 6)} at now = {now:g} s (order {order}, "
             f"{'equalized' if equalize else 'times kept'}): {new.n_segments} segments{moved}"]
    if limited:
        added = info["added_time"]
        lines.append(
            "within limits: the window meets them on its own times" if added == 0.0 else
            f"within limits: window stretched x{fmt(info['window_stretch'], 6)}, "
            f"+{fmt(added, 6)} s (the rest follows that much later; ends at "
            f"{fmt(new.t_end, 6)} s)"
        )
    return lines


def check_line(traj: Trajectory, limits: Any) -> str:
    """The first line of the exact check's summary."""
    from .limits import check_limits

    return check_limits(traj, limits).summary().splitlines()[0]


#: ``scale --method`` values and what they call.
SCALE_METHODS = ("uniform", "per-interval", "fastest")


@click.command("scale")
@click.argument("traj_file", metavar="TRAJ", type=TRAJ_PATH)
@click.option("--limits", "limits_file", type=LIMITS_SOURCE, required=True,
              help="Limits: a file (YAML/JSON) in TRAJ's unit, a URDF, or panda / ur5e.")
@click.option(
    "--method", type=click.Choice(SCALE_METHODS), default="uniform", show_default=True,
    help="uniform: the same path k times slower or faster (exact smallest k); per-interval: "
    "stretch the intervals that violate, re-planning with TRAJ's producer; fastest: the "
    "shortest rest-to-rest trigonometric spline through TRAJ's via points within the limits.",
)
@click.option(
    "--shrink/--no-shrink", default=None,
    help="uniform / per-interval: whether the result may be faster than TRAJ "
    "[default: uniform yes, per-interval no].",
)
@click.option("--extra-knots", type=click.IntRange(0, 8), default=None,
              help="fastest: free knots inside every interval [default: 1].")
@click.option("--out", type=OUT_PATH, required=True,
              help="FILE.json (saved) or FILE.csv (samples).")
@click.option("--rate", type=POSITIVE, default=None, help="Sample rate for a .csv --out [100].")
def scale_command(traj_file: Path, limits_file: str | Path, method: str, shrink: bool | None,
          extra_knots: int | None, out: Path, rate: float | None) -> int:
    """Re-time TRAJ to meet the limits of --limits (docs/limits.md).

    The result is checked exactly and the check's first line printed; with
    per-interval, a re-timed path that leaves the joint range is refused (exit 1)
    and nothing is written.
    """
    from ._cli_robot import load_limits
    from .limits import scale_to_limits

    _check_suffix(out, (".json", ".csv"))
    if rate is not None and out.suffix.lower() != ".csv":
        raise click.BadParameter("only used when --out is a .csv of samples", param_hint="--rate")
    if extra_knots is not None and method != "fastest":
        raise click.BadParameter("only with --method fastest", param_hint="--extra-knots")
    if shrink is not None and method == "fastest":
        raise click.BadParameter("not with --method fastest (it is as short as it can be)",
                                 param_hint="--shrink/--no-shrink")
    from .io import load_trajectory

    saved = load_trajectory(traj_file)
    traj = saved.trajectory
    limits = load_limits(limits_file, saved, saved.unit)
    if method == "fastest":
        from . import min_time_spline

        order = int(traj.method[4:]) if traj.method in ("trig3", "trig4", "trig5", "trig6") else 4
        new = min_time_spline(traj.knot_positions, limits, order=order,
                              extra_knots=1 if extra_knots is None else extra_knots,
                              times=traj.knot_times)
        what = f"fastest trig{order} through its {traj.knot_times.size} via points"
    else:
        new = scale_to_limits(traj, limits, method=method.replace("-", "_"), shrink=shrink)
        what = f"{method} scaling"
    _say(f"{what}: duration {traj.duration:g} s -> {new.duration:g} s "
         f"({new.n_segments} segments)")
    _say(check_line(new, limits))
    _write_trajectory_output(out, new, _names(saved, None), saved.unit, rate)
    return 0
