"""A behavioural fingerprint of an env: what it does, not what its source files say.

``rollout_sha256`` is the sha256 of a short seeded rollout: the observation of
``reset(seed=0)`` and then the observation, reward and end flags of each of ``STEPS`` steps with
the all-zero action (clipped into the action box), with the run's env kwargs. Every number is
written with ``DIGITS`` significant digits (values below ``FLOOR`` in magnitude as 0) before
hashing, so float noise in the last bits does not change it, while any change of the dynamics,
observation, reward, scenario draw or default kwargs that shows in the first steps does. Edits
that do not change the behaviour (comments, other modules, refactorings) leave it as it was.

agents.train stores it in ``run.json`` (``env_fingerprint``); agents.evaluate recomputes it for
the run's env kwargs and warns when it differs (:func:`check_run_env`).
"""

from __future__ import annotations

import hashlib
import sys
from pathlib import Path
from typing import Any

import numpy as np

from agents.envs import build_env
from agents.runs import RunError

STEPS = 20
"""Zero-action steps after the reset."""
SEED = 0
"""Seed of the reset."""
DIGITS = 10
"""Significant digits kept of each number."""
FLOOR = 1e-9
"""Numbers smaller than this in magnitude are hashed as 0 (noise around zero)."""


def _text(x: Any) -> str:
    a = np.asarray(x, dtype=np.float64).ravel()
    a = np.where(np.abs(a) < FLOOR, 0.0, a)
    return " ".join(f"{v:.{DIGITS}g}" for v in a)


def env_fingerprint(env_id: str, env_kwargs: dict[str, Any]) -> dict[str, Any]:
    """The fingerprint record of ``env_id`` built with ``env_kwargs`` (see the module docstring):
    ``{"env_id", "env_kwargs", "seed", "steps", "digits", "rollout_sha256"}``. Builds the env
    through :func:`~agents.envs.build_env`: kwargs it does not take, or cannot reset and step
with, are a ``RunError``."""
    env = build_env(env_id, env_kwargs)
    h = hashlib.sha256()
    try:
        h.update(f"{env.observation_space} {env.action_space}\n".encode())
        obs, _ = env.reset(seed=SEED)
        h.update(_text(obs).encode() + b"\n")
        space = env.action_space
        action = np.zeros(space.shape, dtype=space.dtype)
        if hasattr(space, "low"):
            action = np.clip(action, space.low, space.high)
        for _ in range(STEPS):
            obs, reward, terminated, truncated, _ = env.step(action)
            h.update(f"{_text(obs)} | {_text(reward)} | {bool(terminated)} {bool(truncated)}\n".encode())
            if terminated or truncated:
                break
    except (TypeError, ValueError, LookupError, ArithmeticError) as e:  # kwargs the constructor took but cannot run
        raise RunError(f"{env_id} with env kwargs {env_kwargs} fails in its first steps: {type(e).__name__}: {e}") from e
    finally:
        env.close()
    return {"env_id": env_id, "env_kwargs": dict(env_kwargs), "seed": SEED, "steps": STEPS, "digits": DIGITS,
            "rollout_sha256": h.hexdigest()}


def check_run_env(run_dir: Path, run: dict[str, Any] | None, env_id: str, env_kwargs: dict[str, Any],
                  who: str = "evaluate") -> str:
    """Compare the env as it behaves now with the fingerprint in the run's ``run.json`` (``run``,
    None if the run has none): ``"same"``, or ``"changed"`` / ``"unknown"`` (a run from before
    fingerprints were recorded) with one warning line on stderr, prefixed ``[who]``."""
    saved = (run or {}).get("env_fingerprint")
    if not saved or not saved.get("rollout_sha256"):
        print(f"[{who}] WARNING: {run_dir / 'run.json'} has no behavioural env fingerprint (a run from before "
              f"agents recorded one): cannot check that {env_id} still behaves as it did in training", file=sys.stderr)
        return "unknown"
    now = env_fingerprint(env_id, env_kwargs)["rollout_sha256"]
    if now == saved["rollout_sha256"]:
        return "same"
    print(f"[{who}] WARNING: {env_id} with {env_kwargs} behaves differently from when {run_dir} was trained "
          f"(seeded zero-action rollout sha256 {saved['rollout_sha256'][:12]} -> {now[:12]}); "
          "scores may not be comparable", file=sys.stderr)
    return "changed"
