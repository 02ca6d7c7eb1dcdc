"""Input files are untrusted (issue 16): via-point, limits and saved-trajectory text
that is malformed, deeply nested, aliased, over-long or over-large is refused with a
``FileFormatError`` naming the file and the field or line; the CLI exits 1 without a
traceback and writes nothing.

Saved trajectories go through the one loader gate (``Trajectory.from_dict``): the named
cases (``SAVED_CASES``: the issue's list and their neighbours, e.g. a NaN coefficient,
``"blocks": null`` or an int, an out-of-range or negative ``segment_block``,
``"scalar_joint": true`` on two joints) must be refused naming the field, by the API and
by every command that reads TRAJ; hypothesis replaces any one field or element of a
valid cubic, trigonometric or replanned file by junk.
"""

from __future__ import annotations

import copy
import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from splinetraj import Trajectory, cubic_spline, replace_via_point, trig_spline
from splinetraj.exceptions import FileFormatError
from splinetraj.io import read_limits, read_via_points, save_trajectory

CliRun = Callable[..., tuple[int, str, str]]  # the `cli` fixture (conftest.py)

T = [0.0, 1.0, 2.5, 3.0, 4.0]
Q2 = [[0.0, 10.0], [1.0, 12.0], [0.5, 8.0], [2.0, 9.0], [1.0, 10.0]]
HUGE = int("9" * 400)  # the 400-digit integer



def _nested(depth: int) -> Any:
    x: Any = 1.0
    for _ in range(depth):
        x = [x]
    return x


#: (name, file name, text, what the error names)
VIA_CASES: list[tuple[str, str, str, str]] = [
    ("csv-huge-field", "v.csv", "# unit: deg\ntime,a\n0," + "1" * 140_000 + "\n1,2\n",
     r"line 3: malformed CSV: field larger than field limit"),
    ("csv-nan", "v.csv", "# unit: deg\ntime,a\n0,nan\n1,2\n", r"line 3, column `a`: non-finite"),
    ("csv-inf-time", "v.csv", "# unit: deg\ntime,a\ninf,1\n1,2\n", r"non-finite value 'inf'"),
    ("json-nan", "v.json", '{"unit": "deg", "times": [0, 1], "positions": [NaN, 1]}',
     r"field `positions\[0\]`: non-finite value nan"),
    ("json-400-digits", "v.json",
     '{"unit": "deg", "times": [0, ' + "9" * 400 + '], "positions": [0, 1]}',
     r"field `times\[1\]`: a 400-digit integer is out of range"),
    ("json-5000-digits", "v.json",
     '{"unit": "deg", "times": [0, ' + "9" * 5000 + '], "positions": [0, 1]}',
     r"invalid JSON: Exceeds the limit"),
    ("json-deep", "v.json", "[" * 100_000 + "]" * 100_000, r"nested too deeply"),
    ("json-times-null", "v.json", '{"unit": "deg", "times": null, "positions": [0, 1]}',
     r"field `times`: expected a list of seconds"),
    ("json-positions-int", "v.json", '{"unit": "deg", "times": [0, 1], "positions": 3}',
     r"field `positions`: expected a list of rows"),
    ("json-positions-deep", "v.json", '{"unit": "deg", "times": [0, 1], "positions": ['
     + "[" * 50 + "1" + "]" * 50 + ", [1]]}", r"positions"),
    ("yaml-deep-flow", "v.yaml", "[" * 100_000 + "]" * 100_000, r"nested deeper than 32 levels"),
    ("yaml-deep-block", "v.yaml", "- " * 1000 + "1\n", r"nested deeper than 32 levels"),
    ("yaml-alias", "v.yaml", "unit: deg\ntimes: &t [0, 1]\npositions: *t\n", r"aliases \(\*t\)"),
    ("yaml-nan", "v.yaml", "unit: deg\ntimes: [0, 1]\npositions: [.nan, 1]\n",
     r"non-finite value nan"),
    ("yaml-400-digits", "v.yaml",
     "unit: deg\ntimes: [0, 1]\npositions: [" + "9" * 400 + ", 1]\n",
     r"positions\[0\]`: a 400-digit integer"),
    ("yaml-unit", "v.yaml", "unit: 5\ntimes: [0, 1]\npositions: [0, 1]\n", r"unknown unit 5"),
]


