"""The paper's Examples I-VIII and its conclusions, as data and functions (no plotting).

The paper: A. Visioli, "Trajectory planning of robot manipulators by using algebraic
and trigonometric splines", Robotica, 2000 (:data:`CITATION`).

Section 3 of the paper compares cubic and trigonometric splines through the
knots ``q = [120, 60, 80, 120, 0]`` degrees with four choices of the intervals
(Examples I-IV); Section 5 replaces the third knot of a cubic spline during the
motion (Examples V-VIII). :func:`build_example` computes every trajectory of
an example, :func:`example_table` its figures of merit, and :data:`CLAIMS`
encodes each conclusion of the paper as a rule over those numbers, so that
:func:`evaluate_claims` says, from the numbers, whether the paper's claim
holds. Nothing here is a hand-written verdict.

Degrees and seconds throughout; every spline starts and ends at rest
(``v_0 = v_n = 0``; trigonometric splines also with zero acceleration and jerk).
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from .cubic import cubic_spline
from .exceptions import InputError, OvershootWarning
from .metrics import FIGURES_OF_MERIT, figures_of_merit
from .trajectory import Trajectory

__all__ = [
    "CITATION",
    "KNOTS",
    "REPLAN_TIME",
    "EXAMPLES",
    "EXAMPLE_NAMES",
    "METHOD_LABELS",
    "REPLACEMENT_LABELS",
    "Example",
    "ExampleResult",
    "Claim",
    "Check",
    "ClaimResult",
    "CLAIMS",
    "SIGNIFICANT",
    "SLIGHT",
    "build_example",
    "example_table",
    "evaluate_claims",
]

#: The paper, as the report and the docs cite it. The paper's text that the project
#: works from carries only the title; author, journal and year are those of issue 17.
#: Volume and pages are left out: no source at hand confirms them.
CITATION = (
    'A. Visioli, "Trajectory planning of robot manipulators by using algebraic and '
    'trigonometric splines", *Robotica*, 2000'
)

#: Knot positions of every example, degrees (Section 3).
KNOTS = (120.0, 60.0, 80.0, 120.0, 0.0)

#: Time (s) at which the knot replacement of Examples V-VIII is commanded: during the
#: first segment, before the robot reaches the window [2, 5] s.
REPLAN_TIME = 1.0

#: Legend text of each method of the comparison examples (I-IV).
METHOD_LABELS = MappingProxyType(
    {
        "cubic": "cubic",
        "trig3": "trig3 (order 3, v/a of the order-4 optimum)",
        "trig4": "trig4 (order 4, min jerk)",
        "trig3_optimal": "trig3_optimal (order 3, own min jerk)",
        "trig3_actual": "trig3_actual (optimised with actual h)",
        "trig4_actual": "trig4_actual (optimised with actual h)",
    }
)

#: Legend text of each method of the replacement examples (V-VIII).
REPLACEMENT_LABELS = MappingProxyType(
    {
        "original": "original (cubic)",
        "trig3": "trig3 (two order-3 trig. segments)",
        "trig4": "trig4 (two order-4 trig. segments)",
        "quintic": "quintic (two quintics)",
    }
)


@dataclass(frozen=True)
class Example:
    """One example of the paper.

    Attributes
    ----------
    name : str
        Roman numeral, ``'I'`` .. ``'VIII'``.
    kind : {'comparison', 'replacement'}
        Section 3 (methods through the same knots) or Section 5 (knot replaced).
    intervals : tuple of float
        ``h_i`` in seconds.
    methods : tuple of str
        Names of the trajectories computed (keys of the table).
    figures : tuple of int
        Paper figure numbers for position, velocity, acceleration, jerk.
    optimize_with : {'equal', 'actual'}
        Comparison examples: which intervals the min-jerk knot optimisation uses.
    new_position : float
        Replacement examples: new value of the third knot (degrees).
    equalize : bool
        Replacement examples: the two new intervals are made equal (1.5 s each).
    description : str
    """

    name: str
    kind: str
    intervals: tuple[float, ...]
    methods: tuple[str, ...]
    figures: tuple[int, int, int, int]
    description: str
    optimize_with: str = "equal"
    new_position: float | None = None
    equalize: bool = False

    @property
    def times(self) -> tuple[float, ...]:
        """Knot times ``t_0 = 0, t_i = t_{i-1} + h_i`` (s)."""
        return tuple(float(t) for t in np.concatenate([[0.0], np.cumsum(self.intervals)]))

    def label(self, method: str) -> str:
        """Legend text of `method` in this example's figures."""
        labels = METHOD_LABELS if self.kind == "comparison" else REPLACEMENT_LABELS
        return labels[method]

    @property
    def window(self) -> tuple[float, float] | None:
        """Time window of the figures of merit: the modified part [t_1, t_3] for V-VIII."""
        if self.kind != "replacement":
            return None
        t = self.times
        return (t[1], t[3])


