"""agents/caps.py: CAPS smoothness terms of PPO's policy mean (issue 19).

The terms on hand-made policies and observations, the temporal pairing on a hand-filled rollout
buffer, CapsPPO against PPO, a short run through agents.train, and the config's checks. Seconds.
"""

from __future__ import annotations

import re

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium import spaces
from stable_baselines3 import PPO
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from agents.caps import (NORM_EPS, CapsPPO, CapsRolloutBuffer, action_mean, caps_terms, distance, spatial_sigma,
                         successor_index)
from agents.config import config_path, load_agent_file, load_train_config
from agents.runs import load_model
from agents.train import Args, train

OBS, ACT = spaces.Box(-10, 10, (3,), np.float32), spaces.Box(-1, 1, (2,), np.float32)

# (n_steps=4, n_envs=3): env 1 starts an episode at t=2, env 2 at t=1 and t=3.
STARTS = np.array([[1, 1, 1],
                   [0, 0, 1],
                   [0, 1, 0],
                   [0, 0, 1]], dtype=np.float32)
PAIRS = {(0, 0), (1, 0), (2, 0), (0, 1), (2, 1), (1, 2)}
"""(t, env) whose successor (t + 1, env) is in the same episode and in the rollout."""


def policy(seed: int = 0) -> ActorCriticPolicy:
    """A small policy whose mean moves with its observation (SB3 starts the action layer at gain 0.01)."""
    torch.manual_seed(seed)
    pi = ActorCriticPolicy(OBS, ACT, lambda _: 1e-3, net_arch=[16, 16])
    torch.nn.init.normal_(pi.action_net.weight)
    return pi


def test_successor_index_pairs_each_step_with_the_next_of_its_env_in_the_flattened_layout():
    # SB3 flattens (n_steps, n_envs) env-major: (t, env) is at env * 4 + t.
    expected = np.full(12, -1)
    for t, env in PAIRS:
        expected[env * 4 + t] = env * 4 + t + 1
    np.testing.assert_array_equal(successor_index(STARTS), expected)


def test_rollout_minibatches_carry_the_successor_of_the_same_env_and_episode():
    buffer = CapsRolloutBuffer(4, OBS, ACT, n_envs=3)
    for t in range(4):
        obs = np.array([[t, env, 0] for env in range(3)], dtype=np.float32)  # the observation names its (t, env)
        buffer.add(obs, np.zeros((3, 2)), np.zeros(3), STARTS[t], torch.zeros(3), torch.zeros(3))
    buffer.compute_returns_and_advantage(torch.zeros(3), np.zeros(3))
    pairs, without = set(), set()
    for batch in buffer.get(batch_size=5):  # minibatches cut across envs and steps
        obs, nxt = batch.observations.numpy(), batch.next_observations.numpy()
        for i, row in enumerate(batch.has_next.tolist()):
            t, env = obs[row, :2].astype(int)
            assert (nxt[i, 0], nxt[i, 1]) == (t + 1, env)
            pairs.add((t, env))
        without |= {tuple(obs[r, :2].astype(int)) for r in set(range(len(obs))) - set(batch.has_next.tolist())}
    assert pairs == PAIRS and len(without) == 12 - len(PAIRS) and not pairs & without