@pytest.mark.parametrize(("name", "text", "match"), [c[1:] for c in VIA_CASES],
                         ids=[c[0] for c in VIA_CASES])
def test_via_point_file_cases(tmp_path: Path, cli: CliRun, name: str,
                              text: str, match: str) -> None:
    p = tmp_path / name
    p.write_text(text)
    with pytest.raises(FileFormatError, match=match):
        read_via_points(p)
    out = tmp_path / "out.json"
    rc, _, err = cli("plan", p, "--out", out)
    assert rc == 1 and not out.exists()


_junk = st.one_of(
    st.none(), st.booleans(), st.integers(-3, 10), st.just(HUGE), st.just(-HUGE),
    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=5),
    st.lists(st.floats(allow_nan=True), max_size=3), st.dictionaries(st.text(max_size=3),
                                                                     st.integers(), max_size=2),
    st.just([[[1.0]]]), st.just(_nested(60)),
)


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                 HealthCheck.function_scoped_fixture])
@given(key=st.sampled_from(["unit", "times", "positions", "joint_names", "start_velocity",
                            "end_acceleration", "velocities", "extra"]),
       value=_junk, ext=st.sampled_from([".json", ".yaml"]))
def test_via_point_mutations(tmp_path: Path, key: str, value: Any, ext: str) -> None:
    data: dict[str, Any] = {"unit": "deg", "joint_names": ["a", "b"], "times": T, "positions": Q2}
    data[key] = value
    p = tmp_path / f"m{ext}"
    if ext == ".json":
        p.write_text(json.dumps(data))
    else:
        import yaml

        p.write_text(yaml.safe_dump(data) if value is not _nested(60) else json.dumps(data))
    try:
        vp = read_via_points(p)
    except FileFormatError:
        return
    traj = cubic_spline(vp.times, vp.positions)
    assert np.all(np.isfinite(traj.sample(rate=20).position))


LIMIT_CASES = [
    ("400-digits", "unit: deg\nmax_jerk: " + "9" * 400 + "\n", r"max_jerk.*400-digit"),
    ("deep", "unit: deg\nmax_velocity: " + "[" * 50 + "1" + "]" * 50 + "\n", r"nested deeper"),
    ("alias", "unit: deg\nmax_velocity: &v 1\nmax_acceleration: *v\n", r"aliases \(\*v\)"),
]


@pytest.mark.parametrize(("text", "match"), [c[1:] for c in LIMIT_CASES],
                         ids=[c[0] for c in LIMIT_CASES])
def test_limits_file_cases(tmp_path: Path, cli: CliRun, text: str,
                           match: str) -> None:
    p = tmp_path / "lim.yaml"
    p.write_text(text)
    with pytest.raises(FileFormatError, match=match):
        read_limits(p, 2, "deg")
    traj = tmp_path / "t.json"
    save_trajectory(traj, cubic_spline(T, Q2), joint_names=["a", "b"], unit="deg")
    assert cli("check", traj, "--limits", p)[0] == 1


@pytest.mark.parametrize("text", [
    "[" * 100_000 + "]" * 100_000,           # deeper than the parser's stack
    '{"format": "splinetraj.trajectory", "version": ' + "1" * 5000 + "}",  # > 4300 digits
    "", "{", "NaN", "null", "[]", '"text"', "1e999",
], ids=["deep", "5000-digits", "empty", "truncated", "nan", "null", "list", "string", "inf"])
def test_saved_json_text(text: str) -> None:
    with pytest.raises(FileFormatError):
        Trajectory.from_json(text)


def test_deep_saved_file_in_the_cli(tmp_path: Path, cli: CliRun) -> None:
    p = tmp_path / "t.json"
    p.write_text("[" * 100_000 + "]" * 100_000)
    rc, _, err = cli("info", p)
    assert rc == 1 and "nested too deeply" in err, err


