"""PPO with CAPS smoothness regularisation of the policy mean (Mysore et al., ICRA 2021).

CAPS ("Conditioning for Action Policy Smoothness") adds two terms to the policy loss, both on the
deterministic action mean ``mu(s)`` (the action the policy takes with ``deterministic=True``,
before SB3 clips it to the action box; in the policy's action units):

- temporal, weight ``lambda_T``: ``mean ||mu(s_t) - mu(s_{t+1})||^2`` over pairs of consecutive
  rollout observations of the same env inside one episode;
- spatial, weight ``lambda_S``: ``mean ||mu(s) - mu(s~)||^2``, ``s~ = s + N(0, diag(sigma_S^2))``,
  ``sigma_S`` the same on every entry (``caps_sigma``) or, with ``caps_sigma_noise`` = k > 0, per
  entry ``sqrt(caps_sigma^2 + (k sigma_obs / std)^2)``: ``sigma_obs`` the noise the env's sensors
  add to that entry (the env's ``observation_noise_std``), ``std`` its running std (VecNormalize;
  1 without), so that "near s" means within the noise the policy is fed (:func:`spatial_sigma`);

and two more, not CAPS's, on the same mean: the residual's own size, weight ``lambda_M``
(``residual_magnitude``): ``mean ||mu(s)||^2``, and its bias, weight ``lambda_B``
(``residual_bias``): ``||mean mu(s)||^2``, the square of the minibatch's mean action (a constant
offset pays it in full; a response whose sign follows the state mostly averages out). A residual
that the env cancels in steady state (HumanoidBalance's integral posture law,
``posture_integral``, drives the joints back to ``q_nom`` whatever constant offset the policy
holds) has a null direction that no reward term pins: a trained policy holds an arbitrary
constant offset there (0.15-0.17 action units RMS under calm suites, issue 19), which costs
posture error while the law takes it out after every reset and change. These terms price that
drift; both are zero for the zero residual.

``||.||^2`` sums over the action's dimensions; the means run over a minibatch's samples. The
observations are the ones the policy sees, as stored in the rollout buffer: with VecNormalize,
``s`` and ``sigma_S`` are in normalised units (running std 1).

The form of the four distances, ``caps_norm``: ``"squared"`` (the default, ``||x||^2``, squared
action units) or ``"norm"``, the paper's unsquared distance (action units), smoothed at zero as
``sqrt(||x||^2 + eps^2) - eps`` (:data:`NORM_EPS`; still exactly zero at zero). The two differ in
how they price small against large: a squared term is scale-free (halve every action and every
term falls by 4, so the *share* of the motion that is step-to-step jitter is whatever the reward
leaves it), while a norm's gradient keeps its full size down to ``eps``, so it drives a small
jitter or a small calm offset to zero (as an L1 penalty does) and charges a large reactive move
only in proportion to it. :class:`CapsPPO` mirrors ``stable_baselines3.PPO.train`` of SB3 2.9.2
(``stable_baselines3/ppo/ppo.py``); the lines it adds are marked ``# CAPS``. With every weight
zero its update is PPO's, bit for bit (``tests/test_caps.py``). Box observations and Box actions only.
"""

from __future__ import annotations

from collections.abc import Generator
from typing import Any, NamedTuple

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3 import PPO
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.utils import explained_variance
from torch.nn import functional as F

from agents.config import CAPS_NORMS


class CapsRolloutSamples(NamedTuple):
    """SB3's ``RolloutBufferSamples`` fields, then each sample's successor in its episode."""

    observations: th.Tensor
    actions: th.Tensor
    old_values: th.Tensor
    old_log_prob: th.Tensor
    advantages: th.Tensor
    returns: th.Tensor
    has_next: th.Tensor
    """``(M,)`` int64: the rows of this minibatch whose observation has a successor in the rollout."""
    next_observations: th.Tensor
    """``(M, *obs_shape)``: the observation one step after row ``has_next[i]``, same env, same episode."""


def successor_index(episode_starts: np.ndarray) -> np.ndarray:
    """For each rollout sample, the flat index of the next sample of the same env and episode.

    ``episode_starts``: ``(n_steps, n_envs)``, 1 where the observation is an episode's first (the
    buffer's own array, laid out as collected). Returns ``(n_steps * n_envs,)`` int64 in SB3's
    flattened layout (``RolloutBuffer.swap_and_flatten``: env-major, sample ``(t, env)`` at
    ``env * n_steps + t``): the index of ``(t + 1, env)``, or -1 where ``t`` is the rollout's last
    step or ``(t + 1, env)`` starts a new episode (the step at ``t`` ended one).
    """
    n_steps, n_envs = episode_starts.shape
    t = np.arange(n_steps)[:, None]
    env = np.arange(n_envs)[None, :]
    successor = env * n_steps + t + 1
    ends = np.ones((n_steps, n_envs), dtype=bool)
    ends[:-1] = episode_starts[1:] != 0
    return np.where(ends, -1, successor).T.reshape(-1).astype(np.int64)


