"""The push basin and the forward-push mechanism (issue 16), and its fix.

The claims of ``docs/reproduction.md`` §8 (push basin): on hrp4_class, with a zero action and
the default scenario's perturbations (seed 0), one 120 N x 0.1 s forward torso push fells v2's
stabilised backbone (``proportional_blend``) and not direct compensation on the same env;
direct compensation substituted during the 0.1 s push alone keeps the blend standing, and
substituted from the push's end on does not: the fall is decided while the push acts. v3's
band (the blend with its direct band) stands through the same push, and through the diagonal
160 N pushes v2 fell from on hrp4_class and jvrc1; v4's default (the band held while a sole is
tilted) also through the held-out diagonal v3 fell from (a heel-off stance).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

import propgc_env  # noqa: F401  (registers the env ids)
from propgc_env import sim
from propgc_env.cli import main
from propgc_env.envs.scenario import PushConfig, load_scenario
from propgc_env.experiments import basin

from conftest import require_jvrc1

BLEND, DIRECT, DEFAULT = basin.BLEND_V2, basin.DIRECT, basin.DEFAULT


def test_v2s_blend_falls_from_a_forward_push_that_direct_and_v3_survive():
    """The defect of issue 16 on v2, and v3's fix (seed 0, perturbed stance)."""
    t_blend = basin.episode(BLEND, "hrp4_class", "perturbed", 120.0, 0.0, seed=0)
    t_direct = basin.episode(DIRECT, "hrp4_class", "perturbed", 120.0, 0.0, seed=0)
    assert 3.0 < t_blend < 4.5                    # a slow fall, 1-2.5 s after the push at t = 2 s
    assert math.isnan(t_direct)
    assert math.isnan(basin.episode(DEFAULT, "hrp4_class", "perturbed", 120.0, 0.0, seed=0))


@pytest.mark.parametrize("robot, azimuth, seed", [("hrp4_class", 45.0, 1), ("jvrc1", 315.0, 2)])
def test_v3_stands_through_a_diagonal_push_that_fells_v2(robot, azimuth, seed):
    """Two of the map's cells where v2 fell and direct stands (160 N, perturbed stance)."""
    if robot == "jvrc1":
        require_jvrc1()
    assert not math.isnan(basin.episode(BLEND, robot, "perturbed", 160.0, azimuth, seed=seed))
    assert math.isnan(basin.episode(DIRECT, robot, "perturbed", 160.0, azimuth, seed=seed))
    assert math.isnan(basin.episode(DEFAULT, robot, "perturbed", 160.0, azimuth, seed=seed))


def test_v4_stands_through_the_heel_off_stance_that_fells_v3():
    """The held-out cell v3 left open (hrp4_class, 315°, 160 N, perturbed stance, seed 100): the
    soles pitch up about their toes after the push and v3's band forgets the readings while
    they stay up; v4 holds the band while a sole is tilted and stands, as direct does."""
    t_v3 = basin.episode(basin.BANDED_V3, "hrp4_class", "perturbed", 160.0, 315.0, seed=100)
    assert 4.0 < t_v3 < 5.5                       # a late fall, 2-3.5 s after the push at t = 2 s
    assert math.isnan(basin.episode(DIRECT, "hrp4_class", "perturbed", 160.0, 315.0, seed=100))
    assert math.isnan(basin.episode(DEFAULT, "hrp4_class", "perturbed", 160.0, 315.0, seed=100))


def test_the_fall_is_decided_while_the_push_acts():
    assert math.isnan(basin.direct_window("hrp4_class", 2.0, 2.1, seed=0))
    assert not math.isnan(basin.direct_window("hrp4_class", 2.1, 6.0, seed=0))


def test_a_sideways_push_of_the_same_size_leaves_every_backbone_standing():
    for arm in (BLEND, DIRECT, DEFAULT):
        assert math.isnan(basin.episode(arm, "hrp4_class", "perturbed", 120.0, 90.0, seed=0))


