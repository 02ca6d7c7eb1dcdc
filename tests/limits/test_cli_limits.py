"""The limits part of the CLI: plan --limits / --fastest, and scale (exit codes, files)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from splinetraj import Limits, check_limits
from splinetraj.cli import main
from splinetraj.io import load_trajectory, read_limits

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
TWO = EXAMPLES / "two_joints.yaml"
LIMITS = EXAMPLES / "limits.yaml"


def run(capsys: pytest.CaptureFixture[str], *args: object) -> tuple[int, str, str]:
    rc = main([str(a) for a in args])
    out, err = capsys.readouterr()
    assert "Traceback" not in err and "Traceback" not in out
    return rc, out, err


def _limits() -> Limits:
    return Limits(**read_limits(LIMITS, 2, "deg"))


@pytest.fixture(scope="module")
def fastest_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("fast") / "fast.json"
    assert main(["plan", str(TWO), "--method", "trig4", "--limits", str(LIMITS), "--fastest",
                 "--out", str(out)]) == 0
    return out


def test_plan_within_limits_at_the_file_times(capsys, tmp_path):
    out = tmp_path / "a.json"
    rc, text, _ = run(capsys, "plan", TWO, "--method", "trig4", "--limits", LIMITS, "--out", out)
    assert rc == 0 and "limits check: OK" in text
    traj = load_trajectory(out).trajectory
    assert check_limits(traj, _limits()).ok
    assert traj.info["options"]["limits"]["max_velocity"] == [60.0, 90.0]


def test_plan_fastest_writes_a_checked_round_tripping_trajectory(capsys, fastest_file, tmp_path):
    saved = load_trajectory(fastest_file)
    traj = saved.trajectory
    assert saved.unit == "deg" and traj.info["producer"] == "min_time_spline"
    assert check_limits(traj, _limits()).ok
    assert traj.duration < 6.0  # the file's own timing
    rc, text, _ = run(capsys, "check", fastest_file, "--limits", LIMITS)
    assert rc == 0 and "limits check: OK" in text
    csv = tmp_path / "s.csv"
    assert run(capsys, "sample", fastest_file, "--rate", 50, "--out", csv)[0] == 0


@pytest.mark.parametrize("method", ["uniform", "per-interval", "fastest"])
def test_scale_methods(capsys, tmp_path, method):
    src = tmp_path / "a.json"
    assert run(capsys, "plan", TWO, "--method", "trig4", "--limits", LIMITS, "--out", src)[0] == 0
    out = tmp_path / "b.json"
    extra = ["--shrink"] if method != "fastest" else []
    rc, text, _ = run(capsys, "scale", src, "--limits", LIMITS, "--method", method, *extra,
                      "--out", out)
    assert rc == 0 and "limits check: OK" in text
    assert check_limits(load_trajectory(out).trajectory, _limits()).ok


@pytest.mark.parametrize("args", [
    ["plan", TWO, "--method", "cubic", "--limits", LIMITS],
    ["plan", TWO, "--method", "trig4", "--fastest"],
    ["plan", TWO, "--method", "trig4", "--extra-knots", "1"],
    ["plan", TWO, "--method", "trig4", "--limits", LIMITS, "--fastest", "--extra-knots", "9"],
    ["plan", TWO, "--method", "trig4", "--limits", LIMITS, "--fastest", "--extra-knots", "x"],
    ["plan", TWO, "--method", "trig4", "--limits", LIMITS, "--fastest", "--start-velocity", "1"],
    ["plan", TWO, "--method", "trig4", "--limits", "missing.yaml"],
])
def test_bad_option_values_exit_2(capsys, tmp_path, args):
    rc, _, err = run(capsys, *args, "--out", tmp_path / "x.json")
    assert rc == 2 and "Error" in err
    assert not (tmp_path / "x.json").exists()


def test_scale_bad_options_exit_2(capsys, tmp_path, fastest_file):
    for args in (["--method", "bogus"], ["--method", "uniform", "--extra-knots", "1"],
                 ["--method", "fastest", "--shrink"]):
        rc, _, err = run(capsys, "scale", fastest_file, "--limits", LIMITS, *args,
                         "--out", tmp_path / "x.json")
        assert rc == 2 and "Error" in err


@pytest.mark.parametrize("content", [
    "unit: deg\nmax_velocity: [60, nan]\n",
    "unit: deg\nmax_velocity: -1\n",
    "unit: rad\nmax_velocity: 1\n",
    "unit: deg\nmax_speed: 1\n",
    "[1, 2",
])
def test_bad_limits_files_exit_1_and_write_nothing(capsys, tmp_path, content):
    bad = tmp_path / "bad.yaml"
    bad.write_text(content)
    out = tmp_path / "x.json"
    rc, _, err = run(capsys, "plan", TWO, "--method", "trig4", "--limits", bad, "--fastest",
                     "--out", out)
    assert rc == 1 and err.startswith("Error:")
    assert not out.exists()


def test_infeasible_times_exit_1_with_the_named_error(capsys, tmp_path):
    tight = tmp_path / "tight.yaml"
    tight.write_text("unit: deg\nmax_velocity: 5\nmax_acceleration: 5\n")
    out = tmp_path / "x.json"
    rc, _, err = run(capsys, "plan", TWO, "--method", "trig4", "--limits", tight, "--out", out)
    assert rc == 1 and "cannot meet its" in err and "segment" in err
    assert not out.exists()


def test_fastest_refuses_non_rest_boundary_values_in_the_file(capsys, tmp_path):
    via = tmp_path / "v.yaml"
    via.write_text("unit: deg\ntimes: [0, 1, 2]\npositions: [[0, 0], [10, 5], [0, 0]]\n"
                   "start_velocity: 5\n")
    rc, _, err = run(capsys, "plan", via, "--method", "trig4", "--limits", LIMITS, "--fastest",
                     "--out", tmp_path / "x.json")
    assert rc == 1 and "rest to rest" in err


def test_scale_per_interval_of_a_min_time_result_exits_1(capsys, tmp_path, fastest_file):
    rc, _, err = run(capsys, "scale", fastest_file, "--limits", LIMITS, "--method",
                     "per-interval", "--out", tmp_path / "x.json")
    assert rc == 1 and "method='uniform'" in err and "cannot be re-planned per interval" in err
    assert np.isfinite(load_trajectory(fastest_file).trajectory.duration)
    assert not (tmp_path / "x.json").exists()


def test_a_fresh_process_explains_the_per_interval_refusal(tmp_path, fastest_file):
    # the registered refusal of min_time_spline is found without its module imported
    import subprocess
    import sys

    code = (
        "import sys; from splinetraj.cli import main; "
        "sys.exit(main(['scale', sys.argv[1], '--limits', sys.argv[2], '--method', "
        "'per-interval', '--out', sys.argv[3]]))"
    )
    run = subprocess.run([sys.executable, "-c", code, str(fastest_file), str(LIMITS),
                          str(tmp_path / "x.json")], capture_output=True, text=True)
    assert run.returncode == 1, run.stderr
    assert "cannot be re-planned per interval" in run.stderr + run.stdout