class CapsRolloutBuffer(RolloutBuffer):
    """A ``RolloutBuffer`` whose minibatches carry each sample's successor (:class:`CapsRolloutSamples`)."""

    successor: np.ndarray
    """:func:`successor_index` of the rollout being served."""

    def get(self, batch_size: int | None = None) -> Generator[CapsRolloutSamples, None, None]:
        self.successor = successor_index(self.episode_starts)  # episode_starts keeps its (n_steps, n_envs) layout
        yield from super().get(batch_size)

    def _get_samples(self, batch_inds: np.ndarray, env=None) -> CapsRolloutSamples:
        successor = self.successor[batch_inds]
        has_next = np.flatnonzero(successor >= 0)
        return CapsRolloutSamples(*super()._get_samples(batch_inds, env), self.to_torch(has_next).long(),
                                  self.to_torch(self.observations[successor[has_next]]))


NORM_EPS = 1e-3
"""Where the ``"norm"`` form's smoothing takes over (action units): below it the distance is
quadratic, ``||x||^2 / (2 eps)``; the policy's smallest step-to-step moves worth pricing are
about 10 x larger (a chatter of 0.01 action units per entry)."""


def distance(x: th.Tensor, norm: str) -> th.Tensor:
    """Per row of ``x`` ``(batch, n)``: ``||x||^2`` (``"squared"``) or ``sqrt(||x||^2 + eps^2) - eps``
    (``"norm"``); both zero exactly where the row is zero, and differentiable there."""
    square = x.square().sum(dim=-1)
    if norm == "squared":
        return square
    if norm == "norm":
        return (square + NORM_EPS ** 2).sqrt() - NORM_EPS
    raise ValueError(f"caps_norm must be one of {CAPS_NORMS}, got {norm!r}")


def action_mean(policy: ActorCriticPolicy, obs: th.Tensor) -> th.Tensor:
    """``mu(s)``: the policy's deterministic action, ``(batch, action_dim)``, before clipping."""
    return policy.get_distribution(obs).mode()


def spatial_sigma(caps_sigma: float, noise_scale: float, noise_std: np.ndarray | None,
                  running_var: np.ndarray | None, epsilon: float = 1e-8) -> float | np.ndarray:
    """``sigma_S`` of the spatial term, in the units the policy sees (module docstring).

    ``caps_sigma``: the common part; ``noise_scale``: ``caps_sigma_noise`` (k); ``noise_std``:
    ``(n_obs,)`` the env's sensor noise per entry, observation units (None when ``k == 0``);
    ``running_var`` / ``epsilon``: VecNormalize's ``obs_rms.var`` and ``epsilon`` (None: the
    observation is not normalised). Returns ``caps_sigma`` itself when ``k == 0``, else the
    ``(n_obs,)`` float32 ``sqrt(caps_sigma^2 + (k noise_std / sqrt(running_var + epsilon))^2)``.
    """
    if noise_scale == 0:
        return caps_sigma
    std = 1.0 if running_var is None else np.sqrt(np.asarray(running_var, dtype=np.float64) + epsilon)
    return np.sqrt(caps_sigma ** 2 + (noise_scale * np.asarray(noise_std, dtype=np.float64) / std) ** 2).astype(np.float32)


