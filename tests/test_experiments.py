"""Short versions of the paper's experiments, asserting the claims the reproduction reports.

Everything runs on the built-in HRP-4-class robot (it settles within 3 s); each test takes
seconds. The full-length numbers come from ``propgc reproduce all`` (docs/reproduction.md).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from propgc_env import robots
from propgc_env.cli import main
from propgc_env.disturbances import LoadSchedule, LoadStep
from propgc_env.experiments import common, hip_load, knee_load, startup, table1


@pytest.fixture(scope="module")
def robot():
    return robots.load("hrp4_class")


@pytest.fixture(scope="module")
def short_table1(robot):
    return table1.run(robot, seeds=2, duration=0.5, settle_s=3.0, estimators=("direct", "proportional"))


def test_both_estimates_match_the_actual_knee_torque_without_sensor_error(short_table1):
    h = short_table1.headline
    assert h["baseline_direct_rel_err"] < 0.01
    assert h["baseline_prop_rel_err"] < 0.01


def test_proportional_knee_variance_is_below_direct_under_noise(short_table1):
    per_seed = short_table1.per_seed
    ratio = per_seed["proportional"]["var"] / per_seed["direct"]["var"]
    assert np.all(ratio < 0.75), ratio              # about 0.5 expected with two symmetric feet
    s = short_table1.stats["noise"]
    assert abs(s["proportional"]["mean"] - s["actual"]["mean"]) < 0.5   # zero-mean noise, 100 samples


@pytest.mark.parametrize("case", ["rotation", "rotation_neg", "scaling"])
def test_proportional_mean_error_is_below_direct_under_one_sensor_error(short_table1, case):
    assert table1.error_ratio(short_table1.stats, case) < 0.6


def test_common_scale_on_both_sensors_leaves_proportional_unchanged(short_table1):
    h = short_table1.headline
    assert h["common_scaling_prop_rel_change"] < 1e-6
    assert h["common_scaling_direct_rel_change"] > 0.1          # while direct moves by ~20 %


def test_paper_rotation_sign_moves_direct_mean_below_actual(short_table1):
    s = short_table1.stats[short_table1.rotation_case]
    assert s["direct"]["mean"] < s["actual"]["mean"]


def test_direct_sees_an_external_load_and_proportional_barely(robot):
    # Direct in the loop: no joint yields, so the change of tau_gc^s is the load's torque at the
    # knee; the proportional estimate from the same readings moves only with the robot's lean.
    res = knee_load.run(robot, mass=5.0, t_load=1.0, duration=4.0, steady_s=1.0, in_loop=("direct",))
    run = res.runs["direct"]
    assert np.all(np.abs(run.deflection_deg) < 0.01)
    assert np.all(np.abs(run.load_torque) > 0.3)
    assert np.all(np.abs(run.prop_change) < 0.25 * np.abs(run.load_torque))


def test_knee_yields_under_proportional_and_direct_equals_prop_plus_impedance(robot):
    res = knee_load.run(robot, mass=5.0, t_load=1.0, duration=6.0, steady_s=1.0, in_loop=("proportional",))
    run = res.runs["proportional"]
    assert np.all(np.abs(run.deflection_deg) > 0.1)
    assert run.residual_rms_steady < 0.02 * np.abs(run.load_torque).max()
    assert run.rocking["asymmetry_ptp"] < 1e-3 and not run.fell


def test_hip_deflection_grows_with_load_under_proportional_only(robot):
    res = hip_load.run(robot, hold=2.5, still_s=1.0, runs=("proportional", "direct"))
    prop = res.runs["proportional"].deflection_deg[:6, 0]
    assert np.all(np.diff(prop) < -0.1)                       # hip flexes more with each load
    assert abs(prop[5]) > 3.0
    assert np.all(np.abs(res.runs["direct"].deflection_deg) < 0.5)


def test_mass_ramp_prevents_foot_to_foot_rocking_at_start_up(robot):
    res = startup.run(robot, duration=8.0, gain_sets=("stiff",), variants=("ramp", "no_ramp"))
    ramp, no_ramp = res.runs[("stiff", "ramp")], res.runs[("stiff", "no_ramp")]
    assert ramp.late_rocking["asymmetry_ptp"] < 0.05
    assert no_ramp.late_rocking["asymmetry_ptp"] > common.ROCKING_PTP
    assert no_ramp.late_rocking["single_support_fraction"] > 0.2


def test_ramped_mass_interpolates_each_step():
    sched = LoadSchedule((LoadStep(1.0, 2.0), LoadStep(3.0, 0.0)), (1,))
    assert common.ramped_mass(sched, 0.5, 1.0) == 0.0
    assert common.ramped_mass(sched, 1.5, 1.0) == pytest.approx(1.0)
    assert common.ramped_mass(sched, 2.5, 1.0) == pytest.approx(2.0)
    assert common.ramped_mass(sched, 3.25, 1.0) == pytest.approx(1.5)
    assert common.ramped_mass(sched, 3.25, 0.0) == 0.0


def test_cli_table1_writes_numbers_table_and_figure(tmp_path):
    assert main(["reproduce", "table1", "--quick", "--seeds", "2", "--out", str(tmp_path)]) == 0
    out = tmp_path / "hrp4_class"
    summary = json.loads((out / "table1.json").read_text())
    assert summary["headline"]["common_scaling_prop_rel_change"] < 1e-6
    assert "| baseline |" in (out / "table1.md").read_text()
    assert (out / "table1.png").stat().st_size > 1000


def test_cli_fails_with_one_line_for_a_robot_whose_model_is_absent(tmp_path, capsys):
    yaml = tmp_path / "ghost.yaml"
    yaml.write_text((robots.CONFIG_DIR / "jvrc1.yaml").read_text().replace(
        "../../../shared/robots/jvrc1/xml/scene.xml", str(tmp_path / "missing.xml")))
    assert main(["reproduce", "table1", "--robot", str(yaml), "--out", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "missing.xml" in err and "does not exist" in err
    assert not (tmp_path / "out").exists()
    assert main(["reproduce", "table1", "--robot", "no_such_robot", "--out", str(tmp_path / "out")]) == 1
    assert "unknown robot 'no_such_robot'" in capsys.readouterr().err


@pytest.mark.parametrize("kwargs", [{"t_load": 0.5}, {"steady_s": 0.0}, {"duration": 6.0, "steady_s": 4.0},
                                    {"in_loop": ("model_only",)}])
def test_knee_load_rejects_windows_it_cannot_measure(robot, kwargs):
    with pytest.raises(ValueError, match="t_load|in_loop"):
        knee_load.run(robot, **kwargs)


def test_cli_rejects_zero_seeds(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["reproduce", "table1", "--seeds", "0"])
    assert exit_.value.code == 2 and "--seeds" in capsys.readouterr().err


def test_csv_columns_of_unequal_length_are_an_error(tmp_path):
    from propgc_env.experiments.report import write_csv
    with pytest.raises(ValueError):
        write_csv(tmp_path / "x.csv", {"a": np.zeros(3), "b": np.zeros(2)})


def test_too_short_a_run_is_an_error(robot):
    import mujoco
    from propgc_env.controller import Backbone
    with pytest.raises(ValueError, match="at least 2"):
        common.run(robot, mujoco.MjData(robot.model), Backbone(robot, "direct"), 0.001, robot.kp, robot.kd)
