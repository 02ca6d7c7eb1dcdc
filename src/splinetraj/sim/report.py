"""The closed-loop comparison: do the smoother plans track better on a simulated arm?

:func:`run_report` runs the paper's Examples I-VIII (degrees mapped to radians) on
one joint of each shipped model, plus a multi-joint case per model, with every
method (cubic, trig3, trig4; for the replacements of Examples V-VIII the original
cubic and the replacements trig3, trig4 and quintic, requested *in the loop* at
:data:`splinetraj.paper.REPLAN_TIME`), under two controllers:

* ``exact``: PD + computed-torque feed-forward from the exact model;
* ``mismatch``: the same with the feed-forward model's link masses and inertias
  10 % low (a typical identification error).

It writes ``report.md`` (the table and the verdicts, computed from the numbers),
``results.csv`` (every figure of merit of every run) and ``figures/*.png``
(tracking error and torque over time, per method) into the output directory.
"""

from __future__ import annotations

import csv
import math
import time as _time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, TypedDict

import numpy as np

from ..cubic import cubic_spline
from ..exceptions import InputError
from ..plotting import tracking_figure
from .arm import MODEL_NAMES, ArmModel, load_model
from .simulate import (
    PDController,
    Replacement,
    SimulationResult,
    figures_of_merit,
    simulate,
)

__all__ = [
    "DRIVEN_JOINT",
    "MULTI_JOINT_CASE",
    "CONTROLLERS",
    "ReportRow",
    "Report",
    "run_report",
]

#: The axis of each model that the paper's one-joint examples drive (others hold home).
DRIVEN_JOINT: Mapping[str, str] = {
    "planar2": "shoulder",
    "planar2_compliant": "shoulder",
    "panda": "joint1",
}

#: Multi-joint case: knot times (s) and knot offsets from the home pose (degrees),
#: one column per axis of the model.
MULTI_JOINT_CASE: Mapping[str, tuple[tuple[float, ...], tuple[tuple[float, ...], ...]]] = {
    "planar2": (
        (0.0, 2.0, 3.5, 6.0, 8.0),
        ((0, 0), (-60, 40), (-40, -20), (0, 30), (-120, 0)),
    ),
    "planar2_compliant": (
        (0.0, 2.0, 3.5, 6.0, 8.0),
        ((0, 0), (-60, 40), (-40, -20), (0, 30), (-120, 0)),
    ),
    "panda": (
        (0.0, 2.0, 3.5, 6.0, 8.0),
        (
            (0, 0, 0, 0, 0, 0, 0),
            (30, 20, -20, 25, 30, -20, 45),
            (-20, 35, 15, 45, -30, 25, -30),
            (40, -10, 30, 10, 20, 30, 60),
            (0, 0, 0, 0, 0, 0, 0),
        ),
    ),
}

#: The two controllers of the comparison.
CONTROLLERS: Mapping[str, PDController] = {
    "exact": PDController(),
    "mismatch": PDController(feedforward_mass_scale=0.9),
}

_MULTI = "multi"


@dataclass(frozen=True)
class ReportRow:
    """Figures of merit of one (model, case, method) under both controllers.

    Errors are in mrad, torques in Nm, torque rates in Nm/s, saturation in ms. For
    one-joint examples the values are those of the driven axis; for the multi-joint
    case, the maximum over axes.
    """

    model: str
    case: str
    method: str
    rms_error: float
    peak_error: float
    rms_error_mismatch: float
    peak_torque: float
    peak_torque_rate: float
    residual_vibration: float
    saturation_ms: float
    range_exceeded: bool

    def as_dict(self) -> dict[str, Any]:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


@dataclass(frozen=True)
class Report:
    """What :func:`run_report` produced."""

    rows: tuple[ReportRow, ...]
    verdicts: tuple[str, ...]
    markdown: str
    out_dir: Path
    files: tuple[Path, ...]
    elapsed: float
    runs: int = 0
    notes: tuple[str, ...] = field(default=())