def caps_terms(policy: ActorCriticPolicy, obs: th.Tensor, has_next: th.Tensor, next_obs: th.Tensor,
               sigma: float | th.Tensor, norm: str = "squared") -> tuple[th.Tensor, th.Tensor | None, th.Tensor, th.Tensor]:
    """The unweighted terms of a minibatch (module docstring), differentiable in the policy's parameters.

    ``obs``: ``(B, *obs_shape)``; ``has_next``: ``(M,)`` rows of ``obs`` with a successor
    ``next_obs`` ``(M, *obs_shape)``; ``sigma``: ``sigma_S`` in observation units, a float or a
    tensor of one per entry (:func:`spatial_sigma`); ``norm``: the distances' form
    (:func:`distance`). Returns the temporal term (0 when ``M == 0``), the spatial term (None when
    ``sigma`` is the float 0), the magnitude term ``mean d(mu(s))`` and the bias term
    ``d(mean mu(s))`` (over ``obs``), each a scalar in squared action units (``"squared"``: ``d =
    ||.||^2``) or action units (``"norm"``). One forward pass over all the observations involved.
    """
    spatial_on = isinstance(sigma, th.Tensor) or sigma > 0
    perturbed = [obs + sigma * th.randn_like(obs)] if spatial_on else []
    mu = action_mean(policy, th.cat([obs, next_obs, *perturbed]))
    mu_s, mu_next, mu_perturbed = th.split(mu, [len(obs), len(next_obs), len(mu) - len(obs) - len(next_obs)])
    temporal = distance(mu_s[has_next] - mu_next, norm).mean() if len(has_next) else mu.new_zeros(())
    spatial = distance(mu_s - mu_perturbed, norm).mean() if spatial_on else None
    return temporal, spatial, distance(mu_s, norm).mean(), distance(mu_s.mean(dim=0), norm)


