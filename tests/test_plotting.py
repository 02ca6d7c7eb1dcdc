"""Tests of splinetraj.plotting: headless (Agg), artists returned, labels with units."""

from __future__ import annotations

import numpy as np
import pytest

from splinetraj import cubic_spline
from splinetraj.exceptions import InputError
from splinetraj.plotting import axis_label, derivative_figure, plot_derivative

T = [0.0, 2.0, 4.0, 6.0, 8.0]
Q = [120.0, 60.0, 80.0, 120.0, 0.0]


@pytest.fixture(scope="module")
def curves():
    return [("cubic", cubic_spline(T, Q)), ("cubic II", cubic_spline([0, 1, 4, 9, 10], Q))]


@pytest.mark.parametrize(
    ("d", "label"),
    [(0, "position [deg]"), (1, "velocity [deg/s]"), (2, "acceleration [deg/s²]"),
     (3, "jerk [deg/s³]")],
)
def test_axis_labels_carry_units(d, label):
    assert axis_label(d) == label


def test_plot_returns_one_line_and_knot_markers_per_curve(curves):
    out = plot_derivative(curves, 2, title="t")
    ax = out["axes"]
    assert len(out["lines"]) == 2 and len(out["knots"]) == 2
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["cubic", "cubic II"]
    assert ax.get_xlabel() == "time [s]" and ax.get_ylabel() == "acceleration [deg/s²]"
    # knot markers sit on the curve's values at the knots
    kx, ky = out["knots"][0].get_data()
    np.testing.assert_allclose(kx, T)
    np.testing.assert_allclose(ky, curves[0][1].evaluate(np.array(T), 2), atol=1e-9)


def test_jumps_are_drawn_with_both_one_sided_values(curves):
    traj = curves[0][1]
    out = plot_derivative(curves[:1], 3, samples_per_segment=5)
    t, v = out["lines"][0].get_data()
    at2 = np.flatnonzero(np.isclose(t, 2.0))
    assert len(at2) == 2  # end of segment 0 and start of segment 1
    np.testing.assert_allclose(
        sorted(v[at2]),
        sorted([float(traj.one_sided(2.0, 3, "left")), float(traj.one_sided(2.0, 3, "right"))]),
    )


def test_draws_into_given_axes(curves):
    from matplotlib.figure import Figure

    fig = Figure()
    ax = fig.add_subplot(1, 1, 1)
    out = plot_derivative(curves, 0, ax=ax, styles={"cubic": {"linestyle": "--"}})
    assert out["axes"] is ax and out["lines"][0].get_linestyle() == "--"


def test_figure_file_is_a_nonempty_png(tmp_path, curves):
    p = derivative_figure(curves, 1, tmp_path / "v.png", title="velocity")
    data = p.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000


def test_bad_input_is_named(curves):
    with pytest.raises(InputError, match=r"`curves` must be a non-empty sequence"):
        plot_derivative([], 0)
    with pytest.raises(InputError, match=r"`curves\[0\]` must be a \(label, Trajectory\) pair"):
        plot_derivative([("x", [1, 2])], 0)
    with pytest.raises(InputError, match=r"`derivative` must be 0..4; got 7"):
        plot_derivative(curves, 7)
    with pytest.raises(InputError, match=r"`joint` must be in 0..0 for curves\[0\]; got 2"):
        plot_derivative(curves, 0, joint=2)


def test_trajectory_figure_scales_to_the_data_and_keeps_limits_out_of_the_range():
    """Position axes follow the curves, a far limit is named instead of widening the
    range, a near one is drawn; one row per joint, readable size for 7 joints."""
    from splinetraj.plotting import FIGURE_WIDTH, JOINT_ROW_HEIGHT, trajectory_figure

    q = np.array([[10.0, -100.0], [12.0, -80.0], [11.0, -95.0]])
    traj = cubic_spline([0.0, 1.0, 2.0], q)
    limits = {"min_position": [-360.0, -360.0], "max_position": [360.0, -81.0],
              "max_velocity": 1e4, "max_acceleration": None}
    fig = trajectory_figure([("c", traj)], ["j1", "j2"], limits=limits)
    axes = np.array(fig.axes[:8]).reshape(2, 4)
    lo, hi = axes[0, 0].get_ylim()
    assert 9.0 < lo < 10.0 and 12.0 < hi < 13.0  # not stretched to +-360 (nor to 0)
    texts = [t.get_text() for t in axes[0, 0].texts]
    assert texts == ["limit -360, +360 off scale"]
    drawn = [ln.get_ydata()[0] for ln in axes[1, 0].get_lines() if ln.get_linestyle() == "--"]
    assert drawn == [-81.0]  # inside the data's range: drawn
    assert axes[1, 1].texts[0].get_text() == "limit -1e+04, +1e+04 off scale"
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert labels[0] == "c" and any("acceleration step" in s for s in labels)
    w, h = fig.get_size_inches()
    assert (w, h) == (FIGURE_WIDTH, JOINT_ROW_HEIGHT * 2 + 1.0)
    assert JOINT_ROW_HEIGHT * 7 + 1.0 < 17  # 7 joints: under 1900 px at 110 dpi


def test_rest_step_drawn_only_where_at_rest_with_acceleration():
    from splinetraj.plotting import trajectory_figure

    smooth = cubic_spline(T, Q, start_acceleration=0.0, end_acceleration=0.0)
    fig = trajectory_figure([("q", smooth)], ["j"])
    assert not any("acceleration step" in t.get_text() for t in fig.legends[0].get_texts())
    fig = trajectory_figure([("c", cubic_spline(T, Q))], ["j"])
    dotted = [ln for ln in fig.axes[2].get_lines() if ln.get_linestyle() == ":"]
    assert len(dotted) == 2 and dotted[0].get_ydata()[0] == 0.0