# ------------------------------------------------------------------------ the cases
def _comparison_methods() -> dict[str, Callable[[np.ndarray, np.ndarray, str], Any]]:
    from ..trig import trig_spline

    def trig3(t: np.ndarray, q: np.ndarray, opt: str) -> Any:
        # the paper's trig3: order 3 with the velocities/accelerations of the
        # order-4 minimum-jerk optimum (as splinetraj.paper builds it)
        return trig_spline(t, q, order=3, optimize_with=opt, optimize_order=4)

    return {
        "cubic": lambda t, q, opt: cubic_spline(t, q),
        "trig3": trig3,
        "trig4": lambda t, q, opt: trig_spline(t, q, order=4, optimize_with=opt),
    }


def _cases(arm: ArmModel, examples: Sequence[str]) -> Iterable[tuple[str, str, Any, Any, list]]:
    """(case, method, trajectory, joints, replacements) for one model."""
    from .. import paper

    needs_trig = any(e in ("I", "II", "III", "IV", _MULTI) for e in examples)
    methods = _comparison_methods() if needs_trig else {}
    joint = DRIVEN_JOINT.get(arm.name, arm.axis_names[0])
    knots = np.deg2rad(np.array(paper.KNOTS))
    for name in examples:
        if name == _MULTI:
            continue
        ex = paper.EXAMPLES[name]
        t = np.array(ex.times)
        if ex.kind == "comparison":
            for method, make in methods.items():
                yield name, method, make(t, knots, ex.optimize_with), [joint], []
        else:
            original = cubic_spline(t, knots)
            if ex.new_position is None:  # every replacement example in EXAMPLES sets it
                raise InputError(f"replacement example {name!r} has no `new_position`")
            new = math.radians(float(ex.new_position))
            yield name, "original", original, [joint], []
            for method, opts in (
                ("trig3", {"order": 3, "method": "trig"}),
                ("trig4", {"order": 4, "method": "trig"}),
                ("quintic", {"order": 3, "method": "quintic"}),
            ):
                opts = dict(opts, equalize=ex.equalize)
                rep = Replacement(paper.REPLAN_TIME, 2, new, opts)
                yield name, method, original, [joint], [rep]
    if _MULTI in examples and arm.name in MULTI_JOINT_CASE:
        times, offsets = MULTI_JOINT_CASE[arm.name]
        q = arm.home + np.deg2rad(np.array(offsets, dtype=float))
        for method, make in methods.items():
            yield _MULTI, method, make(np.array(times), q, "equal"), None, []


class _Summary(TypedDict):
    """Figures of merit of one run, in the units of :class:`ReportRow`."""

    rms_error: float
    peak_error: float
    peak_torque: float
    peak_torque_rate: float
    residual_vibration: float
    saturation_ms: float
    range_exceeded: bool


def _summary(
    arm: ArmModel, res: SimulationResult, multi: bool, window: tuple[float, float] | None
) -> _Summary:
    """Figures of merit of the reported axes; over `window` (s) when given (V-VIII:
    the modified part of the motion) except the residual vibration (after the end)."""
    axes = list(range(arm.n_axes)) if multi else list(res.joints)
    sel = np.asarray(axes)
    if window is None:
        f = res.merit
    else:
        lo_t, hi_t = window
        keep = (res.time >= lo_t - 1e-9) & (res.time <= hi_t + 1e-9)
        f = figures_of_merit(
            res.time[keep], res.tracking_error[keep], res.torque[keep], t_end=hi_t,
            saturated=res.saturated[keep], t_start=lo_t,
        )
        f = replace(f, residual_vibration=res.merit.residual_vibration)
    lo, hi = arm.position_range[sel, 0], arm.position_range[sel, 1]
    q = res.commanded_position[:, sel]
    return {
        "rms_error": 1e3 * float(f.rms_error[sel].max()),
        "peak_error": 1e3 * float(f.peak_error[sel].max()),
        "peak_torque": float(f.peak_torque[sel].max()),
        "peak_torque_rate": float(f.peak_torque_rate[sel].max()),
        "residual_vibration": 1e3 * float(f.residual_vibration[sel].max()),
        "saturation_ms": 1e3 * float(f.saturation_time[sel].max()),
        "range_exceeded": bool(np.any(q < lo) or np.any(q > hi)),
    }


