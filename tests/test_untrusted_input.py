"""Saved trajectories are untrusted input; producers never return non-finite data
(issue 16): a fuzz-style suite.

Each malformed value or file must raise the named error (an ``InputError``, usually a
``FileFormatError`` naming the field) or make the CLI exit 1/2 with one ``Error:``
line, never a traceback, never an "internal error", and never leave NaN or an
infinity in an output. The named cases are the issue's list plus their neighbours;
the hypothesis properties mutate a valid saved trajectory (cubic, trigonometric,
replanned) one field or element at a time, and feed the producers extreme but finite
knot data. Via-point and limits files, option values and query arguments are fuzzed
in tests/test_untrusted_files.py, tests/test_cli_options.py and
tests/test_query_validation.py.

Run them all: ``python -m pytest tests/test_untrusted_input.py tests/test_untrusted_files.py
tests/test_cli_options.py tests/test_query_validation.py tests/limits/test_units.py -q``.
"""

from __future__ import annotations

import copy
import json
import math
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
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
from splinetraj.cli import main
from splinetraj.exceptions import FileFormatError, IllConditionedError, InputError

T = [0.0, 1.0, 2.5, 3.0, 4.0]
Q2 = [[0.0, 10.0], [1.0, 12.0], [0.5, 8.0], [2.0, 9.0], [1.0, 10.0]]
HUGE = int("9" * 400)  # the 400-digit integer


def _saved(kind: str = "cubic") -> dict[str, Any]:
    if kind == "cubic":
        traj = cubic_spline(T, Q2, unit="deg", joint_names=["a", "b"])
    elif kind == "trig":
        traj = trig_spline(T, Q2, unit="deg", joint_names=["a", "b"])
    else:  # replanned: several blocks
        traj = replace_via_point(cubic_spline(T, Q2, unit="deg"), 2, [1.0, 11.0], now=0.5)
    return traj.to_dict()


def run(capsys: pytest.CaptureFixture[str], *args: object) -> tuple[int, str, str]:
    rc = main([str(a) for a in args])
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err, err
    assert "internal error" not in err, err
    assert rc in (0, 1, 2)
    if rc:
        assert err.startswith(("Error", "Usage")), err
    return rc, out, err


def _no_nonfinite_in(path: Path) -> None:
    """No NaN or infinity written (as Python, JSON or YAML spell them)."""
    bad = re.search(r"(?<![a-z])(nan|inf|infinity|\.nan|\.inf)(?![a-z])", path.read_text().lower())
    assert bad is None, f"{bad.group(0) if bad else ''} in {path.name}"


# ====================================================== saved trajectories
def _set(d: dict[str, Any], path: tuple[Any, ...], value: Any) -> dict[str, Any]:
    out = copy.deepcopy(d)
    node: Any = out
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return out


def _nested(depth: int) -> Any:
    x: Any = 1.0
    for _ in range(depth):
        x = [x]
    return x


