"""Tests of the command line, in process: main([...]) and its exit codes (0 / 1 / 2)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from splinetraj import cubic_spline
from splinetraj.cli import cli, main
from splinetraj.io import load_trajectory, read_samples
from splinetraj.ros import read_joint_trajectory

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
EX1 = EXAMPLES / "example1.csv"
TWO = EXAMPLES / "two_joints.yaml"
LIMITS = EXAMPLES / "limits.yaml"
T1 = [0.0, 2.0, 4.0, 6.0, 8.0]
Q1 = [120.0, 60.0, 80.0, 120.0, 0.0]


def run(capsys: pytest.CaptureFixture[str], *args: object) -> tuple[int, str, str]:
    rc = main([str(a) for a in args])
    out, err = capsys.readouterr()
    assert "Traceback" not in err and "Traceback" not in out
    return rc, out, err


@pytest.fixture()
def traj_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> Path:
    out = tmp_path / "traj.json"
    assert run(capsys, "plan", EX1, "--out", out)[0] == 0
    return out


@pytest.fixture()
def two_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> Path:
    out = tmp_path / "two.json"
    assert run(capsys, "plan", TWO, "--out", out)[0] == 0
    return out


# ===================================================================== help
@pytest.mark.parametrize("command", [[], *([c] for c in sorted(cli.commands))])
def test_help_for_every_command(capsys: pytest.CaptureFixture[str], command: list[str]) -> None:
    for flag in ("--help", "-h"):
        rc, out, _ = run(capsys, *command, flag)
        assert rc == 0 and "Usage: splinetraj" in out


def test_commands_present() -> None:
    assert {"plan", "sample", "export-ros", "replan", "plot", "check", "demo", "reproduce",
            "info"} <= set(cli.commands)


def test_version(capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, _ = run(capsys, "--version")
    assert rc == 0 and "splinetraj, version" in out


@pytest.mark.parametrize(
    "args",
    [
        ["bogus"],
        ["plan"],
        ["plan", EX1],
        ["plan", "missing.csv", "--out", "x.json"],
        ["plan", EX1, "--out", "x.txt"],
        ["plan", EX1, "--method", "quartic", "--out", "x.json"],
        ["plan", EX1, "--start-velocity", "abc", "--out", "x.json"],
        ["plan", EX1, "--start-velocity", "nan", "--out", "x.json"],
        ["plan", EX1, "--start-velocity", "1,2", "--out", "x.json"],
        ["plan", EX1, "--rate", "10", "--out", "x.json"],
        ["plan", EX1, "--optimize-with", "equal", "--out", "x.json"],
        ["plan", EX1, "--joint-names", "a,b", "--out", "x.json"],
        ["plan", EX1, "--joint-names", "a,a", "--out", "x.json"],
        ["plan", EX1, "--unknown-option"],
        ["sample", EX1, "--rate", "-5", "--out", "s.csv"],
        ["sample", EX1, "--rate", "10"],
        ["export-ros", "nope.json", "--rate", "10", "--out", "r.yaml"],
    ],
    ids=lambda a: " ".join(str(x) for x in a) if isinstance(a, list) else str(a),
)
def test_usage_errors_exit_2(capsys: pytest.CaptureFixture[str], tmp_path: Path,
                             monkeypatch: pytest.MonkeyPatch, args: list[object]) -> None:
    monkeypatch.chdir(tmp_path)
    rc, _, err = run(capsys, *args)
    assert rc == 2
    assert "Error" in err or "Usage" in err
    assert not (tmp_path / "x.json").exists()


def test_no_arguments_shows_help(capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, err = run(capsys)
    assert rc in (0, 2) and "Usage: splinetraj" in out + err


# ===================================================================== plan
def test_plan_round_trip_identical_samples(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """plan -> save -> load -> identical samples, through the command line."""
    out = tmp_path / "t.json"
    rc, text, _ = run(capsys, "plan", EX1, "--method", "cubic", "--out", out)
    assert rc == 0
    assert "read 5 via points x 1 joint (joint1) in deg" in text
    assert "planned cubic: 4 segments, t = [0, 8] s" in text
    saved = load_trajectory(out)
    assert saved.unit == "deg" and saved.joint_names == ("joint1",)
    ref = cubic_spline(T1, np.array(Q1)[:, None])
    for a, b in zip(saved.trajectory.sample(rate=250.0), ref.sample(rate=250.0), strict=True):
        np.testing.assert_array_equal(a, b)
    csv = tmp_path / "s.csv"
    assert run(capsys, "sample", out, "--rate", 250, "--out", csv)[0] == 0
    s, names, unit = read_samples(csv)
    r = ref.sample(rate=250.0)
    assert names == ("joint1",) and unit == "deg"
    np.testing.assert_array_equal(s.time, r.time)
    np.testing.assert_array_equal(s.position, r.position)
    np.testing.assert_array_equal(s.jerk, r.jerk)


def test_plan_yaml_options(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    out = tmp_path / "t.json"
    rc, _, _ = run(
        capsys, "plan", TWO, "--start-velocity", "1,-2", "--end-velocity", "0.5",
        "--start-acceleration", "0", "--end-acceleration", "0",
        "--acceleration-method", "extra_knots", "--joint-names", "a,b", "--out", out,
    )
    assert rc == 0
    saved = load_trajectory(out)
    assert saved.joint_names == ("a", "b") and saved.trajectory.method == "cubic_extra_knots"
    traj = saved.trajectory
    np.testing.assert_allclose(traj.evaluate(traj.t_start, 1), [1.0, -2.0], atol=1e-12)
    np.testing.assert_allclose(traj.evaluate(traj.t_end, 1), [0.5, 0.5], atol=1e-12)
    np.testing.assert_allclose(traj.evaluate(traj.t_end, 2), [0.0, 0.0], atol=1e-9)


def test_plan_negative_values_and_samples_out(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    out = tmp_path / "s.csv"
    rc, text, _ = run(capsys, "plan", EX1, "--start-velocity", "-5", "--rate", 20, "--out", out)
    assert rc == 0 and "wrote 161 samples at 20 Hz" in text
    s, _, _ = read_samples(out)
    assert s.velocity[0, 0] == -5.0


def test_plan_unit_for_csv(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    p = tmp_path / "v.csv"
    p.write_text("time,a\n0,0\n1,1\n")
    rc, _, err = run(capsys, "plan", p, "--out", tmp_path / "t.json")
    assert rc == 1 and "unit is not declared" in err and str(p) in err
    assert run(capsys, "plan", p, "--unit", "rad", "--out", tmp_path / "t.json")[0] == 0
    assert load_trajectory(tmp_path / "t.json").unit == "rad"


MALFORMED = {
    "non-numeric": ("v.csv", "# unit: deg\ntime,a\n0,1\n1,x\n", "line 4, column `a`: non-numeric"),
    "non-increasing": ("v.csv", "# unit: deg\ntime,a\n0,1\n0,2\n", "line 4: non-increasing time"),
    "missing-column": ("v.csv", "# unit: deg\nangle\n0\n", "line 2: missing column `time`"),
    "unknown-unit": ("v.csv", "# unit: grad\ntime,a\n0,1\n1,2\n", "line 1: unknown unit 'grad'"),
    "wrong-joints": ("v.csv", "# unit: deg\ntime,a,b\n0,1,2\n1,2\n", "wrong number of joints"),
    "yaml-field": ("v.yaml", "unit: deg\ntimes: [0, 1]\npositions: [0, x]\n",
                   "field `positions[1]`: non-numeric"),
    "yaml-syntax": ("v.yaml", "unit: deg\ntimes: [0, 1\n", "invalid YAML"),
}


@pytest.mark.parametrize("case", list(MALFORMED), ids=list(MALFORMED))
def test_malformed_input_exit_1_and_old_output_kept(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, case: str
) -> None:
    name, text, expected = MALFORMED[case]
    p = tmp_path / name
    p.write_text(text)
    out = tmp_path / "t.json"
    out.write_text("previous result")
    rc, _, err = run(capsys, "plan", p, "--out", out)
    assert rc == 1
    assert err.startswith("Error: ") and str(p) in err and expected in err
    assert out.read_text() == "previous result"


@pytest.mark.parametrize("method", ["trig3", "trig4"])
def test_plan_trig(capsys: pytest.CaptureFixture[str], tmp_path: Path, method: str) -> None:
    from splinetraj.trig import trig_spline

    out = tmp_path / "t.json"
    rc, text, _ = run(capsys, "plan", EX1, "--method", method, "--optimize-with", "actual",
                      "--out", out)
    assert rc == 0 and f"planned {method}" in text
    ref = trig_spline(T1, np.array(Q1)[:, None], order=int(method[-1]), optimize_with="actual")
    got = load_trajectory(out).trajectory
    np.testing.assert_array_equal(got.sample(rate=50.0).position, ref.sample(rate=50.0).position)


def test_plan_trig_with_given_knot_derivatives(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    p = tmp_path / "v.yaml"
    p.write_text(
        "unit: deg\ntimes: [0, 1, 2]\npositions: [0, 10, 0]\n"
        "velocities: [0, 0, 0]\naccelerations: [0, -5, 0]\n"
    )
    out = tmp_path / "t.json"
    assert run(capsys, "plan", p, "--method", "trig3", "--out", out)[0] == 0
    traj = load_trajectory(out).trajectory
    np.testing.assert_allclose(traj.evaluate(1.0, 2), [-5.0], atol=1e-9)
    rc, _, err = run(capsys, "plan", p, "--method", "trig4", "--out", out)
    assert rc == 1 and "missing field `jerks`" in err


def test_output_directory_missing_exit_1(capsys: pytest.CaptureFixture[str],
                                         tmp_path: Path) -> None:
    target = tmp_path / "nodir" / "t.json"
    rc, _, err = run(capsys, "plan", EX1, "--out", target)
    assert rc == 1 and str(target) in err
    assert f"the directory '{target.parent}' does not exist" in err
    assert not target.parent.exists()


# ========================================================= sample / info
@pytest.mark.parametrize("ext", [".csv", ".json"])
def test_sample(capsys: pytest.CaptureFixture[str], tmp_path: Path, two_file: Path,
                ext: str) -> None:
    out = tmp_path / ("s" + ext)
    rc, text, _ = run(capsys, "--no-progress", "sample", two_file, "--rate", 10, "--out", out)
    assert rc == 0 and "wrote 61 samples at 10 Hz" in text
    s, names, unit = read_samples(out)
    ref = load_trajectory(two_file).trajectory.sample(rate=10.0)
    assert names == ("shoulder_pan_joint", "elbow_joint") and unit == "deg"
    np.testing.assert_array_equal(s.acceleration, ref.acceleration)


def test_sample_rejects_via_point_file(capsys: pytest.CaptureFixture[str],
                                       tmp_path: Path) -> None:
    p = tmp_path / "v.json"
    p.write_text(json.dumps({"unit": "deg", "times": [0, 1], "positions": [0, 1]}))
    rc, _, err = run(capsys, "sample", p, "--rate", 10, "--out", tmp_path / "s.csv")
    assert rc == 1 and "looks like a via-point file" in err


def test_info(capsys: pytest.CaptureFixture[str], two_file: Path) -> None:
    rc, out, _ = run(capsys, "info", two_file)
    assert rc == 0 and "n_joints=2" in out and "unit: deg" in out


# ============================================================== export-ros
def test_export_ros_yaml(capsys: pytest.CaptureFixture[str], tmp_path: Path,
                         two_file: Path) -> None:
    out = tmp_path / "r.yaml"
    rc, text, _ = run(capsys, "export-ros", two_file, "--rate", 100, "--out", out)
    assert rc == 0
    assert "converted deg -> rad" in text and "jerk not exported" in text
    assert "controller-style quintic reconstruction" in text
    msg = read_joint_trajectory(out)
    assert msg["joint_names"] == ["shoulder_pan_joint", "elbow_joint"]
    assert len(msg["points"]) == 601
    assert msg["points"][-1]["positions"] == pytest.approx([0.0, np.radians(-90.0)], abs=1e-12)


def test_export_ros_json_names_and_rad(capsys: pytest.CaptureFixture[str],
                                       tmp_path: Path) -> None:
    p = tmp_path / "v.csv"
    p.write_text("# unit: rad\ntime,a\n0,0\n1,1\n2,0\n")
    traj = tmp_path / "t.json"
    assert run(capsys, "plan", p, "--out", traj)[0] == 0
    out = tmp_path / "r.json"
    rc, text, _ = run(capsys, "export-ros", traj, "--rate", 10, "--joint-names", "j1",
                      "--out", out)
    assert rc == 0 and "converted" not in text
    msg = json.loads(out.read_text())
    assert msg["joint_names"] == ["j1"] and msg["points"][10]["positions"] == [1.0]


def test_export_ros_errors(capsys: pytest.CaptureFixture[str], tmp_path: Path,
                           two_file: Path) -> None:
    out = tmp_path / "r.yaml"
    rc, _, err = run(capsys, "export-ros", two_file, "--rate", 10, "--joint-names", "a",
                     "--out", out)
    assert rc == 2 and "wrong number of joints" in err
    rc, _, err = run(capsys, "export-ros", two_file, "--rate", 10, "--unit", "rad", "--out", out)
    assert rc == 2 and "contradicts" in err
    plain = tmp_path / "plain.json"
    plain.write_text(cubic_spline(T1, Q1).to_json())
    rc, _, err = run(capsys, "export-ros", plain, "--rate", 10, "--out", out)
    assert rc == 2 and "--unit" in err
    assert run(capsys, "export-ros", plain, "--rate", 10, "--unit", "deg", "--out", out)[0] == 0


def test_export_ros_tolerance_failure_writes_nothing(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, two_file: Path
) -> None:
    out = tmp_path / "r.yaml"
    out.write_text("old export")
    rc, _, err = run(capsys, "export-ros", two_file, "--rate", 10, "--tolerance", 1e-30,
                     "--out", out)
    assert rc == 1 and "exceeds the tolerance" in err
    assert out.read_text() == "old export"


# ====================================================================== plot
@pytest.mark.parametrize("ext, magic", [(".png", b"\x89PNG"), (".svg", b"<?xml"),
                                        (".pdf", b"%PDF")])
def test_plot(capsys: pytest.CaptureFixture[str], tmp_path: Path, two_file: Path, ext: str,
              magic: bytes) -> None:
    out = tmp_path / ("p" + ext)
    rc, text, _ = run(capsys, "plot", two_file, "--limits", LIMITS, "--out", out)
    assert rc == 0 and "wrote figure (1 trajectory(ies), 2 joint(s)" in text
    assert out.read_bytes().startswith(magic)


def test_plot_several(capsys: pytest.CaptureFixture[str], tmp_path: Path, traj_file: Path,
                      two_file: Path) -> None:
    other = tmp_path / "fast.json"
    assert run(capsys, "plan", EX1, "--start-velocity", "-20", "--out", other)[0] == 0
    out = tmp_path / "both.png"
    rc, text, _ = run(capsys, "plot", traj_file, other, "--out", out)
    assert rc == 0 and "2 trajectory(ies)" in text and out.stat().st_size > 0
    rc, _, err = run(capsys, "plot", traj_file, two_file, "--out", out)
    assert rc == 1 and "has 2 joints" in err
    rc, _, err = run(capsys, "plot", traj_file, "--unit", "rad", "--out", out)
    assert rc == 2 and "nothing is converted" in err


def test_plot_errors(capsys: pytest.CaptureFixture[str], tmp_path: Path,
                     traj_file: Path) -> None:
    rc, _, _ = run(capsys, "plot", traj_file, "--out", tmp_path / "p.bmp")
    assert rc == 2
    rc, _, err = run(capsys, "plot", traj_file, "--limits", LIMITS, "--out", tmp_path / "p.png")
    assert rc == 1 and "expected 1 values" in err and "wrong number of joints" in err


# ===================================================================== check
def test_check(capsys: pytest.CaptureFixture[str], tmp_path: Path, two_file: Path,
               traj_file: Path) -> None:
    rc, out, _ = run(capsys, "check", two_file, "--limits", LIMITS)
    assert rc == 0 and "limits check: OK" in out
    tight = tmp_path / "tight.yaml"
    tight.write_text("unit: deg\nmax_velocity: 40\nmax_acceleration: 60\n")
    rc, out, _ = run(capsys, "check", traj_file, "--limits", tight)
    assert rc == 1 and "violation" in out and "velocity of joint 0" in out
    rad = tmp_path / "rad.yaml"
    rad.write_text("unit: rad\nmax_velocity: 1\n")
    rc, _, err = run(capsys, "check", traj_file, "--limits", rad)
    assert rc == 1 and "nothing is converted" in err


# ==================================================================== replan
def test_replan(capsys: pytest.CaptureFixture[str], tmp_path: Path, traj_file: Path) -> None:
    out = tmp_path / "r.json"
    rc, text, _ = run(capsys, "replan", traj_file, "--index", 2, "--position", 100,
                      "--now", 1.0, "--order", 3, "--out", out)
    assert rc == 0 and "replaced via point 2" in text
    old = load_trajectory(traj_file).trajectory
    new = load_trajectory(out)
    assert new.unit == "deg"
    np.testing.assert_allclose(new.trajectory.evaluate(4.0), [100.0], atol=1e-9)
    t = np.linspace(0.0, 1.0, 50)
    np.testing.assert_array_equal(new.trajectory.evaluate(t), old.evaluate(t))
    rc, _, err = run(capsys, "replan", traj_file, "--index", 2, "--position", "1,2",
                     "--now", 1.0, "--out", out)
    assert rc == 2 and "--position" in err
    rc, _, err = run(capsys, "replan", traj_file, "--index", 1, "--position", 10,
                     "--now", 7.0, "--out", out)
    assert rc == 1 and err.startswith("Error: ")


# ========================================================= demo / reproduce
def test_demo(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    rc, out, _ = run(capsys, "demo", "--out", tmp_path / "demo")
    assert rc == 0
    png = tmp_path / "demo" / "example1.png"
    assert png.read_bytes().startswith(b"\x89PNG") and f"wrote {png}" in out
    saved = load_trajectory(tmp_path / "demo" / "example1_cubic.json")
    np.testing.assert_array_equal(saved.trajectory.evaluate(T1)[:, 0], Q1)


def test_reproduce_wiring(capsys: pytest.CaptureFixture[str], tmp_path: Path,
                          monkeypatch: pytest.MonkeyPatch) -> None:
    import splinetraj.reproduce as reproduce

    calls = []

    def fake(out_dir: Path, *, progress: bool = True) -> dict:
        calls.append((Path(out_dir), progress))
        return {"files": ["a", "b"], "unavailable": {"V": "ImportError: x"}}

    monkeypatch.setattr(reproduce, "run_reproduce", fake)
    rc, out, _ = run(capsys, "--no-progress", "reproduce", "--out", tmp_path / "r")
    assert rc == 0 and calls == [(tmp_path / "r", False)]
    assert "wrote 2 files" in out and "Example V skipped" in out


def test_reproduce_out_is_a_file(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    p = tmp_path / "f"
    p.write_text("x")
    rc, _, err = run(capsys, "reproduce", "--out", p)
    assert rc == 2 and "is a file" in err


# ============================================================ first contact
def test_help_and_import_load_nothing_heavy() -> None:
    """`splinetraj --help` and `import splinetraj` import neither the numerics nor numba,
    scipy or matplotlib (issue 17: they start at once); a public name loads its module."""
    import subprocess
    import sys

    code = (
        "import sys; import splinetraj; a = set(sys.modules); "
        "from splinetraj.cli import main; main(['--help']); b = set(sys.modules); "
        "splinetraj.cubic_spline; c = set(sys.modules); "
        "heavy = ('numba', 'scipy', 'matplotlib', 'splinetraj.trajectory', 'splinetraj.io'); "
        "print([m for m in b if m.split('.')[0] in heavy[:3] or m in heavy]); "
        "print('splinetraj.cubic' in c, sorted(splinetraj.__all__) == sorted(dir(splinetraj)) "
        "or set(splinetraj.__all__) <= set(dir(splinetraj)))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.splitlines()
    assert out[-2:] == ["[]", "True True"]


def test_a_fresh_process_loads_and_rescales_every_family(tmp_path: Path) -> None:
    """A saved trajectory with trigonometric (and polynomial) blocks loads and checks in a
    new process, where nothing has imported the trig package yet (the lazy start-up of
    issue 17 once left the family unregistered: "blocks[1].kind is unknown")."""
    import subprocess
    import sys

    from splinetraj import cubic_spline, replace_via_point

    cubic = cubic_spline([0.0, 1.0, 2.0, 3.0], [[0.0, 1.0], [1.0, 0.0], [0.5, 0.5], [0.0, 0.0]])
    path = tmp_path / "replanned.json"
    path.write_text(replace_via_point(cubic, 2, [0.2, 0.8], now=0.5).to_json())
    (tmp_path / "lim.yaml").write_text("max_velocity: 100\nmax_acceleration: 1000\n")
    code = (
        "import sys, numpy as np; from splinetraj.io import load_trajectory; "
        "from splinetraj.cli import main; t = load_trajectory(sys.argv[1]).trajectory; "
        "print(sorted(b.kind for b in t.blocks), np.isfinite(t.evaluate(1.5)).all()); "
        "sys.exit(main(['check', sys.argv[1], '--limits', sys.argv[2]]))"
    )
    run = subprocess.run([sys.executable, "-c", code, str(path), str(tmp_path / "lim.yaml")],
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert run.stdout.splitlines()[0] == "['polynomial', 'trigonometric'] True"
    assert "unknown" not in run.stdout + run.stderr
    # per-interval scaling finds the producer's re-planner without the producer having
    # run in this process (it was registered only on import of cubic.py)
    path.write_text(cubic.to_json())
    code = (
        "import sys; from splinetraj.io import load_trajectory; "
        "from splinetraj.limits import Limits, scale_to_limits; "
        "t = load_trajectory(sys.argv[1]).trajectory; "
        "s = scale_to_limits(t, Limits(max_velocity=0.5, max_acceleration=2.0), "
        "method='per_interval'); print(s.info['producer'], s.t_end > t.t_end)"
    )
    run = subprocess.run([sys.executable, "-c", code, str(path)], capture_output=True,
                         text=True)
    assert run.returncode == 0, run.stderr
    assert run.stdout.split() == ["cubic_spline", "True"]


def test_every_public_name_resolves() -> None:
    import splinetraj

    for name in splinetraj.__all__:
        assert getattr(splinetraj, name) is not None
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        splinetraj.nope  # noqa: B018


def test_plan_cubic_says_its_acceleration_step(capsys: pytest.CaptureFixture[str],
                                               tmp_path: Path) -> None:
    rc, text, _ = run(capsys, "plan", TWO, "--out", tmp_path / "c.json")
    assert rc == 0 and "acceleration steps from 0 (start [48.1, 62.7] deg/s^2" in text
    rc, text, _ = run(capsys, "plan", TWO, "--start-acceleration", "0", "--end-acceleration",
                      "0", "--out", tmp_path / "q.json")
    assert rc == 0 and "acceleration steps" not in text


def test_export_ros_says_what_is_exact_and_explains_off_grid_knots(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """A knot between two nanoseconds: the jerk step is reported as such, apart from the
    errors elsewhere, and positions at the points are exact."""
    from splinetraj.io import save_trajectory

    traj = cubic_spline([0.0, 0.7123456784, 1.5, 3.0], [[0.0], [0.7], [0.3], [1.0]])
    src = tmp_path / "off.json"
    save_trajectory(src, traj, joint_names=["a"], unit="rad")
    rc, text, _ = run(capsys, "export-ros", src, "--rate", 100, "--out", tmp_path / "r.yaml")
    assert rc == 0
    lines = text.splitlines()
    away = next(s for s in lines if s.startswith("controller-style"))
    assert "away from the 1 knot below" in away
    jerk_away = float(away.split("jerk ")[1].split(" ")[0])
    off = next(s for s in lines if "between two nanoseconds" in s)
    assert "t = 0.7123456784 s" in off
    jerk_off = float(off.split("differs by up to ")[1].split(" ")[0])
    assert jerk_off > 1e3 * jerk_away
    assert any(s.startswith("exact at the 302 points") for s in lines)


# ================================================ bags, --from, URDF/robot limits
needs_rosbags = pytest.mark.skipif(
    __import__("importlib").util.find_spec("rosbags") is None, reason="rosbags not installed"
)


@needs_rosbags
@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_export_ros_bag_reads_back(capsys: pytest.CaptureFixture[str], tmp_path: Path,
                                   two_file: Path, storage: str) -> None:
    from splinetraj.rosbag import DEFAULT_TOPIC, read_joint_trajectory_bag

    bag = tmp_path / "bag"
    yml = tmp_path / "r.yaml"
    rc, text, _ = run(capsys, "--no-progress", "export-ros", two_file, "--rate", 100,
                      "--bag", bag, "--storage", storage, "--out", yml)
    assert rc == 0
    assert f"wrote ROS 2 bag {bag} ({storage}" in text and "601 points, identical" in text
    assert f"ros2 bag play {bag}" in text
    (msg,) = read_joint_trajectory_bag(bag, topic=DEFAULT_TOPIC)
    assert msg == read_joint_trajectory(yml)  # the bag and the YAML hold the same message


@needs_rosbags
def test_export_ros_bag_only_with_topic_and_from(capsys: pytest.CaptureFixture[str],
                                                 tmp_path: Path, two_file: Path) -> None:
    from splinetraj.rosbag import read_joint_trajectory_bag

    bag = tmp_path / "rest"
    rc, text, _ = run(capsys, "export-ros", two_file, "--rate", 50, "--from", 2.5, "--bag", bag,
                      "--topic", "/arm_controller/joint_trajectory")
    assert rc == 0 and "the remaining part from t = 2.5 s of [0, 6] s" in text
    (msg,) = read_joint_trajectory_bag(bag, topic="/arm_controller/joint_trajectory")
    traj = load_trajectory(two_file).trajectory
    first = msg["points"][0]
    assert first["time_from_start"] == {"sec": 0, "nanosec": 0}
    assert first["positions"] == np.radians(traj.evaluate(2.5)).tolist()
    assert first["velocities"] == np.radians(traj.evaluate(2.5, 1)).tolist()
    assert msg["points"][-1]["time_from_start"] == {"sec": 3, "nanosec": 500000000}


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--from", "6"], r"`from` must lie in \[0.0, 6.0\) s"),
        (["--from", "-0.1"], r"`from` must lie in"),
        (["--from", "nan"], r"`from` must be finite"),
        (["--from", "inf"], r"`from` must be finite"),
        (["--from", "abc"], r"'abc' is not a valid float"),
        (["--topic", "/a"], r"--topic: only used with --bag DIR"),
        (["--storage", "mcap"], r"--storage: only used with --bag DIR"),
        (["--bag", "{tmp}/b", "--topic", "no/slash"], r"fully qualified ROS 2 topic"),
        (["--bag", "{tmp}/b", "--storage", "db3"], r"'db3' is not one of"),
        (["--bag", "{tmp}"], r"exists already; a bag is a new directory"),
        ([], r"give --out FILE.yaml\|FILE.json and/or --bag DIR"),
    ],
)
def test_export_ros_option_errors_exit_2(capsys: pytest.CaptureFixture[str], tmp_path: Path,
                                         two_file: Path, extra: list[str], message: str) -> None:
    args = [a.replace("{tmp}", str(tmp_path)) for a in extra]
    if "--bag" not in extra and extra and extra[0] == "--from":
        args += ["--out", str(tmp_path / "r.yaml")]
    if extra and extra[0] in ("--topic", "--storage"):
        args += ["--out", str(tmp_path / "r.yaml")]
    rc, _, err = run(capsys, "export-ros", two_file, "--rate", 10, *args)
    assert rc == 2 and __import__("re").search(message, err), err
    assert not (tmp_path / "r.yaml").exists() and not (tmp_path / "b").exists()


def test_export_ros_bag_without_rosbags(capsys: pytest.CaptureFixture[str], tmp_path: Path,
                                        two_file: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "rosbags.rosbag2", None)
    out = tmp_path / "r.yaml"
    rc, _, err = run(capsys, "export-ros", two_file, "--rate", 10, "--bag", tmp_path / "b",
                     "--out", out)
    assert rc == 1 and "pip install 'splinetraj[ros]'" in err
    assert not out.exists() and not (tmp_path / "b").exists()  # nothing half done


@pytest.mark.parametrize("ext", [".csv", ".json"])
def test_sample_from(capsys: pytest.CaptureFixture[str], tmp_path: Path, two_file: Path,
                     ext: str) -> None:
    out = tmp_path / ("s" + ext)
    rc, text, _ = run(capsys, "--no-progress", "sample", two_file, "--rate", 10, "--from", 2.5,
                      "--out", out)
    assert rc == 0 and "wrote 36 samples at 10 Hz (the remaining part from t = 2.5 s" in text
    s, _, _ = read_samples(out)
    traj = load_trajectory(two_file).trajectory
    assert s.time[0] == 0.0 and s.time[-1] == 3.5
    np.testing.assert_array_equal(s.position[0], traj.evaluate(2.5))
    np.testing.assert_array_equal(s.acceleration[0], traj.evaluate(2.5, 2))
    rc, _, err = run(capsys, "sample", two_file, "--rate", 10, "--from", 7, "--out", out)
    assert rc == 2 and "`from` must lie in" in err


def _urdf_for_two(tmp_path: Path, elbow_limit: str = 'lower="-3.2" upper="0"') -> Path:
    p = tmp_path / "two.urdf"
    p.write_text(
        '<robot name="two" xmlns:xacro="http://www.ros.org/wiki/xacro">'
        '<joint name="elbow_joint" type="revolute"><limit ' + elbow_limit
        + ' velocity="0.6" effort="1"/><drake:rotor_inertia value="1"/></joint>'
        '<joint name="shoulder_pan_joint" type="continuous"><limit velocity="3.0" '
        'effort="1"/></joint></robot>')
    return p


def test_check_with_urdf_and_robots(capsys: pytest.CaptureFixture[str], tmp_path: Path,
                                    two_file: Path) -> None:
    urdf = _urdf_for_two(tmp_path)
    rc, out, _ = run(capsys, "check", two_file, "--limits", urdf)
    assert rc == 0, out
    assert f"limits: URDF {urdf}, joints matched by name" in out
    assert "converted URDF limits rad -> deg (x 180/pi)" in out
    assert "not checked (no limit given): position of joint 0 (shoulder_pan_joint); acceleration; jerk" in out
    tight = _urdf_for_two(tmp_path, 'lower="-1.0" upper="0"')
    rc, out, _ = run(capsys, "check", two_file, "--limits", tight)
    assert rc == 1 and "position of joint 1" in out
    rc, out, _ = run(capsys, "check", two_file, "--limits", "ur5e")
    assert rc == 0 and "robot 'ur5e'" in out and "matched by name" in out
    rc, _, err = run(capsys, "check", two_file, "--limits", "panda")
    assert rc == 1 and "robot 'panda' has 7 joints" in err
    rc, _, err = run(capsys, "check", two_file, "--limits", "kuka")
    assert rc == 2 and "does not exist" in err
    png = tmp_path / "p.png"
    rc, out, _ = run(capsys, "plot", two_file, "--limits", urdf, "--out", png)
    assert rc == 0 and png.read_bytes().startswith(b"\x89PNG")


def test_check_urdf_missing_joint_and_unit(capsys: pytest.CaptureFixture[str], tmp_path: Path,
                                           two_file: Path) -> None:
    p = tmp_path / "other.urdf"
    p.write_text('<robot name="o"><joint name="elbow_joint" type="revolute"><limit lower="-1" '
                 'upper="1" velocity="1" effort="1"/></joint></robot>')
    rc, _, err = run(capsys, "check", two_file, "--limits", p)
    assert rc == 1 and f"{p}: no joint 'shoulder_pan_joint'" in err
    plain = tmp_path / "plain.json"
    plain.write_text(cubic_spline([0.0, 1.0], [[0.0, 0.0], [0.1, 0.2]]).to_json())
    rc, _, err = run(capsys, "check", plain, "--limits", "ur5e")
    assert rc == 1 and "does not record its position unit" in err


@settings(max_examples=60, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_check_fuzzed_urdf_never_a_traceback(capsys: pytest.CaptureFixture[str], tmp_path: Path,
                                             two_file: Path, data: st.DataObject) -> None:
    text = bytearray(_urdf_for_two(tmp_path).read_bytes())
    for _ in range(data.draw(st.integers(1, 6))):
        i = data.draw(st.integers(0, len(text) - 1))
        text[i] = data.draw(st.sampled_from(list(b'<>/"= &-.09einfa;!x\xff')))
    p = tmp_path / "f.urdf"
    p.write_bytes(bytes(text))
    rc, out, err = run(capsys, "check", two_file, "--limits", p)
    assert rc in (0, 1)
    if err:
        assert err.startswith("Error: ") and err.count("\n") == 1


@settings(max_examples=40, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(value=st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr),
                       st.text(max_size=8)))
def test_from_option_fuzz(capsys: pytest.CaptureFixture[str], tmp_path: Path, two_file: Path,
                          value: str) -> None:
    out = tmp_path / "s.csv"
    rc, _, err = run(capsys, "--no-progress", "sample", two_file, "--rate", 5, "--from",
                     value, "--out", out)
    try:
        ok = 0.0 <= float(value) < 6.0
    except ValueError:
        ok = False
    assert rc == (0 if ok else 2), (value, err)


# ================================================================ simulate TRAJ
def test_simulate_saved_trajectory(capsys: pytest.CaptureFixture[str], tmp_path: Path,
                                   two_file: Path) -> None:
    pytest.importorskip("mujoco")
    short = tmp_path / "short.json"
    p = tmp_path / "v.yaml"
    p.write_text("unit: deg\njoint_names: [elbow, shoulder]\ntimes: [0, 0.4]\n"
                 "positions: [[0, 0], [10, -5]]\n")
    assert run(capsys, "plan", p, "--out", short)[0] == 0
    out = tmp_path / "sim"
    rc, text, _ = run(capsys, "simulate", short, "--model", "planar2", "--settle", 0.1,
                      "--out", out)
    assert rc == 0, text
    assert "converted deg -> rad" in text and "joints mapped to axes by name" in text
    lines = text.splitlines()
    row = next(line for line in lines if line.startswith("elbow"))
    assert "/25 Nm" in row and row.endswith("ok")
    assert (out / "results.csv").is_file()
    assert (out / "figures" / "short_planar2_elbow.png").read_bytes().startswith(b"\x89PNG")
    rc, _, err = run(capsys, "simulate", two_file, "--model", "panda", "--out", out)
    assert rc == 1 and "has 2 joint(s)" in err and "model 'panda' has 7 axes" in err
    rc, _, err = run(capsys, "simulate", two_file, "--out", out)
    assert rc == 2 and "give exactly one --model with TRAJ" in err
    rc, _, err = run(capsys, "simulate", two_file, "--model", "planar2", "--examples", "I",
                     "--out", out)
    assert rc == 2 and "--examples" in err
    rc, _, err = run(capsys, "simulate", "--unit", "deg", "--out", out)
    assert rc == 2 and "--unit" in err


def test_warnings_print_as_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A library warning reaches a CLI user as one ``Warning:`` line, not Python's
    file/line/source format (issue 16: UnlimitedQuantityWarning through `scale`)."""
    from splinetraj import cubic_spline

    path = tmp_path / "c.json"
    path.write_text(cubic_spline([0.0, 1.0, 2.0], [0.0, 1.0, 0.0]).to_json())
    (tmp_path / "v.yaml").write_text("max_velocity: 10\n")
    code = main(["scale", str(path), "--limits", str(tmp_path / "v.yaml"),
                 "--out", str(tmp_path / "s.json")])
    err = capsys.readouterr().err
    assert code == 0
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert lines == [lines[0]] and lines[0].startswith("Warning: `limits` leave the acceleration")
    assert "scaling.py" not in err and "UnlimitedQuantityWarning" not in err
