"""Typed agent configurations, read from rl-baselines3-zoo style YAML (``configs/agents/<algo>.yml``).

One file per algorithm, keyed by Gymnasium env id; each entry holds the run-level fields of
:class:`TrainConfig` and, flat beside them as in the zoo, the algorithm's hyperparameters
(:class:`PPOHyperparams` or :class:`SACHyperparams`)::

    propgc_env/HumanoidBalance-v0:
      n_envs: 2                  # parallel envs (SubprocVecEnv or DummyVecEnv)
      n_timesteps: 200000        # total env steps, all envs together
      policy: MlpPolicy
      normalize: {norm_obs: true, norm_reward: true}   # VecNormalize; `true` = these defaults
      policy_kwargs: {net_arch: {pi: [64, 64], vf: [64, 64]}, activation_fn: tanh}
      env_kwargs: {robot: hrp4_class, backbone: proportional, scenario: default}
      n_steps: 1024              # PPO hyperparameters from here on
      learning_rate: lin_3.0e-4  # "lin_X": linear decay from X to 0

Every field is type-checked and an unknown field is a ``ValueError`` that names it (with a
suggestion), so a typo never silently falls back to a default. ``TrainConfig.to_yaml()`` writes
the same format back, so a run directory's resolved ``config.yml`` loads with the same function.

**The zoo reads the shipped files too** (``python -m rl_zoo3.train --algo ppo --env
propgc_env/HumanoidBalance-v4 --gym-packages propgc_env -conf configs/agents/ppo.yml``; a test
holds it). For that the files follow the zoo's conventions: floats with a dot (``3.0e-4``; YAML
1.1 reads ``3e-4`` as a string, which this reader accepts but the zoo's schedule parser does not)
and ``policy_kwargs`` as the zoo's Python string (``"dict(activation_fn=nn.Tanh, ...)"``), which
:func:`zoo_policy_kwargs` reads here *without* evaluating it. The fields only this project knows
(``zero_init_head``, ``caps_*``) are not set in the shipped entries: the zoo would pass them to
the algorithm; set them with ``agents.train --overrides``. Files are read by
:func:`propgc_env.yamlfile.read` (size cap, no duplicate keys; aliases only as a merge ``<<: *x``).
"""

from __future__ import annotations

import ast
import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import yaml

from propgc_env import fields, yamlfile

CONFIG_DIR = Path(__file__).resolve().parents[1] / "configs" / "agents"
"""Where ``configs/agents/<algo>.yml`` live in the checkout."""

ACTIVATIONS: dict[str, str] = {"tanh": "Tanh", "relu": "ReLU", "elu": "ELU", "leaky_relu": "LeakyReLU", "gelu": "GELU",
                               "silu": "SiLU"}
"""``policy_kwargs.activation_fn`` name (case-insensitive) -> its ``torch.nn`` class name (torch is
imported only when a policy is built)."""


@dataclass(frozen=True)
class NormalizeConfig:
    """``VecNormalize`` settings (running mean/std of observations and of discounted returns)."""

    norm_obs: bool = True
    """Normalise observations with their running mean and std."""
    norm_reward: bool = True
    """Scale rewards by the running std of the discounted return (training only)."""
    clip_obs: float = 10.0
    """Clip normalised observations to ``[-clip_obs, clip_obs]``."""
    clip_reward: float = 10.0
    """Clip normalised rewards to ``[-clip_reward, clip_reward]``."""


