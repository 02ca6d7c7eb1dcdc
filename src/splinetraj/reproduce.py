"""The reproduction job: every example of the paper, its 32 figures, a table and a report.

``splinetraj reproduce --out DIR`` calls :func:`run_reproduce`, which

1. computes the trajectories of Examples I-VIII (:func:`splinetraj.paper.build_example`),
2. their figures of merit (:func:`splinetraj.paper.example_table`) -> ``table.json``,
3. the paper's Figures 1-32 -> ``fig01.png`` ... ``fig32.png``,
4. and ``report.md``: definitions, modelling choices, the tables and, for each of
   the paper's conclusions, whether the numbers support it
   (:func:`splinetraj.paper.evaluate_claims`; nothing in the verdicts is
   written by hand).

A progress bar (tqdm, on stderr) shows the steps.
"""

from __future__ import annotations

import contextlib
import json
import os
import sys
import time
from pathlib import Path
from typing import Any

from . import __version__
from ._validation import fmt
from .exceptions import InputError
from .paper import (
    CITATION,
    EXAMPLE_NAMES,
    EXAMPLES,
    KNOTS,
    REPLAN_TIME,
    SIGNIFICANT,
    SLIGHT,
    ClaimResult,
    ExampleResult,
    build_example,
    evaluate_claims,
    example_table,
)

__all__ = ["run_reproduce", "FIGURE_COUNT"]

#: Figures written by a full run (the paper's Figures 1-32).
FIGURE_COUNT = 32

_DERIVATIVES = ("Position", "Velocity", "Acceleration", "Jerk")

#: Line styles by method (colours stay the same across all figures).
_STYLES: dict[str, dict[str, Any]] = {
    "cubic": {"color": "tab:blue"},
    "original": {"color": "0.45", "linestyle": "--", "linewidth": 1.4},
    "trig3": {"color": "tab:orange"},
    "trig4": {"color": "tab:green"},
    "trig3_optimal": {"color": "tab:red", "linestyle": ":"},
    "trig3_actual": {"color": "tab:purple", "linestyle": "-."},
    "trig4_actual": {"color": "tab:brown", "linestyle": "-."},
    "quintic": {"color": "tab:pink", "linestyle": "-."},
}


