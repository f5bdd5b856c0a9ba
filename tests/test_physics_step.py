"""The physics-step study's own parts (benchmarks/physics_step.py): the backbone rate it picks,
its pass rule, and the settings it writes into the env's model."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from benchmarks.physics_step import REFERENCE, Setting, backbone_rate, fidelity, grid, make_env


def test_backbone_keeps_200_hz_where_it_divides_the_physics_rate():
    assert [backbone_rate(ms * 1e-3) for ms in (1, 2, 2.5, 4, 5)] == [200, 250, 200, 250, 200]
    with pytest.raises(ValueError, match="no backbone rate"):
        backbone_rate(0.003)                           # 333 Hz: nothing >= 200 Hz divides it


def test_grid_has_the_reference_and_a_control_per_other_backbone_rate():
    g = grid((1, 2), ("euler", "implicitfast"))
    assert g[0] == REFERENCE and sum(s.role == "reference" for s in g) == 1
    assert {(s.backbone_hz, s.jitter) for s in g if s.role == "control"} == {(250, 0.0), (200, 1e-6)}
    assert len(g) == 1 + 3 + 2                          # reference, the 3 others, 2 controls


def _episodes(falls, steps=10, tilt=0.1, sq=1e-4):
    return [{"seed": i, "fell": f, "steps": steps, "badqacc": 0, "sq": np.full(steps, sq),
             "tilt": np.full(steps, tilt)} for i, f in enumerate(falls)]


def test_fidelity_passes_itself_and_names_each_failed_check():
    ref = _episodes([False] * 18 + [True] * 2)
    same = fidelity(ref, ref)
    assert all(same["passes"].values()) and same["same_outcome"] == 1.0 and same["rel_tilt"] == 0.0
    worse = _episodes([False] * 16 + [True] * 4, tilt=0.12)        # 2 more falls of 20, tilt +20 %
    f = fidelity(ref, worse)
    assert f["fall"] - f["fall_ref"] == pytest.approx(10.0) and f["same_outcome"] == pytest.approx(0.9)
    assert f["rel_tilt"] == pytest.approx(0.2)
    assert {k for k, ok in f["passes"].items() if not ok} == {"fall", "tilt"}


def test_fidelity_compares_a_pair_over_its_common_time():
    ref = _episodes([False], steps=10, tilt=0.1)
    run = _episodes([True], steps=4, tilt=0.1)
    run[0]["tilt"] = np.array([0.1, 0.1, 0.1, 0.1])
    ref[0]["tilt"][4:] = 5.0                            # after the run fell: not compared
    assert fidelity(ref, run)["rel_tilt"] == 0.0


def test_settings_reach_the_envs_private_model():
    s = Setting(0.005, "implicitfast", 200, opt=(("iterations", 7), ("tolerance", 1e-6)), contacts="feet")
    env = make_env("hrp4_class", s, "default", {})
    m = env.model
    assert m.opt.timestep == 0.005 and m.opt.integrator == int(mujoco.mjtIntegrator.mjINT_IMPLICITFAST)
    assert m.opt.iterations == 7 and m.opt.tolerance == 1e-6 and env.frame_skip == 4
    colliding = {int(m.geom_bodyid[g]) for g in range(m.ngeom) if m.geom_contype[g] or m.geom_conaffinity[g]}
    feet = {int(b) for b in np.flatnonzero(env.model.body_parentid) if _below_a_sensor(env, b)}
    assert colliding <= feet | {0} and 0 in colliding
    env.reset(seed=0)
    env.step(np.zeros(env.action_space.shape))
    assert all(m.geom_bodyid[c.geom1] == 0 or m.geom_bodyid[c.geom2] == 0 for c in env.data.contact)
    with pytest.raises(ValueError, match="not a solver option"):
        make_env("hrp4_class", Setting(0.001, "euler", 200, opt=(("timestep", 0.002),)), "default", {})


def _below_a_sensor(env, body: int) -> bool:
    m = env.model
    sensors = set(int(b) for b in env.backbone.idx.sensor_body)
    while body:
        if body in sensors:
            return True
        body = int(m.body_parentid[body])
    return False
