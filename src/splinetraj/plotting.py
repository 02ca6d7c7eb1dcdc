"""Plots of trajectories and their derivatives (the only module that imports matplotlib).

matplotlib is imported lazily, inside the functions, so ``import splinetraj``
never loads it. Figures are made with :class:`matplotlib.figure.Figure` and
the Agg canvas, never through ``pyplot``, so nothing here opens a window, needs
a display or touches pyplot's global state; nothing calls ``show()``.

Functions take ``ax=`` (an existing Axes to draw into) and return the artists
they made, as in python-control.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ._validation import as_choice, as_derivative_order
from .exceptions import InputError
from .trajectory import Trajectory

__all__ = [
    "DERIVATIVE_NAMES",
    "axis_label",
    "plot_derivative",
    "derivative_figure",
    "trajectory_figure",
    "tracking_figure",
    "LIMIT_KEYS",
]

#: Name of derivative r, for labels.
DERIVATIVE_NAMES = ("position", "velocity", "acceleration", "jerk", "snap")

_SUPERSCRIPT = {1: "", 2: "\u00b2", 3: "\u00b3", 4: "\u2074"}


def axis_label(derivative: int, unit: str = "deg") -> str:
    """Axis label with units, e.g. ``'acceleration [deg/s²]'``.

    Examples
    --------
    >>> axis_label(0), axis_label(3, "rad")
    ('position [deg]', 'jerk [rad/s³]')
    """
    d = as_derivative_order(derivative)
    if d >= len(DERIVATIVE_NAMES):
        raise InputError(f"`derivative` must be 0..{len(DERIVATIVE_NAMES) - 1}; got {d}")
    if d == 0:
        return f"position [{unit}]"
    return f"{DERIVATIVE_NAMES[d]} [{unit}/s{_SUPERSCRIPT[d]}]"


def _segment_samples(
    traj: Trajectory, derivative: int, joint: int, per_segment: int
) -> tuple[np.ndarray, np.ndarray]:
    """Samples of every segment on its closed interval (one-sided ends), so a
    jump at a breakpoint is drawn as a vertical step."""
    br = traj.breakpoints
    ts, vs = [], []
    for i in range(traj.n_segments):
        t = np.linspace(br[i], br[i + 1], per_segment)
        inner = np.asarray(traj.evaluate(t[:-1], derivative))
        end = np.asarray(traj.one_sided(t[-1:], derivative, side="left"))
        v = np.concatenate([inner, end], axis=0)
        ts.append(t)
        vs.append(v if v.ndim == 1 else v[:, joint])
    return np.concatenate(ts), np.concatenate(vs)


def plot_derivative(
    curves: Sequence[tuple[str, Trajectory]],
    derivative: int = 0,
    *,
    ax: Any = None,
    joint: int = 0,
    unit: str = "deg",
    styles: Mapping[str, Mapping[str, Any]] | None = None,
    mark_knots: bool = True,
    samples_per_segment: int = 200,
    title: str | None = None,
    legend: bool = True,
) -> dict[str, list[Any]]:
    """Plot one derivative of several trajectories on one Axes, knots marked.

    Parameters
    ----------
    curves : sequence of (label, Trajectory)
        The trajectories to compare; `label` goes into the legend.
    derivative : int
        0 position, 1 velocity, 2 acceleration, 3 jerk.
    ax : matplotlib Axes, optional
        Where to draw; a new Figure (Agg canvas) with one Axes if omitted.
    joint : int
        Which joint of multi-joint trajectories.
    unit : str
        Position unit for the axis label (``'deg'`` gives deg/s, deg/s², ...).
    styles : mapping label -> Line2D keyword arguments, optional
        E.g. ``{'original': {'color': '0.5', 'linestyle': '--'}}``.
    mark_knots : bool
        Marker at each via point of each curve (right-hand value at the knot, the
        left-hand one at the end), and faint vertical lines at the knot times of the
        first curve.
    samples_per_segment : int
        Points per segment; each segment is drawn on its closed interval with its
        own one-sided end values, so jumps appear as vertical steps.
    title : str, optional
    legend : bool
        Draw a legend in this Axes (figures of several Axes draw one for all).

    Returns
    -------
    dict
        ``'lines'`` (one Line2D per curve), ``'knots'`` (marker artists),
        ``'axes'`` (the Axes).

    Raises
    ------
    InputError
        Empty `curves`, an entry that is not ``(label, Trajectory)``, a bad
        `derivative` or `joint`.

    Examples
    --------
    >>> from splinetraj import cubic_spline
    >>> out = plot_derivative([("cubic", cubic_spline([0, 1, 2], [0, 1, 0]))], 1)
    >>> len(out["lines"]), out["axes"].get_ylabel()
    (1, 'velocity [deg/s]')
    """
    d = as_derivative_order(derivative)
    axis_label(d, unit)  # validates d
    if isinstance(curves, (str, bytes)) or not curves:
        raise InputError("`curves` must be a non-empty sequence of (label, Trajectory)")
    for k, item in enumerate(curves):
        if not (isinstance(item, tuple) and len(item) == 2 and isinstance(item[1], Trajectory)):
            raise InputError(f"`curves[{k}]` must be a (label, Trajectory) pair; got {item!r}")
        if not 0 <= joint < item[1].n_joints:
            raise InputError(
                f"`joint` must be in 0..{item[1].n_joints - 1} for curves[{k}]; got {joint}"
            )
    if samples_per_segment < 2:
        raise InputError(f"`samples_per_segment` must be >= 2; got {samples_per_segment}")
    if ax is None:
        ax = _new_axes()
    styles = styles or {}
    lines, knots = [], []
    for label, traj in curves:
        t, v = _segment_samples(traj, d, joint, samples_per_segment)
        style = {"linewidth": 1.6, **styles.get(label, {})}
        (line,) = ax.plot(t, v, label=label, **style)
        lines.append(line)
        if mark_knots:
            kt = traj.knot_times
            right = np.asarray(traj.one_sided(kt[:-1], d, side="right"))
            last = np.asarray(traj.one_sided(kt[-1:], d, side="left"))
            kv = np.concatenate([right, last], axis=0)
            if kv.ndim > 1:
                kv = kv[:, joint]
            (mk,) = ax.plot(
                kt, kv, linestyle="none", marker="o", markersize=4.5,
                color=line.get_color(), markeredgecolor="black", markeredgewidth=0.5,
            )
            knots.append(mk)
    if mark_knots:
        for tk in curves[0][1].knot_times:
            ax.axvline(tk, color="0.85", linewidth=0.8, zorder=0)
    if d > 0:  # zero is a reference for derivatives, not for positions (keeps their scale)
        ax.axhline(0.0, color="0.6", linewidth=0.6, zorder=0)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(axis_label(d, unit))
    ax.grid(True, color="0.92", linewidth=0.6)
    if legend:
        ax.legend(loc="best", fontsize="small", framealpha=0.9)
    if title:
        ax.set_title(title, fontsize="medium")
    return {"lines": lines, "knots": knots, "axes": ax}


def derivative_figure(
    curves: Sequence[tuple[str, Trajectory]],
    derivative: int,
    path: str | Path,
    *,
    title: str | None = None,
    unit: str = "deg",
    styles: Mapping[str, Mapping[str, Any]] | None = None,
    size: tuple[float, float] = (7.0, 4.2),
    dpi: int = 110,
    fmt: str = "png",
) -> Path:
    """Write a one-Axes figure of :func:`plot_derivative` to `path`.

    Returns the path written. The figure is closed (freed) afterwards.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from splinetraj import cubic_spline
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     p = derivative_figure([("cubic", cubic_spline([0, 1, 2], [0, 1, 0]))], 0,
    ...                           pathlib.Path(tmp) / "q.png")
    ...     p.stat().st_size > 0
    True
    """
    fmt = as_choice(fmt, "fmt", ("png", "svg", "pdf"))
    ax = _new_axes(size)
    plot_derivative(curves, derivative, ax=ax, unit=unit, styles=styles, title=title)
    fig = ax.figure
    fig.tight_layout()
    out = Path(path)
    fig.savefig(out, dpi=dpi, format=fmt)
    return out


def tracking_figure(
    path: str | Path,
    title: str,
    runs: Mapping[str, tuple[Any, Any, Any]],
    *,
    error_scale: float = 1e3,
    error_label: str = "tracking error [mrad]",
    torque_label: str = "torque [Nm]",
) -> None:
    """Write a two-row figure (tracking error over torque) of simulated runs to `path`.

    `runs` maps a label to ``(time (n,), tracking error (n,), torque (n,))``; the
    error is multiplied by `error_scale` (rad -> mrad by default).
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8.0, 5.5), layout="constrained")
    FigureCanvasAgg(fig)
    ax_e, ax_t = fig.subplots(2, 1, sharex=True)
    for label, (time, error, torque) in runs.items():
        ax_e.plot(time, error_scale * np.asarray(error), lw=0.9, label=label)
        ax_t.plot(time, torque, lw=0.9, label=label)
    ax_e.set_ylabel(error_label)
    ax_t.set_ylabel(torque_label)
    ax_t.set_xlabel("time [s]")
    ax_e.legend(loc="best", fontsize="small")
    ax_e.set_title(title)
    for ax in (ax_e, ax_t):
        ax.grid(True, lw=0.3)
    fig.savefig(path, dpi=90)