@dataclass(frozen=True)
class PPOHyperparams:
    """``stable_baselines3.PPO`` constructor arguments (SB3 defaults)."""

    learning_rate: float | str = 3e-4
    """Adam step size; ``"lin_X"`` decays linearly from X to 0 over training."""
    n_steps: int = 2048
    """Steps per env per rollout (rollout size = ``n_steps * n_envs``)."""
    batch_size: int = 64
    """Minibatch size."""
    n_epochs: int = 10
    """Passes over each rollout."""
    gamma: float = 0.99
    """Discount factor (also VecNormalize's return discount)."""
    gae_lambda: float = 0.95
    """GAE lambda."""
    clip_range: float = 0.2
    """PPO ratio clip."""
    ent_coef: float = 0.0
    """Entropy bonus weight."""
    vf_coef: float = 0.5
    """Value loss weight."""
    max_grad_norm: float = 0.5
    """Gradient norm clip."""
    use_sde: bool = False
    """Generalised state-dependent exploration."""
    sde_sample_freq: int = -1
    """Resample the gSDE noise every n steps (-1: once per rollout)."""
    target_kl: float | None = None
    """Stop an update early when the approximate KL exceeds this."""
    normalize_advantage: bool = True
    """Normalise advantages per minibatch."""


@dataclass(frozen=True)
class SACHyperparams:
    """``stable_baselines3.SAC`` constructor arguments (SB3 defaults)."""

    learning_rate: float | str = 3e-4
    """Adam step size; ``"lin_X"`` decays linearly from X to 0 over training."""
    buffer_size: int = 1_000_000
    """Replay buffer capacity (transitions)."""
    learning_starts: int = 100
    """Random-action steps before the first gradient step."""
    batch_size: int = 256
    """Minibatch size."""
    tau: float = 0.005
    """Polyak coefficient of the target networks."""
    gamma: float = 0.99
    """Discount factor (also VecNormalize's return discount)."""
    train_freq: int = 1
    """Env steps between updates."""
    gradient_steps: int = 1
    """Gradient steps per update (-1: as many as env steps collected)."""
    ent_coef: float | str = "auto"
    """Entropy coefficient; ``"auto"`` or ``"auto_X"`` learns it (starting at X)."""
    target_update_interval: int = 1
    """Gradient steps between target updates."""
    target_entropy: float | str = "auto"
    """Target entropy for the learned coefficient (``"auto"``: ``-dim(action)``)."""
    use_sde: bool = False
    """Generalised state-dependent exploration."""
    sde_sample_freq: int = -1
    """Resample the gSDE noise every n steps (-1: once per rollout)."""


HYPERPARAMS: dict[str, type] = {"ppo": PPOHyperparams, "sac": SACHyperparams}
"""The hyperparameter dataclass of each algorithm name."""

RULES = fields.Rules(number_strings=True)
"""How :func:`propgc_env.fields.build` reads an entry: a float field takes a string that reads as
a number too (YAML 1.1 reads ``3e-4``, without a dot, as a string)."""

# (predicate, wording) pairs shared by several fields of RANGES
_POSITIVE_INT = (lambda x: x >= 1, ">= 1")
_POSITIVE = (lambda x: x > 0, "> 0")
_NON_NEGATIVE = (lambda x: x >= 0, ">= 0")
_UNIT = (lambda x: 0 < x <= 1, "in (0, 1]")

RANGES: dict[str, tuple[Callable[[float], bool], str]] = {
    "n_envs": _POSITIVE_INT, "n_timesteps": _POSITIVE_INT, "batch_size": _POSITIVE_INT, "n_steps": _POSITIVE_INT,
    "n_epochs": _POSITIVE_INT, "buffer_size": _POSITIVE_INT, "train_freq": _POSITIVE_INT,
    "target_update_interval": _POSITIVE_INT, "learning_starts": _NON_NEGATIVE,
    "gradient_steps": (lambda x: x == -1 or x >= 1, "-1 or >= 1"),
    "gamma": _UNIT, "tau": _UNIT, "gae_lambda": (lambda x: 0 <= x <= 1, "in [0, 1]"),
    "learning_rate": _POSITIVE, "clip_range": _POSITIVE, "max_grad_norm": _POSITIVE, "target_kl": _POSITIVE,
    "ent_coef": _NON_NEGATIVE, "vf_coef": _NON_NEGATIVE,
    "normalize.clip_obs": _POSITIVE, "normalize.clip_reward": _POSITIVE,
    "caps_temporal": _NON_NEGATIVE, "caps_spatial": _NON_NEGATIVE, "caps_sigma": _NON_NEGATIVE,
    "caps_sigma_noise": _NON_NEGATIVE,
    "residual_magnitude": _NON_NEGATIVE, "residual_bias": _NON_NEGATIVE,
}
"""Allowed range of each numeric field (by :meth:`TrainConfig.scalar_fields` name): a predicate and
its wording for the error. A number outside this table only has to be finite."""