#: (name, saved kind, field path, value, what the error names)
SAVED_CASES: list[tuple[str, str, tuple[Any, ...], Any, str]] = [
    ("nan-coefficient", "cubic", ("blocks", 0, "coefficients", 1, 2, 0), math.nan,
     r"blocks\[0\].*coefficients\[1\]\[2\]\[0\]`: non-finite value nan"),
    ("inf-breakpoint", "cubic", ("breakpoints", 2), math.inf, r"breakpoints\[2\]`: non-finite"),
    ("blocks-null", "cubic", ("blocks",), None, r"field `blocks`: expected a non-empty list"),
    ("blocks-int", "cubic", ("blocks",), 3, r"field `blocks`: expected a non-empty list"),
    ("blocks-empty", "cubic", ("blocks",), [], r"field `blocks`: expected a non-empty list"),
    ("block-null", "cubic", ("blocks", 0), None, r"field `blocks\[0\].kind` is unknown"),
    ("block-kind", "cubic", ("blocks", 0, "kind"), "spline", r"`blocks\[0\].kind` is unknown"),
    ("block-no-coefficients", "cubic", ("blocks", 0), {"kind": "polynomial"},
     r"blocks\[0\].*coefficients`: expected a list"),
    ("coefficients-ragged", "cubic", ("blocks", 0, "coefficients", 1), [[1.0]],
     r"coefficients`: rows of different lengths"),
    ("coefficients-string", "cubic", ("blocks", 0, "coefficients", 0, 0, 0), "1.0",
     r"coefficients\[0\]\[0\]\[0\]`: expected a number; got '1.0'"),
    ("coefficients-400-digits", "cubic", ("blocks", 0, "coefficients", 0, 0, 0), HUGE,
     r"coefficients\[0\]\[0\]\[0\]`: a 400-digit integer is out of range"),
    ("coefficients-deep", "cubic", ("blocks", 0, "coefficients"), _nested(200),
     r"coefficients`"),
    ("coefficients-overflow", "cubic", ("blocks", 0, "coefficients", 0, 3, 0), 1e308,
     r"field `blocks`: a non-finite velocity"),
    ("segment_block-out-of-range", "cubic", ("segment_block", 1), 5,
     r"`segment_block\[1\]` must be in 0..0; got 5"),
    ("segment_block-negative", "cubic", ("segment_block", 0), -1,
     r"`segment_block\[0\]` must be in 0..0; got -1"),
    ("segment_block-float", "cubic", ("segment_block", 0), 0.5,
     r"segment_block\[0\]`: expected an integer"),
    ("segment_block-bool", "cubic", ("segment_block",), [True] * 4, r"segment_block"),
    ("segment_index-out-of-range", "cubic", ("segment_index", 3), 4,
     r"`segment_index\[3\]`=4 is out of range for block 0"),
    ("segment_index-negative", "cubic", ("segment_index", 0), -2, r"`segment_index\[0\]` must be >= 0"),
    ("segment_index-short", "cubic", ("segment_index",), [0, 1], r"`segment_index` must be 4 integers"),
    ("scalar_joint-on-two-joints", "cubic", ("scalar_joint",), True,
     r"`scalar_joint` is True but the blocks have 2 joints"),
    ("scalar_joint-string", "cubic", ("scalar_joint",), "yes", r"field `scalar_joint`: expected bool"),
    ("joint_names-count", "cubic", ("joint_names",), ["a"], r"field `joint_names`: .*one name per joint \(2\)"),
    ("joint_names-duplicate", "cubic", ("joint_names",), ["a", "a"], r"field `joint_names`: .*distinct"),
    ("joint_names-number", "cubic", ("joint_names",), ["a", 5], r"field `joint_names`: `joint_names\[1\]`"),
    ("unit-unknown", "cubic", ("unit",), "grad", r"field `unit`: .*got 'grad'"),
    ("version-bool", "cubic", ("version",), True, r"field `version` must be 1"),
    ("version-string", "cubic", ("version",), "1", r"field `version` must be 1"),
    ("format", "cubic", ("format",), "other", r"field `format` must be"),
    ("breakpoints-decreasing", "cubic", ("breakpoints", 2), 0.5, r"`breakpoints` must be strictly increasing"),
    ("breakpoints-one", "cubic", ("breakpoints",), [0.0], r"breakpoints"),
    ("breakpoints-400-digits", "cubic", ("breakpoints", 4), HUGE, r"breakpoints\[4\]`: a 400-digit"),
    ("via-ints", "cubic", ("via",), [1, 1, 1, 1, 1], r"field `via\[0\]`: expected true or false"),
    ("via-short", "cubic", ("via",), [True, True], r"`via` must be 5 booleans"),
    ("info-list", "cubic", ("info",), [1, 2], r"field `info`: expected Mapping"),
    ("info-deep", "cubic", ("info", "x"), _nested(40), r"`info.*nested deeper than 32"),
    ("unknown-field", "cubic", ("colour",), "red", r"field `colour` is unknown"),
    ("trig-order-float", "trig", ("blocks", 0, "order", 0), 4.5, r"order\[0\]`: expected an integer"),
    ("trig-theta-negative", "trig", ("blocks", 0, "theta", 1), -0.3, r"blocks\[0\].*theta"),
    ("trig-time_scale-zero", "trig", ("blocks", 0, "time_scale", 0), 0.0, r"blocks\[0\].*time_scale"),
    ("trig-time_scale-huge", "trig", ("blocks", 0, "time_scale", 0), 1e300, r"non-finite"),
    ("trig-nan", "trig", ("blocks", 0, "coefficients", 0, 0, 0), math.nan, r"non-finite value nan"),
    ("replanned-block-index", "replanned", ("segment_block", 1), 7, r"`segment_block\[1\]` must be in"),
]


@pytest.mark.parametrize(("kind", "path", "value", "match"), [c[1:] for c in SAVED_CASES],
                         ids=[c[0] for c in SAVED_CASES])
def test_saved_trajectory_cases(kind: str, path: tuple[Any, ...], value: Any, match: str) -> None:
    data = _set(_saved(kind), path, value)
    with pytest.raises(FileFormatError, match=match):
        Trajectory.from_dict(data)
    if not isinstance(value, list) or len(str(value)) < 10_000:
        text = json.dumps(data)  # the JSON NaN/Infinity literals included
        with pytest.raises(FileFormatError):
            Trajectory.from_json(text)


