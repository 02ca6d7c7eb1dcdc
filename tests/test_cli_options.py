"""Bad CLI option values exit 2 without a traceback; resource bounds (issue 16).

NaN, infinities, out-of-range values, a via-point index that does not exist and rates
giving more than :data:`splinetraj.cli.MAX_SAMPLES` samples are usage errors (exit 2,
one ``Error``/``Usage`` line, nothing written); valid runs write finite output.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from splinetraj import cubic_spline
from splinetraj.cli import MAX_SAMPLES, main
from splinetraj.io import save_trajectory

CliRun = Callable[..., tuple[int, str, str]]  # the `cli` fixture (conftest.py)

T = [0.0, 1.0, 2.5, 3.0, 4.0]
Q2 = [[0.0, 10.0], [1.0, 12.0], [0.5, 8.0], [2.0, 9.0], [1.0, 10.0]]



def _traj_file(tmp_path: Path) -> Path:
    p = tmp_path / "t.json"
    save_trajectory(p, cubic_spline(T, Q2), joint_names=["a", "b"], unit="deg")
    return p


def test_every_command_on_a_valid_file_writes_finite_output(
    tmp_path: Path, cli: CliRun, assert_finite_file: Callable[[Path], None],
    saved_command: tuple[str, ...],
) -> None:
    traj = _traj_file(tmp_path)
    limits = tmp_path / "lim.yaml"
    limits.write_text("unit: deg\nmax_velocity: 100\n")
    out = tmp_path / "out"
    args = [a.format(out=out, limits=limits) for a in saved_command]
    assert cli(args[0], traj, *args[1:])[0] == 0
    for f in tmp_path.glob("out*"):
        if f.suffix != ".png":
            assert_finite_file(f)


BAD_OPTIONS = [
    ("sample", "--rate", "1e12", "--out", "{out}.csv"),
    ("sample", "--rate", "nan", "--out", "{out}.csv"),
    ("sample", "--rate", "inf", "--out", "{out}.csv"),
    ("sample", "--rate", "-5", "--out", "{out}.csv"),
    ("sample", "--rate", "0", "--out", "{out}.csv"),
    ("export-ros", "--rate", "1e12", "--out", "{out}.yaml"),
    ("export-ros", "--rate", "50", "--tolerance", "nan", "--out", "{out}.yaml"),
    ("replan", "--index", "2", "--position", "1,11", "--now", "nan", "--out", "{out}.json"),
    ("replan", "--index", "99", "--position", "1,11", "--now", "0.5", "--out", "{out}.json"),
    ("replan", "--index", "-99", "--position", "1,11", "--now", "0.5", "--out", "{out}.json"),
    ("replan", "--index", "0", "--position", "1,11", "--now", "0.5", "--out", "{out}.json"),
    ("replan", "--index", "2", "--position", "nan,1", "--now", "0.5", "--out", "{out}.json"),
    ("replan", "--index", "2", "--position", "1,11", "--now", "0.5", "--rate", "1e12",
     "--out", "{out}.csv"),
]


@pytest.mark.parametrize("command", BAD_OPTIONS, ids=["-".join(c[:3]) for c in BAD_OPTIONS])
def test_bad_option_values_exit_2(tmp_path: Path, cli: CliRun,
                                  command: tuple[str, ...]) -> None:
    traj = _traj_file(tmp_path)
    out = tmp_path / "out"
    args = [a.format(out=out) for a in command]
    rc, _, err = cli(args[0], traj, *args[1:])
    assert rc == 2, err
    assert not list(tmp_path.glob("out*"))


def test_rate_bound_names_the_limit(tmp_path: Path, cli: CliRun) -> None:
    traj = _traj_file(tmp_path)
    rate = (MAX_SAMPLES - 2) / 4.0  # exactly MAX_SAMPLES samples over 4 s is allowed ...
    _, _, err = cli("sample", traj, "--rate", repr(rate * 1.01), "--out",
                    tmp_path / "o.csv")
    assert "per command" in err and "--rate" in err, err  # ... 1 % more is not


def test_plan_rate_bound_and_simulate_nan(tmp_path: Path, cli: CliRun) -> None:
    via = tmp_path / "v.yaml"
    via.write_text("unit: deg\ntimes: [0, 1, 2]\npositions: [0, 1, 0]\n")
    assert cli("plan", via, "--rate", "1e12", "--out", tmp_path / "o.csv")[0] == 2
    assert cli("plan", via, "--rate", "nan", "--out", tmp_path / "o.csv")[0] == 2
    assert cli("simulate", "--rate", "nan", "--out", tmp_path / "sim")[0] == 2
    assert cli("simulate", "--settle", "inf", "--out", tmp_path / "sim")[0] == 2
    assert not (tmp_path / "o.csv").exists()


def test_unexpected_errors_print_one_line(monkeypatch: pytest.MonkeyPatch,
                                          capsys: pytest.CaptureFixture[str],
                                          tmp_path: Path) -> None:
    import splinetraj.io as io

    def boom(*args: object, **kwargs: object) -> None:
        raise KeyError("bug")

    monkeypatch.setattr(io, "load_trajectory", boom)
    rc = main(["info", str(_traj_file(tmp_path))])
    err = capsys.readouterr().err
    assert rc == 1 and err.startswith("Error: internal error") and "Traceback" not in err