class CapsPPO(PPO):
    """``stable_baselines3.PPO`` with the CAPS terms added to its loss (module docstring).

    ``caps_temporal`` (``lambda_T``), ``caps_spatial`` (``lambda_S``), ``residual_magnitude``
    (``lambda_M``) and ``residual_bias`` (``lambda_B``) weight the terms, ``caps_sigma`` is
    ``sigma_S`` (observation units, as the policy sees them) and ``caps_sigma_noise`` its part
    that follows the env's sensor noise (:func:`spatial_sigma`: the env must have an
    ``observation_noise_std`` of the observation's shape, read at every update, with VecNormalize's
    running std of that moment); all >= 0, and ``caps_spatial > 0`` needs ``caps_sigma > 0`` or
    ``caps_sigma_noise > 0``. Logged each update, unweighted, averaged over its minibatches:
    ``train/caps_temporal``, ``train/residual_magnitude``, ``train/residual_bias`` and, when
    ``caps_sigma > 0``, ``train/caps_spatial`` (and ``train/caps_sigma``, the mean ``sigma_S`` over
    the entries, with ``caps_sigma_noise > 0``). ``caps_norm`` is the form of all four terms
    (:data:`CAPS_NORMS`). The other arguments are PPO's; the rollout buffer is a
    :class:`CapsRolloutBuffer`.
    """

    def __init__(self, policy: str | type[ActorCriticPolicy], env: Any, caps_temporal: float = 0.0,
                 caps_spatial: float = 0.0, caps_sigma: float = 0.0, residual_magnitude: float = 0.0,
                 residual_bias: float = 0.0, caps_norm: str = "squared", caps_sigma_noise: float = 0.0,
                 **kwargs: Any):
        for name, value in (("caps_temporal", caps_temporal), ("caps_spatial", caps_spatial), ("caps_sigma", caps_sigma),
                            ("residual_magnitude", residual_magnitude), ("residual_bias", residual_bias),
                            ("caps_sigma_noise", caps_sigma_noise)):
            if not (np.isfinite(value) and value >= 0):
                raise ValueError(f"CapsPPO: {name} must be finite and >= 0, got {value}")
        if caps_spatial > 0 and caps_sigma == 0 and caps_sigma_noise == 0:
            raise ValueError("CapsPPO: caps_spatial > 0 needs caps_sigma > 0 or caps_sigma_noise > 0 "
                             "(the spatial term is zero without noise)")
        if caps_norm not in CAPS_NORMS:
            raise ValueError(f"CapsPPO: caps_norm must be one of {CAPS_NORMS}, got {caps_norm!r}")
        if kwargs.get("rollout_buffer_class") not in (None, CapsRolloutBuffer):
            raise ValueError("CapsPPO: rollout_buffer_class must be CapsRolloutBuffer (its samples carry the successors)")
        self.caps_temporal, self.caps_spatial, self.caps_sigma = caps_temporal, caps_spatial, caps_sigma
        self.residual_magnitude, self.residual_bias, self.caps_norm = residual_magnitude, residual_bias, caps_norm
        self.caps_sigma_noise = caps_sigma_noise
        super().__init__(policy, env, **{**kwargs, "rollout_buffer_class": CapsRolloutBuffer})
        if caps_sigma_noise > 0 and self.env is not None:
            self._spatial_sigma()               # the env's noise checked now, not at the first update

    def _spatial_sigma(self) -> float | th.Tensor:
        """This update's ``sigma_S`` (:func:`spatial_sigma`): ``caps_sigma`` itself, or with
        ``caps_sigma_noise`` a tensor of one per observation entry from the env's sensor noise
        and VecNormalize's running std now."""
        if self.caps_sigma_noise == 0:
            return self.caps_sigma
        where = "CapsPPO: caps_sigma_noise > 0 needs an env with an observation_noise_std"
        try:
            noise = np.asarray(self.env.get_attr("observation_noise_std", [0])[0], dtype=np.float64)
        except AttributeError as e:
            raise ValueError(f"{where} (the per-entry std of its sensor noise); {e}") from None
        if noise.shape != self.observation_space.shape or not np.isfinite(noise).all() or (noise < 0).any() \
                or not noise.any():
            raise ValueError(f"{where} of the observation's shape {self.observation_space.shape}, finite, >= 0 and "
                             f"not all zero; got shape {noise.shape}, max {noise.max(initial=0.0)}")
        normalize = self.get_vec_normalize_env()
        var, eps = ((normalize.obs_rms.var, normalize.epsilon) if normalize is not None and normalize.norm_obs
                    else (None, 0.0))
        sigma = spatial_sigma(self.caps_sigma, self.caps_sigma_noise, noise, var, eps)
        return th.as_tensor(sigma, device=self.device)

    def _setup_model(self) -> None:
        if not isinstance(self.observation_space, spaces.Box):
            raise ValueError(f"CapsPPO needs a Box observation space, got {type(self.observation_space).__name__} "
                             f"(a Dict observation would need its policy part perturbed alone: not supported)")
        if not isinstance(self.action_space, spaces.Box):
            raise ValueError(f"CapsPPO needs a Box action space (a continuous action mean), "
                             f"got {type(self.action_space).__name__}")
        self.rollout_buffer_class = CapsRolloutBuffer  # not saved (below): set again on load
        super()._setup_model()

    def _excluded_save_params(self) -> list[str]:
        # The zip then loads as a plain PPO (agents.evaluate) without importing this module's buffer.
        return [*super()._excluded_save_params(), "rollout_buffer_class", "spatial_sigma_now"]

    def _add_caps(self, loss: th.Tensor, rollout_data: CapsRolloutSamples, caps_temporal: list[float],
                  caps_spatial: list[float], magnitude: list[float], bias: list[float]) -> th.Tensor:
        """The CAPS lines of :meth:`train`: ``loss`` plus the weighted terms of a minibatch (their unweighted
        values appended to ``caps_temporal``, ``caps_spatial``, ``magnitude`` and ``bias``)."""
        temporal, spatial, size, offset = caps_terms(self.policy, rollout_data.observations,  # CAPS
                                                     rollout_data.has_next, rollout_data.next_observations,
                                                     self.spatial_sigma_now, self.caps_norm)
        caps_temporal.append(temporal.item())  # CAPS
        magnitude.append(size.item())  # CAPS
        bias.append(offset.item())  # CAPS
        if self.caps_temporal > 0:  # CAPS
            loss = loss + self.caps_temporal * temporal  # CAPS
        if self.residual_magnitude > 0:  # CAPS
            loss = loss + self.residual_magnitude * size  # CAPS
        if self.residual_bias > 0:  # CAPS
            loss = loss + self.residual_bias * offset  # CAPS
        if spatial is not None:  # CAPS
            caps_spatial.append(spatial.item())  # CAPS
            if self.caps_spatial > 0:  # CAPS
                loss = loss + self.caps_spatial * spatial  # CAPS
        return loss

    def train(self) -> None:
        """PPO's update (SB3 2.9.2 ``PPO.train``) with the weighted CAPS terms added to each minibatch's loss."""
        # Switch to train mode (this affects batch norm / dropout)
        self.policy.set_training_mode(True)
        # Update optimizer learning rate
        self._update_learning_rate(self.policy.optimizer)
        # Compute current clip range
        clip_range = self.clip_range(self._current_progress_remaining)  # type: ignore[operator]
        # Optional: clip range for the value function
        if self.clip_range_vf is not None:
            clip_range_vf = self.clip_range_vf(self._current_progress_remaining)  # type: ignore[operator]

        entropy_losses = []
        pg_losses, value_losses = [], []
        clip_fractions = []
        caps_temporal, caps_spatial, magnitude, bias = [], [], [], []  # CAPS
        self.spatial_sigma_now = self._spatial_sigma()  # CAPS

        continue_training = True
        # train for n_epochs epochs
        for epoch in range(self.n_epochs):
            approx_kl_divs = []
            # Do a complete pass on the rollout buffer
            for rollout_data in self.rollout_buffer.get(self.batch_size):
                actions = rollout_data.actions  # a Box action space (checked in _setup_model)

                values, log_prob, entropy = self.policy.evaluate_actions(rollout_data.observations, actions)
                values = values.flatten()
                # Normalize advantage
                advantages = rollout_data.advantages
                # Normalization does not make sense if mini batchsize == 1, see GH issue #325
                if self.normalize_advantage and len(advantages) > 1:
                    advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)

                # ratio between old and new policy, should be one at the first iteration
                ratio = th.exp(log_prob - rollout_data.old_log_prob)

                # clipped surrogate loss
                policy_loss_1 = advantages * ratio
                policy_loss_2 = advantages * th.clamp(ratio, 1 - clip_range, 1 + clip_range)
                policy_loss = -th.min(policy_loss_1, policy_loss_2).mean()

                # Logging
                pg_losses.append(policy_loss.item())
                clip_fraction = th.mean((th.abs(ratio - 1) > clip_range).float()).item()
                clip_fractions.append(clip_fraction)

                if self.clip_range_vf is None:
                    # No clipping
                    values_pred = values
                else:
                    # Clip the difference between old and new value
                    # NOTE: this depends on the reward scaling
                    values_pred = rollout_data.old_values + th.clamp(
                        values - rollout_data.old_values, -clip_range_vf, clip_range_vf
                    )
                # Value loss using the TD(gae_lambda) target
                value_loss = F.mse_loss(rollout_data.returns, values_pred)
                value_losses.append(value_loss.item())

                # Entropy loss favor exploration
                if entropy is None:
                    # Approximate entropy when no analytical form
                    entropy_loss = -th.mean(-log_prob)
                else:
                    entropy_loss = -th.mean(entropy)

                entropy_losses.append(entropy_loss.item())

                loss = policy_loss + self.ent_coef * entropy_loss + self.vf_coef * value_loss

                loss = self._add_caps(loss, rollout_data, caps_temporal, caps_spatial, magnitude, bias)  # CAPS

                # Calculate approximate form of reverse KL Divergence for early stopping
                # see issue #417: https://github.com/DLR-RM/stable-baselines3/issues/417
                # and discussion in PR #419: https://github.com/DLR-RM/stable-baselines3/pull/419
                # and Schulman blog: http://joschu.net/blog/kl-approx.html
                with th.no_grad():
                    log_ratio = log_prob - rollout_data.old_log_prob
                    approx_kl_div = th.mean((th.exp(log_ratio) - 1) - log_ratio).cpu().numpy()
                    approx_kl_divs.append(approx_kl_div)

                if self.target_kl is not None and approx_kl_div > 1.5 * self.target_kl:
                    continue_training = False
                    if self.verbose >= 1:
                        print(f"Early stopping at step {epoch} due to reaching max kl: {approx_kl_div:.2f}")
                    break

                # Optimization step
                self.policy.optimizer.zero_grad()
                loss.backward()
                # Clip grad norm
                th.nn.utils.clip_grad_norm_(self.policy.parameters(), self.max_grad_norm)
                self.policy.optimizer.step()

            self._n_updates += 1
            if not continue_training:
                break

        explained_var = explained_variance(self.rollout_buffer.values.flatten(), self.rollout_buffer.returns.flatten())

        # Logs
        self.logger.record("train/entropy_loss", np.mean(entropy_losses))
        self.logger.record("train/policy_gradient_loss", np.mean(pg_losses))
        self.logger.record("train/value_loss", np.mean(value_losses))
        self.logger.record("train/approx_kl", np.mean(approx_kl_divs))
        self.logger.record("train/clip_fraction", np.mean(clip_fractions))
        self.logger.record("train/loss", loss.item())
        self.logger.record("train/explained_variance", explained_var)
        self.logger.record("train/caps_temporal", np.mean(caps_temporal))  # CAPS
        self.logger.record("train/residual_magnitude", np.mean(magnitude))  # CAPS
        self.logger.record("train/residual_bias", np.mean(bias))  # CAPS
        if caps_spatial:  # CAPS
            self.logger.record("train/caps_spatial", np.mean(caps_spatial))  # CAPS
        if isinstance(self.spatial_sigma_now, th.Tensor):  # CAPS
            self.logger.record("train/caps_sigma", self.spatial_sigma_now.mean().item())  # CAPS
        if hasattr(self.policy, "log_std"):
            self.logger.record("train/std", th.exp(self.policy.log_std).mean().item())

        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/clip_range", clip_range)
        if self.clip_range_vf is not None:
            self.logger.record("train/clip_range_vf", clip_range_vf)
