"""Tests of the reproduction job: outputs, schema, and the conclusions the numbers support.

The job runs once per test session (module-scoped fixture) into a temporary
directory, headless (Agg).
"""

from __future__ import annotations

import json
import math

import pytest

from splinetraj.exceptions import InputError
from splinetraj.metrics import FIGURES_OF_MERIT
from splinetraj.paper import EXAMPLE_NAMES, EXAMPLES, evaluate_claims
from splinetraj.reproduce import FIGURE_COUNT, run_reproduce


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    return out, run_reproduce(out, progress=False)


@pytest.fixture(scope="module")
def table(run):
    out, _ = run
    return json.loads((out / "table.json").read_text())


def test_all_32_figures_are_nonempty_pngs(run):
    out, res = run
    for n in range(1, FIGURE_COUNT + 1):
        data = (out / f"fig{n:02d}.png").read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n", n
        assert len(data) > 10_000, n  # a drawn plot, not an empty canvas
    assert sum(p.endswith(".png") for p in res["files"]) == FIGURE_COUNT


def test_table_schema(table, run):
    assert list(table) == list(EXAMPLE_NAMES)
    for name, rows in table.items():
        assert list(rows) == list(EXAMPLES[name].methods)
        for row in rows.values():
            assert list(row) == list(FIGURES_OF_MERIT)
            for v in row.values():
                assert type(v) is float and math.isfinite(v) and v >= 0.0
    assert run[1]["table"] == table


def test_report_verdicts_are_recomputed_from_the_table(table, run):
    out, res = run
    report = (out / "report.md").read_text()
    recomputed = evaluate_claims(table)
    assert [c["verdict"] for c in res["conclusions"]] == [r.verdict for r in recomputed]

    def value(ref: str, metric: str) -> float:  # "example.method" or "f x example.method"
        factor, _, ref = ref.rpartition(" x ")
        example, method = ref.split(".", 1)
        return (float(factor) if factor else 1.0) * table[example][method][metric]

    for r in recomputed:
        # each comparison uses the table's numbers, and the verdict follows from them
        held = 0
        for chk in r.checks:
            lhs, rhs = value(chk.lhs, chk.metric), value(chk.rhs, chk.metric)
            assert (chk.lhs_value, chk.rhs_value) == pytest.approx((lhs, rhs), rel=1e-12)
            held += (lhs < rhs) if chk.relation == "<" else (lhs > rhs)
        n = len(r.checks)
        if r.claim.mode == "mixed":
            expected = "holds" if 0 < held < n else "does not hold"
        else:
            expected = ("holds" if held == n else "does not hold" if held == 0
                        else f"holds in part ({held} of {n} checks)")
        assert r.verdict == expected
    for r in recomputed:
        assert f"### {r.claim.source}: {r.verdict}" in report
        for chk in r.checks:
            assert str(chk) in report
    for name in EXAMPLE_NAMES:
        assert f"### Example {name}" in report
    assert "## Figures of merit" in report and "## Modelling choices" in report


# --- the conclusions that the numbers support, asserted from the computed table
def _v(table, ex, method, metric):
    return table[ex][method][metric]


def test_equal_interval_optimisation_beats_actual_in_ii_vs_iii(table):
    for m in ("trig3", "trig4"):
        assert _v(table, "II", m, "overshoot") < _v(table, "III", m, "overshoot")


def test_ii_trig_smaller_overshoot_but_larger_acceleration_and_jerk(table):
    for m in ("trig3", "trig4"):
        assert _v(table, "II", m, "overshoot") < _v(table, "II", "cubic", "overshoot")
        for metric in ("peak_acceleration", "peak_jerk"):
            assert _v(table, "II", m, metric) > _v(table, "II", "cubic", metric)
    # Fig. 5: the fourth-order spline has the best position function
    assert _v(table, "II", "trig4", "overshoot") < _v(table, "II", "trig3", "overshoot")


def test_regular_times_cubic_has_smallest_overshoot(table):
    for ex in ("I", "IV"):
        for m in ("trig3", "trig4"):
            assert _v(table, ex, "cubic", "overshoot") < _v(table, ex, m, "overshoot")
    for m in ("trig3", "trig4"):
        assert _v(table, "IV", "cubic", "peak_acceleration") < _v(
            table, "IV", m, "peak_acceleration"
        )


