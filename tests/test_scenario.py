"""Scenario YAML: aliases refused, sizes and counts bounded with the bound in the message, every
choice of a string parameter checked at load, messages that quote only a short excerpt, joint
friction (set at reset, restored, felt by the simulation, no draw without it), and a
hypothesis fuzz of random edits of ``hard.yaml``: a clean load that samples episodes without
error (and resets the env for a few), or a ScenarioError naming a field."""

from __future__ import annotations

import re
import time
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings, strategies as st

import propgc_env  # noqa: F401  (registers the env)
from propgc_env.envs.scenario import (ATTACH_POINTS, MAX_COUNT, MAX_LIST, PushConfig, ScenarioConfig,
                                      ScenarioError, load_scenario, sample_episode)
from propgc_env.yamlfile import MAX_BYTES

SCENARIOS = Path(__file__).resolve().parents[1] / "configs" / "scenarios"
HARD = yaml.safe_load((SCENARIOS / "hard.yaml").read_text())


def load_text(tmp_path: Path, text: str) -> ScenarioConfig:
    path = tmp_path / "scenario.yaml"
    path.write_text(text)
    return load_scenario(path)


def alias_bomb(levels: int) -> str:
    """'Billion laughs': 9 ** levels strings from a few hundred bytes of nested aliases."""
    parts = ['&a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]']
    names = "abcdefghijk"
    for c, p in zip(names[1:levels], names):
        parts.append(f"&{c} [" + ",".join(f"*{p}" for _ in range(9)) + "]")
    return "description: [" + ", ".join(parts) + "]\n"


def test_an_alias_bomb_is_refused_at_once_with_a_short_message(tmp_path):
    """8 levels (305 bytes) took 12 s and 0.8 GiB and produced a 351 MB message; 9 levels
    (the issue's 535 bytes) about nine times that."""
    text = alias_bomb(9)
    t = time.perf_counter()
    with pytest.raises(ScenarioError, match=r"cannot read: not valid YAML: line 1, column \d+: YAML aliases") as info:
        load_text(tmp_path, text)
    assert time.perf_counter() - t < 1.0
    assert len(str(info.value)) < 300


@pytest.mark.parametrize("text, field, bound", [
    # was a 38 s reset (2e6 pushes)
    ("pushes: {probability: 1.0, n: [2000000, 2000000]}\n", "pushes.n[0]", f"[0, {MAX_COUNT}]"),
    # was an 89 GiB allocation at reset
    ("faults:\n  - {kind: latency, params: {samples: 1000000000}}\n", "faults[0].params.samples", f"[0, {MAX_COUNT}]"),
    ("faults:\n  - {kind: latency, params: {samples: [0, 1000000000]}}\n", "faults[0].params.samples", f"[0, {MAX_COUNT}]"),
    # was "high is out of bounds for int64" at reset, naming no field
    ("loads: {probability: 1.0, n_steps: [1, 100000000000000000000]}\n", "loads.n_steps[1]", f"[0, {MAX_COUNT}]"),
    ("loads: {probability: 1.0, levels: [" + ", ".join(["1.0"] * (MAX_LIST + 1)) + "]}\n", "loads.levels",
     f"at most {MAX_LIST} entries"),
    ("faults:\n  - {kind: dropout, params: {probability: 0.1, value: [" + ", ".join(["zero"] * (MAX_LIST + 1)) + "]}}\n",
     "faults[0].params.value", f"1 to {MAX_LIST} strings"),
    # was accepted and failed only at reset, naming no field (issue 17's audit)
    ("loads: {probability: 1.0, mass_range: [0.0, 1.0e+300]}\n", "loads.mass_range", "within 1e+06 kg"),
    ("loads: {probability: 1.0, levels: [1.0e+300]}\n", "loads.levels", "[0, 1e+06 kg]"),
    ("pushes: {probability: 1.0, force_range: [0.0, 1.0e+300]}\n", "pushes.force_range", "within 1e+09 N"),
])
def test_sizes_and_counts_are_bounded_at_load_with_the_bound_in_the_message(tmp_path, text, field, bound):
    with pytest.raises(ScenarioError) as info:
        load_text(tmp_path, text)
    msg = str(info.value)
    assert f"field '{field}'" in msg and bound in msg, msg


def test_counts_are_bounded_in_a_dict_and_in_the_dataclasses_too():
    with pytest.raises(ScenarioError, match=r"loads.n_steps\[1\].*\[0, 100\]"):
        load_scenario({"loads": {"probability": 1.0, "n_steps": [1, 10 ** 20]}})
    with pytest.raises(ValueError, match=f"field 'n' must be integers .* <= {MAX_COUNT}"):
        PushConfig(n=(0, 10 ** 6))


def test_every_choice_of_a_string_parameter_is_checked_at_load(tmp_path):
    """A bad middle entry was accepted and failed at some later reset."""
    text = "faults:\n  - {kind: dropout, params: {probability: 0.1, value: [zero, bogus, nan]}}\n"
    with pytest.raises(ScenarioError, match=r"faults\[0\].params': value must be 'zero' or 'nan', got 'bogus'"):
        load_text(tmp_path, text)
    ok = load_text(tmp_path, "faults:\n  - {kind: dropout, params: {probability: 0.1, value: [zero, nan, zero]}}\n")
    assert ok.faults[0].params["value"] == ["zero", "nan", "zero"]