def test_the_terms_are_zero_for_a_constant_policy_and_positive_for_a_chattering_one():
    a, b = torch.tensor([[1.0, -2.0, 0.5]]), torch.tensor([[-1.0, 2.0, 0.0]])
    obs = torch.cat([a, b] * 16)  # the observation flips every step, and the mean with it
    has_next, nxt = torch.arange(31), obs[1:]
    chattering = policy()
    temporal, spatial, size, bias = caps_terms(chattering, obs, has_next, nxt, sigma=0.5)
    mu = action_mean(chattering, obs)
    assert size.item() == pytest.approx(mu.square().sum(dim=1).mean().item(), rel=1e-6) and size.item() > 1e-3
    half = (action_mean(chattering, a) + action_mean(chattering, b)) / 2          # the mean over the batch
    assert bias.item() == pytest.approx(half.square().sum().item(), rel=1e-5) and bias.item() < size.item()
    jump = (action_mean(chattering, a) - action_mean(chattering, b)).square().sum()
    assert jump.item() > 0.1
    assert temporal.item() == pytest.approx(jump.item(), rel=1e-6) and spatial.item() > 1e-3
    constant = policy()
    with torch.no_grad():
        constant.action_net.weight.zero_()
        constant.action_net.bias.fill_(0.3)
    temporal, spatial, size, bias = caps_terms(constant, obs, has_next, nxt, sigma=0.5)
    assert (temporal.item(), spatial.item()) == (0.0, 0.0)
    assert size.item() == pytest.approx(2 * 0.3 ** 2, rel=1e-6)       # a constant residual still has a size,
    assert bias.item() == pytest.approx(size.item(), rel=1e-6)        # and all of it is bias
    np.testing.assert_allclose(action_mean(constant, obs).detach().numpy(), 0.3)
    with torch.no_grad():
        constant.action_net.bias.zero_()
    assert caps_terms(constant, obs, has_next, nxt, sigma=0.5)[2:] == (0.0, 0.0)   # the zero residual: none


def test_the_norm_form_is_zero_for_a_constant_policy_and_the_unsquared_distance_of_a_chattering_one():
    a, b = torch.tensor([[1.0, -2.0, 0.5]]), torch.tensor([[-1.0, 2.0, 0.0]])
    obs = torch.cat([a, b] * 16)
    has_next, nxt = torch.arange(31), obs[1:]
    chattering = policy()
    temporal, spatial, size, bias = caps_terms(chattering, obs, has_next, nxt, sigma=0.5, norm="norm")
    jump = (action_mean(chattering, a) - action_mean(chattering, b)).norm()
    assert temporal.item() == pytest.approx(jump.item() - NORM_EPS, rel=1e-5) and spatial.item() > 1e-3
    mu = action_mean(chattering, obs)
    assert size.item() == pytest.approx(mu.norm(dim=1).mean().item() - NORM_EPS, rel=1e-4)
    constant = policy()
    with torch.no_grad():
        constant.action_net.weight.zero_()
        constant.action_net.bias.fill_(0.3)
    temporal, spatial, size, bias = caps_terms(constant, obs, has_next, nxt, sigma=0.5, norm="norm")
    assert (temporal.item(), spatial.item()) == (0.0, 0.0)
    assert size.item() == pytest.approx(0.3 * 2 ** 0.5 - NORM_EPS, rel=1e-5) and bias.item() == pytest.approx(size.item())


def test_the_norm_form_prices_a_small_move_more_and_a_large_one_less_than_the_square_at_their_crossing():
    """Scale-free against not: halving a squared term's argument quarters it; the norm only halves
    it. So with the two weighted to cost the same at a move of size c (the norm's weight 2c per
    squared weight 1, equal gradients there), below c the norm's gradient is the larger."""
    for size in (0.01, 0.05):
        x = torch.tensor([[size, 0.0]], requires_grad=True)
        (2 * 0.2 * distance(x, "norm")).sum().backward()
        g_norm = x.grad.norm().item()
        x.grad = None
        distance(x, "squared").sum().backward()
        assert g_norm > 2 * x.grad.norm().item()
    assert distance(torch.zeros(1, 3), "norm").item() == 0.0
    with pytest.raises(ValueError, match="caps_norm must be one of"):
        distance(torch.zeros(1, 3), "l1")


def test_no_successor_gives_a_zero_temporal_term_and_no_noise_no_spatial_term():
    obs = torch.ones(4, 3)
    temporal, spatial, _, _ = caps_terms(policy(), obs, torch.zeros(0, dtype=torch.long), obs[:0], sigma=0.0)
    assert temporal.item() == 0.0 and spatial is None