def test_the_forward_trace_shows_the_heel_lift_and_the_lagging_model_moment():
    tr = basin.forward_push("hrp4_class", basin.BLEND_V2, seed=0)
    assert tr["fell"]
    push = (tr["t"] > 2.0) & (tr["t"] < 2.2)
    ankle = tr["joints"].index("R_ANKLE_P")
    # the CoP reaches the toe edge within 0.2 s of the push (the heel lifts) ...
    assert (tr["cop"][push, 0] / tr["half_length"][0]).max() > 0.95
    # ... where direct's ankle torque from the same readings follows MuJoCo's static torque
    # and the blend's (the model's moment about the COM) lags it by more than 10 N·m
    gap = tr["true"][push, ankle] - tr["tau_gc"][push, ankle]
    assert gap.max() > 10.0
    assert np.abs(tr["true"][push, ankle] - tr["direct"][push, ankle]).max() < 0.5 * gap.max()


def test_the_centre_of_pressure_from_the_readings_matches_mujocos_contact_forces():
    """basin._cop_x against the CoP of MuJoCo's own floor contact forces, standing still."""
    import gymnasium as gym
    env = gym.make("propgc_env/HumanoidBalance-v2", scenario=basin.push_scenario("settled", 0.0, 0.0),
                   reset_noise_scale=0.0)
    u = env.unwrapped
    env.reset(seed=0)
    for _ in range(50):
        env.step(np.zeros(env.action_space.shape, dtype=np.float32))
    m, d, idx = u.model, u.data, u.backbone.idx
    r = sim.read(m, d, idx, soles=True)
    cop = basin._cop_x(r, r.F_s, r.T_s)
    f6 = np.zeros(6)
    for j, body in enumerate(idx.sole_body):
        feet = {body, *np.flatnonzero(m.body_parentid == body)}         # the sole and its toe
        num, den = np.zeros(3), 0.0
        for i in range(d.ncon):
            c = d.contact[i]
            if {m.geom_bodyid[c.geom1], m.geom_bodyid[c.geom2]} & feet:
                mujoco.mj_contactForce(m, d, i, f6)
                num += f6[0] * c.pos
                den += f6[0]
        x_true = (r.sole_rotation[j].T @ (num / den - r.sole_pos[j]))[0]
        assert abs(cop[j] - x_true) < 2e-3, (j, cop[j], x_true)        # m; the below-sensor mass's share
    env.close()


def test_a_tiny_map_has_every_cell_and_names_where_direct_stands():
    bm = basin.run("hrp4_class", arms=(BLEND, DIRECT), stances=("settled",), directions=(0.0, 90.0),
                   forces=(120.0,), seeds=1, workers=1, progress=False)
    assert len(bm.cells) == 4
    f = bm.falls(BLEND.label, "settled")
    assert f.shape == (2, 1) and f[0, 0] == 1.0 and f[1, 0] == 0.0
    rows = {r["arm"]: r for r in basin.summary(bm)}
    assert rows[BLEND.label]["falls_where_reference_stands"] == [(0.0, 120.0)]
    assert rows[DIRECT.label]["falls_where_reference_stands"] == []
    md = basin.markdown(bm)
    assert "(0, 120)" in md and "| 0 | # |" in md


@pytest.mark.parametrize("kwargs, match", [({"seeds": 0}, "seeds"), ({"stances": ("upside_down",)}, "stance"),
                                          ({"duration": 5.0}, "duration"), ({"directions": ()}, "directions"),
                                          ({"forces": (float("nan"),)}, "forces"), ({"forces": (-1.0,)}, "forces"),
                                          ({"directions": (float("inf"),)}, "directions"), ({"workers": 0}, "workers")])
def test_bad_grid_arguments_are_errors_naming_them(kwargs, match):
    with pytest.raises(ValueError, match=match):
        basin.run("hrp4_class", progress=False, **kwargs)