_CMP = ("cubic", "trig3", "trig4", "trig3_optimal")
_REP = ("original", "trig3", "trig4", "quintic")
_H_REPLACE = (2.0, 1.0, 2.0, 3.0)


def _figs(k: int) -> tuple[int, int, int, int]:
    return (4 * k + 1, 4 * k + 2, 4 * k + 3, 4 * k + 4)


#: The eight examples, by name.
EXAMPLES: Mapping[str, Example] = MappingProxyType(
    {
        "I": Example("I", "comparison", (2.0, 2.0, 2.0, 2.0), _CMP, _figs(0),
                     "equal intervals h = [2, 2, 2, 2] s"),
        "II": Example("II", "comparison", (1.0, 3.0, 5.0, 1.0), _CMP, _figs(1),
                      "h = [1, 3, 5, 1] s; knot derivatives optimised as if the "
                      "intervals were equal", optimize_with="equal"),
        "III": Example("III", "comparison", (1.0, 3.0, 5.0, 1.0), _CMP, _figs(2),
                       "h = [1, 3, 5, 1] s; knot derivatives optimised with the actual "
                       "intervals", optimize_with="actual"),
        "IV": Example("IV", "comparison", (3.0, 1.0, 2.0, 6.0),
                      _CMP + ("trig3_actual", "trig4_actual"), _figs(3),
                      "h = [3, 1, 2, 6] s (proportional to the displacements); "
                      "optimised with equal h",
                      optimize_with="equal"),
        "V": Example("V", "replacement", _H_REPLACE, _REP, _figs(4),
                     "third knot 80 -> 100 deg, new knot kept at t = 3 s",
                     new_position=100.0, equalize=False),
        "VI": Example("VI", "replacement", _H_REPLACE, _REP, _figs(5),
                      "third knot 80 -> 100 deg, new intervals equalised (knot at 3.5 s)",
                      new_position=100.0, equalize=True),
        "VII": Example("VII", "replacement", _H_REPLACE, _REP, _figs(6),
                       "third knot 80 -> 180 deg, new knot kept at t = 3 s",
                       new_position=180.0, equalize=False),
        "VIII": Example("VIII", "replacement", _H_REPLACE, _REP, _figs(7),
                        "third knot 80 -> 180 deg, new intervals equalised (knot at 3.5 s)",
                        new_position=180.0, equalize=True),
    }
)

#: Example names in the paper's order.
EXAMPLE_NAMES = tuple(EXAMPLES)


@dataclass(frozen=True)
class ExampleResult:
    """The trajectories of one example, by method name (in the example's order)."""

    example: Example
    trajectories: Mapping[str, Trajectory]

    @property
    def window(self) -> tuple[float, float] | None:
        return self.example.window