# ====================================================== saved trajectories
def _saved(kind: str = "cubic") -> dict[str, Any]:
    if kind == "cubic":
        traj = cubic_spline(T, Q2, unit="deg", joint_names=["a", "b"])
    elif kind == "trig":
        traj = trig_spline(T, Q2, unit="deg", joint_names=["a", "b"])
    else:  # replanned: several blocks
        traj = replace_via_point(cubic_spline(T, Q2, unit="deg"), 2, [1.0, 11.0], now=0.5)
    return traj.to_dict()



# ====================================================== saved trajectories
def _set(d: dict[str, Any], path: tuple[Any, ...], value: Any) -> dict[str, Any]:
    out = copy.deepcopy(d)
    node: Any = out
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return out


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
    ("trig-time_scale-huge", "trig", ("blocks", 0, "time_scale", 0), 1e300,  # arc 7.9e-301 s
     r"segment 0 \(\[0.0, 1.0\] s\) is longer than the 7.85\d*e-301 s"),
    ("trig-theta-tiny", "trig", ("blocks", 0, "theta", 0), 2.8e-234,  # hypothesis found it
     r"blocks\[0\].*segment lengths .*overflow double precision"),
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
_CLI_FILE_CASES = ["nan-coefficient", "blocks-null", "blocks-int", "segment_block-out-of-range",
                   "segment_block-negative", "scalar_joint-on-two-joints", "coefficients-400-digits",
                   "trig-time_scale-huge", "info-deep"]


@pytest.mark.parametrize("case", _CLI_FILE_CASES)
def test_every_command_refuses_malformed_saved_files(
    tmp_path: Path, cli: CliRun, saved_command: tuple[str, ...], case: str
) -> None:
    name, kind, path, value, _ = next(c for c in SAVED_CASES if c[0] == case)
    traj = tmp_path / "t.json"
    traj.write_text(json.dumps(_set(_saved(kind), path, value)))
    limits = tmp_path / "lim.yaml"
    limits.write_text("unit: deg\nmax_velocity: 100\n")
    out = tmp_path / "out"
    args = [a.format(out=out, limits=limits) for a in saved_command]
    rc, _, err = cli(args[0], traj, *args[1:])
    assert rc == 1 and "saved trajectory" in err or "field" in err, err
    assert not list(tmp_path.glob("out*"))


def test_oversized_input_file_is_refused(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import splinetraj._parse as parse

    monkeypatch.setattr(parse, "MAX_FILE_BYTES", 100)
    p = tmp_path / "v.csv"
    p.write_text("# unit: deg\ntime,a\n" + "".join(f"{i},{i}\n" for i in range(100)))
    with pytest.raises(FileFormatError, match=r"input files are limited to"):
        read_via_points(p)


@settings(max_examples=40, deadline=None, suppress_health_check=[
    HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(kind=st.sampled_from(sorted(_SAVED)), data=st.data(),
       command=st.sampled_from(["info", "sample", "check", "export-ros"]))
def test_saved_mutations_in_the_cli(tmp_path: Path, cli: CliRun,
                                    assert_finite_file: Callable[[Path], None], kind: str,
                                    data: st.DataObject, command: str) -> None:
    """The mutations above through the commands that read TRAJ: exit 0 with finite
    output, or exit 1 with one `Error:` line (the `cli` fixture checks: no traceback,
    no internal error), never a half-written output."""
    path = data.draw(st.sampled_from(_PATHS[kind]))
    traj = tmp_path / "m.json"
    traj.write_text(json.dumps(_set(_SAVED[kind], path, data.draw(_junk))))
    limits = tmp_path / "lim.yaml"
    limits.write_text("unit: deg\nmax_velocity: 100\n")
    out = tmp_path / ("o.csv" if command == "sample" else "o.yaml")
    out.unlink(missing_ok=True)
    extra = {"info": [], "sample": ["--rate", "20", "--out", out], "check": ["--limits", limits],
             "export-ros": ["--rate", "20", "--out", out]}[command]
    rc, _, _ = cli(command, traj, *extra)
    if rc == 0 and out.exists():
        assert_finite_file(out)
    elif rc:
        assert not out.exists()