# ------------------------------------------------------------------------ verdicts
def _ratio_stats(rows: Sequence[ReportRow], attr: str, a: str, b: str) -> tuple[int, int, float]:
    """How often method `a` is below method `b` on `attr`, over matching cases."""
    by = {(r.model, r.case, r.method): r for r in rows}
    wins = total = 0
    ratios = []
    for (model, case, method), r in by.items():
        if method != a or (model, case, b) not in by:
            continue
        va, vb = getattr(r, attr), getattr(by[(model, case, b)], attr)
        total += 1
        wins += va < vb
        if vb > 0 and va > 0:
            ratios.append(va / vb)
    med = float(np.median(ratios)) if ratios else float("nan")
    return wins, total, med


_METRICS = (
    ("rms_error", "RMS error, exact FF"),
    ("rms_error_mismatch", "RMS error, FF masses -10 %"),
    ("peak_error", "peak error, exact FF"),
    ("peak_torque", "peak torque"),
    ("peak_torque_rate", "peak torque rate"),
    ("residual_vibration", "residual vibration"),
)

_COMPARISON_METHODS = ("cubic", "trig3", "trig4")
_REPLACEMENT_CASES = ("V", "VI", "VII", "VIII")


def _pairs_table(rows: Sequence[ReportRow], pairs: Sequence[tuple[str, str]]) -> str:
    head = "| model | metric | " + " | ".join(f"{a} < {b}" for a, b in pairs) + " |"
    lines = [head, "|" + "---|" * (2 + len(pairs))]
    for model in dict.fromkeys(r.model for r in rows):
        mrows = [r for r in rows if r.model == model]
        for attr, label in _METRICS:
            cells = []
            for a, b in pairs:
                w, n, med = _ratio_stats(mrows, attr, a, b)
                cells.append(f"{w}/{n} (x{med:.2g})" if n else "")
            lines.append(f"| {model} | {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _verdicts(rows: Sequence[ReportRow]) -> list[str]:
    """Sentences computed from the table: who tracks better, by how much."""
    out = []
    comp = [r for r in rows if r.case not in _REPLACEMENT_CASES]
    total_w = total_n = 0
    for model in dict.fromkeys(r.model for r in comp):
        mrows = [r for r in comp if r.model == model]
        parts = []
        for attr, label in (("rms_error", "exact feed-forward"),
                            ("rms_error_mismatch", "feed-forward masses 10 % low")):
            w = n = 0
            meds = []
            for smooth in ("trig3", "trig4"):
                wi, ni, med = _ratio_stats(mrows, attr, smooth, "cubic")
                w, n = w + wi, n + ni
                meds.append(med)
            total_w, total_n = total_w + w, total_n + n
            verdict = "better" if w > n / 2 else ("as well" if 2 * w == n else "worse")
            parts.append(
                f"with {label} the smoother plans track {verdict} than the cubic "
                f"(lower RMS error in {w}/{n} comparisons; median ratio trig3/cubic "
                f"{meds[0]:.2f}, trig4/cubic {meds[1]:.2f})"
            )
        _, _, rate3 = _ratio_stats(mrows, "peak_torque_rate", "trig3", "cubic")
        _, _, rate4 = _ratio_stats(mrows, "peak_torque_rate", "trig4", "cubic")
        parts.append(
            f"peak torque rate: trig3/cubic x{rate3:.2g}, trig4/cubic x{rate4:.2g} (median)"
        )
        if model.endswith("compliant"):
            w3, n3, v3 = _ratio_stats(mrows, "residual_vibration", "trig3", "cubic")
            w4, n4, v4 = _ratio_stats(mrows, "residual_vibration", "trig4", "cubic")
            parts.append(
                f"residual vibration lower than the cubic's in {w3}/{n3} (trig3, median "
                f"x{v3:.2g}) and {w4}/{n4} cases (trig4, x{v4:.2g})"
            )
        out.append(f"**{model}**: " + "; ".join(parts) + ".")
    if total_n:
        def count(attr: str, subset: Sequence[ReportRow]) -> tuple[int, int]:
            w = n = 0
            for model in dict.fromkeys(r.model for r in subset):
                mrows = [r for r in subset if r.model == model]
                for smooth in ("trig3", "trig4"):
                    wi, ni, _ = _ratio_stats(mrows, attr, smooth, "cubic")
                    w, n = w + wi, n + ni
            return w, n

        def word(w: int, n: int) -> str:
            return "yes" if 2 * w > n else "no" if 2 * w < n else "undecided"

        pw, pn = count("peak_error", comp)
        rw, rn = count("peak_torque_rate", comp)
        compliant = [r for r in comp if r.model.endswith("compliant")]
        vw, vn = count("residual_vibration", compliant)
        lines = [
            f"**Do the smoother methods track better, as the paper expects?** Lower RMS "
            f"tracking error than the cubic (all models, both controllers, cases I-IV and "
            f"multi): {total_w}/{total_n} comparisons, **{word(total_w, total_n)}**. Lower "
            f"peak error (exact feed-forward): {pw}/{pn}, **{word(pw, pn)}**."
        ]
        if vn:
            lines.append(
                f"**Do they excite the resonance less?** Lower residual vibration on the "
                f"compliant arm: {vw}/{vn}, **{word(vw, vn)}**; lower peak torque rate "
                f"(all models): {rw}/{rn}, **{word(rw, rn)}**."
            )
        out[0:0] = lines
    rep = [r for r in rows if r.case in _REPLACEMENT_CASES]
    for model in dict.fromkeys(r.model for r in rep):
        mrows = [r for r in rep if r.model == model]
        best: dict[str, list[str]] = {}
        for attr in ("rms_error", "peak_torque", "peak_torque_rate"):
            for case in _REPLACEMENT_CASES:
                cand = [r for r in mrows if r.case == case and r.method != "original"]
                if cand:
                    winner = min(cand, key=lambda r: getattr(r, attr)).method
                    best.setdefault(attr, []).append(f"{case}: {winner}")
        eq = []
        for a, b in (("VI", "V"), ("VIII", "VII")):
            ra = [r for r in mrows if r.case == a and r.method != "original"]
            rb = {r.method: r for r in mrows if r.case == b}
            if ra and rb:
                w = sum(r.peak_torque < rb[r.method].peak_torque for r in ra if r.method in rb)
                eq.append(f"{a} vs {b}: lower peak torque in {w}/{len(ra)}")
        out.append(
            f"**{model}, replacements**: lowest RMS error "
            + ", ".join(best.get("rms_error", []))
            + "; lowest peak torque " + ", ".join(best.get("peak_torque", []))
            + "; equalised intervals (the paper's recommendation) " + ", ".join(eq) + "."
        )
    return out


# -------------------------------------------------------------------------- output
def _fmt(v: float) -> str:
    if v == 0:
        return "0"
    if abs(v) >= 100:
        return f"{v:.0f}"
    if abs(v) >= 1:
        return f"{v:.2f}"
    return f"{v:.3g}"


_COLUMNS = (
    ("model", "model"),
    ("case", "case"),
    ("method", "method"),
    ("rms_error", "RMS err [mrad]"),
    ("peak_error", "peak err [mrad]"),
    ("rms_error_mismatch", "RMS err, -10% mass [mrad]"),
    ("peak_torque", "peak torque [Nm]"),
    ("peak_torque_rate", "peak torque rate [Nm/s]"),
    ("residual_vibration", "residual [mrad]"),
    ("saturation_ms", "saturated [ms]"),
    ("range_exceeded", "leaves range"),
)


def _markdown_table(rows: Sequence[ReportRow]) -> str:
    lines = [
        "| " + " | ".join(h for _, h in _COLUMNS) + " |",
        "|" + "|".join("---" for _ in _COLUMNS) + "|",
    ]
    for r in rows:
        cells = []
        for attr, _ in _COLUMNS:
            v = getattr(r, attr)
            if isinstance(v, bool):
                cells.append("yes" if v else "")
            elif isinstance(v, float):
                cells.append(_fmt(v))
            else:
                cells.append(str(v))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _figure(path: Path, title: str, runs: Mapping[str, SimulationResult], axis: int) -> None:
    tracking_figure(path, title, {
        method: (res.time, res.tracking_error[:, axis], res.torque[:, axis])
        for method, res in runs.items()
    })


def run_report(
    out_dir: str | Path,
    *,
    models: Sequence[str] = MODEL_NAMES,
    examples: Sequence[str] | None = None,
    rate: float = 1000.0,
    settle: float = 1.5,
    figures: bool = True,
    progress: Callable[[str], None] | None = None,
) -> Report:
    """Run the comparison and write ``report.md``, ``results.csv`` and figures.

    Parameters
    ----------
    out_dir : path
        Output directory (created).
    models : sequence of str
        Shipped model names (default all three).
    examples : sequence of str, optional
        Paper example names ``'I'`` .. ``'VIII'`` and/or ``'multi'`` (default all).
    rate : float
        Control rate, Hz.
    settle : float
        Time simulated after each motion, seconds (residual vibration window).
    figures : bool
        Write one PNG per (model, case): tracking error and torque of the driven
        axis (the axis with the largest RMS error for the multi-joint case).
    progress : callable, optional
        Called with a short line after each (model, case).

    Returns
    -------
    Report

    Raises
    ------
    InputError
        Unknown model or example names.

    Notes
    -----
    Examples II-IV reach their knots with much larger accelerations than I; the
    trigonometric splines optimised with the actual intervals (III) overshoot (the
    paper's Figure 9), which the table flags when a command leaves the joint range
    recorded in the model (the simulation does not enforce ranges).
    """
    from .. import paper

    t_start = _time.perf_counter()
    all_examples = tuple(paper.EXAMPLE_NAMES) + (_MULTI,)
    examples = all_examples if examples is None else tuple(examples)
    for k, e in enumerate(examples):
        if e not in all_examples:
            raise InputError(
                f"`examples[{k}]`={e!r} is not one of {', '.join(all_examples)}"
            )
    for k, m in enumerate(models):
        if m not in MODEL_NAMES:
            raise InputError(f"`models[{k}]`={m!r} is not one of {', '.join(MODEL_NAMES)}")
    out = Path(out_dir)
    fig_dir = out / "figures"
    fig_dir.mkdir(parents=True, exist_ok=True)
    rows: list[ReportRow] = []
    files: list[Path] = []
    n_runs = 0
    for model_name in models:
        arm = load_model(model_name)
        per_case: dict[str, dict[str, SimulationResult]] = {}
        cache: dict[Any, dict[str, SimulationResult]] = {}
        for case, method, traj, joints, reps in _cases(arm, examples):
            # the cubic of II and III, and the original of V-VIII, are the same run
            key = None
            if not reps and method in ("cubic", "original") and case != _MULTI:
                key = (method, tuple(paper.EXAMPLES[case].times))
            if key is not None and key in cache:
                results = cache[key]
            else:
                results = {}
                for cname, ctrl in CONTROLLERS.items():
                    results[cname] = simulate(
                        traj, arm, ctrl, joints=joints, rate=rate, settle=settle,
                        replacements=reps,
                    )
                    n_runs += 1
                if key is not None:
                    cache[key] = results
            multi = case == _MULTI
            window = None if multi else paper.EXAMPLES[case].window
            ex = _summary(arm, results["exact"], multi, window)
            mm = _summary(arm, results["mismatch"], multi, window)
            rows.append(ReportRow(
                model=model_name, case=case, method=method,
                rms_error=ex["rms_error"], peak_error=ex["peak_error"],
                rms_error_mismatch=mm["rms_error"], peak_torque=ex["peak_torque"],
                peak_torque_rate=ex["peak_torque_rate"],
                residual_vibration=ex["residual_vibration"],
                saturation_ms=ex["saturation_ms"], range_exceeded=ex["range_exceeded"],
            ))
            per_case.setdefault(case, {})[method] = results["exact"]
        if figures:
            for case, runs in per_case.items():
                first = next(iter(runs.values()))
                if case == _MULTI:
                    axis = int(np.argmax(first.merit.rms_error))
                else:
                    axis = first.joints[0]
                path = fig_dir / f"{model_name}_{case}.png"
                _figure(path, f"{model_name}, {case}: axis {arm.axis_names[axis]} "
                        "(exact feed-forward)", runs, axis)
                files.append(path)
        if progress is not None:
            progress(f"{model_name}: {len(per_case)} cases done")
    verdicts = _verdicts(rows)
    elapsed = _time.perf_counter() - t_start
    md = _render(rows, verdicts, models, rate, settle, elapsed, n_runs, figures)
    (out / "report.md").write_text(md)
    files.insert(0, out / "report.md")
    with (out / "results.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(ReportRow.__dataclass_fields__))
        w.writeheader()
        for r in rows:
            w.writerow(r.as_dict())
    files.insert(1, out / "results.csv")
    return Report(tuple(rows), tuple(verdicts), md, out, tuple(files), elapsed, n_runs)


def _render(rows: Sequence[ReportRow], verdicts: Sequence[str], models: Sequence[str],
            rate: float, settle: float, elapsed: float, n_runs: int, figures: bool) -> str:
    from .. import paper

    lines = [
        "# Closed-loop check: cubic vs trigonometric splines on simulated arms",
        "",
        f"MuJoCo, control at {rate:g} Hz, PD (5 Hz, critically damped) + computed-torque "
        "feed-forward (`mj_inverse` of the plan), torques saturated at the model's limits; "
        f"{settle:g} s simulated after each motion. Generated by "
        "`splinetraj.sim.report.run_report` "
        f"({n_runs} runs, {elapsed:.0f} s).",
        "",
        "Cases: the paper's Examples I-VIII (knots "
        f"{list(paper.KNOTS)} deg, as radians) on one axis of each model "
        f"({', '.join(f'{m}: {DRIVEN_JOINT[m]}' for m in models)}); the other axes hold "
        "the home pose; `multi`: every axis of the model through five knots. Examples "
        f"V-VIII: the third knot is replaced *during the run* at t = {paper.REPLAN_TIME:g} s "
        "(`replace_via_point` called in the loop); `original` is the cubic without the "
        "replacement.",
        "",
        "Columns: RMS / peak link tracking error during the motion (mrad) with the exact "
        "feed-forward model and with the feed-forward model's masses 10 % low; peak |torque| "
        "and peak |torque rate| (change between ticks / period; a jump of the planned "
        "acceleration shows as a one-tick step); residual vibration = peak |error| after "
        "the motion ends; time the demanded torque exceeded the limit; whether the command "
        "leaves the joint range recorded in the model. One-joint cases: the driven axis; "
        "multi: the maximum over axes.",
        "",
        _markdown_table(rows),
        "",
        "## What the numbers say",
        "",
    ]
    lines += [f"* {v}" for v in verdicts]
    rigid = [r.rms_error for r in rows if not r.model.endswith("compliant")]
    if rigid:
        lines.append(
            f"* Scale: on the rigid models with the exact feed-forward every RMS error is "
            f"at most {max(rigid):.2g} mrad, the size of the zero-order-hold error of a 1 kHz "
            "loop; there the differences between methods are real but tiny, and the "
            "10 %-mass-error column is the one that resembles a real arm."
        )
    comp = [r for r in rows if r.case not in _REPLACEMENT_CASES]
    rep = [r for r in rows if r.case in _REPLACEMENT_CASES]
    if comp:
        lines += ["", "Cases I-IV and multi, smoother vs cubic: wins/cases (median ratio).", "",
                  _pairs_table(comp, (("trig3", "cubic"), ("trig4", "cubic")))]
    if rep:
        lines += ["", "Replacements V-VIII: wins/cases (median ratio).", "",
                  _pairs_table(rep, (("trig3", "quintic"), ("trig4", "quintic"),
                                     ("trig4", "trig3")))]
    if figures:
        lines += ["", "Figures: `figures/<model>_<case>.png` (error and torque over time, "
                  "per method, exact feed-forward)."]
    lines.append("")
    return "\n".join(lines)