def _example(name: str) -> Example:
    if not isinstance(name, str) or name not in EXAMPLES:
        raise InputError(f"`name` must be one of {', '.join(EXAMPLE_NAMES)}; got {name!r}")
    return EXAMPLES[name]


def build_example(name: str) -> ExampleResult:
    """Compute every trajectory of Example `name`.

    Parameters
    ----------
    name : str
        ``'I'`` .. ``'VIII'``.

    Returns
    -------
    ExampleResult
        ``trajectories[method]`` for every method of ``EXAMPLES[name].methods``.

    Raises
    ------
    InputError
        Unknown `name`.

    Notes
    -----
    Comparison examples (I-IV): ``cubic`` is the clamped cubic (eqs 1-3);
    ``trig4`` the order-4 trigonometric spline whose knot velocities,
    accelerations and jerks minimise the integral of the squared jerk (Section
    2.3) with the example's choice of intervals for the optimisation; ``trig3``
    the order-3 spline with the velocities and accelerations of that order-4
    optimum (the paper's procedure); ``trig3_optimal`` the order-3 spline with
    its own optimum. Replacement examples (V-VIII): ``original`` is the cubic with
    h = [2, 1, 2, 3] s; the third knot is replaced at ``now = REPLAN_TIME`` by
    :func:`splinetraj.replace_via_point` with two trigonometric segments of order
    3 or 4 (``trig3``, ``trig4``) or two quintics (``quintic``, the order-3
    boundary data).

    Examples
    --------
    >>> res = build_example("I")
    >>> list(res.trajectories)
    ['cubic', 'trig3', 'trig4', 'trig3_optimal']
    """
    ex = _example(name)
    t = np.array(ex.times)
    q = np.array(KNOTS)
    out: dict[str, Trajectory] = {}
    if ex.kind == "comparison":
        from .trig import trig_spline

        for method in ex.methods:
            if method == "cubic":
                out[method] = cubic_spline(t, q)
                continue
            opt = "actual" if method.endswith("_actual") else ex.optimize_with
            with warnings.catch_warnings():
                # Example III reproduces the paper's overshoot on purpose ('actual' on
                # [1, 3, 5, 1] s: 500 deg), which trig_spline would warn about.
                warnings.simplefilter("ignore", OvershootWarning)
                if method.startswith("trig4"):
                    out[method] = trig_spline(t, q, order=4, optimize_with=opt)
                elif method == "trig3_optimal":
                    out[method] = trig_spline(t, q, order=3, optimize_with=opt)
                else:  # trig3, trig3_actual: order 3 with the order-4 optimum's v and a
                    out[method] = trig_spline(t, q, order=3, optimize_with=opt,
                                              optimize_order=4)
    else:
        from .online import replace_via_point

        original = cubic_spline(t, q)
        if ex.new_position is None:  # every replacement example in EXAMPLES sets it
            raise InputError(f"replacement example {ex.name!r} has no `new_position`")
        new = float(ex.new_position)
        for method in ex.methods:
            if method == "original":
                out[method] = original
            elif method == "quintic":
                out[method] = replace_via_point(
                    original, 2, new, now=REPLAN_TIME, order=3, equalize=ex.equalize,
                    method="quintic",
                )
            else:
                out[method] = replace_via_point(
                    original, 2, new, now=REPLAN_TIME, order=int(method[-1]),
                    equalize=ex.equalize, method="trig",
                )
    return ExampleResult(ex, MappingProxyType(out))


def example_table(result: ExampleResult) -> dict[str, dict[str, float]]:
    """Figures of merit of every method of an example: ``{method: {name: value}}``.

    For V-VIII they are taken over the modified window [2, 5] s. Values are
    plain floats (the examples have one joint).
    """
    table: dict[str, dict[str, float]] = {}
    for method, traj in result.trajectories.items():
        fom = figures_of_merit(traj, window=result.window)
        table[method] = {k: float(np.asarray(fom[k]).reshape(-1)[0]) for k in FIGURES_OF_MERIT}
    return table


