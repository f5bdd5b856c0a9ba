"""Where the built-in posture law changes which episodes fall, and how little it takes.

    python scripts/law_edges.py RUN [--suite hard] [--episodes 50] [--seed 20000] [--policy]
        [--law-without JOINT ...] [--law-gain K ...]
    python scripts/law_edges.py RUN --suite hard --episode 20006 --hold-after 0 97 98 1000

RUN is a policy run folder whose env has ``posture_integral`` (issue 19's recipes). The first form
plays episodes ``seed + i`` of ``--suite`` under the backbone alone (the run's env without the law,
:data:`ALONE`) and under the law alone (the zero action in the run's env); with ``--policy`` also
under the run's policy (deterministic, VecNormalize frozen); with ``--law-without`` also under the
law computed here with those action joints left out of it (their offsets stay 0); with
``--law-gain`` also under the law alone at each of those ``posture_integral`` gains. It prints each
arm's falls, the episodes where an arm falls and the backbone alone stands or the other way round
(for the policy also those where it falls and the law alone stands), and each arm's posture RMS
(``info["posture_error"]``, rad: over all steps, and the mean of the episodes' RMS as
``agents.evaluate`` reports it, with its ratio to the backbone alone's).

The second form plays the one episode seeded ``--episode`` under the backbone alone with the law
computed here and held (its offsets frozen) after ``--hold-after`` env steps each, and prints, per
hold, whether the episode falls and the three largest offsets when the law was held (mrad). First
it checks the law computed here against the env's own on that episode (the fall steps and the
largest difference of the offsets applied).

The law computed here is ``HumanoidBalanceEnv``'s (``offset <- clip(offset - k dt (q - q_nom),
+-action_scale)`` on the action joints, ``q`` their angles before the step, rad, ``k`` the run's
``posture_integral``), given to the env without the law as the action ``offset / action_scale``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

from agents.evaluate import load_run, make_eval_env, run_episodes, zero_policy
from propgc_env.cli import positive_float, positive_int

ALONE = {"posture_integral": None, "posture_integral_start": "zero", "posture_integral_start_s": 0.0}
"""The run's env kwargs that leave the backbone alone (no law); the studies' ``baseline_env_kwargs``."""

FOREVER = 1 << 62
"""A hold after more steps than any episode has: the law never held."""


def _env(loaded, suite: str, alone: bool, policy: bool, gain: float | None = None):
    """The run's env on ``suite``: without the law (``alone``), with the run's statistics
    (``policy``), with the law at ``gain`` (1/s) instead of the run's ``posture_integral``."""
    kwargs = {**loaded.config.env_kwargs, "scenario": suite, **(ALONE if alone else {}),
              **({"posture_integral": gain} if gain is not None else {})}
    return make_eval_env(loaded.config.replace(env_kwargs=kwargs), loaded.files if policy else None)


class PythonLaw:
    """The env's posture law as an action for the env without it (module docstring), with the
    joints in ``without`` left out and held after ``hold_after`` steps. Its state starts again with
    each episode (a new ``env.episode`` draw); :attr:`offset` is the offset now (after the hold,
    the held one) and :attr:`applied` the episode's offsets applied at each step (rad)."""

    def __init__(self, loaded, u, venv, without=(), hold_after: int = FOREVER):
        k = loaded.config.env_kwargs.get("posture_integral")
        if k is None:
            raise SystemExit(f"{loaded.config.env_kwargs}: the run's env has no posture_integral")
        names = list(u.action_joints)
        unknown = sorted(set(without) - set(names))
        if unknown:
            raise SystemExit(f"--law-without: {unknown} are not action joints; they are {names}")
        self.u, self.dtype, self.names = u, venv.action_space.dtype, names
        self.step_gain, self.scale = float(k) * u.dt, u.action_scale
        self.mask = np.array([n not in without for n in names])
        self.hold_after, self.episode = hold_after, None

    def __call__(self, obs):
        if self.u.episode is not self.episode:       # the first step after a reset
            self.episode, self.offset, self.applied = self.u.episode, np.zeros(len(self.names)), []
        if len(self.applied) < self.hold_after:
            err = self.u.action_joint_error
            self.offset = np.clip(self.offset - self.step_gain * err * self.mask, -self.scale, self.scale)
        self.applied.append(self.offset.copy())
        return (self.offset / self.scale)[None].astype(self.dtype)


def outcomes(loaded, suite: str, episodes: int, seed: int, arm: str, without=(),
             gain: float | None = None) -> tuple[np.ndarray, float, float]:
    """``(falls (episodes,) bool, posture RMS over all steps, the mean of the episodes' posture
    RMS (agents.evaluate's figure), rad)`` of episodes ``seed + i`` under ``arm``: "alone", "law"
    (at ``gain`` when given), "policy" or "law without" (:class:`PythonLaw` without the joints
    ``without``), played by :func:`agents.evaluate.run_episodes`."""
    venv = _env(loaded, suite, alone=arm in ("alone", "law without"), policy=arm == "policy", gain=gain)
    try:
        if arm == "policy":
            act = lambda obs: loaded.model.predict(obs, deterministic=True)[0]  # noqa: E731
        elif arm == "law without":
            act = PythonLaw(loaded, venv.get_attr("unwrapped")[0], venv, without)
        else:
            act = zero_policy(venv.action_space)
        stats = run_episodes(venv, act, episodes, seed)
    finally:
        venv.close()
    steps, rms = np.asarray(stats.lengths), np.asarray(stats.posture_rms)
    return np.asarray(stats.falls), float(np.sqrt(np.sum(rms ** 2 * steps) / np.sum(steps))), float(rms.mean())


