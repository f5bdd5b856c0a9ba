"""Scenario YAML: aliases refused, sizes and counts bounded with the bound in the message, every
choice of a string parameter checked at load, messages that quote only a short excerpt, and a
hypothesis fuzz of random edits of ``hard.yaml``: a clean load that samples episodes without
error (and resets the env for a few), or a ScenarioError naming a field."""

from __future__ import annotations

import re
import time
from pathlib import Path

import gymnasium as gym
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
        ep = sample_episode(cfg, np.random.default_rng(seed), BODIES, push_body=1, n_sensors=2, n_bodies=5)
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
    env = gym.make("propgc_env/HumanoidBalance-v0", scenario=cfg)
    try:
        for seed in (0, 1):
            obs, _ = env.reset(seed=seed)
            assert np.isfinite(obs).all()
    finally:
        env.close()