@pytest.mark.parametrize("norm", ["squared", "norm"])
def test_a_gradient_step_on_the_terms_lowers_them(norm):
    rng = np.random.default_rng(1)
    obs = torch.as_tensor(rng.normal(size=(64, 3)), dtype=torch.float32)
    has_next, nxt = torch.arange(63), obs[1:]
    pi = policy()
    optimiser = torch.optim.SGD(pi.parameters(), lr=1e-3)

    def terms() -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
        torch.manual_seed(7)  # the same spatial noise before and after the step
        return caps_terms(pi, obs, has_next, nxt, sigma=0.3, norm=norm)

    before = terms()
    optimiser.zero_grad()
    sum(before).backward()
    optimiser.step()
    after = terms()
    assert all(x.item() < y.item() for x, y in zip(after, before)), (after, before)


def pendulum(n_envs: int = 2) -> DummyVecEnv:
    return DummyVecEnv([lambda: gym.make("Pendulum-v1")] * n_envs)


def test_with_zero_weights_capsppo_updates_like_ppo_bit_for_bit():
    """Guards the copy of PPO.train: CapsPPO's loop is SB3's but for the CAPS lines."""
    params = []
    for cls in (PPO, CapsPPO):
        env = pendulum()
        env.seed(0)
        model = cls("MlpPolicy", env, n_steps=64, batch_size=32, n_epochs=2, seed=0, policy_kwargs={"net_arch": [16]})
        model.learn(256)
        params.append(model.policy.state_dict())
        env.close()
    assert params[0].keys() == params[1].keys()
    for name in params[0]:
        assert torch.equal(params[0][name], params[1][name]), name


def test_capsppo_refuses_bad_weights_and_dict_observations():
    with pytest.raises(ValueError, match="caps_temporal must be finite and >= 0"):
        CapsPPO("MlpPolicy", pendulum(1), caps_temporal=-0.1)
    with pytest.raises(ValueError, match="caps_spatial > 0 needs caps_sigma > 0"):
        CapsPPO("MlpPolicy", pendulum(1), caps_spatial=0.1)
    with pytest.raises(ValueError, match="residual_magnitude must be finite and >= 0"):
        CapsPPO("MlpPolicy", pendulum(1), residual_magnitude=-1.0)
    with pytest.raises(ValueError, match="residual_bias must be finite and >= 0"):
        CapsPPO("MlpPolicy", pendulum(1), residual_bias=float("nan"))
    with pytest.raises(ValueError, match="caps_norm must be one of"):
        CapsPPO("MlpPolicy", pendulum(1), caps_temporal=0.1, caps_norm="l1")

    class DictObs(gym.Env):
        observation_space = spaces.Dict({"policy": OBS})
        action_space = ACT

    with pytest.raises(ValueError, match="needs a Box observation space, got Dict"):
        CapsPPO("MultiInputPolicy", DummyVecEnv([DictObs]), caps_temporal=0.1)


def test_a_short_caps_run_logs_both_terms_and_saves_a_model_ppo_can_load(tmp_path):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    config = tmp_path / "ppo.yml"
    config.write_text("Pendulum-v1:\n  n_envs: 2\n  n_timesteps: 256\n  policy_kwargs: {net_arch: [32, 32]}\n"
                      "  n_steps: 64\n  batch_size: 64\n  n_epochs: 2\n"
                      "  caps_temporal: 0.5\n  caps_spatial: 0.2\n  caps_sigma: 0.1\n"
                      "  residual_magnitude: 0.3\n  residual_bias: 0.4\n  caps_norm: norm\n")
    out = train(Args(algo="ppo", env_id="Pendulum-v1", config=str(config), seed=0, out=str(tmp_path / "run"), vec="dummy",
                     eval_freq=0, final_eval_episodes=0, checkpoint_freq=0, progress_bar=False, verbose=0))
    events = EventAccumulator(str(out / "tb"))
    events.Reload()
    for tag in ("train/caps_temporal", "train/caps_spatial", "train/residual_magnitude", "train/residual_bias"):
        values = [e.value for e in events.Scalars(tag)]
        # 2 rollouts of 128: SB3 writes the first update's records with the second rollout's
        assert len(values) == 1 and np.isfinite(values[0]) and values[0] > 0, (tag, values)
    assert load_train_config(out / "config.yml", "Pendulum-v1", "ppo").caps_kwargs() == {
        "caps_temporal": 0.5, "caps_spatial": 0.2, "caps_sigma": 0.1, "residual_magnitude": 0.3, "residual_bias": 0.4,
        "caps_norm": "norm"}
    resumed = load_model(out / "model.zip", "ppo", cls=CapsPPO)  # how --resume loads a checkpoint
    assert (resumed.caps_temporal, resumed.caps_spatial, resumed.caps_sigma, resumed.residual_magnitude,
            resumed.residual_bias, resumed.caps_norm) == (0.5, 0.2, 0.1, 0.3, 0.4, "norm")
    assert isinstance(resumed.rollout_buffer, CapsRolloutBuffer)
    plain = load_model(out / "model.zip", "ppo")  # how agents.evaluate loads it
    assert type(plain) is PPO and type(plain.rollout_buffer).__name__ == "RolloutBuffer"


