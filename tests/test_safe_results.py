"""Producers and transformations never return non-finite data, and a trajectory's
``info`` is deeply read-only (issue 16).

Extreme but finite knot data (intervals 1e-320..1e300 s, positions up to 1e300), factors
and limits beyond double precision: a named error (``IllConditionedError`` or another
``InputError``) or a trajectory whose position..jerk are finite at every knot, never
the NaN trajectory that passed the checks before. The other fuzz suites: saved files
(tests/test_untrusted_files.py), option values (tests/test_cli_options.py), query
arguments (tests/test_query_validation.py), units (tests/limits/test_units.py); run
them all with ``python -m pytest tests/test_safe_results.py tests/test_untrusted_files.py
tests/test_cli_options.py tests/test_query_validation.py tests/limits/test_units.py -q``.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from splinetraj import (
    Limits,
    Trajectory,
    check_limits,
    cubic_spline,
    replace_via_point,
    scale_to_limits,
    trig_spline,
)
from splinetraj._frozen import MAX_INFO_DEPTH, FrozenDict, FrozenList, frozen
from splinetraj.exceptions import IllConditionedError, InputError

T = [0.0, 1.0, 2.5, 3.0, 4.0]
Q2 = [[0.0, 10.0], [1.0, 12.0], [0.5, 8.0], [2.0, 9.0], [1.0, 10.0]]


@pytest.mark.parametrize("make", [
    lambda: cubic_spline(T, Q2), lambda: trig_spline(T, Q2),
    lambda: replace_via_point(cubic_spline(T, Q2), 2, [1.0, 11.0], now=0.5).time_scaled(1.5),
    lambda: Trajectory.from_json(cubic_spline(T, Q2).to_json()),
], ids=["cubic", "trig", "replanned-scaled", "loaded"])
def test_info_is_deeply_read_only(make: Any) -> None:
    """`traj.info` of an immutable trajectory: no mapping, list or array in it can be
    changed (issue 16: `info['options']` was a mutable dict)."""
    info = make().info
    with pytest.raises(TypeError):
        info["new"] = 1  # type: ignore[index]
    for value in info.values():
        if isinstance(value, dict):
            with pytest.raises(TypeError):
                value["x"] = 1
            with pytest.raises(TypeError):
                value.update(x=1)
        elif isinstance(value, list):
            with pytest.raises(TypeError):
                value.append(1)
        elif isinstance(value, np.ndarray):
            assert not value.flags.writeable


def test_info_options_are_frozen_lists() -> None:
    info = cubic_spline(T, Q2).info
    with pytest.raises(TypeError):
        info["options"]["start_velocity"] = [1.0]  # type: ignore[index]
    with pytest.raises(TypeError):
        info["options"]["start_velocity"].append(1.0)
    with pytest.raises(ValueError):
        info["knot_velocities"][0, 0] = 1.0
    assert json.loads(json.dumps(dict(info["options"]))) == dict(info["options"])


def _reference_frozen(value: Any, depth: int = 0) -> Any:
    """What `frozen` promises, written plainly: the same data with every list a
    FrozenList and every dict a FrozenDict; a container nested deeper than
    MAX_INFO_DEPTH refused."""
    if isinstance(value, (dict, list)):
        if depth > MAX_INFO_DEPTH:
            raise InputError("too deep")
        if isinstance(value, dict):
            return FrozenDict({k: _reference_frozen(v, depth + 1) for k, v in value.items()})
        return FrozenList([_reference_frozen(v, depth + 1) for v in value])
    return value


_LEAVES = st.one_of(st.none(), st.booleans(), st.integers(), st.floats(allow_nan=False),
                    st.text(max_size=3))
_TREES = st.recursive(_LEAVES, lambda kids: st.one_of(
    st.lists(kids, max_size=3), st.dictionaries(st.text(max_size=2), kids, max_size=3)
), max_leaves=12)


def _wrap(value: Any, levels: int, key: str | None) -> Any:
    for _ in range(levels):
        value = [value] if key is None else {key: value}
    return value


def _kinds(value: Any) -> Any:
    if isinstance(value, dict):
        return (type(value), {k: _kinds(v) for k, v in value.items()})
    if isinstance(value, list):
        return (type(value), [_kinds(v) for v in value])
    return type(value)


@settings(max_examples=300, deadline=None)
@given(tree=_TREES, levels=st.integers(0, MAX_INFO_DEPTH + 2),
       key=st.one_of(st.none(), st.just("k")))
@example(tree=[[1.0]], levels=MAX_INFO_DEPTH - 1, key="k")  # a table's rows at the limit
@example(tree=[[1.0]], levels=MAX_INFO_DEPTH, key="k")  # ... and one level beyond it
@example(tree=[[1.0]], levels=MAX_INFO_DEPTH, key=None)
@example(tree=[1.0], levels=MAX_INFO_DEPTH + 1, key="k")
def test_frozen_matches_its_reference(tree: Any, levels: int, key: str | None) -> None:
    """`frozen`'s fast paths (leaves, lists of leaves and tables of them inline) give what
    the plain recursive rule gives, types included, and refuse exactly what it refuses,
    near the depth limit too."""
    value = _wrap(tree, levels, key)
    try:
        want = _reference_frozen(value)
    except InputError:
        with pytest.raises(InputError, match="nested deeper than"):
            frozen(value)
        return
    got = frozen(value)
    assert got == want
    assert _kinds(got) == _kinds(want)


def test_frozen_names_the_path_of_a_too_deep_value() -> None:
    deep = _wrap([[1.0]], MAX_INFO_DEPTH, None)
    with pytest.raises(InputError, match=r"`info\['options'\]\[0\]\[0\]"):
        frozen({"options": deep})


@settings(max_examples=100, deadline=None)
@given(exp_h=st.floats(-320, 300), scale_q=st.floats(-300, 300), n=st.integers(1, 5),
       method=st.sampled_from(["cubic", "quintic", "trig"]))
def test_producers_refuse_or_give_finite(exp_h: float, scale_q: float, n: int, method: str) -> None:
    """Extreme but finite inputs (intervals 1e-320..1e300 s, positions up to 1e300):
    a named error, or a trajectory whose position..jerk are finite at every knot."""
    rng = np.random.default_rng(n)
    t = np.concatenate([[0.0], np.cumsum(rng.uniform(0.5, 2.0, n))]) * 10.0**exp_h
    q = rng.standard_normal(n + 1) * 10.0**scale_q
    try:
        if method == "cubic":
            traj = cubic_spline(t, q)
        elif method == "quintic":
            traj = cubic_spline(t, q, start_acceleration=0.0, end_acceleration=0.0)
        else:
            traj = trig_spline(t, q)
    except (InputError, IllConditionedError):
        return
    for r in range(4):
        assert np.all(np.isfinite(traj.evaluate(traj.breakpoints, r)))


@pytest.mark.parametrize("call", [
    lambda: cubic_spline(np.arange(5) * 1e-103, [0.0, 1.0, 0.0, 1.0, 0.0]),  # the case
    lambda: cubic_spline(np.arange(3) * 1e-200, [0.0, 1.0, 0.0], start_acceleration=0.0,
                         end_acceleration=0.0),
    lambda: cubic_spline(T, Q2).time_scaled(1e-300),  # the case
    lambda: cubic_spline(T, Q2).time_scaled(1e308),
    lambda: trig_spline(T, Q2).time_scaled(1e-300),
    lambda: scale_to_limits(cubic_spline(T, Q2), Limits(max_velocity=1e300,
                                                        max_acceleration=1e300), shrink=True),
    lambda: Trajectory.from_polynomials([0.0, 1e300], [[0.0, 0.0, 0.0, 1e300]]),
    lambda: cubic_spline(T, Q2).splice(
        __import__("splinetraj").segments.PolynomialBlock([[[0.0, 0.0], [1e308, 1e308], [1e308, 1e308]]]),
        [0.0, 1.0], shift=0.0),
], ids=["cubic-1e-103", "quintic-1e-200", "time_scaled-1e-300", "time_scaled-1e308",
        "trig-time_scaled-1e-300", "scale-1e300", "from_polynomials", "splice"])
def test_non_finite_results_are_refused(call: Any) -> None:
    """Producers and transformations whose result would overflow double precision raise
    a named error (IllConditionedError or another InputError) instead of returning NaN
    that passed the checks before issue 16."""
    with pytest.raises(InputError, match=r"overflow|non-finite|vanish|double precision|1e300"):
        call()


def test_scale_to_limits_1e300_is_a_no_op_without_shrink() -> None:
    """Without shrink (the default) huge limits leave the trajectory as planned: finite."""
    traj = cubic_spline(T, Q2)
    out = scale_to_limits(traj, Limits(max_velocity=1e300, max_acceleration=1e300))
    assert out.duration == traj.duration
    assert check_limits(out, Limits(max_velocity=1e300)).ok


@pytest.mark.parametrize("text", [5, None, ["{}"]], ids=["int", "none", "list"])
def test_from_json_refuses_non_text(text: Any) -> None:
    with pytest.raises(InputError, match=r"`text` must be a JSON string"):
        Trajectory.from_json(text)


def test_check_limits_on_a_vanishing_segment() -> None:
    """A segment of 1e-169 s (a replanned window starting just after a breakpoint, found
    by tests/online/test_replanner.py's random requests): h**3 underflows, and the
    extremes computed in unit local time divided 0 by 0 (NaN, a violation). They are
    evaluated in local time itself there: finite, and the check passes."""
    c = [[0.0, 1.0, 0.5, 0.1], [1e-169, 1.0, 0.5, 0.1]]
    traj = Trajectory.from_polynomials([0.0, 1e-169, 1.0], c)
    report = check_limits(traj, Limits(max_velocity=10.0, max_acceleration=10.0, max_jerk=10.0))
    assert report.ok
    for e in report.extremes.values():
        assert np.all(np.isfinite(e.max_value)) and np.all(np.isfinite(e.min_value))
    np.testing.assert_allclose(report.extremes["jerk"].max_value[:, 0], [0.6, 0.6], rtol=1e-15)