# ------------------------------------------------------------------ claims
Table = Mapping[str, Mapping[str, Mapping[str, float]]]


@dataclass(frozen=True)
class Check:
    """One comparison of two numbers of the table.

    ``holds`` is ``lhs < rhs`` (``relation='<'``) or ``lhs > rhs`` (``'>'``).
    """

    example: str
    metric: str
    lhs: str  # "example/method"
    relation: str
    rhs: str
    lhs_value: float
    rhs_value: float

    @property
    def holds(self) -> bool:
        if self.relation == "<":
            return self.lhs_value < self.rhs_value
        return self.lhs_value > self.rhs_value

    def __str__(self) -> str:
        mark = "yes" if self.holds else "NO"
        return (
            f"{self.metric}: {self.lhs} {self.lhs_value:.4g} {self.relation} "
            f"{self.rhs} {self.rhs_value:.4g} -> {mark}"
        )


def _cmp(
    table: Table,
    metric: str,
    a: tuple[str, str],
    rel: str,
    b: tuple[str, str],
    factor: float = 1.0,
) -> Check:
    """``table[a][metric] rel factor * table[b][metric]``."""
    rhs = f"{b[0]}.{b[1]}"
    return Check(
        example=a[0] if a[0] == b[0] else f"{a[0]}/{b[0]}",
        metric=metric,
        lhs=f"{a[0]}.{a[1]}",
        relation=rel,
        rhs=rhs if factor == 1.0 else f"{factor:g} x {rhs}",
        lhs_value=float(table[a[0]][a[1]][metric]),
        rhs_value=factor * float(table[b[0]][b[1]][metric]),
    )


#: A difference the paper calls "much lower" / "significantly reduced" must exceed this
#: fraction; "slightly higher" must stay below :data:`SLIGHT`.
SIGNIFICANT = 0.10
SLIGHT = 0.20


@dataclass(frozen=True)
class Claim:
    """A conclusion of the paper and the rule by which the numbers test it.

    ``checks(table)`` returns the comparisons; the claim holds when all of them
    hold (``mode='all'``), or, for claims of the form "it cannot be said a priori
    which is better" (``mode='mixed'``), when some hold and some do not.
    """

    key: str
    source: str
    statement: str
    rule: str
    examples: tuple[str, ...]
    checks: Callable[[Table], list[Check]] = field(repr=False)
    mode: str = "all"
    extra: Callable[[Table], str] | None = field(default=None, repr=False)


@dataclass(frozen=True)
class ClaimResult:
    claim: Claim
    checks: tuple[Check, ...]
    note: str = ""

    @property
    def n_hold(self) -> int:
        return sum(c.holds for c in self.checks)

    @property
    def verdict(self) -> str:
        """``'holds'``, ``'does not hold'`` or ``'holds in part (k of n checks)'``.

        Derived from the checks only (see :class:`Claim` for the modes).
        """
        n, k = len(self.checks), self.n_hold
        if self.claim.mode == "mixed":
            return "holds" if 0 < k < n else "does not hold"
        if k == n:
            return "holds"
        if k == 0:
            return "does not hold"
        return f"holds in part ({k} of {n} checks)"

    @property
    def holds(self) -> bool:
        return self.verdict == "holds"


def _equal_vs_actual(t: Table) -> list[Check]:
    out = []
    for m in ("trig3", "trig4"):
        out.append(_cmp(t, "overshoot", ("II", m), "<", ("III", m)))
    for m in ("trig3", "trig4"):
        out.append(_cmp(t, "overshoot", ("IV", m), "<", ("IV", f"{m}_actual")))
    return out


def _regular_times_cubic(t: Table) -> list[Check]:
    out = []
    for ex in ("I", "IV"):
        for metric in ("overshoot", "peak_acceleration"):
            for m in ("trig3", "trig4"):
                out.append(_cmp(t, metric, (ex, "cubic"), "<", (ex, m)))
    return out