def run_reproduce(
    out_dir: str | os.PathLike[str],
    *,
    progress: bool = True,
    figures: bool = True,
) -> dict[str, Any]:
    """Reproduce the paper's examples into `out_dir`.

    Parameters
    ----------
    out_dir : path
        Directory for ``fig01.png`` .. ``fig32.png``, ``table.json`` and
        ``report.md`` (created if missing; existing files are overwritten).
    progress : bool
        Show a progress bar on stderr.
    figures : bool
        Write the figures (False: only the table and the report).

    Returns
    -------
    dict
        ``'out_dir'`` (str), ``'table'`` (``{example: {method: {figure: value}}}``,
        as in ``table.json``), ``'conclusions'`` (list of dicts with ``key``,
        ``source``, ``statement``, ``rule``, ``verdict``, ``holds``, ``checks``),
        ``'files'`` (paths written).

    Raises
    ------
    InputError
        `out_dir` exists and is not a directory.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:                     # doctest: +SKIP
    ...     res = run_reproduce(tmp, progress=False)
    ...     sorted(res["table"])[:2]
    ['I', 'II']
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputError(f"`out_dir` must be a directory; {str(out)!r} is a file")
    out.mkdir(parents=True, exist_ok=True)

    n_fig = FIGURE_COUNT if figures else 0
    total = 2 * len(EXAMPLE_NAMES) + n_fig + 2
    files: list[str] = []
    results: dict[str, ExampleResult] = {}
    table: dict[str, dict[str, dict[str, float]]] = {}
    with _Progress(total, progress) as bar:
        for name in EXAMPLE_NAMES:
            bar.step(f"Example {name}: trajectories")
            results[name] = build_example(name)
        for name, res in results.items():
            bar.step(f"Example {name}: figures of merit")
            table[name] = example_table(res)
        if figures:
            from .plotting import derivative_figure

            for name in EXAMPLE_NAMES:
                ex = EXAMPLES[name]
                trs = results[name].trajectories
                curves = [(ex.label(m), t) for m, t in trs.items()]
                styles = {ex.label(m): _STYLES[m] for m in trs}
                for d, fig_no in enumerate(ex.figures):
                    bar.step(f"Fig. {fig_no}")
                    path = derivative_figure(
                        curves, d, out / f"fig{fig_no:02d}.png",
                        title=f"Fig. {fig_no}. {_DERIVATIVES[d]}, Example {name}\n"
                        f"{ex.description}",
                        styles=styles,
                    )
                    files.append(str(path))
        bar.step("table.json")
        claims = evaluate_claims(table)
        table_path = out / "table.json"
        _write_text(table_path, json.dumps(table, indent=2) + "\n")
        files.append(str(table_path))
        bar.step("report.md")
        report_path = out / "report.md"
        _write_text(report_path, _report(table, claims, figures))
        files.append(str(report_path))
    return {
        "out_dir": str(out),
        "table": table,
        "conclusions": [_claim_dict(c) for c in claims],
        "files": files,
    }


# ----------------------------------------------------------------- progress
class _Progress:
    """The progress bar (tqdm, stderr): the current step and an estimate of the time left
    from the steps' own durations. Kernel compilation (only when the compiled extension
    is missing and numba compiles on first use, see splinetraj._compiled) is shown as
    "compiling kernels" and left out of the estimate, so that a first step that compiles
    for half a minute does not announce a half-hour run."""

    def __init__(self, total: int, enabled: bool) -> None:
        self.total = total
        self.enabled = enabled
        self.done = -1  # steps finished before the current one
        self.label = ""
        self.compiling = 0.0  # seconds spent compiling so far
        self._compile_start: float | None = None

    def __enter__(self) -> _Progress:
        from tqdm.auto import tqdm

        from ._compiled import watch_compilation

        self._bar = tqdm(
            total=self.total, desc="reproduce", unit="step", disable=not self.enabled,
            file=sys.stderr, leave=True, dynamic_ncols=True,
            bar_format="{desc}: {percentage:3.0f}%|{bar}| {n_fmt}/{total_fmt} "
                       "[{elapsed}{postfix}]",
        )
        self._t0 = time.perf_counter()
        self._watch = contextlib.ExitStack()
        self._watch.enter_context(watch_compilation(self._compile_started, self._compile_ended))
        return self

    def __exit__(self, *exc: object) -> None:
        self._watch.close()
        if exc[0] is None:
            self.step(None)
        self._bar.close()

    def step(self, label: str | None) -> None:
        """Finish the current step (if any) and start `label` (None: the last is done)."""
        if self.done >= 0:
            self._bar.update(1)
        self.done += 1
        if label is not None:
            self.label = label
            self._show()

    def _show(self, compiling: str | None = None) -> None:
        if compiling is not None:
            text = f"{self.label}: compiling kernels ({compiling}; first run only)"
        elif self.done == 0:
            text = self.label
        else:
            busy = time.perf_counter() - self._t0 - self.compiling
            left = busy / self.done * (self.total - self.done)
            text = f"{self.label}, about {left:.0f} s left"
        self._bar.set_postfix_str(text, refresh=True)

    def _compile_started(self, name: str) -> None:
        if self._compile_start is None:
            self._compile_start = time.perf_counter()
        self._show(compiling=name)

    def _compile_ended(self) -> None:
        if self._compile_start is not None:
            self.compiling += time.perf_counter() - self._compile_start
            self._compile_start = None


# ----------------------------------------------------------------- helpers
def _write_text(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)


def _claim_dict(c: ClaimResult) -> dict[str, Any]:
    return {
        "key": c.claim.key,
        "source": c.claim.source,
        "statement": c.claim.statement,
        "rule": c.claim.rule,
        "verdict": c.verdict,
        "holds": c.holds,
        "checks": [str(k) for k in c.checks],
        "note": c.note,
    }


_FOM_HEAD = (
    ("overshoot", "overshoot [deg]"),
    ("peak_velocity", "peak vel. [deg/s]"),
    ("peak_acceleration", "peak acc. [deg/s²]"),
    ("peak_jerk", "peak jerk [deg/s³]"),
    ("jerk_integral", "∫jerk² [deg²/s⁵]"),
    ("acceleration_integral", "∫acc² [deg²/s³]"),
)


def _markdown_table(rows: dict[str, dict[str, float]]) -> str:
    head = "| method | " + " | ".join(h for _, h in _FOM_HEAD) + " |"
    sep = "|---|" + "---:|" * len(_FOM_HEAD)
    lines = [head, sep]
    for method, vals in rows.items():
        lines.append(f"| {method} | " + " | ".join(fmt(vals[k], 5) for k, _ in _FOM_HEAD) + " |")
    return "\n".join(lines)


_DEFINITIONS = """\
All figures of merit are per joint (the examples have one joint), in degrees and
seconds, computed by `splinetraj.metrics`:

- **overshoot**: the largest distance by which the position leaves
  `[min(q_{i-1}, q_i), max(q_{i-1}, q_i)]` inside segment i (between consecutive via
  points), over all segments; 0 if it never does.
- **peak_velocity**, **peak_acceleration**, **peak_jerk**: the largest absolute value,
  each segment evaluated on its closed interval with its own formula, so one-sided
  values at knots count and a jump counts by its larger side. The jerk impulses of
  the cubic spline at the two ends (its acceleration jumps from 0 at rest) are not
  counted.
- **jerk_integral**, **acceleration_integral**: the integrals of the squared jerk and
  squared acceleration, by Gauss-Legendre quadrature per segment (exact for
  polynomials, converged to rounding for trigonometric segments).
- Extrema: 129 samples per segment, every sampled local maximum refined by bounded
  Brent search (accurate to far better than 1e-6 relative).
- For Examples V-VIII every figure of merit is taken over the modified window
  [2 s, 5 s] only.
"""


def _choices() -> str:
    q = ", ".join(f"{x:g}" for x in KNOTS)
    return f"""\