# ---- config -------------------------------------------------------------------------------------
def entry(tmp_path, lines: str, algo: str = "ppo"):
    path = tmp_path / f"{algo}.yml"
    path.write_text(f"Pendulum-v1:\n  n_timesteps: 100\n{lines}")
    return load_train_config(path, "Pendulum-v1")


@pytest.mark.parametrize("line, message", [
    ("caps_temporal: -0.1", "field 'caps_temporal' must be >= 0"),
    ("caps_spatial: -1", "field 'caps_spatial' must be >= 0"),
    ("caps_sigma: -0.05", "field 'caps_sigma' must be >= 0"),
    ("caps_temporal: .nan", "field 'caps_temporal' must be a finite number, got nan"),
    ("caps_temporal: big", "field 'caps_temporal' must be a finite number, got 'big'"),
    ("caps_temporl: 0.1", "unknown field 'caps_temporl'.*did you mean 'caps_temporal'"),
    ("caps_spatial: 0.1", "field 'caps_sigma' \\(or 'caps_sigma_noise'\\) must be > 0 when caps_spatial > 0"),
    ("caps_spatial: 0.1\n  caps_sigma_noise: -1.0", "field 'caps_sigma_noise' must be >= 0"),
    ("caps_temporal: 0.1\n  caps_sigma_noise: 1.0", "field 'caps_sigma_noise' is 1.0 but caps_spatial is 0"),
    ("residual_magnitude: -0.5", "field 'residual_magnitude' must be >= 0"),
    ("residual_bias: -1", "field 'residual_bias' must be >= 0"),
    ("caps_temporal: 0.1\n  caps_norm: l1", "field 'caps_norm' must be one of \\('squared', 'norm'\\), got 'l1'"),
    ("caps_norm: norm", "field 'caps_norm' is 'norm' but no CAPS term is on"),
])
def test_a_bad_caps_field_is_an_error_naming_it(tmp_path, line, message):
    with pytest.raises(ValueError, match=message):
        entry(tmp_path, f"  {line}\n")


def test_caps_with_sac_is_an_error_naming_the_field(tmp_path):
    with pytest.raises(ValueError, match="field 'caps_temporal' \\(CAPS\\) applies to ppo only, not sac"):
        entry(tmp_path, "  caps_temporal: 0.1\n", algo="sac")
    with pytest.raises(ValueError, match="field 'residual_bias' \\(CAPS\\) applies to ppo only, not sac"):
        entry(tmp_path, "  residual_bias: 0.1\n", algo="sac")


def test_caps_is_off_in_the_shipped_entries_and_the_commented_example_loads(tmp_path):
    for algo in ("ppo", "sac"):
        for config in load_agent_file(config_path(algo)).values():
            assert config.caps_kwargs() == {} and not any(k.startswith("caps_") for k in config.to_entry())
    text = config_path("ppo").read_text()
    example = re.sub(r"^  # (caps_\w+:)", r"  \1", text, flags=re.M)
    assert example.count("\n  caps_") == 4
    (tmp_path / "ppo.yml").write_text(example)
    config = load_agent_file(tmp_path / "ppo.yml")["propgc_env/HumanoidBalance-v4"]
    assert config.caps_kwargs() == {"caps_temporal": 0.1, "caps_spatial": 0.1, "caps_sigma": 0.05}
    assert config.to_entry()["caps_sigma"] == 0.05



