"""The capture-point bound of a push (propgc_env.capture): the linear inverted pendulum's
numbers on a known polygon, its scaling, bad input; the support polygon of the standing robot;
and the bound against the simulated robot: pushes well past it fell the backbone alone, pushes
well inside it do not. The load's static COM shift (``load_shift_ratio``): the lever rule on a
known polygon, bad input, and against the simulated robot."""

from __future__ import annotations

import math

import numpy as np
import pytest

from propgc_env.capture import capture_ratio, edge_distance, load_shift_ratio, support_polygon

SQUARE = support_polygon(np.array([[-0.1, -0.1], [0.1, -0.1], [0.1, 0.1], [-0.1, 0.1], [0.0, 0.0]]))
G = 9.81


def lip_impulse(distance: float, mass: float, height: float) -> float:
    """The impulse whose capture-point offset is ``distance``: J = M d omega."""
    return mass * distance * math.sqrt(G / height)


def alone_falls(scenario: dict, episodes: int) -> list[bool]:
    """Whether the backbone alone (zero action) falls within 4 s in episodes 0 .. episodes-1 of
    ``scenario`` (reset with seeds 0, 1, ...)."""
    import gymnasium as gym

    from propgc_env.envs import HUMANOID_BALANCE_ID

    env = gym.make(HUMANOID_BALANCE_ID, scenario=scenario, max_episode_seconds=4.0)
    a = np.zeros(env.action_space.shape, dtype=np.float32)
    falls = []
    for seed in range(episodes):
        env.reset(seed=seed)
        while True:
            _, _, term, trunc, _ = env.step(a)
            if term or trunc:
                falls.append(bool(term))
                break
    env.close()
    return falls


def test_a_push_that_carries_the_capture_point_to_the_edge_has_ratio_one():
    J = lip_impulse(0.1, 40.0, 0.8)
    com = np.array([0.0, 0.0, 0.8])
    assert capture_ratio(np.array([J, 0.0]), 40.0, com, SQUARE, G) == pytest.approx(1.0)
    assert capture_ratio(np.array([0.0, -J]), 40.0, com, SQUARE, G) == pytest.approx(1.0)
    diag = np.array([J, J]) / math.sqrt(2)                 # same speed toward a corner, 0.1 sqrt 2 away
    assert capture_ratio(diag, 40.0, com, SQUARE, G) == pytest.approx(1 / math.sqrt(2))
    off = np.array([0.05, 0.0, 0.8])                       # COM 5 cm forward: half the way left ahead
    assert capture_ratio(np.array([J, 0.0]), 40.0, off, SQUARE, G) == pytest.approx(2.0)
    assert capture_ratio(np.array([-J, 0.0]), 40.0, off, SQUARE, G) == pytest.approx(2 / 3)


@pytest.mark.parametrize("k", [0.5, 2.0, 3.0])
def test_the_ratio_scales_with_impulse_over_mass_and_with_the_root_of_height(k):
    J, com = np.array([3.0, 1.0]), np.array([0.01, -0.02, 0.7])
    r = capture_ratio(J, 35.0, com, SQUARE, G)
    assert capture_ratio(k * J, 35.0, com, SQUARE, G) == pytest.approx(k * r)
    assert capture_ratio(J, k * 35.0, com, SQUARE, G) == pytest.approx(r / k)
    assert capture_ratio(J, 35.0, com * [1, 1, k], SQUARE, G) == pytest.approx(r * math.sqrt(k))


def test_no_push_is_zero_and_a_com_outside_the_support_is_infinite():
    assert capture_ratio(np.zeros(2), 40.0, np.array([0.0, 0.0, 0.8]), SQUARE) == 0.0
    assert capture_ratio(np.array([1.0, 0.0]), 40.0, np.array([0.2, 0.0, 0.8]), SQUARE) == math.inf
    assert edge_distance(SQUARE, np.array([0.2, 0.0]), np.array([-1.0, 0.0])) == 0.0


@pytest.mark.parametrize("call, name", [
    (lambda: capture_ratio(np.array([np.nan, 0.0]), 40.0, np.array([0, 0, 0.8]), SQUARE), "impulse"),
    (lambda: capture_ratio(np.array([1.0, 0.0]), 0.0, np.array([0, 0, 0.8]), SQUARE), "mass"),
    (lambda: capture_ratio(np.array([1.0, 0.0]), 40.0, np.array([0, 0, 0.0]), SQUARE), "com"),
    (lambda: capture_ratio(np.array([1.0, 0.0]), 40.0, np.array([0, 0, 0.8]), SQUARE, gravity=-9.81), "gravity"),
    (lambda: edge_distance(SQUARE, np.zeros(2), np.zeros(2)), "direction"),
    (lambda: edge_distance(SQUARE, np.array([np.nan, 0.0]), np.ones(2)), "point"),
    (lambda: edge_distance(SQUARE[:, :2], np.zeros(2), np.ones(2)), "polygon"),
    (lambda: support_polygon(np.array([[0.0, 0.0], [0.1, 0.0]])), "lost contact"),
    (lambda: support_polygon(np.array([[0.0, 0.0], [0.1, 0.0], [0.2, 0.0]])), "one line"),
    (lambda: support_polygon(np.array([[0.0, 0.0], [0.1, np.nan], [0.2, 0.1]])), "finite"),
])
def test_bad_input_is_a_clear_error(call, name):
    with pytest.raises(ValueError, match=name):
        call()


@pytest.mark.parametrize("episodes", [0, -1, 2.5])
def test_capture_ratios_of_no_episodes_is_an_error(episodes):
    from propgc_env.experiments.suites import capture_ratios

    with pytest.raises(ValueError, match="episodes"):
        capture_ratios("hard", episodes)