CAPS_NORMS = ("squared", "norm")
"""The forms of the CAPS terms' distances (``caps_norm``; :mod:`agents.caps`)."""

_STRING_FORMS = {"learning_rate": "a number or 'lin_<number>'", "ent_coef": "a number, 'auto' or 'auto_<number>'",
                 "target_entropy": "a number or 'auto'"}
"""The string values each ``float | str`` field accepts, worded for the error."""


@dataclass(frozen=True)
class TrainConfig:
    """One entry of ``configs/agents/<algo>.yml``: what to train, on what, for how long."""

    env_id: str
    """Gymnasium id, e.g. ``"propgc_env/HumanoidBalance-v0"`` (the YAML key)."""
    algo: str
    """``"ppo"`` or ``"sac"`` (the file's algorithm)."""
    n_timesteps: int
    """Total environment steps, all envs together."""
    hyperparams: PPOHyperparams | SACHyperparams
    """The algorithm's constructor arguments."""
    n_envs: int = 1
    """Parallel environments."""
    policy: str = "MlpPolicy"
    """SB3 policy class name."""
    normalize: NormalizeConfig | None = None
    """``VecNormalize`` settings; ``None`` (YAML ``false``) for no normalisation."""
    policy_kwargs: dict[str, Any] = field(default_factory=dict)
    """Passed to the policy (``net_arch``, ``activation_fn`` by name, ``log_std_init``...)."""
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    """Passed to ``gym.make(env_id, **env_kwargs)``."""
    zero_init_head: bool = False
    """Zero the policy's action-mean layer (weights and bias) when the model is built, so that the
    untrained deterministic policy outputs the zero action: on HumanoidBalance, step 0 of training
    is the backbone alone (the residual starts at zero, as in Residual Policy Learning, Silver et
    al. 2018). The layer still learns; exploration comes from the policy's std (``log_std_init``)."""
    caps_temporal: float = 0.0
    """CAPS temporal weight ``lambda_T`` (PPO only; 0: off): adds ``lambda_T * mean ||mu(s_t) -
    mu(s_{t+1})||^2`` over consecutive samples of one env and episode to the policy loss
    (:mod:`agents.caps`; ``mu``: the deterministic action, in action units)."""
    caps_spatial: float = 0.0
    """CAPS spatial weight ``lambda_S`` (PPO only; 0: off): adds ``lambda_S * mean ||mu(s) -
    mu(s + N(0, sigma_S^2))||^2``; needs ``caps_sigma > 0`` or ``caps_sigma_noise > 0``."""
    caps_sigma: float = 0.0
    """CAPS spatial noise ``sigma_S``, in the units of the observation the policy sees (with
    ``normalize.norm_obs``: running std 1)."""
    caps_sigma_noise: float = 0.0
    """The part of ``sigma_S`` that follows the env's sensor noise (0: off): per observation
    entry ``sigma_S = sqrt(caps_sigma^2 + (caps_sigma_noise x noise / running std)^2)``, ``noise``
    the env's ``observation_noise_std`` (:func:`agents.caps.spatial_sigma`); 1 perturbs each entry
    by the noise its sensor adds."""
    residual_magnitude: float = 0.0
    """Weight ``lambda_M`` of the residual's size (PPO only; 0: off): adds ``lambda_M * mean
    ||mu(s)||^2`` to the policy loss (:mod:`agents.caps`: the constant offset that an env's
    integral posture law cancels is otherwise unpriced)."""
    residual_bias: float = 0.0
    """Weight ``lambda_B`` of the residual's bias (PPO only; 0: off): adds ``lambda_B * ||mean
    mu(s)||^2``, the square of each minibatch's mean action, to the policy loss (:mod:`agents.caps`)."""
    caps_norm: str = "squared"
    """The form of the four terms above (:data:`CAPS_NORMS`): ``"squared"`` (``||x||^2``,
    the weights per squared action unit) or ``"norm"`` (the CAPS paper's unsquared ``||x||``,
    smoothed at zero; the weights per action unit). Only with a term on."""

    # ---- construction -------------------------------------------------------------------------
    @classmethod
    def from_entry(cls, env_id: str, algo: str, entry: dict[str, Any], where: str = "") -> TrainConfig:
        """Build and check a config from one YAML entry (a flat dict, zoo style): the fields'
        types by :func:`propgc_env.fields.build`, their ranges by :meth:`validate`."""
        where = where or env_id
        if algo not in HYPERPARAMS:
            raise ValueError(f"{where}: unknown algo {algo!r}; expected one of {sorted(HYPERPARAMS)}")
        if not isinstance(entry, dict):
            raise ValueError(f"{where}: expected a mapping of fields, got {type(entry).__name__}")
        hp_cls = HYPERPARAMS[algo]
        run_fields = {f.name for f in dataclasses.fields(cls)} - {"env_id", "algo", "hyperparams"}
        hp_fields = {f.name for f in dataclasses.fields(hp_cls)}
        fields.check_keys(entry, run_fields | hp_fields, where)
        hp = fields.build(hp_cls, {k: v for k, v in entry.items() if k in hp_fields}, where, rules=RULES)
        run = {k: v for k, v in entry.items() if k in run_fields}
        if isinstance(run.get("policy_kwargs"), str):
            run["policy_kwargs"] = zoo_policy_kwargs(run["policy_kwargs"], f"{where}: field 'policy_kwargs'")
        if isinstance(run.get("normalize"), bool):          # true: VecNormalize with its defaults; false: none
            run["normalize"] = {} if run["normalize"] else None
        config = fields.build(cls, {**run, "env_id": env_id, "algo": algo, "hyperparams": hp}, where, rules=RULES)
        config.validate(where)
        return config

    def validate(self, where: str = "") -> None:
        """Range checks that the types alone do not catch; ``ValueError`` naming the field.

        Every number must be finite and, where the field has one, inside the range of
        :data:`RANGES`; the string forms (``lin_X``, ``auto_X``, ``auto``) are checked the same way.
        """
        where = where or self.env_id
        for name, value in self.scalar_fields().items():
            if isinstance(value, str):
                value = _string_number(name, value, where)
            if isinstance(value, float) and not math.isfinite(value):
                raise ValueError(f"{where}: field {name!r} must be finite, got {value}")
            if isinstance(value, (int, float)) and not isinstance(value, bool) and name in RANGES:
                ok, text = RANGES[name]
                if not ok(value):
                    raise ValueError(f"{where}: field {name!r} must be {text}, got {value}")
        caps = self.caps_kwargs()
        if caps and self.algo != "ppo":
            name = next(k for k, v in caps.items() if not isinstance(v, str) and v > 0)
            raise ValueError(f"{where}: field {name!r} (CAPS) applies to ppo only, not {self.algo}")
        if self.caps_spatial > 0 and self.caps_sigma == 0 and self.caps_sigma_noise == 0:
            raise ValueError(f"{where}: field 'caps_sigma' (or 'caps_sigma_noise') must be > 0 when caps_spatial > 0 "
                             f"(without noise the spatial term is 0)")
        if self.caps_sigma_noise > 0 and self.caps_spatial == 0:
            raise ValueError(f"{where}: field 'caps_sigma_noise' is {self.caps_sigma_noise} but caps_spatial is 0 "
                             f"(it shapes the spatial term's noise)")
        if self.caps_norm not in CAPS_NORMS:
            raise ValueError(f"{where}: field 'caps_norm' must be one of {CAPS_NORMS}, got {self.caps_norm!r}")
        if self.caps_norm != "squared" and not caps:
            raise ValueError(f"{where}: field 'caps_norm' is {self.caps_norm!r} but no CAPS term is on "
                             f"(caps_temporal, caps_spatial, residual_magnitude or residual_bias)")
        act = self.policy_kwargs.get("activation_fn")
        if act is not None and (not isinstance(act, str) or act.lower() not in ACTIVATIONS):
            raise ValueError(f"{where}: field 'policy_kwargs.activation_fn' must be one of {tuple(ACTIVATIONS)}, got {act!r}")

    def scalar_fields(self) -> dict[str, Any]:
        """The run-level numbers, the hyperparameters and the ``normalize.*`` settings, by field name."""
        fields: dict[str, Any] = {"n_envs": self.n_envs, "n_timesteps": self.n_timesteps, "caps_temporal": self.caps_temporal,
                                  "caps_spatial": self.caps_spatial, "caps_sigma": self.caps_sigma,
                                  "caps_sigma_noise": self.caps_sigma_noise, "residual_magnitude": self.residual_magnitude,
                                  "residual_bias": self.residual_bias}
        fields.update(dataclasses.asdict(self.hyperparams))
        if self.normalize is not None:
            fields.update({f"normalize.{k}": v for k, v in dataclasses.asdict(self.normalize).items()})
        return fields

    def replace(self, **changes: Any) -> TrainConfig:
        """A copy with some run-level fields changed (checked again)."""
        current = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        config = fields.build(TrainConfig, {**current, **changes}, "override", rules=RULES)
        config.validate("override")
        return config

    # ---- use ----------------------------------------------------------------------------------
    def algo_kwargs(self) -> dict[str, Any]:
        """Keyword arguments for ``ALGOS[algo](policy, env, **kwargs)``: hyperparameters with the
        learning-rate schedule and ``policy_kwargs`` resolved to SB3 objects."""
        kwargs = dataclasses.asdict(self.hyperparams)
        kwargs["learning_rate"] = learning_rate_schedule(self.hyperparams.learning_rate)
        kwargs["policy_kwargs"] = resolve_policy_kwargs(self.policy_kwargs)
        return kwargs

    def caps_kwargs(self) -> dict[str, float | str]:
        """``CapsPPO``'s arguments (:mod:`agents.caps`) when a CAPS weight, ``residual_magnitude`` or
        ``residual_bias`` is > 0, else ``{}`` (the last two and ``caps_sigma_noise`` in it only when
        > 0, ``caps_norm`` only when not ``"squared"``)."""
        residual = {k: v for k, v in (("residual_magnitude", self.residual_magnitude),
                                      ("residual_bias", self.residual_bias)) if v > 0}
        if self.caps_temporal == 0 and self.caps_spatial == 0 and not residual:
            return {}
        form = {"caps_norm": self.caps_norm} if self.caps_norm != "squared" else {}
        shaped = {"caps_sigma_noise": self.caps_sigma_noise} if self.caps_sigma_noise > 0 else {}
        return {"caps_temporal": self.caps_temporal, "caps_spatial": self.caps_spatial, "caps_sigma": self.caps_sigma,
                **shaped, **residual, **form}

    def to_entry(self) -> dict[str, Any]:
        """The flat YAML entry this config was (or could have been) read from."""
        entry: dict[str, Any] = {
            "n_envs": self.n_envs,
            "n_timesteps": self.n_timesteps,
            "policy": self.policy,
            "normalize": dataclasses.asdict(self.normalize) if self.normalize else False,
            "policy_kwargs": dict(self.policy_kwargs),
            "env_kwargs": dict(self.env_kwargs),
        }
        if self.zero_init_head:                    # written only when set: older run files stay as they were
            entry["zero_init_head"] = True
        for name in ("caps_temporal", "caps_spatial", "caps_sigma", "caps_sigma_noise", "residual_magnitude",
                     "residual_bias"):  # only when set
            if getattr(self, name) != 0:
                entry[name] = getattr(self, name)
        if self.caps_norm != "squared":
            entry["caps_norm"] = self.caps_norm
        entry.update(dataclasses.asdict(self.hyperparams))
        return entry

    def to_yaml(self) -> str:
        """``{env_id: entry}`` as YAML, loadable with :func:`load_train_config`."""
        return yaml.safe_dump({self.env_id: self.to_entry()}, sort_keys=False)