def test_a_reversed_or_nan_window_is_an_error_naming_it():
    for t_on, t_off in [(2.1, 2.0), (float("nan"), 2.0)]:
        with pytest.raises(ValueError, match="window"):
            basin.direct_window("hrp4_class", t_on, t_off)


def test_a_robot_that_cannot_be_loaded_is_one_line_and_exit_1(tmp_path, capsys):
    assert main(["analyse", "basin", "--robot", "no_such_robot", "--out", str(tmp_path)]) == 1
    err = capsys.readouterr().err.strip()
    assert err.startswith("propgc analyse: cannot load robot") and "\n" not in err
    assert not any(tmp_path.iterdir())


def test_scenario_azimuth_range_reads_from_yaml_and_is_checked():
    sc = load_scenario({"name": "x", "pushes": {"probability": 1.0, "azimuth_range": [0.5, 0.5]}})
    assert sc.pushes.azimuth_range == (0.5, 0.5)
    assert load_scenario("hard").pushes.azimuth_range == PushConfig().azimuth_range
    with pytest.raises(ValueError, match="azimuth_range"):
        load_scenario({"name": "x", "pushes": {"azimuth_range": [1.0, 0.0]}})


def test_the_edge_brackets_the_push_that_fells_the_robot():
    """``edges.edge``: it stands at the bracket's low end and falls at its high end, at most the
    tolerance apart (hrp4_class, forward, seed 300: the fresh seeds of the edge map)."""
    from propgc_env.experiments import edges
    stood, fell = edges.edge(DIRECT, "hrp4_class", 0.0, 300, tolerance=10.0)
    assert 0 < fell - stood <= 10.0 and 80.0 < stood < 200.0
    assert math.isnan(basin.episode(DIRECT, "hrp4_class", "perturbed", stood, 0.0, 300))
    assert not math.isnan(basin.episode(DIRECT, "hrp4_class", "perturbed", fell, 0.0, 300))


def test_the_edge_comparison_counts_brackets_below_overlapping_and_above():
    from propgc_env.experiments.edges import EdgeMap, compare
    em = EdgeMap("r", [0.0, 90.0], 300, 1, (40.0, 320.0), 5.0,
                 edges={"a": [[[119.0, 123.0]], [[150.0, 155.0]]], "b": [[[123.0, 128.0]], [[150.0, 155.0]]]})
    c = compare(em, "a", "b")
    assert (c["below"], c["same"], c["above"], c["pairs"]) == (1, 1, 0, 2)
    assert c["min_ratio"] == pytest.approx(121.0 / 125.5)
    open_ended = EdgeMap("r", [0.0], 300, 1, (40.0, 320.0), 5.0, edges={"a": [[[320.0, math.inf]]], "b": [[[0.0, 40.0]]]})
    assert open_ended.middle("a")[0, 0] == 320.0 and open_ended.middle("b")[0, 0] == 40.0


@pytest.mark.parametrize("kwargs, match", [({"seeds": 0}, "seeds"), ({"force_range": (200.0, 100.0)}, "force_range"),
                                           ({"tolerance": 0.0}, "tolerance"), ({"directions": ()}, "directions")])
def test_bad_edge_arguments_are_errors_naming_them(kwargs, match):
    from propgc_env.experiments import edges
    with pytest.raises(ValueError, match=match):
        edges.run(**kwargs, progress=False)


@pytest.mark.parametrize("kwargs, match", [({"tolerance": 0.0}, "tolerance"), ({"force_range": (100.0, 100.0)}, "force_range"),
                                           ({"force_range": (float("nan"), 100.0)}, "force_range")])
def test_one_edge_refuses_a_bracket_it_could_not_close(kwargs, match):
    """``edges.edge`` called alone checks its bracket too (a zero tolerance never ends the bisection)."""
    from propgc_env.experiments import edges
    with pytest.raises(ValueError, match=match):
        edges.edge(DIRECT, "hrp4_class", 0.0, 300, **kwargs)