def test_the_standing_robots_support_polygon_is_its_two_soles_with_toes():
    """hrp4_class's soles: boxes 0.16 x 0.10 m at y = +-0.075 with 0.06 m toe boxes ahead."""
    from propgc_env import sim
    from propgc_env.envs.humanoid_balance import HumanoidBalanceEnv

    env = HumanoidBalanceEnv()
    env.reset(seed=0)
    poly = support_polygon(sim.floor_contact_points(env.model, env.data))
    com = env.data.subtree_com[0, :2]
    assert edge_distance(poly, com, np.array([0.0, 1.0])) == pytest.approx(0.125, abs=2e-3)
    assert edge_distance(poly, com, np.array([1.0, 0.0])) == pytest.approx(0.144 - com[0], abs=2e-3)
    assert edge_distance(poly, com, np.array([-1.0, 0.0])) == pytest.approx(com[0] + 0.076, abs=2e-3)


@pytest.mark.parametrize("force, fall", [(45.0, False), (330.0, True)])
def test_pushes_far_past_the_bound_fell_the_backbone_and_pushes_well_inside_do_not(force, fall):
    """One 0.1 s torso push in a random horizontal direction, nothing else: at 45 N the ratio
    is below 0.3 in every direction and the backbone alone stands; at 330 N it is above 1.3 in
    every direction and the robot falls."""
    from propgc_env.envs import HUMANOID_BALANCE_ID
    from propgc_env.experiments.suites import capture_ratios

    scenario = {"name": f"push_{force:g}", "pushes": {"probability": 1.0, "body": "torso", "n": [1, 1],
                                                    "force_range": [force, force], "duration_range": [0.1, 0.1],
                                                    "t_range": [1.0, 1.0]}}
    ratios = capture_ratios(scenario, 3, seed=0, env_id=HUMANOID_BALANCE_ID)
    assert (min(ratios) > 1.3) if fall else (max(ratios) < 0.3), ratios
    assert alone_falls(scenario, 3) == [fall] * 3, ratios


def test_a_load_shifts_the_com_by_the_lever_rule_over_the_distance_to_the_edge():
    com = np.array([0.0, 0.0, 0.8])
    # 10 kg at 0.3 m ahead on a 40 kg robot: the COM moves 10 * 0.3 / 50 = 0.06 m of the 0.1 m margin
    assert load_shift_ratio(10.0, np.array([0.3, 0.0, 1.0]), 40.0, com, SQUARE) == pytest.approx(0.6)
    assert load_shift_ratio(10.0, np.array([0.0, -0.3, 1.0]), 40.0, com, SQUARE) == pytest.approx(0.6)
    # toward a corner the margin is 0.1 sqrt 2
    at = np.array([0.3, 0.3, 1.0]) / math.sqrt(2)
    assert load_shift_ratio(10.0, at, 40.0, com, SQUARE) == pytest.approx(0.6 / math.sqrt(2))
    assert load_shift_ratio(0.0, np.array([0.3, 0.0, 1.0]), 40.0, com, SQUARE) == 0.0
    assert load_shift_ratio(10.0, np.array([0.0, 0.0, 0.2]), 40.0, com, SQUARE) == 0.0   # straight below
    outside = np.array([0.2, 0.0, 0.8])
    assert load_shift_ratio(1.0, np.array([0.5, 0.0, 1.0]), 40.0, outside, SQUARE) == math.inf


@pytest.mark.parametrize("call, name", [
    (lambda: load_shift_ratio(-1.0, np.zeros(3), 40.0, np.array([0, 0, 0.8]), SQUARE), "load_mass"),
    (lambda: load_shift_ratio(1.0, np.array([np.nan, 0, 0]), 40.0, np.array([0, 0, 0.8]), SQUARE), "load_at"),
    (lambda: load_shift_ratio(1.0, np.zeros(3), 0.0, np.array([0, 0, 0.8]), SQUARE), "mass"),
    (lambda: load_shift_ratio(1.0, np.zeros(3), 40.0, np.zeros(2), SQUARE), "com"),
])
def test_bad_load_input_is_a_clear_error(call, name):
    with pytest.raises(ValueError, match=name):
        call()


@pytest.mark.parametrize("mass, fall", [(2.0, False), (10.0, True)])
def test_a_load_past_half_the_margin_fells_the_backbone_and_a_light_one_does_not(mass, fall):
    """One load hung on both hands at 1 s, nothing else: 2 kg shifts the COM by about 0.14 of the
    margin and the backbone alone stands; 10 kg by about 0.6 and it falls (hung at once on the
    compliant legs, the yield and the transient carry the COM past the edge: issue 19's within-reach
    `hard` falls are such loads)."""
    from propgc_env.envs import HUMANOID_BALANCE_ID
    from propgc_env.experiments.suites import load_ratios

    scenario = {"name": f"hands_{mass:g}", "loads": {"probability": 1.0, "attach": ["hands"], "mass_range": [mass, mass],
                                                    "n_steps": [1, 1], "t_range": [1.0, 1.0]}}
    ratios = load_ratios(scenario, 3, seed=0, env_id=HUMANOID_BALANCE_ID)
    assert (min(ratios) > 0.55) if fall else (max(ratios) < 0.2), ratios
    assert alone_falls(scenario, 3) == [fall] * 3, ratios


def test_load_ratios_are_zero_without_a_load():
    from propgc_env.envs import HUMANOID_BALANCE_ID
    from propgc_env.experiments.suites import load_ratios

    assert load_ratios({"name": "calm"}, 2, seed=0, env_id=HUMANOID_BALANCE_ID) == [0.0, 0.0]