def _irregular_times_trig(t: Table) -> list[Check]:
    out = []
    for m in ("trig3", "trig4"):
        out.append(_cmp(t, "overshoot", ("II", m), "<", ("II", "cubic")))
    for metric in ("peak_acceleration", "peak_jerk"):
        for m in ("trig3", "trig4"):
            out.append(_cmp(t, metric, ("II", m), ">", ("II", "cubic")))
    return out


def _trig4_best_position_ii(t: Table) -> list[Check]:
    return [
        _cmp(t, "overshoot", ("II", "trig4"), "<", ("II", "trig3")),
        _cmp(t, "overshoot", ("II", "trig4"), "<", ("II", "cubic")),
    ]


def _no_a_priori_order(t: Table) -> list[Check]:
    return [
        _cmp(t, "overshoot", (e, "trig3"), "<", (e, "trig4")) for e in ("I", "II", "III", "IV")
    ]


def _order_winners(t: Table) -> str:
    rows = []
    for metric in FIGURES_OF_MERIT:
        w = []
        for e in ("I", "II", "III", "IV"):
            a, b = t[e]["trig3"][metric], t[e]["trig4"][metric]
            w.append(f"{e}: {'trig3' if a < b else 'trig4' if b < a else 'tie'}")
        rows.append(f"{metric} ({', '.join(w)})")
    return "Smaller value by figure of merit: " + "; ".join(rows) + "."


def _equalize_effort(t: Table) -> list[Check]:
    out = []
    for metric in ("peak_acceleration", "acceleration_integral"):
        for eq, un in (("VI", "V"), ("VIII", "VII")):
            for m in ("trig3", "trig4"):
                out.append(_cmp(t, metric, (eq, m), "<", (un, m), 1.0 - SIGNIFICANT))
    return out


def _order4_higher_accel(t: Table) -> list[Check]:
    out = []
    for e in ("V", "VI", "VII", "VIII"):
        out.append(_cmp(t, "peak_acceleration", (e, "trig4"), ">", (e, "trig3")))
        out.append(_cmp(t, "peak_acceleration", (e, "trig4"), "<", (e, "trig3"), 1.0 + SLIGHT))
    return out


def _relative_accel(t: Table) -> str:
    parts = []
    for e in ("V", "VI", "VII", "VIII"):
        a3, a4 = t[e]["trig3"]["peak_acceleration"], t[e]["trig4"]["peak_acceleration"]
        parts.append(f"{e}: {100.0 * (a4 - a3) / a3:+.1f} %")
    return "Peak acceleration of trig4 relative to trig3: " + ", ".join(parts) + "."


def _trig_vs_quintic(t: Table) -> list[Check]:
    out = []
    for e in ("V", "VI", "VII", "VIII"):
        for m in ("trig3", "trig4"):
            out.append(_cmp(t, "overshoot", (e, m), "<", (e, "quintic"), 1.0 - SIGNIFICANT))
    return out


def _relative_overshoot(t: Table) -> str:
    parts = []
    for e in ("V", "VI", "VII", "VIII"):
        q5 = t[e]["quintic"]["overshoot"]
        for m in ("trig3", "trig4"):
            rel = (t[e][m]["overshoot"] - q5) / q5 if q5 > 0 else float("nan")
            parts.append(f"{e} {m}: {100.0 * rel:+.1f} %")
    return "Overshoot relative to the two quintics: " + ", ".join(parts) + "."