# ---- loading ------------------------------------------------------------------------------------
def config_path(algo: str) -> Path:
    """The shipped hyperparameter file of ``algo``: ``configs/agents/<algo>.yml``."""
    return CONFIG_DIR / f"{algo}.yml"


def load_agent_file(path: str | Path, algo: str | None = None) -> dict[str, TrainConfig]:
    """Every entry of a hyperparameter file, checked; ``algo`` defaults to the file's stem."""
    path = Path(path)
    algo = algo or path.stem
    raw = _read_mapping(path)
    return {env_id: TrainConfig.from_entry(str(env_id), algo, entry, f"{path} [{env_id}]") for env_id, entry in raw.items()}


def load_train_config(path: str | Path, env_id: str, algo: str | None = None) -> TrainConfig:
    """The entry for ``env_id`` in the hyperparameter file ``path``."""
    path = Path(path)
    algo = algo or path.stem
    raw = _read_mapping(path)
    if env_id not in raw:
        raise ValueError(f"{path}: no entry for env id {env_id!r}; entries: {sorted(raw)}")
    return TrainConfig.from_entry(env_id, algo, raw[env_id], f"{path} [{env_id}]")


def _read_mapping(path: Path) -> dict[Any, Any]:
    """The YAML file ``path`` parsed (:func:`propgc_env.yamlfile.read`, merge aliases allowed): a
    mapping from env id to fields (an empty file is ``{}``)."""
    try:
        raw = yamlfile.read(path, merges=True) or {}
    except ValueError as e:
        raise ValueError(f"{path}: {e}") from None
    if not isinstance(raw, dict):
        raise ValueError(f"{path}: expected a mapping from env id to fields")
    return raw


