"""Input files are untrusted (issue 16): via-point, limits and saved-trajectory text
that is malformed, deeply nested, aliased, over-long or over-large is refused with a
``FileFormatError`` naming the file and the field or line; the CLI exits 1 without a
traceback and writes nothing.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from splinetraj import Trajectory, cubic_spline
from splinetraj.cli import main
from splinetraj.exceptions import FileFormatError
from splinetraj.io import read_limits, read_via_points, save_trajectory

T = [0.0, 1.0, 2.5, 3.0, 4.0]
Q2 = [[0.0, 10.0], [1.0, 12.0], [0.5, 8.0], [2.0, 9.0], [1.0, 10.0]]
HUGE = int("9" * 400)  # the 400-digit integer


def run(capsys: pytest.CaptureFixture[str], *args: object) -> tuple[int, str, str]:
    rc = main([str(a) for a in args])
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err, err
    assert "internal error" not in err, err
    assert rc in (0, 1, 2)
    if rc:
        assert err.startswith(("Error", "Usage")), err
    return rc, out, err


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
def test_via_point_file_cases(tmp_path: Path, capsys: pytest.CaptureFixture[str], name: str,
                              text: str, match: str) -> None:
    p = tmp_path / name
    p.write_text(text)
    with pytest.raises(FileFormatError, match=match):
        read_via_points(p)
    out = tmp_path / "out.json"
    rc, _, err = run(capsys, "plan", p, "--out", out)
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
def test_limits_file_cases(tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str,
                           match: str) -> None:
    p = tmp_path / "lim.yaml"
    p.write_text(text)
    with pytest.raises(FileFormatError, match=match):
        read_limits(p, 2, "deg")
    traj = tmp_path / "t.json"
    save_trajectory(traj, cubic_spline(T, Q2), joint_names=["a", "b"], unit="deg")
    assert run(capsys, "check", traj, "--limits", p)[0] == 1


@pytest.mark.parametrize("text", [
    "[" * 100_000 + "]" * 100_000,           # deeper than the parser's stack
    '{"format": "splinetraj.trajectory", "version": ' + "1" * 5000 + "}",  # > 4300 digits
    "", "{",
], ids=["deep", "5000-digits", "empty", "truncated"])
def test_saved_json_text(text: str) -> None:
    with pytest.raises(FileFormatError):
        Trajectory.from_json(text)


def test_deep_saved_file_in_the_cli(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    p = tmp_path / "t.json"
    p.write_text("[" * 100_000 + "]" * 100_000)
    rc, _, err = run(capsys, "info", p)
    assert rc == 1 and "nested too deeply" in err, err


def test_oversized_input_file_is_refused(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import splinetraj._parse as parse

    monkeypatch.setattr(parse, "MAX_FILE_BYTES", 100)
    p = tmp_path / "v.csv"
    p.write_text("# unit: deg\ntime,a\n" + "".join(f"{i},{i}\n" for i in range(100)))
    with pytest.raises(FileFormatError, match=r"input files are limited to"):
        read_via_points(p)