# ---- the spatial noise shaped by the env's sensor noise (caps_sigma_noise) ---------------------
NOISE = np.array([0.2, 0.0, 0.05])
"""The toy env's sensor noise per observation entry, observation units."""


class NoisySensors(gym.Env):
    """Random observations; ``observation_noise_std`` as HumanoidBalance's."""

    observation_space, action_space = OBS, ACT
    observation_noise_std = NOISE

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        return self.np_random.normal(0, [1.0, 3.0, 0.5]).astype(np.float32), {}

    def step(self, action):
        return self.np_random.normal(0, [1.0, 3.0, 0.5]).astype(np.float32), 0.0, False, False, {}


def test_spatial_sigma_is_the_common_part_and_the_noise_over_the_running_std_in_quadrature():
    assert spatial_sigma(0.1, 0.0, None, None) == 0.1                   # off: the float itself
    var = np.array([4.0, 1.0, 0.01])
    sigma = spatial_sigma(0.1, 2.0, NOISE, var, 1e-8)
    np.testing.assert_allclose(sigma, np.sqrt(0.1 ** 2 + (2.0 * NOISE / np.sqrt(var + 1e-8)) ** 2), rtol=1e-6)
    np.testing.assert_allclose(sigma, [np.hypot(0.1, 0.2), 0.1, np.hypot(0.1, 1.0)], rtol=1e-6)
    np.testing.assert_allclose(spatial_sigma(0.0, 1.0, NOISE, None), NOISE, rtol=1e-6)  # unnormalised: obs units


def test_capsppo_perturbs_each_entry_by_its_sensor_noise_over_vecnormalize_running_std(tmp_path):
    env = VecNormalize(DummyVecEnv([NoisySensors] * 2), norm_reward=False)
    model = CapsPPO("MlpPolicy", env, caps_spatial=1.0, caps_sigma=0.05, caps_sigma_noise=1.0, n_steps=64,
                    batch_size=64, n_epochs=1, seed=0, policy_kwargs={"net_arch": [16]})
    model.learn(256)
    var = env.obs_rms.var
    assert var[1] > 4.0                                                 # the running std has moved from 1
    np.testing.assert_allclose(model.spatial_sigma_now.numpy(), spatial_sigma(0.05, 1.0, NOISE, var, env.epsilon),
                               rtol=1e-6)
    model.save(tmp_path / "model.zip")
    resumed = load_model(tmp_path / "model.zip", "ppo", cls=CapsPPO)
    assert resumed.caps_sigma_noise == 1.0 and not hasattr(resumed, "spatial_sigma_now")


def test_caps_sigma_noise_needs_an_env_that_states_its_sensor_noise():
    with pytest.raises(ValueError, match="caps_sigma_noise > 0 needs an env with an observation_noise_std"):
        CapsPPO("MlpPolicy", pendulum(1), caps_spatial=1.0, caps_sigma_noise=1.0)

    class Silent(NoisySensors):
        observation_noise_std = np.zeros(3)

    with pytest.raises(ValueError, match="not all zero"):
        CapsPPO("MlpPolicy", DummyVecEnv([Silent]), caps_spatial=1.0, caps_sigma_noise=1.0)
    with pytest.raises(ValueError, match="caps_sigma_noise must be finite and >= 0"):
        CapsPPO("MlpPolicy", DummyVecEnv([NoisySensors]), caps_spatial=1.0, caps_sigma_noise=-1.0)
    CapsPPO("MlpPolicy", DummyVecEnv([NoisySensors]), caps_spatial=1.0, caps_sigma_noise=1.0)   # no caps_sigma needed
