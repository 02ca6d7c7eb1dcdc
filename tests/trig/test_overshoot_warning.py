"""trig_spline's OvershootWarning (issue 17): warns on the paper's Example II/III
intervals with optimize_with='actual', is silent on ordinary cases, and agrees with the
independent overshoot of splinetraj.metrics (sampling + Brent)."""

from __future__ import annotations

import re
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from splinetraj import trig_spline
from splinetraj.exceptions import OvershootWarning, SplinetrajWarning
from splinetraj.metrics import overshoot
from splinetraj.paper import EXAMPLES, build_example
from splinetraj.trig.spline import OVERSHOOT_WARNING_RATIO

PAPER_Q = [120.0, 60.0, 80.0, 120.0, 0.0]


def _times(h):
    return np.concatenate([[0.0], np.cumsum(h)])


def _plan(*args, **kwargs):
    """The spline and the OvershootWarnings its planning issued."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        traj = trig_spline(*args, **kwargs)
    return traj, [w for w in caught if issubclass(w.category, OvershootWarning)]


def test_warns_on_example_ii_intervals_with_actual():
    with pytest.warns(OvershootWarning) as record:
        trig_spline(_times([1, 3, 5, 1]), PAPER_Q, optimize_with="actual")
    (w,) = record
    msg = str(w.message)
    assert "joint 0" in msg and "interval 2 ([4, 9] s)" in msg, msg
    # metrics.overshoot: 500 deg beyond the via points 0..120 deg; the check samples
    by = float(re.search(r"by at least ([0-9.]+) ", msg)[1])
    assert 0.97 * 500 < by <= 500.0 * (1 + 1e-9) and "the span 120 " in msg, msg
    assert "with optimize_with='equal' the worst is 0.25x (joint 0)" in msg, msg
    assert w.filename == __file__  # points at the caller
    assert issubclass(OvershootWarning, SplinetrajWarning)


@pytest.mark.parametrize("h", [[2, 2, 2, 2], [3, 1, 2, 6], [2, 1, 2, 3]])
@pytest.mark.parametrize("mode", ["equal", "actual"])
def test_silent_on_the_other_paper_intervals(h, mode):
    _, caught = _plan(_times(h), PAPER_Q, optimize_with=mode)
    assert not caught


def test_silent_with_equal_on_example_ii_and_on_even_multijoint_moves():
    _, caught = _plan(_times([1, 3, 5, 1]), PAPER_Q, optimize_with="equal")
    assert not caught
    rng = np.random.default_rng(3)
    q = np.cumsum(rng.uniform(-1, 1, (8, 6)), axis=0)
    _, caught = _plan(np.arange(8.0), q, order=3)
    assert not caught


def test_not_checked_with_given_derivatives_or_limits():
    t = _times([1, 3, 5, 1])
    plan, caught = _plan(t, PAPER_Q, optimize_with="actual")
    assert caught
    kd = plan.info["knot_derivatives"][:, 1:, 0]
    _, caught = _plan(t, PAPER_Q, derivatives=kd)
    assert not caught
    from splinetraj import Limits

    _, caught = _plan(t, PAPER_Q, optimize_with="actual",
                      limits=Limits(min_position=[-500.0], max_position=[700.0]))
    assert not caught


def test_paper_examples_build_without_the_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error", OvershootWarning)
        for name in EXAMPLES:
            build_example(name)


@settings(max_examples=60, deadline=None)
@given(
    steps=st.lists(st.floats(-90, 90), min_size=2, max_size=6),
    logh=st.lists(st.floats(0.0, np.log(8.0)), min_size=6, max_size=6),
    mode=st.sampled_from(["equal", "actual"]),
)
def test_warns_exactly_when_metrics_overshoot_exceeds_the_span(steps, logh, mode):
    q = np.concatenate([[0.0], np.cumsum(steps)])
    span = np.ptp(q)
    if span < 1.0:
        return
    t = _times(np.exp(logh[: len(steps)]))
    traj, caught = _plan(t, q, optimize_with=mode)
    ratio = float(overshoot(traj)) / span
    if caught:  # the check samples: a lower bound, so it never warns falsely
        assert ratio > OVERSHOOT_WARNING_RATIO * (1 - 1e-9)
    if ratio > OVERSHOOT_WARNING_RATIO * 1.1:  # nor misses a clear excursion past the span
        assert caught, ratio


def test_cli_plan_shows_the_warning_as_one_line(tmp_path, capsys):
    from splinetraj.cli import main

    via = tmp_path / "ex2.yaml"
    via.write_text("unit: deg\ntimes: [0, 1, 4, 9, 10]\npositions: [[120], [60], [80], [120], [0]]\n")
    with warnings.catch_warnings():  # pyproject's filter ignores it elsewhere in the suite
        warnings.simplefilter("always", OvershootWarning)
        assert main(["plan", str(via), "--method", "trig4", "--out", str(tmp_path / "a.json")]) == 0
    err = capsys.readouterr().err
    (line,) = [x for x in err.splitlines() if "optimize_with" in x]
    assert line.startswith("Warning: trig_spline(optimize_with='actual'): joint 0"), err
    assert "OvershootWarning" not in err and "return trig_spline(" not in err, err
    assert main(["plan", str(via), "--method", "trig4", "--optimize-with", "equal",
                 "--out", str(tmp_path / "b.json")]) == 0
    assert "Warning" not in capsys.readouterr().err


def test_both_choices_past_the_threshold_warn_once():
    # 'equal' and 'actual' both overshoot more than the span here (the message's replan of
    # the other choice must not check again: it recursed before)
    t = [0.0, 0.2, 0.4, 4.6, 4.8, 5.0]
    q = [0.0, 100.0, 0.0, 0.0, 100.0, 0.0]
    for mode in ("actual", "equal"):
        _, caught = _plan(t, q, optimize_with=mode)
        assert len(caught) <= 1