def test_neither_order_wins_everywhere(table):
    wins3 = [
        _v(table, e, "trig3", "overshoot") < _v(table, e, "trig4", "overshoot")
        for e in ("I", "II", "III", "IV")
    ]
    assert any(wins3) and not all(wins3)


def test_equalising_lowers_effort(table):
    for eq, un in (("VI", "V"), ("VIII", "VII")):
        for m in ("trig3", "trig4"):
            for metric in ("peak_acceleration", "acceleration_integral"):
                assert _v(table, eq, m, metric) < _v(table, un, m, metric)


def test_order4_has_higher_peak_acceleration_in_v_to_viii(table):
    for e in ("V", "VI", "VII", "VIII"):
        assert _v(table, e, "trig4", "peak_acceleration") > _v(
            table, e, "trig3", "peak_acceleration"
        )


def test_trig4_overshoots_less_than_two_quintics(table):
    for e in ("V", "VI", "VII", "VIII"):
        assert _v(table, e, "trig4", "overshoot") < _v(table, e, "quintic", "overshoot")


def test_two_quintics_overshoot_about_as_much_as_order3_trig(table, run):
    # Section 4 expects large quintic overshoots; like for like (same order-3 boundary
    # data) the two differ by less than 10 % in every example
    for e in ("V", "VI", "VII", "VIII"):
        t3, q5 = _v(table, e, "trig3", "overshoot"), _v(table, e, "quintic", "overshoot")
        assert abs(t3 - q5) < 0.1 * q5
    verdicts = {c["key"]: c["verdict"] for c in run[1]["conclusions"]}
    assert verdicts["trig_overshoots_less_than_quintics"] != "holds"


# --- where the numbers contradict the paper (pinned, and said plainly in the report)
def test_iv_actual_interval_optimisation_overshoots_less(table, run):
    for m in ("trig3", "trig4"):
        assert _v(table, "IV", f"{m}_actual", "overshoot") < _v(table, "IV", m, "overshoot")
    verdicts = {c["key"]: c["verdict"] for c in run[1]["conclusions"]}
    assert verdicts["equal_intervals_for_optimisation"].startswith("holds in part")


def test_i_cubic_has_the_higher_peak_acceleration(table, run):
    for m in ("trig3", "trig4"):
        assert _v(table, "I", "cubic", "peak_acceleration") > _v(table, "I", m, "peak_acceleration")
    verdicts = {c["key"]: c["verdict"] for c in run[1]["conclusions"]}
    assert verdicts["regular_times_keep_cubic"].startswith("holds in part")


def test_progress_goes_to_stderr_and_bad_out_dir(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(InputError, match=r"`out_dir` must be a directory"):
        run_reproduce(f, progress=False)
    res = run_reproduce(tmp_path / "quick", progress=True, figures=False)
    err = capsys.readouterr().err
    assert "reproduce" in err and "100%" in err
    assert (tmp_path / "quick" / "table.json").exists() and "report.md" in res["files"][-1]


def test_progress_leaves_compilation_out_of_the_estimate(monkeypatch, capsys):
    """A first step that compiles kernels for 30 s says so, and the estimate of the time
    left counts only the steps' own time (no half-hour ETA after one step)."""
    from splinetraj import reproduce

    clock = [0.0]
    monkeypatch.setattr(reproduce.time, "perf_counter", lambda: clock[0])
    with reproduce._Progress(50, True) as bar:
        bar.step("Example I")
        bar._compile_started("_nb_hermite")
        assert "Example I: compiling kernels (_nb_hermite; first run only)" in bar._bar.postfix
        clock[0] += 30.0
        bar._compile_ended()
        clock[0] += 0.5
        bar.step("Example II")
        assert bar._bar.postfix.endswith("Example II, about 24 s left")  # 0.5 s x 49 steps
        for k in range(48):
            bar.step(f"Fig. {k}")
    err = capsys.readouterr().err
    assert "50/50" in err