def _new_axes(size: tuple[float, float] = (7.0, 4.2)) -> Any:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=size)
    FigureCanvasAgg(fig)
    return fig.add_subplot(1, 1, 1)


#: Limit names per derivative (position bounds, then velocity, acceleration, jerk).
LIMIT_KEYS = (("min_position", "max_position"), ("max_velocity",), ("max_acceleration",),
              ("max_jerk",))

#: Figure width (inches) of `joints_figure` and height per joint row, at ``dpi=110``:
#: 1430 px wide, about 230 px per joint (7 joints: 1750 px high).
FIGURE_WIDTH = 13.0
JOINT_ROW_HEIGHT = 2.1


def trajectory_figure(
    curves: Sequence[tuple[str, Trajectory]],
    joint_names: Sequence[str],
    unit: str = "deg",
    limits: Any = None,
    title: str | None = None,
) -> Any:
    """Position, velocity, acceleration and jerk of every joint: one row per joint.

    Each Axes is scaled to its curves; limits (`limits`: ``min_position``,
    ``max_position``, ``max_velocity``, ``max_acceleration``, ``max_jerk``, each a
    scalar or one value per joint, None or inf for none) are drawn as dashed red lines
    when they fall inside that range, and named in the Axes' corner when they do not
    (so that a wide position range does not flatten the curves). A trajectory that
    starts or ends at rest (zero velocity) with a non-zero acceleration (the clamped
    cubic) has an acceleration step there: drawn as a dotted vertical line from 0 and
    named in the legend (its jerk is an impulse, not drawn).

    Returns the :class:`matplotlib.figure.Figure` (Agg canvas, constrained layout,
    ``FIGURE_WIDTH`` x ``JOINT_ROW_HEIGHT`` per joint inches).

    Examples
    --------
    >>> from splinetraj import cubic_spline
    >>> fig = trajectory_figure([("cubic", cubic_spline([0, 1, 2], [[0, 1], [1, 0], [0, 2]]))],
    ...                         ["a", "b"], limits={"max_position": 360.0, "max_velocity": 2.0})
    >>> len(fig.axes), [round(v) for v in fig.get_size_inches() * 110]
    (8, [1430, 572])
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    nj = len(joint_names)
    fig = Figure(figsize=(FIGURE_WIDTH, JOINT_ROW_HEIGHT * nj + 1.0), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(nj, 4, squeeze=False, sharex=True)
    steps = False
    for j, name in enumerate(joint_names):
        for d in range(4):
            ax = axes[j][d]
            plot_derivative(curves, d, ax=ax, joint=j, unit=unit, legend=False,
                            title=DERIVATIVE_NAMES[d] if j == 0 else None)
            ax.set_ylabel(f"{name}\n{axis_label(d, unit)}" if d == 0 else axis_label(d, unit),
                          fontsize="small")
            if j < nj - 1:
                ax.set_xlabel("")
            if d == 2:
                steps |= _draw_rest_steps(ax, curves, j)
            if limits is not None:
                _draw_limits(ax, limits, d, j)
    handles, labels = axes[0][0].get_legend_handles_labels()
    if steps:
        from matplotlib.lines import Line2D

        handles.append(Line2D([], [], color="0.3", linestyle=":", linewidth=1.4))
        labels.append("acceleration step at a rest end (jerk impulse, not drawn)")
    if limits is not None:
        from matplotlib.lines import Line2D

        handles.append(Line2D([], [], **_LIMIT_STYLE))
        labels.append("limit")
    fig.legend(handles, labels, loc="outside lower center", ncol=min(len(labels), 4),
               fontsize="small", frameon=False)
    if title:
        fig.suptitle(title)
    return fig


_LIMIT_STYLE: dict[str, Any] = {"color": "tab:red", "linestyle": "--", "linewidth": 1.0}


def rest_acceleration_steps(traj: Trajectory) -> list[tuple[str, float, np.ndarray]]:
    """The ends where `traj` is at rest but its acceleration is not 0 (the clamped cubic's
    step from rest, a jerk impulse): ``(label, time, mask per joint)``.

    "At rest" and "not 0" are judged relative to the trajectory's own scale (its largest
    |velocity| and |acceleration| at the knots), to 1e-9: the quintic ends' end
    accelerations are 0 to rounding (about 1e-15 of that scale), not exactly.
    """
    knots = traj.knot_times
    v_scale = float(np.max(np.abs(traj.evaluate(knots, 1)), initial=0.0))
    a_scale = float(np.max(np.abs(traj.evaluate(knots, 2)), initial=0.0))
    out = []
    for label, tk, side in (("start", traj.t_start, "right"), ("end", traj.t_end, "left")):
        v = np.ravel(traj.one_sided(tk, 1, side=side))
        a = np.ravel(traj.one_sided(tk, 2, side=side))
        mask = (np.abs(v) <= 1e-12 * v_scale) & (np.abs(a) > 1e-9 * a_scale)
        if np.any(mask):
            out.append((label, float(tk), mask))
    return out


def _draw_rest_steps(ax: Any, curves: Sequence[tuple[str, Trajectory]], joint: int) -> bool:
    """Dotted line from 0 to the acceleration at an end where the velocity is zero."""
    drawn = False
    for _, traj in curves:
        for label, tk, mask in rest_acceleration_steps(traj):
            if mask[joint]:
                side = "right" if label == "start" else "left"
                a = np.ravel(traj.one_sided(tk, 2, side=side))[joint]
                ax.plot([tk, tk], [0.0, a], color="0.3", linestyle=":", linewidth=1.4)
                drawn = True
    return drawn


def _draw_limits(ax: Any, limits: Any, d: int, joint: int) -> None:
    """Limit lines inside the Axes' data range; the others named in its corner."""
    lo, hi = ax.get_ylim()
    values = []
    for key in LIMIT_KEYS[d]:
        val = _limit_value(limits, key, joint)
        if val is None or not np.isfinite(val):
            continue
        values += [val] if d == 0 else [val, -val]
    off = []
    for val in values:
        if lo <= val <= hi:
            ax.axhline(val, **_LIMIT_STYLE)
        else:
            off.append(val)
    ax.set_ylim(lo, hi)  # the lines never widen the range
    if off:
        text = "limit " + ", ".join(f"{v:+.4g}" for v in sorted(set(off))) + " off scale"
        ax.text(0.99, 0.98, text, transform=ax.transAxes, ha="right", va="top",
                fontsize="x-small", color="tab:red",
                bbox={"facecolor": "white", "alpha": 0.8, "edgecolor": "none", "pad": 1.0})


def _limit_value(limits: Any, key: str, joint: int) -> float | None:
    val = limits.get(key) if isinstance(limits, dict) else getattr(limits, key, None)
    if val is None:
        return None
    arr = np.asarray(val, dtype=float)
    return float(arr) if arr.ndim == 0 else float(arr[joint])