def parse_overrides(items: list[str]) -> dict[str, Any]:
    """``["robot=jvrc1", "max_steps=500"]`` -> ``{"robot": "jvrc1", "max_steps": 500}``.

    Values are read as YAML scalars/flow collections, so numbers, booleans, ``null`` and
    ``[1, 2]`` come out typed; anything else stays a string.
    """
    out: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise ValueError(f"override {item!r} is not of the form key=value")
        try:
            out[key.strip()] = yamlfile.loads(value) if value.strip() else ""
        except ValueError as e:
            raise ValueError(f"override {key.strip()!r}: {e}") from None
    return out


_ZOO_TEXT_CHARS = 2000
"""Longest ``policy_kwargs`` string read."""


def zoo_policy_kwargs(text: str, where: str = "policy_kwargs") -> dict[str, Any]:
    """rl-baselines3-zoo's string form of ``policy_kwargs`` (the zoo evaluates it as Python, with
    ``nn`` as ``torch.nn``) read *without* evaluating it, e.g.
    ``"dict(net_arch=dict(pi=[128, 128], vf=[128, 128]), activation_fn=nn.Tanh, log_std_init=-1.5)"``
    -> ``{"net_arch": {"pi": [128, 128], "vf": [128, 128]}, "activation_fn": "tanh", "log_std_init": -1.5}``.

    Accepted: ``dict(k=v, ...)`` calls and ``{"k": v}`` displays, lists, tuples (as lists),
    numbers (a leading minus too), strings, booleans, None, and ``nn.<Activation>`` (also
    ``th.nn.`` / ``torch.nn.``) for the activations of :data:`ACTIVATIONS` (read as their names).
    Anything else is a ``ValueError`` naming ``where``.
    """
    if len(text) > _ZOO_TEXT_CHARS:
        raise ValueError(f"{where}: longer than {_ZOO_TEXT_CHARS} characters")
    try:
        tree = ast.parse(text.strip(), mode="eval").body
    except SyntaxError as e:
        raise ValueError(f"{where}: not a Python expression: {e.msg}") from None
    classes = {cls: name for name, cls in ACTIVATIONS.items()}

    def read(node: ast.AST) -> Any:
        if isinstance(node, ast.Constant) and (node.value is None or isinstance(node.value, (bool, int, float, str))):
            return node.value
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub) and isinstance(node.operand, ast.Constant) \
                and isinstance(node.operand.value, (int, float)) and not isinstance(node.operand.value, bool):
            return -node.operand.value
        if isinstance(node, (ast.List, ast.Tuple)):
            return [read(e) for e in node.elts]
        if isinstance(node, ast.Dict) and all(isinstance(k, ast.Constant) and isinstance(k.value, str) for k in node.keys):
            return {k.value: read(v) for k, v in zip(node.keys, node.values)}
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "dict" and not node.args \
                and all(kw.arg is not None for kw in node.keywords):
            return {kw.arg: read(kw.value) for kw in node.keywords}
        dotted = ast.unparse(node) if isinstance(node, ast.Attribute) else ""
        module, _, cls = dotted.rpartition(".")
        if module in ("nn", "th.nn", "torch.nn") and cls in classes:
            return classes[cls]
        raise ValueError(f"{where}: cannot read {ast.unparse(node)[:60]!r} (dict(...), literals and "
                         f"nn.<{'|'.join(ACTIVATIONS.values())}> only; nothing is evaluated)")

    value = read(tree)
    if not isinstance(value, dict):
        raise ValueError(f"{where}: expected dict(...), got {text[:60]!r}")
    return value


