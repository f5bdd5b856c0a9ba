"""What the rendered frames draw over the robot (issue 19's videos): the push, the loads and each
foot's read and estimated force, as markers in the world frame; and the side-by-side video of
the policy beside the backbone alone."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from agents.evaluate import side_by_side
from propgc_env.envs import overlays
from propgc_env.envs.humanoid_balance import HumanoidBalanceEnv


def _z(marker) -> np.ndarray:
    return marker["mat"].reshape(3, 3)[:, 2]


def test_an_arrow_points_along_its_vector_with_a_length_per_unit():
    m = overlays.arrow(np.zeros(3), np.array([0.0, 300.0, 400.0]), 1e-3, overlays.PUSH_RGBA)
    np.testing.assert_allclose(_z(m), [0.0, 0.6, 0.8], atol=1e-12)
    R = m["mat"].reshape(3, 3)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)
    assert m["size"][2] == pytest.approx(0.5)
    assert overlays.arrow(np.zeros(3), np.zeros(3), 1.0, overlays.PUSH_RGBA) is None
    assert overlays.arrow(np.zeros(3), np.array([np.nan, 0, 1.0]), 1.0, overlays.PUSH_RGBA) is None


def test_a_push_arrow_ends_short_of_the_body_and_points_into_it():
    com = np.array([0.1, 0.0, 1.0])
    (m,) = overlays.push_markers(com, np.array([-100.0, 0.0, 0.0]))
    tip = m["pos"] + _z(m) * m["size"][2]
    np.testing.assert_allclose(tip, com + np.array([overlays.PUSH_GAP, 0.0, 0.0]), atol=1e-12)
    assert overlays.push_markers(com, np.zeros(3)) == []


def test_loads_are_spheres_growing_with_the_mass_and_feet_get_two_arrows_outside_the_legs():
    spheres = overlays.load_markers(np.array([[0, 0.2, 1.0], [0, -0.2, 1.0]]), np.array([8.0, 0.0]))
    assert len(spheres) == 1 and spheres[0]["size"][0] == pytest.approx(2 * overlays.LOAD_RADIUS)
    sensors = np.array([[0.0, 0.1, 0.1], [0.0, -0.1, 0.1]])
    up = np.array([[0.0, 0.0, 200.0], [0.0, 0.0, 180.0]])
    arrows = overlays.foot_markers(sensors, up, up * 0.9)
    assert len(arrows) == 4
    ys = [a["pos"][1] for a in arrows]
    assert ys[0] > 0.1 and ys[1] > ys[0] and ys[2] < -0.1 and ys[3] < ys[2]      # outwards, read then estimate
    assert overlays.foot_markers(sensors, np.zeros((2, 3)), np.zeros((2, 3))) == []   # lifted feet: nothing


def test_the_env_draws_the_push_and_the_feet_while_they_act():
    env = HumanoidBalanceEnv(scenario={"name": "one_push", "pushes": {
        "probability": 1.0, "body": "torso", "n": [1, 1], "force_range": [80.0, 80.0],
        "duration_range": [0.2, 0.2], "t_range": [0.05, 0.05]}})
    env.reset(seed=0)
    kinds = [m["type"] for m in env.overlay_markers()]
    assert kinds.count(overlays.ARROW) == 4                    # the two feet, read and estimated
    for _ in range(5):
        env.step(np.zeros(env.action_space.shape, np.float32))
    kinds = [m["type"] for m in env.overlay_markers()]
    assert kinds.count(overlays.ARROW) == 5                    # and the push
    env.close()


def test_side_by_side_holds_the_shorter_episodes_last_frame():
    a = [np.full((2, 3, 3), i, np.uint8) for i in range(4)]
    b = [np.full((2, 2, 3), 10 + i, np.uint8) for i in range(2)]
    out = side_by_side(a, b)
    assert len(out) == 4 and out[0].shape == (2, 5, 3)
    assert out[3][0, 0, 0] == 3 and out[3][0, 4, 0] == 11
    assert len(side_by_side(a, [])) == 4


def test_render_effects_switch_shadows_and_reflections():
    try:
        frames = {}
        for effects in (True, False):
            env = HumanoidBalanceEnv(render_mode="rgb_array", width=96, height=96, render_effects=effects)
            env.reset(seed=0)
            frames[effects] = env.render()
            flags = env.mujoco_renderer._get_viewer("rgb_array").scn.flags
            assert bool(flags[mujoco.mjtRndFlag.mjRND_SHADOW]) is effects
            env.close()
    except Exception as e:                              # no EGL / OSMesa on this machine
        pytest.skip(f"offscreen rendering unavailable: {e}")
    assert frames[True].shape == frames[False].shape and not np.array_equal(frames[True], frames[False])


def test_side_by_side_refuses_frames_of_different_heights():
    with pytest.raises(ValueError, match="one height"):
        side_by_side([np.zeros((2, 3, 3), np.uint8)], [np.zeros((4, 3, 3), np.uint8)])