@pytest.mark.parametrize("text", [
    "description: " + yaml.safe_dump(list(range(8000)), default_flow_style=True),
    "loads: {attach: [" + ", ".join(["elbowz"] * MAX_LIST) + "]}\n",
    "loads: {attach: [" + "x" * 50000 + "]}\n",
    "x" * 50000 + ": 1\n",
    "faults:\n  - {kind: bias, params: {force: [" + ", ".join(["1"] * 5000) + "]}}\n",
    "faults:\n  - {kind: " + "q" * 50000 + "}\n",
])
def test_messages_quote_only_a_short_excerpt_of_a_value(tmp_path, text):
    with pytest.raises(ScenarioError) as info:
        load_text(tmp_path, text)
    assert len(str(info.value)) < 400, str(info.value)[:500]


def test_duplicate_keys_and_oversized_files_are_refused(tmp_path):
    with pytest.raises(ScenarioError, match="line 2, column 1: key 'name' is given twice"):
        load_text(tmp_path, "name: a\nname: b\n")
    with pytest.raises(ScenarioError, match=f"larger than {MAX_BYTES} bytes"):
        load_text(tmp_path, "description: '" + "x" * MAX_BYTES + "'\n")


def test_the_shipped_scenarios_load_as_before():
    for name in ("default", "hard", "paper"):
        cfg = load_scenario(name)
        assert cfg.name == name
    assert load_scenario("hard").pushes.n == (1, 3)


# ------------------------------------------------------------------- joint friction

def friction_env(joint_friction: dict):
    return gym.make("propgc_env/HumanoidBalance-v1", scenario={"name": "f", "joint_friction": joint_friction})


def test_joint_friction_is_drawn_at_reset_on_the_controlled_joints_and_restored_otherwise():
    env = friction_env({"probability": 0.5, "base": 0.5, "scale_range": [0.5, 2.0]})
    u = env.unwrapped
    dofs = u._const.idx.dof_ids
    others = np.setdiff1d(np.arange(u.model.nv), dofs)
    drawn = 0
    try:
        for seed in range(12):
            env.reset(seed=seed)
            fr = u.model.dof_frictionloss
            assert (fr[others] == 0.0).all()                   # the free joint never gets friction
            if u._ep.episode.friction_factor is None:
                assert (fr[dofs] == 0.0).all()                 # nominal (0 N·m) restored
            else:
                drawn += 1
                assert ((fr[dofs] >= 0.25) & (fr[dofs] <= 1.0)).all()   # 0.5 N·m x U(0.5, 2)
                assert len(np.unique(fr[dofs])) == len(dofs)            # drawn per joint
    finally:
        env.close()
    assert 0 < drawn < 12


def test_joint_friction_slows_the_joints_with_everything_else_the_same():
    """Two scenarios that make the same draws (friction factors 1) differ only in the friction
    level: 0 N·m and 20 N·m. The reset noise puts the same velocities on the upper-body joints;
    with friction they move less, and MuJoCo's dry-friction constraint forces stay within it."""
    speeds = {}
    for base in (0.0, 20.0):
        env = friction_env({"probability": 1.0, "base": base, "scale_range": [1.0, 1.0]})
        u = env.unwrapped
        upper = u._const.idx.dof_ids[~u._const.leg]
        try:
            env.reset(seed=3)
            v = 0.0
            for _ in range(5):
                env.step(np.zeros(env.action_space.shape, np.float32))
                v += float(np.abs(u.data.qvel[upper]).sum())
            d = u.data
            rows = d.efc_type[:d.nefc] == mujoco.mjtConstraint.mjCNSTR_FRICTION_DOF
            assert rows.sum() == (len(u._const.idx.dof_ids) if base else 0)
            assert (np.abs(d.efc_force[:d.nefc][rows]) <= base + 1e-9).all()
        finally:
            env.close()
        speeds[base] = v
    assert speeds[20.0] < 0.5 * speeds[0.0], speeds


def test_a_scenario_without_joint_friction_draws_no_number_for_it():
    """The existing scenarios stay bit-identical: the generator ends where it did without the field."""
    def state_after(cfg):
        rng = np.random.default_rng(7)
        sample_episode(cfg, rng, BODIES, push_body=1, n_sensors=2, n_bodies=5, n_joints=3)
        return rng.random()
    hard = load_scenario("hard")
    assert state_after(hard) == state_after(load_scenario({**HARD, "joint_friction": {"probability": 0.0, "base": 1.0}}))
    assert state_after(hard) != state_after(load_scenario({**HARD, "joint_friction": {"probability": 0.5, "base": 1.0}}))