- Knots q = [{q}] deg; every trajectory starts and ends at rest (v_0 = v_n = 0).
  Trigonometric splines are rest-to-rest also in acceleration and jerk.
- `cubic`: the clamped cubic spline (eqs 1-3); its end accelerations are not zero.
- `trig4`: order-4 trigonometric spline (Definition 1, normalised by eq 7) whose
  interior knot velocities, accelerations and jerks minimise the integral of the
  squared jerk. Examples I, II, IV optimise with the intervals treated as equal
  (T_tot/n each); Example III and the `_actual` variants of IV with the actual
  intervals. The segments themselves always use the actual intervals. (The paper
  writes T_tot/(n-1), counting knots from 1; with n intervals and eq (7) the equal
  interval that keeps T_tot, and theta = pi/m, is T_tot/n, which is what we use.)
- `trig3`: order-3 segments with the velocities and accelerations of the order-4
  optimum (the paper's procedure); `trig3_optimal`: order 3 with its own optimum.
- V-VIII: `original` is the clamped cubic with h = [2, 1, 2, 3] s (knots at
  t = 0, 2, 3, 5, 8 s). The third knot (80 deg at 3 s) is replaced at
  now = {REPLAN_TIME:g} s by `replace_via_point`: two new segments over [2, 5] s take the
  kept cubic's velocity and acceleration (order 4: also its jerk; left limit at 2 s,
  right limit at 5 s); the free derivatives at the new knot minimise the squared
  jerk over the two segments. `trig3`/`trig4`: two trigonometric segments of order
  3/4, normalised by eq (7) as a trajectory of their own (n = 2, T_tot = 3 s).
  `quintic`: two quintic polynomials with the order-3 boundary data and the same
  min-jerk choice at the new knot. V and VII keep the new knot at 3 s; VI and VIII
  put it at 3.5 s (two 1.5 s intervals).
- Section 4 compares trigonometric segments with "two polynomials of the 5th order":
  `quintic` has the same boundary data as `trig3` (derivatives 0..2), so `trig3` vs
  `quintic` is the like-for-like comparison; `trig4` also matches the jerk.
- Words of degree in the paper are made numbers: "much lower" and "significantly
  reduced" mean by more than {100 * SIGNIFICANT:g} %; "slightly higher" means higher by
  less than {100 * SLIGHT:g} %. Other comparisons are strict (a tie is not "smaller").
- Figures: each example's methods on one plot per derivative; markers at the via
  points; segments drawn with their one-sided end values, so jumps appear as steps.
  The cubic's end impulses are not drawn.
"""


def _report(
    table: dict[str, dict[str, dict[str, float]]],
    claims: list[ClaimResult],
    figures: bool,
) -> str:
    out: list[str] = []
    out.append("# Reproduction of *Trajectory planning of robot manipulators by using "
               "algebraic and trigonometric splines*\n")
    out.append(f"The paper: {CITATION}.\n")
    out.append(f"Generated by `splinetraj reproduce` (splinetraj {__version__}). Every number "
               "and every verdict below is computed by this run; the verdicts apply the stated "
               "rule to the numbers of `table.json`.\n")
    out.append("## Verdicts\n")
    for c in claims:
        out.append(f"- **{c.verdict}**: {c.claim.statement} ({c.claim.source})")
    failed = [c for c in claims if not c.holds]
    out.append("")
    if failed:
        out.append(f"{len(failed)} of {len(claims)} conclusions of the paper do not hold "
                   "(fully) on these numbers: " + ", ".join(f"`{c.claim.key}`" for c in failed)
                   + ".\n")
    else:
        out.append(f"All {len(claims)} conclusions tested hold on these numbers.\n")
    out.append("## Figures of merit\n")
    out.append(_DEFINITIONS)
    out.append("## Modelling choices\n")
    out.append(_choices())
    out.append("## Tables\n")
    for name in EXAMPLE_NAMES:
        if name not in table:
            continue
        ex = EXAMPLES[name]
        h = ", ".join(f"{x:g}" for x in ex.intervals)
        figs = f"Figures {ex.figures[0]}-{ex.figures[-1]}"
        if figures:
            figs += ": " + ", ".join(f"[fig{n:02d}](fig{n:02d}.png)" for n in ex.figures)
        window = " Over the window [2 s, 5 s]." if ex.window else ""
        out.append(f"### Example {name}\n")
        where = "" if "h = [" in ex.description else f" (original cubic: h = [{h}] s)"
        out.append(f"{ex.description}{where}. {figs}.{window}\n")
        out.append(_markdown_table(table[name]) + "\n")
    out.append("## The paper's conclusions against the numbers\n")
    for c in claims:
        out.append(f"### {c.claim.source}: {c.verdict}\n")
        out.append(f"*Paper:* {c.claim.statement}\n")
        out.append(f"*Rule:* {c.claim.rule}.\n")
        out.append(f"*Result:* {c.n_hold} of {len(c.checks)} comparisons hold; "
                   f"the claim **{c.verdict}**.\n")
        for k in c.checks:
            out.append(f"- {k}")
        out.append("")
        if c.note:
            out.append(c.note + "\n")
    return "\n".join(out).rstrip() + "\n"
