"""The closed-loop linearisation (``propgc_env.stability``): the linear model predicts the
nonlinear loop, and it names the mechanism of the foot-to-foot rocking."""

import numpy as np
import pytest

from propgc_env import gains, robots
from propgc_env.controller import Backbone
from propgc_env.stability import analysis, linear
from propgc_env.stability.plant import equilibrium, make_plant


@pytest.fixture(scope="module")
def standing():
    r = robots.load("hrp4_class")
    kp, kd = gains.compliant(r, analysis.compliant_mask(r), gains.DynamicGains(4.0, 0.05))
    plant = make_plant(r, kp, kd)
    return r, plant, equilibrium(plant, r)


def _spectrum(plant, data, lin, hz):
    return linear.loop_spectrum(plant, data, lin, analysis.Variant("direct", hz).substeps(lin.dt))[1]


def test_equilibrium_is_at_rest_and_rigid_motions_are_neutral(standing):
    r, plant, data = standing
    assert np.abs(data.qvel).max() < 1e-5
    sp = _spectrum(plant, data, linear.linearise(plant, data, Backbone(plant.robot, "proportional")), 200)
    assert sp.neutral_residual < 1e-5          # translation and yaw of the whole robot: lambda = 1


@pytest.mark.parametrize("estimator", ["proportional", "direct"])
def test_linear_growth_rate_matches_a_small_push_in_the_nonlinear_loop(standing, estimator):
    r, plant, data = standing
    v = analysis.Variant(estimator, 200)
    lin = linear.linearise(plant, data, v.backbone(plant.robot))
    M, sp = linear.loop_spectrum(plant, data, lin, v.substeps(lin.dt))
    measured = analysis.measured_rate(plant, data, v, M, sp)
    assert measured == pytest.approx(sp.growth_rate, rel=0.2)


def test_proportional_is_linearly_direct_with_the_common_wrench_from_the_model(standing):
    """The mechanism: about the stance, the proportional estimate equals the direct one with the
    feet's summed (common-mode) wrench replaced by the model's static one (Eqs. 8 and 12)."""
    r, plant, data = standing

    prop = linear.linearise(plant, data, Backbone(plant.robot, "proportional"))
    hybrid = linear.linearise(plant, data, analysis.CommonModeFromModel(plant.robot, "direct"))
    np.testing.assert_allclose(hybrid.J_y, prop.J_y, atol=1e-3 * np.abs(prop.J_y).max())
    assert _spectrum(plant, data, hybrid, 200).growth_rate == pytest.approx(
        _spectrum(plant, data, prop, 200).growth_rate, rel=0.05)


def test_the_rocking_enters_through_the_readings_not_the_model_com(standing):
    rows = {r["loop"]: r["growth_rate"] for r in analysis.mechanism(standing[1], standing[2])}
    assert rows["proportional"] > 0 > rows["direct"]
    assert rows["readings as direct, posture as proportional"] == pytest.approx(rows["direct"], rel=1e-3)
    assert rows["readings as proportional, posture as direct"] > 0


def test_the_stabilised_backbone_is_stable_where_the_papers_rocks(standing):
    r, plant, data = standing
    prop = _spectrum(plant, data, linear.linearise(plant, data, Backbone(plant.robot, "proportional")), 200)
    v = analysis.Variant("proportional_blend", 200, 0.5)
    d_v = analysis.own_equilibrium(plant, r, v, data)
    blend = _spectrum(plant, d_v, linear.linearise(plant, d_v, v.backbone(plant.robot)), 200)
    assert prop.growth_rate > 0 and 0.5 < prop.frequency < 3.0     # the foot-to-foot rocking mode
    assert blend.radius < 1.0


def test_the_cli_says_in_one_line_why_a_robot_cannot_be_analysed(capsys):
    from propgc_env.cli import main
    assert main(["analyse", "stability", "--robot", "gym_humanoid", "--quick"]) == 1
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "'gym_humanoid' does not stand" in err
    assert main(["analyse", "stability", "--robot", "nosuchrobot"]) == 1


def test_the_analysis_runs_at_another_physics_step_with_the_same_gains():
    """``physics=(5 ms, implicitfast)`` (HumanoidBalance-v2's step): the gains are the 1 ms
    design's, a backbone rate the step does not divide (direct at 1 kHz) is left out, and the
    linearisation is per 5 ms step."""
    import mujoco
    r = robots.load("hrp4_class")
    variants = (analysis.Variant("direct", 1000), analysis.Variant("proportional_blend", 200, 0.5))
    ref = analysis.run(r, variants=variants[1:], stiffness_ratios=(), damping_times=(), frictions=(),
                       forces=(), directions_deg=(), progress=False)
    rep = analysis.run(r, variants=variants, stiffness_ratios=(), damping_times=(), frictions=(), forces=(),
                       directions_deg=(), progress=False,
                       physics=(0.005, int(mujoco.mjtIntegrator.mjINT_IMPLICITFAST)))
    assert (rep.dt, rep.design_dt, rep.integrator) == (0.005, 0.001, "implicitfast")
    assert rep.kd == ref.kd and rep.kp == ref.kp
    assert [s.variant for s in rep.default] == [s.variant for s in ref.default]     # no 1 kHz row
    assert rep.default[0].growth_rate < 0                                            # stable at 5 ms too


@pytest.mark.parametrize("dt", [0.0, float("nan"), -0.005])
def test_the_analysis_refuses_a_bad_physics_step_naming_it(dt):
    with pytest.raises(ValueError, match="timestep must be finite and > 0"):
        analysis.run(robots.load("hrp4_class"), physics=(dt, 0), progress=False)


def test_a_plant_refuses_an_integrator_mujoco_does_not_have():
    r = robots.load("hrp4_class")
    kp, kd = gains.stiff(r)
    with pytest.raises(ValueError, match="integrator must be one of"):
        make_plant(r, kp, kd, integrator=7)
