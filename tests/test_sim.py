"""Tests of the closed-loop check (splinetraj.sim): models, simulation, figures of merit."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from splinetraj import cubic_spline
from splinetraj.exceptions import InputError
from splinetraj.sim import figures_of_merit

mujoco = pytest.importorskip("mujoco")

from splinetraj.sim import (  # noqa: E402
    MODEL_NAMES,
    PDController,
    Replacement,
    load_model,
    simulate,
)


# --------------------------------------------------------------------------- models
@pytest.mark.parametrize("name", MODEL_NAMES)
def test_models_load_and_are_physically_sane(name):
    arm = load_model(name)
    m = arm.model
    assert arm.n_axes == m.nu
    # every body that moves has a positive mass and a positive-definite inertia
    moving = {int(m.jnt_bodyid[j]) for j in range(m.njnt)}
    for b in moving:
        assert m.body_mass[b] > 0, b
        assert np.all(m.body_inertia[b] > 0), b
    assert np.all(m.body_mass >= 0)
    # torque limits and joint ranges are set
    assert np.all(np.isfinite(arm.torque_limit)) and np.all(arm.torque_limit > 0)
    assert np.all(m.actuator_ctrllimited == 1)
    assert np.all(arm.position_range[:, 0] < arm.position_range[:, 1])
    # damping and rotor inertia on every motor joint
    assert np.all(m.dof_damping[arm.motor_dof] > 0)
    assert np.all(m.dof_armature[arm.motor_dof] > 0)
    # the home pose is inside the recorded ranges; the inertia matrix is SPD there
    assert np.all(arm.home >= arm.position_range[:, 0])
    assert np.all(arm.home <= arm.position_range[:, 1])
    d = mujoco.MjData(m)
    d.qpos[arm.motor_qpos] = arm.home
    mujoco.mj_forward(m, d)
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, full)
    assert np.all(np.linalg.eigvalsh(full) > 0)
    # the arm can hold itself against gravity at home
    assert np.all(np.abs(d.qfrc_bias[arm.motor_dof]) < arm.torque_limit)
    assert arm.source


def test_panda_uses_the_published_figures():
    arm = load_model("panda")
    assert arm.torque_limit.tolist() == [87.0] * 4 + [12.0] * 3
    assert arm.max_velocity.tolist() == [2.175] * 4 + [2.61] * 3
    assert arm.max_torque_rate.tolist() == [1000.0] * 7
    # Gaz et al. 2019 link masses (plus base and hand): about 17.4 kg in all
    assert arm.model.body_mass.sum() == pytest.approx(17.42, abs=0.05)
    # Franka's modified DH table: the flange of the zero pose sits at
    # x = a4 + a5 + a7 = 0.088 m, z = d1 + d3 + d5 - d_flange = 0.926 m
    d = mujoco.MjData(arm.model)
    mujoco.mj_forward(arm.model, d)
    hand = mujoco.mj_name2id(arm.model, mujoco.mjtObj.mjOBJ_BODY, "hand")
    np.testing.assert_allclose(d.xpos[hand], [0.088, 0.0, 0.333 + 0.316 + 0.384 - 0.107],
                               atol=1e-9)


def test_compliant_model_resonates_in_the_stated_band():
    arm = load_model("planar2_compliant")
    assert arm.compliant and np.all(arm.stiffness > 0)
    m = arm.model
    d = mujoco.MjData(m)
    d.qpos[arm.motor_qpos] = arm.home
    mujoco.mj_forward(m, d)
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, full)
    link_inertia = np.diag(full)[arm.spring_dof]
    f = np.sqrt(arm.stiffness / link_inertia) / (2 * np.pi)  # rotor held
    np.testing.assert_allclose(f, [5.6, 7.4], atol=0.1)


def test_unknown_model_is_named():
    with pytest.raises(InputError, match=r"`model` must be one of 'planar2'.*'nope'"):
        load_model("nope")


# ----------------------------------------------------------------------- simulation
def _short(n_joints=1, amplitude=0.3, duration=0.6):
    t = np.linspace(0.0, duration, 4)
    q = amplitude * np.array([0.0, 0.6, 0.8, 1.0])
    if n_joints > 1:
        q = np.outer(q, np.linspace(1.0, 0.5, n_joints))
    return cubic_spline(t, q)


def test_feedforward_tracks_a_followable_trajectory_almost_exactly():
    traj = _short(2)
    with_ff = simulate(traj, "planar2", settle=0.2)
    without = simulate(traj, "planar2", PDController(feedforward=False), settle=0.2)
    assert with_ff.merit.peak_error.max() < 1e-5  # rad
    assert without.merit.peak_error.max() > 100 * with_ff.merit.peak_error.max()
    assert not with_ff.saturated.any()


def test_feedforward_error_is_the_discretisation_error():
    """Halving the control period (and the physics step) quarters the residual error:
    what remains with exact feed-forward is the zero-order hold of the torque (second
    order with the mid-period feed-forward), not a model error."""
    traj = _short(2)
    coarse = simulate(traj, "planar2", settle=0.0).merit.peak_error.max()
    arm = load_model("planar2")
    arm.model.opt.timestep = 0.0005
    fine = simulate(traj, arm, rate=2000.0, settle=0.0).merit.peak_error.max()
    assert 3.0 < coarse / fine < 5.0


def test_panda_all_joints_track_with_feedforward():
    arm = load_model("panda")
    t = [0.0, 0.3, 0.6]
    q = np.stack([arm.home, arm.home + 0.05, arm.home + 0.1])
    res = simulate(cubic_spline(t, q), arm, settle=0.1)
    assert res.merit.peak_error.max() < 1e-4
    assert res.tracking_error.shape == (res.time.size, 7)
    assert np.all(np.abs(res.torque) <= arm.torque_limit + 1e-12)


def test_undriven_axes_hold_home_and_record_is_time_major():
    res = simulate(_short(1), "planar2", joints=["shoulder"], settle=0.1, lead_in=0.05)
    arm = load_model("planar2")
    assert res.joints == (0,)
    np.testing.assert_array_equal(res.commanded_position[:, 1], arm.home[1])
    dt = 1.0 / res.rate
    np.testing.assert_allclose(np.diff(res.time), dt, rtol=1e-9)
    assert res.time[0] == pytest.approx(-0.05) and res.time[-1] == pytest.approx(0.7)
    for name in ("commanded_position", "commanded_velocity", "actual_position",
                 "actual_velocity", "tracking_error", "torque", "feedforward_torque"):
        arr = getattr(res, name)
        assert arr.shape == (res.time.size, 2), name
        assert not arr.flags.writeable, name
    np.testing.assert_array_equal(res.tracking_error,
                                  res.commanded_position - res.actual_position)


def test_saturation_is_reported_and_respected():
    fast = cubic_spline([0.0, 0.25], [0.0, 1.5])
    res = simulate(fast, "planar2", joints=[0], settle=0.2)
    lim = load_model("planar2").torque_limit
    assert res.merit.saturation_time[0] > 0
    assert np.all(np.abs(res.torque) <= lim + 1e-12)
    assert res.merit.peak_torque[0] == pytest.approx(lim[0])
    assert np.any(np.abs(res.demanded_torque[:, 0]) > lim[0])


def test_compliant_model_vibrates_after_the_motion_and_compensation_helps():
    traj = cubic_spline([0.0, 0.4], [0.0, 0.4])
    rigid = simulate(traj, "planar2", joints=[0], settle=0.5)
    plain = simulate(traj, "planar2_compliant", PDController(compensate_deflection=False),
                     joints=[0], settle=0.5)
    comp = simulate(traj, "planar2_compliant", joints=[0], settle=0.5)
    assert plain.merit.residual_vibration[0] > 10 * rigid.merit.residual_vibration[0]
    assert comp.merit.residual_vibration[0] < plain.merit.residual_vibration[0]
    # motor and link differ on the compliant model, not on the rigid one
    np.testing.assert_array_equal(rigid.motor_position, rigid.actual_position)
    assert np.abs(plain.motor_position - plain.actual_position).max() > 1e-3


def test_replacement_in_the_loop_keeps_commands_continuous():
    traj = cubic_spline([0.0, 0.9, 1.35, 2.25, 3.6], [0.2, 0.05, 0.1, 0.2, 0.0])
    base = simulate(traj, "planar2", joints=[0], settle=0.1)
    req = Replacement(0.3, 2, 0.35, {"order": 3, "method": "quintic", "equalize": True})
    res = simulate(traj, "planar2", joints=[0], settle=0.1, replacements=[req])
    (ev,) = res.events
    assert ev["applied"] == pytest.approx(0.3) and ev["index"] == 2
    k = int(np.searchsorted(res.time, ev["applied"] - 1e-12))
    # identical before the request, the new plan afterwards
    np.testing.assert_array_equal(res.commanded_position[:k], base.commanded_position[:k])
    np.testing.assert_allclose(res.commanded_position[k:, 0],
                               res.trajectory.evaluate(np.minimum(res.time[k:], 3.6)),
                               atol=1e-12)
    assert res.trajectory.evaluate(1.575) == pytest.approx(0.35)  # equalised knot time
    # continuity: no step in commanded position, velocity or feed-forward torque
    for name, scale in (("commanded_position", 1), ("commanded_velocity", 1),
                        ("feedforward_torque", 1)):
        sig = getattr(res, name)[:, 0]
        jumps = np.abs(np.diff(sig))
        near = jumps[k - 3 : k + 3].max()
        typical = np.median(jumps[k - 50 : k + 50]) + 1e-12
        assert near < 5 * typical * scale, name
    assert res.merit.peak_error[0] < 1e-5
    assert not res.saturated.any()


def test_replacement_outside_the_motion_is_rejected():
    with pytest.raises(InputError, match=r"`replacements\[0\].time`=5.0 must lie"):
        simulate(_short(), "planar2", joints=[0], replacements=[Replacement(5.0, 1, 0.0)])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({}, r"`trajectory` has 1 joints but model 'planar2' has 2 axes"),
        ({"joints": ["wrist"]}, r"`joints\[0\]`='wrist' is not an axis"),
        ({"joints": [5]}, r"`joints\[0\]`=5 out of range"),
        ({"joints": [0], "rate": 300.0}, r"`rate`=300.0 Hz is not a whole number"),
        ({"joints": [0], "settle": -1.0}, r"`settle` must be >= 0"),
        ({"joints": [0], "controller": PDController(kp=[1.0, 2.0, 3.0])}, r"`kp` must be"),
        ({"joints": [0], "controller": PDController(kd=-1.0)}, r"`kd` must be >= 0"),
    ],
)
def test_bad_arguments_are_named(kwargs, match):
    with pytest.raises(InputError, match=match):
        simulate(_short(), "planar2", **kwargs)


# ------------------------------------------------------------------ figures of merit
@settings(max_examples=30, deadline=None)
@given(
    amp=st.floats(1e-4, 10.0),
    cycles=st.integers(1, 5),
    slope=st.floats(-50.0, 50.0),
)
def test_figures_of_merit_on_synthetic_signals(amp, cycles, slope):
    dt = 1e-3
    n = 1000 * cycles  # whole periods of a 1 Hz sine during the motion
    t = np.arange(n + 200) * dt
    t_end = (n - 1) * dt
    e = np.zeros((t.size, 2))
    e[:n, 0] = amp * np.sin(2 * np.pi * t[:n])
    e[n:, 0] = 0.25 * amp * np.cos(2 * np.pi * 3 * t[n:])  # residual oscillation
    e[:, 1] = 0.5
    tau = np.zeros((t.size, 2))
    tau[:, 0] = slope * t
    tau[100, 1] = 3.0  # a spike: rate 3/dt up and down
    sat = np.zeros((t.size, 2), dtype=bool)
    sat[10:30, 0] = True
    f = figures_of_merit(t, e, tau, t_end=t_end, saturated=sat)
    assert f.rms_error[0] == pytest.approx(amp / np.sqrt(2), rel=1e-9)
    assert f.peak_error[0] == pytest.approx(amp, rel=1e-5)
    assert f.rms_error[1] == pytest.approx(0.5) and f.peak_error[1] == 0.5
    assert f.residual_vibration[0] == pytest.approx(0.25 * amp, rel=1e-3)
    assert f.peak_torque[0] == pytest.approx(abs(slope) * t[-1])
    assert f.peak_torque_rate[0] == pytest.approx(abs(slope), rel=1e-9, abs=1e-9)
    assert f.peak_torque_rate[1] == pytest.approx(3.0 / dt)
    np.testing.assert_allclose(f.saturation_time, [20 * dt, 0.0])


def test_figures_of_merit_skip_the_lead_in():
    t = np.arange(-5, 6) * 0.1
    e = np.where(t < 0, 9.0, 1.0)[:, None]
    f = figures_of_merit(t, e, np.zeros_like(e), t_end=0.5, t_start=0.0)
    assert f.peak_error[0] == 1.0 and f.residual_vibration[0] == 0.0


def test_figures_of_merit_reject_bad_shapes():
    t = np.arange(4.0)
    with pytest.raises(InputError, match=r"`error` must have shape \(4, n_axes\)"):
        figures_of_merit(t, np.zeros(4), np.zeros((4, 1)), t_end=1.0)
    with pytest.raises(InputError, match=r"`saturated` must have shape \(4, 1\)"):
        figures_of_merit(t, np.zeros((4, 1)), np.zeros((4, 1)), t_end=1.0, saturated=[1, 0])


# --------------------------------------------------------------------------- report
def test_report_writes_table_csv_and_verdicts_from_the_numbers(tmp_path):
    pytest.importorskip("splinetraj.trig", reason="trig_spline (issue 3)")
    from splinetraj.sim.report import run_report

    rep = run_report(tmp_path, models=["planar2"], examples=["I", "V"], settle=0.3,
                     figures=True)
    methods = [(r.case, r.method) for r in rep.rows]
    assert methods == [("I", "cubic"), ("I", "trig3"), ("I", "trig4"), ("V", "original"),
                       ("V", "trig3"), ("V", "trig4"), ("V", "quintic")]
    assert rep.runs == 2 * 7
    assert (tmp_path / "report.md").read_text() == rep.markdown
    assert (tmp_path / "figures" / "planar2_I.png").stat().st_size > 0
    lines = (tmp_path / "results.csv").read_text().splitlines()
    assert len(lines) == 1 + len(rep.rows)
    # the headline count is recomputed from the rows
    rows = {(r.case, r.method): r for r in rep.rows}
    wins = sum(rows[("I", m)].rms_error < rows[("I", "cubic")].rms_error
               for m in ("trig3", "trig4"))
    wins += sum(rows[("I", m)].rms_error_mismatch < rows[("I", "cubic")].rms_error_mismatch
                for m in ("trig3", "trig4"))
    assert f"multi): {wins}/4 comparisons" in rep.verdicts[0]
    # replacements are in the loop: the modified rows differ from the original
    assert rows[("V", "trig4")].peak_torque != rows[("V", "original")].peak_torque
    assert "| planar2 | I | cubic |" in rep.markdown


def test_report_rejects_unknown_names(tmp_path):
    from splinetraj.sim.report import run_report

    with pytest.raises(InputError, match=r"`examples\[0\]`='IX' is not one of"):
        run_report(tmp_path, examples=["IX"])
    with pytest.raises(InputError, match=r"`models\[0\]`='ur5' is not one of"):
        run_report(tmp_path, models=["ur5"])


def test_cli_simulate_writes_the_report(tmp_path, capsys):
    pytest.importorskip("splinetraj.trig", reason="trig_spline (issue 3)")
    from splinetraj.cli import main

    out = tmp_path / "rep"
    code = main(["--no-progress", "simulate", "--out", str(out), "--model", "planar2",
                 "--examples", "I", "--settle", "0.2", "--no-figures"])
    assert code == 0
    assert "| planar2 | I | trig4 |" in (out / "report.md").read_text()
    assert "Do the smoother methods track better" in capsys.readouterr().out
    assert main(["simulate", "--out", str(out), "--examples", "IX"]) == 1
    assert "`examples[0]`='IX'" in capsys.readouterr().err
    assert main(["simulate", "--out", str(out), "--model", "ur5"]) == 2


# ------------------------------------------------------------ a saved trajectory
def test_run_saved_in_degrees_is_the_run_in_radians():
    from splinetraj.sim.saved import run_saved

    q_deg = np.array([[0.0, 0.0], [15.0, -10.0], [5.0, 5.0]])
    deg = cubic_spline([0.0, 0.3, 0.6], q_deg)
    rad = cubic_spline([0.0, 0.3, 0.6], np.radians(q_deg))
    a = run_saved(deg, "planar2", joint_names=["elbow", "shoulder"], unit="deg", settle=0.1)
    b = run_saved(rad, "planar2", joint_names=["elbow", "shoulder"], unit="rad", settle=0.1)
    assert a.mapping == "by name" and [x.axis for x in a.axes] == ["elbow", "shoulder"]
    for name in ("exact", "mismatch"):
        np.testing.assert_allclose(a.results[name].tracking_error,
                                   b.results[name].tracking_error, rtol=0, atol=1e-12)
        np.testing.assert_allclose(a.results[name].torque, b.results[name].torque,
                                   rtol=1e-9, atol=1e-9)
    # by name: trajectory joint 0 ("elbow") drives axis 1
    assert a.results["exact"].joints == (1, 0)
    np.testing.assert_allclose(a.results["exact"].commanded_position[-1],
                               np.radians([5.0, 5.0])[::-1], atol=1e-12)
    f = a.axes[0]
    assert f.joint == "elbow" and f.torque_limit == 25.0 and f.peak_error < 1e-4
    assert f.peak_torque == pytest.approx(float(a.results["exact"].merit.peak_torque[1]))
    assert a.axes[0].rms_error_mismatch > a.axes[0].rms_error
    assert "elbow" in a.table().splitlines()[1]


def test_run_saved_mapping_in_order_and_errors(tmp_path):
    from splinetraj.sim.saved import run_saved

    traj = cubic_spline([0.0, 0.3], np.zeros((2, 2)) + [[0.0, 0.0], [0.1, 0.05]])
    run = run_saved(traj, "planar2", tmp_path / "o", joint_names=["a", "b"], settle=0.05,
                    figures=False)
    assert run.mapping == "in order: a -> shoulder, b -> elbow"
    assert [p.name for p in run.files] == ["results.csv"]
    assert (tmp_path / "o" / "results.csv").read_text().startswith("model,axis,joint,")
    with pytest.raises(InputError, match=r"has 2 joint\(s\) \(a, b\) but model 'panda' has 7"):
        run_saved(traj, "panda", joint_names=["a", "b"])
    with pytest.raises(InputError, match=r"`unit` must be 'rad' or 'deg'"):
        run_saved(traj, "planar2", unit="grad")
    with pytest.raises(InputError, match=r"one name per joint"):
        run_saved(traj, "planar2", joint_names=["a"])