# ---- SB3 objects from plain data ----------------------------------------------------------------
def learning_rate_schedule(value: float | str) -> float | Callable[[float], float]:
    """A constant, or for ``"lin_X"`` the linear schedule ``progress_remaining * X`` (1 -> 0)."""
    if isinstance(value, str):
        initial = float(value[4:])
        return _LinearSchedule(initial)
    return float(value)


@dataclass(frozen=True)
class _LinearSchedule:
    """Picklable linear schedule (SB3 saves the schedule in model.zip)."""

    initial: float

    def __call__(self, progress_remaining: float) -> float:
        return progress_remaining * self.initial


def resolve_policy_kwargs(policy_kwargs: dict[str, Any]) -> dict[str, Any]:
    """``policy_kwargs`` with ``activation_fn`` turned from a name into its ``torch.nn`` class."""
    import torch.nn as nn

    out = dict(policy_kwargs)
    if "activation_fn" in out:
        out["activation_fn"] = getattr(nn, ACTIVATIONS[str(out["activation_fn"]).lower()])
    return out


def _string_number(name: str, value: str, where: str) -> float | str:
    """The number a string field value stands for (``lin_X``, ``auto_X`` -> X; checked like the
    field's plain numbers), ``"auto"`` itself where the field learns its value; otherwise
    ``ValueError`` naming the field and the forms it accepts (:data:`_STRING_FORMS`)."""
    if name == "learning_rate" and value.startswith("lin_") and fields.reads_as_float(value[4:]):
        return float(value[4:])
    if name in ("ent_coef", "target_entropy") and value == "auto":
        return value
    if name == "ent_coef" and value.startswith("auto_") and fields.reads_as_float(value[5:]):
        initial = float(value[5:])
        if not initial > 0:  # SB3 learns log(ent_coef) from this start
            raise ValueError(f"{where}: field 'ent_coef' must start its learned value > 0, got {value!r}")
        return initial
    raise ValueError(f"{where}: field {name!r} must be {_STRING_FORMS.get(name, 'a number')}, got {value!r}")