#: The paper's conclusions, each with the rule that tests it.
CLAIMS: tuple[Claim, ...] = (
    Claim(
        "equal_intervals_for_optimisation", "Section 3, conclusion 1",
        "For trigonometric splines the min-jerk knot optimisation should treat the "
        "spline times as equal, disregarding their actual values.",
        "overshoot with equal-interval optimisation < overshoot with actual intervals, "
        "for trig3 and trig4, in II vs III and in IV (trigN vs trigN_actual)",
        ("II", "III", "IV"), _equal_vs_actual,
    ),
    Claim(
        "regular_times_keep_cubic", "Section 3, conclusion 2 (and Examples I, IV)",
        "With regular spline times (equal, or proportional to the displacements) it is "
        "not worth leaving the cubic splines; cubic splines outperform the "
        "trigonometric ones.",
        "in I and in IV: cubic overshoot < trig3's and trig4's, and cubic peak "
        "acceleration < trig3's and trig4's",
        ("I", "IV"), _regular_times_cubic,
    ),
    Claim(
        "irregular_times_trig_smaller_overshoot", "Section 3, conclusion 3 (Example II)",
        "When the spline times are unrelated to the knots, trigonometric splines give "
        "smaller overshoots but larger accelerations and jerks.",
        "in II: trig3 and trig4 overshoot < cubic's; trig3 and trig4 peak acceleration "
        "and peak jerk > cubic's",
        ("II",), _irregular_times_trig,
    ),
    Claim(
        "trig4_best_position_ii", "Section 3, text on Fig. 5",
        "In Example II the best position function is the fourth-order trigonometric "
        "spline.",
        "in II: trig4 overshoot < trig3's and < cubic's",
        ("II",), _trig4_best_position_ii,
    ),
    Claim(
        "no_a_priori_order", "Section 3, conclusion 4",
        "It cannot be said a priori whether third- or fourth-order trigonometric "
        "splines are better.",
        "over I-IV, trig3 overshoot < trig4 overshoot in some examples but not in all "
        "(neither order wins everywhere)",
        ("I", "II", "III", "IV"), _no_a_priori_order, mode="mixed", extra=_order_winners,
    ),
    Claim(
        "equalize_lowers_effort", "Section 5",
        "Equalising the two new spline times gives a much lower actuator effort.",
        "'much lower' = lower by more than 10 %: peak acceleration and integral of "
        "squared acceleration over [2, 5] s, VI < 0.9 x V and VIII < 0.9 x VII, for trig3 "
        "and trig4",
        ("V", "VI", "VII", "VIII"), _equalize_effort,
    ),
    Claim(
        "order4_higher_peak_acceleration", "Section 5",
        "Fourth-order trigonometric segments generally give a slightly higher maximum "
        "acceleration than third-order ones.",
        "'slightly higher' = higher, by less than 20 %: trig3 < trig4 < 1.2 x trig3 "
        "in peak acceleration, in each of V-VIII",
        ("V", "VI", "VII", "VIII"), _order4_higher_accel, extra=_relative_accel,
    ),
    Claim(
        "trig_overshoots_less_than_quintics", "Section 4",
        "Connecting the knots with trigonometric segments avoids the large overshoots of "
        "two fifth-order polynomials (the abstract: overshoots are significantly reduced).",
        "'significantly smaller' = smaller by more than 10 %: overshoot over [2, 5] s, "
        "trig3 < 0.9 x quintic and trig4 < 0.9 x quintic, in each of V-VIII",
        ("V", "VI", "VII", "VIII"), _trig_vs_quintic, extra=_relative_overshoot,
    ),
)


def evaluate_claims(table: Table) -> list[ClaimResult]:
    """Test every claim of :data:`CLAIMS` whose examples are all in `table`.

    Parameters
    ----------
    table : mapping example -> method -> figure of merit -> value
        As built from :func:`example_table`.

    Returns
    -------
    list of ClaimResult
        In the order of :data:`CLAIMS`; claims needing a missing example are skipped.
    """
    out = []
    for claim in CLAIMS:
        if not all(e in table for e in claim.examples):
            continue
        checks = tuple(claim.checks(table))
        note = claim.extra(table) if claim.extra else ""
        out.append(ClaimResult(claim, checks, note))
    return out
