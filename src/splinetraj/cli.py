"""The ``splinetraj`` command line: plan from via-point files, sample, export, plot.

Argument parsing and file handling only; the numerics live in the library.
Exit codes: 0 success, 1 failure (malformed file content, planning error,
limits exceeded, a missing optional part), 2 usage error (unknown command or
option, bad option value - NaN, infinite, out of range, or more samples than
:data:`MAX_SAMPLES` - missing file). Expected errors print one line
``Error: ...`` naming the file and line/field, never a traceback; an unexpected
one prints ``Error: internal error ...`` (please report it) and exits 1.

Run ``splinetraj --help`` and ``splinetraj COMMAND --help``; docs/cli.md has a
worked example.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import click
import numpy as np

from . import __version__
from ._cli_limits import (
    check_limit_options,
    check_line,
    plan_fastest,
    planned_line,
    read_limits_for,
    replanned_lines,
    scale_command,
)
from ._cli_params import (
    FINITE,
    FLOATS,
    LIMITS_SOURCE,
    MAX_SAMPLES,
    NAMES,
    OUT_PATH,
    POSITIVE,
    TRAJ_PATH,
    FiniteFloat,
    _check_rate,
    _check_suffix,
    _check_via_index,
    _end_derivatives,
    _knot_derivatives,
    _load,
    _names,
    _per_joint,
    _progress_enabled,
    _rest_step_note,
    _say,
    _unit,
    _unit_for_plot,
    _write_trajectory_output,
    with_one_line_warnings,
)
from ._cli_robot import (
    bag_options,
    check_bag_options,
    export_message,
    from_time_option,
    load_limits,
    simulate_saved,
)
from ._validation import fmt
from .exceptions import SplinetrajError

if TYPE_CHECKING:  # the library is imported inside each command: `--help` starts at once
    from .io import ViaPoints
    from .trajectory import Trajectory

__all__ = ["main", "cli", "MAX_SAMPLES"]

#: Paper's Example I: knots in degrees, equal intervals of 2 s.
EXAMPLE_I_POSITIONS = (120.0, 60.0, 80.0, 120.0, 0.0)
EXAMPLE_I_TIMES = (0.0, 2.0, 4.0, 6.0, 8.0)

_FIGURE_TYPES = (".png", ".svg", ".pdf")


class _Unavailable(SplinetrajError):
    """An optional part of splinetraj that this command needs is not installed/built."""


# ---------------------------------------------------------------- planning
def _plan(vp: ViaPoints, method: str, opts: dict[str, Any]) -> Trajectory:
    nj = vp.n_joints
    v0 = _per_joint(opts.get("start_velocity"), nj, "--start-velocity")
    vn = _per_joint(opts.get("end_velocity"), nj, "--end-velocity")
    a0 = _per_joint(opts.get("start_acceleration"), nj, "--start-acceleration")
    an = _per_joint(opts.get("end_acceleration"), nj, "--end-acceleration")
    v0 = v0 if v0 is not None else vp.start_velocity
    vn = vn if vn is not None else vp.end_velocity
    a0 = a0 if a0 is not None else vp.start_acceleration
    an = an if an is not None else vp.end_acceleration
    if (a0 is None) != (an is None):
        raise click.UsageError(
            "give both --start-acceleration and --end-acceleration (or neither)"
        )
    if method == "cubic":
        from .cubic import cubic_spline

        for key in ("optimize_with", "optimize_order"):
            if opts.get(key) is not None:
                raise click.BadParameter(
                    "only for the trigonometric methods (trig3, trig4)",
                    param_hint="--" + key.replace("_", "-"),
                )
        return cubic_spline(
            vp.times,
            vp.positions,
            0.0 if v0 is None else v0,
            0.0 if vn is None else vn,
            start_acceleration=a0,
            end_acceleration=an,
            acceleration_method=opts.get("acceleration_method") or "quintic_ends",
        )
    from .trig import trig_spline
    from .trig.knots import DEFAULT_OPTIMIZE_WITH
    order = 3 if method == "trig3" else 4
    start = _end_derivatives(v0, a0, order, nj)
    end = _end_derivatives(vn, an, order, nj)
    derivatives: Any = None
    if vp.derivatives:
        derivatives = _knot_derivatives(vp, order)
    if opts.get("acceleration_method") is not None:
        raise click.BadParameter("only for --method cubic", param_hint="--acceleration-method")
    if opts.get("limits") is not None and derivatives is not None:
        raise SplinetrajError(f"{vp.source}: per-knot derivatives are given, so --limits has "
                              "nothing to choose; check the plan with `splinetraj check`")
    return trig_spline(
        vp.times,
        vp.positions,
        order=order,
        derivatives=derivatives,
        optimize_with=opts.get("optimize_with") or DEFAULT_OPTIMIZE_WITH,
        start_derivatives=start,
        end_derivatives=end,
        optimize_order=opts.get("optimize_order"),
        limits=opts.get("limits"),
    )


# ================================================================= commands
@click.group(context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
@click.version_option(__version__, prog_name="splinetraj")
@click.option(
    "--progress/--no-progress",
    default=True,
    show_default=True,
    help="Progress bar on stderr for work that lasts more than a second.",
)
def cli(progress: bool) -> None:
    """Joint-space trajectories with algebraic (cubic) and trigonometric splines.

    Plan from a via-point file (CSV, JSON, YAML), then sample, export to ROS 2, plot,
    check against limits or replan a via point. Times are seconds; positions stay
    in the unit the file declares (rad or deg), except in the ROS export (rad).

    Exit codes: 0 success, 1 failure, 2 usage error.
    """


@cli.command()
@click.argument("input_file", metavar="INPUT", type=TRAJ_PATH)
@click.option(
    "--method",
    type=click.Choice(["cubic", "trig3", "trig4"]),
    default="cubic",
    show_default=True,
    help="Clamped cubic spline, or trigonometric spline of order 3 or 4.",
)
@click.option(
    "--optimize-with",
    type=click.Choice(["equal", "actual"]),
    default=None,
    help="trig: minimum-jerk knot derivatives for the actual intervals (default, the true "
    "optimum) or as if they were equal (less overshoot, more acceleration; docs/trig.md).",
)
@click.option(
    "--optimize-order",
    type=click.IntRange(3, 6),
    default=None,
    help="trig: order of the spline whose minimum-jerk optimum gives the knot derivatives "
    "(default: the spline's order; 4 with trig3 is the paper's Section 3 procedure).",
)
@click.option("--start-velocity", type=FLOATS, help="v_0 (unit/s), one value or one per joint.")
@click.option("--end-velocity", type=FLOATS, help="v_n (unit/s).")
@click.option("--start-acceleration", type=FLOATS, help="a_0 (unit/s^2); give both or neither.")
@click.option("--end-acceleration", type=FLOATS, help="a_n (unit/s^2).")
@click.option(
    "--acceleration-method",
    type=click.Choice(["quintic_ends", "extra_knots"]),
    default=None,
    help="cubic with end accelerations: quintic first/last pieces (default) or two extra knots.",
)
@click.option(
    "--unit",
    type=click.Choice(["rad", "deg"]),
    default=None,
    help="Position unit, for a CSV that does not declare one (must agree if it does).",
)
@click.option("--joint-names", type=NAMES, default=None, help="Override the file's joint names.")
@click.option("--limits", "limits_file", type=LIMITS_SOURCE, default=None, help="trig: limits "
              "(a YAML/JSON file, a URDF, or panda / ur5e): knot derivatives within them at "
              "the file's times.")
@click.option("--fastest", is_flag=True, help="trig, --limits: the shortest rest-to-rest "
              "timing within them (the file's times only start the search).")
@click.option("--extra-knots", type=click.IntRange(0, 8), default=None,
              help="With --fastest: free knots per interval [default: 1].")
@click.option(
    "--rate",
    type=POSITIVE,
    default=None,
    help="Sample rate (Hz) when --out is a .csv of samples [default: 100].",
)
@click.option(
    "--out",
    type=OUT_PATH,
    required=True,
    help="FILE.json: the saved trajectory; FILE.csv: samples (t, then q, qd, qdd, qddd per joint).",
)
def plan(
    input_file: Path,
    method: str,
    optimize_with: str | None,
    optimize_order: int | None,
    start_velocity: tuple[float, ...] | None,
    end_velocity: tuple[float, ...] | None,
    start_acceleration: tuple[float, ...] | None,
    end_acceleration: tuple[float, ...] | None,
    acceleration_method: str | None,
    unit: str | None,
    joint_names: tuple[str, ...] | None,
    limits_file: str | Path | None,
    fastest: bool,
    extra_knots: int | None,
    rate: float | None,
    out: Path,
) -> int:
    """Plan a trajectory through the via points of INPUT (.csv, .json, .yaml).

    --limits (trig): knot derivatives within the limits; --fastest: the timing too.

    \b
    Example:
      splinetraj plan examples/example1.csv --method cubic --out traj.json
    """
    from .io import read_via_points
    _check_suffix(out, (".json", ".csv"))
    if rate is not None and out.suffix.lower() != ".csv":
        raise click.BadParameter("only used when --out is a .csv of samples", param_hint="--rate")
    check_limit_options(method, limits_file, fastest, extra_knots, (
        start_velocity, end_velocity, start_acceleration, end_acceleration, optimize_with,
        optimize_order))
    vp = read_via_points(input_file, unit=unit, progress=_progress_enabled())
    names = list(vp.joint_names)
    if joint_names is not None:
        if len(joint_names) != vp.n_joints:
            raise click.BadParameter(
                f"{len(joint_names)} names for {vp.n_joints} joints in {input_file} "
                "(wrong number of joints)",
                param_hint="--joint-names",
            )
        names = list(joint_names)
    _say(
        f"read {vp.times.size} via points x {vp.n_joints} joint"
        f"{'s' if vp.n_joints > 1 else ''} ({', '.join(names)}) in {vp.unit} from {input_file}"
    )
    limits = read_limits_for(limits_file, vp) if limits_file is not None else None
    opts = dict(optimize_with=optimize_with, optimize_order=optimize_order, limits=limits,
                start_velocity=start_velocity, end_velocity=end_velocity,
                start_acceleration=start_acceleration, end_acceleration=end_acceleration,
                acceleration_method=acceleration_method)
    traj = (plan_fastest(vp, 3 if method == "trig3" else 4, limits, extra_knots) if fastest
            else _plan(vp, method, opts))
    _say(planned_line(traj, limits_file if fastest else None))
    for note in _rest_step_note(traj, vp.unit):
        _say(note)
    if limits is not None:
        _say(check_line(traj, limits))
    _write_trajectory_output(out, traj, names, vp.unit, rate)
    return 0


@cli.command()
@click.argument("traj_file", metavar="TRAJ", type=TRAJ_PATH)
@click.option("--rate", type=POSITIVE, required=True, help="Sample rate, Hz.")
@click.option("--out", type=OUT_PATH, required=True, help="FILE.csv or FILE.json.")
@click.option(
    "--from", "from_time", type=float, default=None,
    help="Only the remaining part from this time of TRAJ (s); times then count from it.",
)
def sample(traj_file: Path, rate: float, out: Path, from_time: float | None) -> int:
    """Sample a saved trajectory TRAJ at a fixed rate.

    Time-major: the time, then per joint q, qd, qdd, qddd (position unit / s^k).
    Floats are written exactly (shortest round-trip repr). With --from T: samples
    at T, T + 1/rate, ... (and the end), the time column measured from T.
    """
    from .io import write_samples
    _check_suffix(out, (".csv", ".json"))
    saved = _load(traj_file)
    start = from_time_option(from_time, saved.trajectory)
    _check_rate(saved.trajectory, rate)
    n = write_samples(
        out, saved.trajectory, rate, joint_names=_names(saved, None), unit=saved.unit,
        progress=_progress_enabled(), start=start,
    )
    part = "" if start is None else f" (the remaining part from t = {start:g} s; times from it)"
    _say(f"wrote {n} samples at {rate:g} Hz{part} to {out}")
    return 0


@cli.command("export-ros")
@click.argument("traj_file", metavar="TRAJ", type=TRAJ_PATH)
@click.option(
    "--rate", type=POSITIVE, required=True, help="Export rate (Hz): a point every 1/rate s."
)
@click.option(
    "--joint-names", type=NAMES, default=None,
    help="Joint names as the controller knows them [default: those in TRAJ].",
)
@click.option(
    "--unit", type=click.Choice(["rad", "deg"]), default=None,
    help="TRAJ's unit if the file does not record it.",
)
@click.option(
    "--tolerance", type=POSITIVE, default=None,
    help="Max position error (rad) of the controller-style reconstruction [default: 1e-6].",
)
@click.option(
    "--breakpoints/--no-breakpoints", default=True, show_default=True,
    help="Also put a point at every breakpoint (exact reconstruction of polynomial pieces).",
)
@click.option(
    "--from", "from_time", type=float, default=None,
    help="Export only the remaining part from this time of TRAJ (s): time_from_start counts "
    "from it, the first point is TRAJ's state there.",
)
@click.option("--out", type=OUT_PATH, default=None, help="FILE.yaml or FILE.json.")
@bag_options
def export_ros(
    traj_file: Path,
    rate: float,
    joint_names: tuple[str, ...] | None,
    unit: str | None,
    tolerance: float | None,
    breakpoints: bool,
    from_time: float | None,
    out: Path | None,
    bag: Path | None,
    topic: str | None,
    storage: str | None,
) -> int:
    """Export TRAJ as a ROS 2 trajectory_msgs/JointTrajectory (YAML, JSON and/or a bag).

    Positions in rad, velocities in rad/s, accelerations in rad/s^2 (a trajectory
    in degrees is converted, and this says so). Jerk is not exported: the message
    has no field for it; the controller's quintic between points implies it.
    Before writing, the points are interpolated as ROS 2's joint_trajectory_controller
    does (quintic from position, velocity, acceleration) and compared with TRAJ; the
    export fails (exit 1, nothing written) if the position error exceeds --tolerance.
    A bag (--bag DIR, rosbag2 with MCAP or SQLite3 storage, CDR-serialised) is read
    back after writing and compared point for point; send it with `ros2 bag play DIR`.
    """
    if out is None and bag is None:
        raise click.UsageError("give --out FILE.yaml|FILE.json and/or --bag DIR")
    if out is not None:
        _check_suffix(out, (".yaml", ".yml", ".json"))
    check_bag_options(bag, topic, storage)
    saved = _load(traj_file)
    _check_rate(saved.trajectory, rate)
    names = _names(saved, joint_names)
    u = _unit(saved, unit)
    traj = saved.trajectory
    start = from_time_option(from_time, traj)
    return export_message(traj, rate, names, u, breakpoints, start, tolerance, out,
                          (bag, topic, storage), _progress_enabled())


@cli.command()
@click.argument("traj_file", metavar="TRAJ", type=TRAJ_PATH)
@click.option("--index", type=int, required=True, help="Via-point index to replace (1..n-1).")
@click.option(
    "--position", type=FLOATS, required=True,
    help="New knot position in TRAJ's unit, one per joint (comma-separated).",
)
@click.option("--now", type=FINITE, required=True, help="Current time of the motion, s.")
@click.option(
    "--order", type=click.IntRange(3, 4), default=4, show_default=True,
    help="Trigonometric order: 3 (continuous acceleration) or 4 (continuous jerk).",
)
@click.option(
    "--equalize/--keep-times", default=False, show_default=True,
    help="Move the new knot to the middle of its window (paper's Examples VI, VIII).",
)
@click.option(
    "--method", type=click.Choice(["trig", "quintic"]), default="trig", show_default=True,
    help="New segments: trigonometric (the paper) or quintic polynomials (for comparison).",
)
@click.option(
    "--limits", "limits_file", type=LIMITS_SOURCE, default=None,
    help="Limits (as for check: a file, a URDF, panda, ur5e) the new window must meet; if "
    "its times cannot, it is stretched by the least factor that works.",
)
@click.option(
    "--out", type=OUT_PATH, required=True, help="FILE.json (saved) or FILE.csv (samples)."
)
@click.option("--rate", type=POSITIVE, default=None, help="Sample rate for a .csv --out [100].")
def replan(
    traj_file: Path,
    index: int,
    position: tuple[float, ...],
    now: float,
    order: int,
    equalize: bool,
    method: str,
    limits_file: str | Path | None,
    out: Path,
    rate: float | None,
) -> int:
    """Replace via point --index of TRAJ by --position while the robot moves (at --now).

    The paper's combined method (Sections 4-5): the two segments around the knot
    become trigonometric; everything outside them is kept bit for bit. With --limits
    the new window meets the limits (exactly, as check judges): if its times cannot,
    its intervals after --now are stretched by the least common factor that works and
    the rest of TRAJ follows that much later; a request no stretch can fix (e.g. the
    state at --now already violates them) fails (exit code 1) and writes nothing.
    """
    _check_suffix(out, (".json", ".csv"))
    from .online import replace_via_point

    saved = _load(traj_file)
    traj = saved.trajectory
    _check_via_index(traj, index)
    pos = cast(np.ndarray, _per_joint(position, traj.n_joints, "--position"))
    limits = None if limits_file is None else load_limits(limits_file, saved, saved.unit)
    new = replace_via_point(
        traj, index, pos if not traj.scalar_joint else float(pos[0]), now=now, order=order,
        equalize=equalize, method=method, limits=limits,
    )
    for line in replanned_lines(new, index, pos, now, order, equalize, limits is not None):
        _say(line)
    _write_trajectory_output(out, new, _names(saved, None), saved.unit, rate)
    return 0


@cli.command()
@click.argument("traj_files", metavar="TRAJ...", type=TRAJ_PATH, nargs=-1, required=True)
@click.option("--out", type=OUT_PATH, required=True, help="FILE.png, FILE.svg or FILE.pdf.")
@click.option(
    "--limits", "limits_file", type=LIMITS_SOURCE, default=None,
    help="Limits to draw as dashed lines: a limits file (YAML/JSON), a URDF, panda or ur5e.",
)
@click.option("--unit", type=click.Choice(["rad", "deg"]), default=None,
              help="TRAJ's unit if the file does not record it (axis labels).")
@click.option("--title", default=None, help="Figure title [default: the file name(s)].")
def plot(traj_files: tuple[Path, ...], out: Path, limits_file: str | Path | None,
         unit: str | None,
         title: str | None) -> int:
    """Plot position, velocity, acceleration and jerk of TRAJ, one column per joint.

    Via points are marked; with --limits the velocity/acceleration/jerk limits
    (and position bounds) are drawn as dashed lines. Several TRAJ files (same
    joints and unit, e.g. a plan and its replanned version) are drawn together,
    labelled by file name.

    \b
    Example:
      splinetraj plot out/traj.json --limits examples/limits.yaml --out out/traj.png
    """
    from .plotting import trajectory_figure
    ext = _check_suffix(out, _FIGURE_TYPES)
    saved = [_load(f) for f in traj_files]
    first = saved[0]
    for other in saved[1:]:
        if other.trajectory.n_joints != first.trajectory.n_joints:
            raise SplinetrajError(
                f"{other.source} has {other.trajectory.n_joints} joints but {first.source} has "
                f"{first.trajectory.n_joints}; plot trajectories of the same robot together"
            )
        if other.unit != first.unit:
            raise SplinetrajError(
                f"{other.source} is in {other.unit!r} but {first.source} in {first.unit!r}; "
                "nothing is converted"
            )
    u = _unit_for_plot(first, unit)
    limits = load_limits(limits_file, first, u) if limits_file is not None else None
    labels = [f.stem for f in traj_files] if len(traj_files) > 1 else [first.trajectory.method]
    curves = [(lab, sv.trajectory) for lab, sv in zip(labels, saved, strict=True)]
    fig = trajectory_figure(
        curves, _names(first, None), u or "unit", limits,
        title or ", ".join(f.name for f in traj_files),
    )
    _save_figure(fig, out, ext)
    _say(
        f"wrote figure ({len(curves)} trajectory(ies), {first.trajectory.n_joints} joint(s) x "
        f"position..jerk) to {out}"
    )
    return 0


@cli.command()
@click.argument("traj_file", metavar="TRAJ", type=TRAJ_PATH)
@click.option("--limits", "limits_file", type=LIMITS_SOURCE, required=True,
              help="A limits file (YAML/JSON, in TRAJ's unit, joint order), a URDF (joints "
              "matched by name) or a built-in robot: panda, ur5e.")
def check(traj_file: Path, limits_file: str | Path) -> int:
    """Check TRAJ against actuator limits; exit 1 if any is exceeded (URDF and robot
    limits are converted to TRAJ's degrees, and this says so; unlimited is unchecked)."""
    from .limits import check_limits
    saved = _load(traj_file)
    report = check_limits(saved.trajectory, load_limits(limits_file, saved, saved.unit))
    names = _names(saved, None)
    _say(f"joints: {', '.join(f'{j}={n}' for j, n in enumerate(names))}; "
         f"unit: {saved.unit or 'not recorded'}")
    _say(report.summary())
    return 0 if report.ok else 1


cli.add_command(scale_command, "scale")


@cli.command()
@click.argument("traj_file", metavar="TRAJ", type=TRAJ_PATH)
def info(traj_file: Path) -> int:
    """Print a summary of a saved trajectory TRAJ."""
    saved = _load(traj_file)
    traj = saved.trajectory
    _say(repr(traj))
    _say(f"joints: {', '.join(_names(saved, None))}; unit: {saved.unit or 'not recorded'}")
    _say(f"knot times [s]: {fmt(traj.knot_times, 6)}")
    kinds = sorted(set(traj.segment_kinds))
    _say(f"segments: {traj.n_segments} ({', '.join(kinds)})")
    return 0


@cli.command()
@click.option("--out", "out_dir", type=click.Path(file_okay=False, path_type=Path),
              required=True, help="Directory for the figure and saved trajectories.")
def demo(out_dir: Path) -> int:
    """Plan the paper's Example I and write its figure (position..jerk).

    q = [120, 60, 80, 120, 0] deg at t = [0, 2, 4, 6, 8] s: clamped cubic, and the
    trigonometric splines of order 4 (minimum jerk) and 3 (the order-4 optimum's
    velocities and accelerations), as in the paper's Figures 1-4.
    """
    from .cubic import cubic_spline
    from .io import save_trajectory
    from .plotting import trajectory_figure
    out_dir.mkdir(parents=True, exist_ok=True)
    t = np.array(EXAMPLE_I_TIMES)
    q = np.array(EXAMPLE_I_POSITIONS)[:, None]
    curves: list[tuple[str, Trajectory]] = [("cubic", cubic_spline(t, q))]
    from .trig import trig_spline

    # The paper's Section 3: trig4 with minimum-jerk knot derivatives; trig3 with
    # the same velocities and accelerations (optimum of the order-4 problem).
    curves.append(("trig3", trig_spline(t, q, order=3, optimize_order=4)))
    curves.append(("trig4", trig_spline(t, q, order=4)))
    for label, traj in curves:
        path = out_dir / f"example1_{label}.json"
        save_trajectory(path, traj, joint_names=["joint1"], unit="deg")
        _say(f"wrote {path}")
    fig = trajectory_figure(curves, ["joint1"], "deg", None,
                            "Example I: q = [120, 60, 80, 120, 0] deg, h = 2 s")
    path = out_dir / "example1.png"
    _save_figure(fig, path, ".png")
    _say(f"wrote {path}")
    return 0


@cli.command()
@click.option("--out", "out_dir", type=click.Path(file_okay=False, path_type=Path),
              required=True, help="Directory for the reproduced figures and tables.")
def reproduce(out_dir: Path) -> int:
    """Reproduce the paper's Examples I-VIII (figures and tables) into --out."""
    from .reproduce import run_reproduce

    result = run_reproduce(out_dir, progress=_progress_enabled())
    for reason in result.get("unavailable", {}).items():
        _say(f"Example {reason[0]} skipped: {reason[1]}")
    _say(f"wrote {len(result.get('files', []))} files to {out_dir}")
    return 0


@cli.command("simulate")
@click.argument("traj_file", metavar="[TRAJ]", type=TRAJ_PATH, required=False)
@click.option("--out", "out_dir", type=click.Path(file_okay=False, path_type=Path),
              required=True, help="Directory for report.md, results.csv and figures/.")
@click.option("--model", "models", multiple=True,
              type=click.Choice(["planar2", "planar2_compliant", "panda"]),
              help="Arm model (repeatable; default: all three). With TRAJ: exactly one.")
@click.option("--unit", type=click.Choice(["rad", "deg"]), default=None,
              help="TRAJ's unit if the file does not record it.")
@click.option("--examples", type=NAMES, default=None,
              help="Comma list of the paper's examples I..VIII and/or 'multi' (default all).")
@click.option("--rate", type=FiniteFloat(1.0), default=1000.0, show_default=True,
              help="Control rate, Hz (a whole number of 1 ms physics steps).")
@click.option("--settle", type=FiniteFloat(0.0), default=1.5, show_default=True,
              help="Seconds simulated after each motion (residual vibration).")
@click.option("--figures/--no-figures", default=True, show_default=True,
              help="Write error and torque figures per model and case.")
def simulate_cmd(traj_file: Path | None, out_dir: Path, models: tuple[str, ...],
                 unit: str | None, examples: tuple[str, ...] | None, rate: float,
                 settle: float, figures: bool) -> int:
    """Closed-loop check in MuJoCo: the paper's comparison, or TRAJ on one --model.

    Without TRAJ: the paper's Examples I-VIII and a multi-joint case on three arms
    (planar 2-link, compliant, Franka Panda), PD + computed-torque control: table, CSV,
    figures. With TRAJ (one joint per axis of --model): the same figures of merit, exact
    and 10 %-low feed-forward. Needs the `sim` extra. See docs/simulation.md.
    """
    try:
        import mujoco  # noqa: F401

        from .sim.report import run_report
    except ImportError:
        raise _Unavailable(
            "simulate needs MuJoCo: pip install 'splinetraj[sim]'"
        ) from None
    if traj_file is not None:
        return simulate_saved(traj_file, out_dir, models, unit, examples, rate, settle,
                              figures)
    if unit is not None:
        raise click.BadParameter("only used with TRAJ", param_hint="--unit")
    kwargs: dict[str, Any] = {"rate": rate, "settle": settle, "figures": figures}
    if models:
        kwargs["models"] = models
    if examples:
        kwargs["examples"] = examples
    rep = run_report(out_dir, progress=_say if _progress_enabled() else None, **kwargs)
    for line in rep.verdicts:
        _say(line)
    _say(f"wrote {len(rep.files)} files to {out_dir} ({rep.runs} runs, {rep.elapsed:.0f} s)")
    return 0


def _save_figure(fig: Any, path: Path, ext: str) -> None:
    from .io import atomic_open
    with atomic_open(path, "wb") as f:
        fig.savefig(f, format=ext[1:], dpi=110)


# --------------------------------------------------------------------- main
def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit code (0 ok, 1 failure, 2 usage error).

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments without the program name; default ``sys.argv[1:]``.

    Examples
    --------
    >>> main(["--version"])
    splinetraj, version 0.1.0
    0
    """
    args = list(sys.argv[1:] if argv is None else argv)
    try:
        rv = with_one_line_warnings(cli.main, args=args, prog_name="splinetraj",
                                    standalone_mode=False)
    except click.exceptions.UsageError as exc:
        exc.show()
        return 2
    except click.exceptions.Abort:
        click.echo("Aborted.", err=True)
        return 1
    except click.ClickException as exc:
        exc.show()
        return 1
    except SplinetrajError as exc:
        click.echo(f"Error: {exc}", err=True)
        return 1
    except OSError as exc:
        name = exc.filename if exc.filename is not None else ""
        click.echo(f"Error: {name}: {exc.strerror or exc}", err=True)
        return 1
    except (MemoryError, RecursionError) as exc:
        click.echo(f"Error: out of resources ({type(exc).__name__}); the input is too large "
                   "or too deeply nested", err=True)
        return 1
    except Exception as exc:  # a bug: say so in one line rather than a traceback
        click.echo(f"Error: internal error (please report it): {type(exc).__name__}: {exc}",
                   err=True)
        return 1
    if isinstance(rv, int):
        return rv
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