@pytest.mark.parametrize("value, field", [
    ({"scale_range": [2.0, 1.0]}, "joint_friction.scale_range"),
    ({"scale_range": [-1.0, 1.0]}, "joint_friction.scale_range"),
    ({"base": -0.5}, "joint_friction.base"),
    ({"probability": 1.5}, "joint_friction.probability"),
    ({"bse": 0.5}, "joint_friction.bse"),
])
def test_bad_joint_friction_names_the_field(value, field):
    with pytest.raises(ScenarioError, match=re.escape(f"field '{field}'")):
        load_scenario({"joint_friction": value})


def test_the_new_suites_load_and_train_covers_them():
    masses, friction, train = (load_scenario(n) for n in ("masses", "friction", "train"))
    assert masses.link_mass.relative == 0.1 and masses.joint_friction.probability == 0.0
    assert friction.joint_friction.base == 0.5 and friction.joint_friction.scale_range == (0.5, 2.0)
    assert friction.link_mass.probability == 0.0
    for name in ("default", "paper", "pushes", "faults", "loads", "masses", "friction", "hard"):
        s = load_scenario(name)
        assert train.loads.mass_range[1] >= max((s.loads.mass_range[1], *s.loads.levels))
        assert set(s.loads.attach) <= set(train.loads.attach)
        assert train.pushes.force_range[1] >= s.pushes.force_range[1]
        assert train.pushes.n[1] >= s.pushes.n[1]
        assert train.link_mass.relative >= s.link_mass.relative
        assert {f.kind for f in s.faults} <= {f.kind for f in train.faults}
        jf = s.joint_friction
        assert jf.probability == 0 or (train.joint_friction.base >= jf.base
                                       and train.joint_friction.scale_range == jf.scale_range)


# ----------------------------------------------------------------------------- fuzz

def _paths(x, prefix=()):
    items = x.items() if isinstance(x, dict) else enumerate(x) if isinstance(x, list) else ()
    for k, v in items:
        yield prefix + (k,)
        yield from _paths(v, prefix + (k,))


PATHS = sorted(_paths(HARD), key=str)
OPS = ("nan", "inf", "negate", "string", "list", "delete", "add_key", "duplicate", "huge_int", "empty")
FIELD = re.compile(r"field '([A-Za-z_]+)")


def _edit(raw, path, op):
    parent = raw
    for k in path[:-1]:
        parent = parent[k]
    key, value = path[-1], parent[path[-1]]
    if op == "delete":
        del parent[key]
    elif op == "add_key":
        (value if isinstance(value, dict) else raw)["colour"] = 1
    elif op == "duplicate" and isinstance(value, list) and value:
        value.append(value[0])
    elif op == "duplicate":
        return yaml.safe_dump(raw, sort_keys=False) + "name: again\n"
    elif op == "negate":
        parent[key] = -value if isinstance(value, (int, float)) and not isinstance(value, bool) else -1
    else:
        parent[key] = {"nan": float("nan"), "inf": float("inf"), "string": "x", "list": [1, 2],
                       "huge_int": 10 ** 30, "empty": []}[op]
    return yaml.safe_dump(raw, sort_keys=False)


def _load_edited(tmp_path, path, op):
    raw = yaml.safe_load(yaml.safe_dump(HARD))
    file = tmp_path / "scenario.yaml"
    file.write_text(_edit(raw, path, op))
    try:
        return load_scenario(file)
    except ScenarioError as e:
        msg = str(e)
        assert str(file) in msg and len(msg) < 400, msg
        named = FIELD.findall(msg)
        assert named or "cannot read" in msg, msg
        if op not in ("delete", "add_key", "duplicate") and named:
            assert str(path[0]) in named, (path, op, msg)
        return None


BODIES = {a: (1,) if "_" in a else (1, 2) for a in ATTACH_POINTS}


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(path=st.sampled_from(PATHS), op=st.sampled_from(OPS))
def test_fuzzed_scenario_loads_cleanly_or_names_the_field(tmp_path, path, op):
    """A clean load samples episodes without an error: nothing is left to fail at reset."""
    cfg = _load_edited(tmp_path, path, op)
    if cfg is None:
        return
    for seed in range(3):
        ep = sample_episode(cfg, np.random.default_rng(seed), BODIES, push_body=1, n_sensors=2, n_bodies=5, n_joints=3)
        assert np.isfinite(ep.mass_factor).all()
        if ep.loads is not None:
            assert all(np.isfinite([s.mass, s.t_start]).all() for s in ep.loads.steps)
        assert all(np.isfinite(p.force).all() for p in ep.pushes.pushes)


@settings(max_examples=3, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(path=st.sampled_from([p for p in PATHS if p[0] in ("loads", "pushes", "obs_noise", "link_mass")]),
       op=st.sampled_from(("delete", "negate", "duplicate")))
def test_fuzzed_scenario_that_loads_resets_the_env_to_finite_observations(tmp_path, path, op):
    cfg = _load_edited(tmp_path, path, op)
    if cfg is None:
        return
    env = gym.make("propgc_env/HumanoidBalance-v0", scenario=tmp_path / "scenario.yaml")   # the file just loaded
    try:
        for seed in (0, 1):
            obs, _ = env.reset(seed=seed)
            assert np.isfinite(obs).all()
    finally:
        env.close()

