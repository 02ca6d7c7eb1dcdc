"""The command line's options for the robot stack: bags (``--bag``, ``--topic``,
``--storage``), the remaining part (``--from``), ``--limits FILE|URDF|panda|ur5e``
and ``simulate TRAJ``; every message names the option."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import click

from ._cli_params import _names, _unit
from .exceptions import SplinetrajError

if TYPE_CHECKING:  # io and the numerics load inside the commands (`--help` stays light)
    from .io import SavedTrajectory
    from .trajectory import Trajectory


__all__ = ["bag_options", "check_bag_options", "from_time_option", "write_bag", "export_message",
           "simulate_saved", "load_limits"]


def bag_options(command: Any) -> Any:
    """The options ``--bag DIR``, ``--topic``, ``--storage`` of ``export-ros``."""
    for option in (
        click.option("--storage", type=click.Choice(["mcap", "sqlite3"]), default=None,
                     help="Storage of the bag [default: mcap]."),
        click.option("--topic", default=None, help="Topic of the bag's message [default: "
                     "/joint_trajectory_controller/joint_trajectory]."),
        click.option("--bag", type=click.Path(file_okay=False, path_type=Path), default=None,
                     help="Also (or instead) write a ROS 2 bag: a new directory DIR for "
                     "`ros2 bag play DIR`."),
    ):
        command = option(command)
    return command


def check_bag_options(bag: Path | None, topic: str | None, storage: str | None) -> None:
    from ._validation import as_ros_topic

    if bag is None:
        for value, option in ((topic, "--topic"), (storage, "--storage")):
            if value is not None:
                raise click.BadParameter("only used with --bag DIR", param_hint=option)
        return
    if bag.exists() or bag.is_symlink():
        raise click.BadParameter(
            f"{str(bag)!r} exists already; a bag is a new directory (nothing is overwritten)",
            param_hint="--bag",
        )
    if topic is not None:
        try:
            as_ros_topic(topic, "topic")
        except SplinetrajError as exc:
            raise click.BadParameter(str(exc), param_hint="--topic") from None


def from_time_option(value: float | None, traj: Trajectory) -> float | None:
    """--from T checked against TRAJ's domain (a usage error when outside)."""
    from ._validation import as_time_in_domain

    if value is None:
        return None
    try:
        return as_time_in_domain(value, "from", traj.t_start, traj.t_end)
    except SplinetrajError as exc:
        raise click.BadParameter(str(exc), param_hint="--from") from None


def write_bag(bag: Path, msg: dict[str, Any], topic: str | None, storage: str | None) -> None:
    from .rosbag import DEFAULT_TOPIC, write_joint_trajectory_bag

    topic = topic or DEFAULT_TOPIC
    storage = storage or "mcap"
    written = write_joint_trajectory_bag(bag, msg, topic=topic, storage=storage)
    click.echo(
        f"wrote ROS 2 bag {bag} ({storage}: {written.name}, {written.stat().st_size} bytes), "
        f"1 trajectory_msgs/msg/JointTrajectory on {topic}; read back with rosbags: "
        f"{len(msg['points'])} points, identical"
    )
    click.echo(f"send it to the controller: ros2 bag play {bag} --delay 1")


def simulate_saved(traj_file: Path, out_dir: Path, models: tuple[str, ...], unit: str | None,
                    examples: tuple[str, ...] | None, rate: float, settle: float,
                    figures: bool) -> int:
    from .sim.saved import run_saved

    if len(models) != 1:
        raise click.BadParameter(
            f"give exactly one --model with TRAJ; got {len(models)}", param_hint="--model"
        )
    if examples is not None:
        raise click.BadParameter("only without TRAJ (the paper's examples)",
                                 param_hint="--examples")
    from .io import load_trajectory

    saved = load_trajectory(traj_file)
    u = _unit(saved, unit)
    run = run_saved(saved.trajectory, models[0], out_dir, joint_names=_names(saved, None),
                    unit=u, rate=rate, settle=settle, figures=figures, name=traj_file.stem)
    if u == "deg":
        click.echo("converted deg -> rad (x pi/180) for the simulator")
    click.echo(f"{traj_file} on {run.model}: joints mapped to axes {run.mapping}; {rate:g} Hz, "
         f"{settle:g} s settle; errors in mrad (exact feed-forward; 'FF-10%': masses 10 % low)")
    click.echo(run.table())
    click.echo(f"wrote {len(run.files)} files to {out_dir}")
    return 0


def export_message(
    traj: Trajectory, rate: float, names: list[str], u: str, breakpoints: bool,
    start: float | None, tolerance: float | None, out: Path | None,
    bag_options: tuple[Path | None, str | None, str | None], progress: bool,
) -> int:
    """The body of ``export-ros``: build the message, check the controller-style
    reconstruction, write the bag (first) and the YAML/JSON."""
    from .ros import (
        DEFAULT_TOLERANCE,
        reconstruction_error,
        reconstruction_report,
        to_joint_trajectory,
        write_joint_trajectory,
    )

    bag, topic, storage = bag_options
    tol = DEFAULT_TOLERANCE if tolerance is None else tolerance
    msg = to_joint_trajectory(
        traj, rate, names, u, include_breakpoints=breakpoints, from_time=start
    )
    if u == "deg":
        click.echo("converted deg -> rad (x pi/180) for ROS: positions rad, velocities rad/s, "
             "accelerations rad/s^2")
    err = reconstruction_error(traj, msg, u, from_time=start)
    span = (
        f"t = [0, {traj.duration:g}] s" if start is None else
        f"the remaining part from t = {start:g} s of [{traj.t_start:g}, {traj.t_end:g}] s "
        f"(time_from_start 0 at {start:g} s, first point = the state there)"
    )
    click.echo(
        f"{len(msg['points'])} points at {rate:g} Hz"
        f"{' + breakpoints' if breakpoints else ''}, {span}; "
        "jerk not exported (no field in the message)"
    )
    for line in reconstruction_report(traj, err, tol):
        click.echo(line)
    if not err["position"] <= tol:
        targets = " and ".join(str(x) for x in (out, bag) if x is not None)
        raise SplinetrajError(
            f"reconstruction error {err['position']:.3g} rad exceeds the tolerance {tol:g} rad; "
            f"raise --rate; {targets} not written"
        )
    if bag is not None:  # first: a missing `rosbags` must not leave --out half done
        write_bag(bag, msg, topic, storage)
    if out is not None:
        write_joint_trajectory(out, msg, progress=progress)
        click.echo(f"wrote trajectory_msgs/JointTrajectory to {out}")
    return 0


def load_limits(source: str | Path, saved: SavedTrajectory, unit: str | None) -> Any:
    """``--limits FILE|URDF|panda|ur5e`` for `saved`, printing how they were matched."""
    from .limit_sources import resolve_limits

    limits, notes = resolve_limits(source, _names(saved, None), unit)
    for line in notes:
        click.echo(line)
    return limits