@pytest.mark.parametrize("text", [
    "[" * 100_000 + "]" * 100_000,           # deeper than the parser's stack
    '{"format": "splinetraj.trajectory", "version": ' + "1" * 5000 + "}",  # > 4300 digits
    "NaN", "", "{", "null", "[]", '"text"', "1e999",
], ids=["deep", "5000-digits", "nan", "empty", "truncated", "null", "list", "string", "inf"])
def test_saved_json_text(text: str) -> None:
    with pytest.raises(FileFormatError):
        Trajectory.from_json(text)


_junk = st.one_of(
    st.none(), st.booleans(), st.integers(-3, 10), st.just(HUGE), st.just(-HUGE),
    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=5),
    st.lists(st.floats(allow_nan=True), max_size=3), st.dictionaries(st.text(max_size=3),
                                                                     st.integers(), max_size=2),
    st.just([[[1.0]]]), st.just(_nested(60)),
)


def _paths(node: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = []
    if isinstance(node, dict):
        for k, v in node.items():
            out.append(prefix + (k,))
            out.extend(_paths(v, prefix + (k,)))
    elif isinstance(node, list) and node and len(node) < 50:
        for i, v in enumerate(node[:3]):
            out.append(prefix + (i,))
            out.extend(_paths(v, prefix + (i,)))
    return out


_SAVED = {k: _saved(k) for k in ("cubic", "trig", "replanned")}
_PATHS = {k: _paths(v) for k, v in _SAVED.items()}


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(kind=st.sampled_from(sorted(_SAVED)), data=st.data())
def test_saved_trajectory_mutations(kind: str, data: st.DataObject) -> None:
    """Any one field (or element) of a saved trajectory replaced by junk: the load
    either refuses with a FileFormatError or gives a trajectory that evaluates to
    finite values everywhere it is sampled."""
    path = data.draw(st.sampled_from(_PATHS[kind]))
    value = data.draw(_junk)
    mutated = _set(_SAVED[kind], path, value)
    try:
        traj = Trajectory.from_dict(mutated)
    except FileFormatError:
        return
    for arr in traj.evaluate_all(np.linspace(traj.t_start, traj.t_end, 101)):
        assert np.all(np.isfinite(arr))


# ==================================================================== CLI
COMMANDS = [
    ("info",), ("sample", "--rate", "20", "--out", "{out}.csv"),
    ("check", "--limits", "{limits}"), ("export-ros", "--rate", "50", "--out", "{out}.yaml"),
    ("replan", "--index", "2", "--position", "1,11", "--now", "0.5", "--out", "{out}.json"),
    ("plot", "--out", "{out}.png"),
    ("scale", "--limits", "{limits}", "--out", "{out}.json"),
]
_CLI_FILE_CASES = ["nan-coefficient", "blocks-null", "blocks-int", "segment_block-out-of-range",
                   "segment_block-negative", "scalar_joint-on-two-joints", "coefficients-400-digits",
                   "trig-time_scale-huge", "info-deep"]


@pytest.mark.parametrize("command", COMMANDS, ids=[c[0] for c in COMMANDS])
@pytest.mark.parametrize("case", _CLI_FILE_CASES)
def test_every_command_refuses_malformed_saved_files(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], command: tuple[str, ...], case: str
) -> None:
    name, kind, path, value, _ = next(c for c in SAVED_CASES if c[0] == case)
    traj = tmp_path / "t.json"
    traj.write_text(json.dumps(_set(_saved(kind), path, value)))
    limits = tmp_path / "lim.yaml"
    limits.write_text("unit: deg\nmax_velocity: 100\n")
    out = tmp_path / "out"
    args = [a.format(out=out, limits=limits) for a in command]
    rc, _, err = run(capsys, args[0], traj, *args[1:])
    assert rc == 1 and "saved trajectory" in err or "field" in err, err
    assert not list(tmp_path.glob("out*"))


@pytest.mark.parametrize("command", COMMANDS, ids=[c[0] for c in COMMANDS])
def test_every_command_on_a_valid_file_writes_finite_output(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], command: tuple[str, ...]
) -> None:
    traj = tmp_path / "t.json"
    traj.write_text(json.dumps(_saved("cubic")))
    limits = tmp_path / "lim.yaml"
    limits.write_text("unit: deg\nmax_velocity: 100\n")
    out = tmp_path / "out"
    args = [a.format(out=out, limits=limits) for a in command]
    assert run(capsys, args[0], traj, *args[1:])[0] == 0
    for f in tmp_path.glob("out*"):
        if f.suffix != ".png":
            _no_nonfinite_in(f)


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