def held_law(loaded, suite: str, seed: int, hold_after: int) -> tuple[int | None, PythonLaw]:
    """The episode seeded ``seed`` under the backbone alone with :class:`PythonLaw` held after
    ``hold_after`` env steps: ``(the fall's step or None, the law)``."""
    venv = _env(loaded, suite, alone=True, policy=False)
    try:
        law = PythonLaw(loaded, venv.get_attr("unwrapped")[0], venv, hold_after=hold_after)
        stats = run_episodes(venv, law, 1, seed)
    finally:
        venv.close()
    return (stats.lengths[0] if stats.falls[0] else None), law


def law_check(loaded, suite: str, seed: int) -> tuple[int | None, int | None, float]:
    """:class:`PythonLaw` against the env's own law on the episode seeded ``seed``: ``(fall step
    here, fall step in the env, the largest difference of the offsets applied over the steps both
    ran, rad)``."""
    here, law = held_law(loaded, suite, seed, FOREVER)
    venv = _env(loaded, suite, alone=False, policy=False)
    try:
        u, zero, seen = venv.get_attr("unwrapped")[0], zero_policy(venv.action_space), []

        def act(obs):                                # the env's offsets as the previous step left them
            seen.append(u.set_point_offsets)
            return zero(obs)

        stats = run_episodes(venv, act, 1, seed)
    finally:
        venv.close()
    env, applied = (stats.lengths[0] if stats.falls[0] else None), seen[1:]   # seen[0]: the reset's
    n = min(len(applied), len(law.applied))
    return here, env, float(np.abs(np.array(applied[:n]) - np.array(law.applied[:n])).max())


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("run", type=Path, help="policy run folder whose env has posture_integral")
    p.add_argument("--suite", default="hard")
    p.add_argument("--episodes", type=positive_int, default=50)
    p.add_argument("--seed", type=int, default=20000)
    p.add_argument("--policy", action="store_true", help="also the run's policy")
    p.add_argument("--law-without", nargs="+", default=[], metavar="JOINT",
                   help="also the law computed here without these action joints")
    p.add_argument("--law-gain", type=positive_float, nargs="+", default=[], metavar="K",
                   help="also the law alone at these posture_integral gains (1/s) instead of the run's")
    p.add_argument("--episode", type=int, help="one episode's seed: the hold sweep")
    p.add_argument("--hold-after", type=int, nargs="+", default=[], help="env steps before the law is held")
    args = p.parse_args()
    if args.episode is None and args.hold_after:
        p.error("--hold-after needs --episode")
    if args.episode is not None:
        if not args.hold_after or min(args.hold_after) < 0:
            p.error("--episode needs --hold-after with env step counts >= 0")
        if args.policy or args.law_without or args.law_gain:
            p.error("--policy, --law-without and --law-gain are for the suite form, not with --episode")
    torch.set_num_threads(1)
    loaded = load_run(args.run)
    if loaded.config.env_kwargs.get("posture_integral") is None:
        raise SystemExit(f"{args.run}: its env has no posture_integral, so the law alone is the backbone alone")
    if args.episode is not None:
        here, env, diff = law_check(loaded, args.suite, args.episode)
        print(f"episode {args.episode}, {args.suite}: the law here falls at step {here}, the env's at {env}; "
              f"offsets differ by at most {diff:.1e} rad")
        for n in args.hold_after:
            step, law = held_law(loaded, args.suite, args.episode, n)
            held = law.offset
            top = np.argsort(-np.abs(held))[:3]
            print(f"  held after {n} steps: {'falls at step ' + str(step) if step else 'stands'}; largest "
                  f"offsets " + ", ".join(f"{law.names[i]} {1e3 * held[i]:+.1f}" for i in top) + " mrad")
        return
    arms = ["alone", "law"] + (["policy"] if args.policy else []) + (["law without"] if args.law_without else [])
    # "law without" first: a joint name it does not know is an error before the other arms' episodes
    results = {arm: outcomes(loaded, args.suite, args.episodes, args.seed, arm, args.law_without)
               for arm in sorted(arms, key=lambda arm: arm != "law without")}
    for k in args.law_gain:
        arms.append(f"law at {k:g} /s")
        results[arms[-1]] = outcomes(loaded, args.suite, args.episodes, args.seed, "law", gain=k)
    falls = {arm: f for arm, (f, _, _) in results.items()}
    print(f"{args.suite}, episodes {args.seed}-{args.seed + args.episodes - 1} (the run's law: "
          f"{loaded.config.env_kwargs['posture_integral']:g} /s):")
    for arm in arms:
        label = arm + (" " + " ".join(args.law_without) if arm == "law without" else "")
        mean_rms = results[arm][2]
        line = (f"  {label}: falls in {falls[arm].sum()} of {args.episodes}, posture RMS {results[arm][1]:.4f} rad "
                f"(episodes' mean {1e3 * mean_rms:.2f} mrad, x{mean_rms / results['alone'][2]:.2f} the backbone alone's)")
        if arm != "alone":
            worse = np.flatnonzero(falls[arm] & ~falls["alone"]) + args.seed
            better = np.flatnonzero(~falls[arm] & falls["alone"]) + args.seed
            line += f"; falls where the backbone alone stands: {worse.tolist()}; stands where it falls: {better.tolist()}"
        if arm == "policy":
            line += f"; falls where the law alone stands: {(np.flatnonzero(falls[arm] & ~falls['law']) + args.seed).tolist()}"
        print(line)


if __name__ == "__main__":
    main()
