"""Where the built-in posture law changes which episodes fall, and how little it takes.

    python scripts/law_edges.py RUN [--suite hard] [--episodes 50] [--seed 20000] [--policy]
        [--law-without JOINT ...] [--law-gain K ...] [--causes [--push-edge 0.6]]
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

With ``--causes`` it also prints, per episode, its strongest push's capture ratio
(:func:`propgc_env.experiments.suites.capture_ratios`, 1 at the bound of stopping it without a
step) and its heaviest load's static COM shift over the distance to the support edge
(:func:`propgc_env.experiments.suites.load_ratios`), with the arms that fall there, and then each
arm's falls among the episodes whose push is below ``--push-edge`` of the bound (issue 19's 0.6),
by bins of the load's ratio.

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
from propgc_env.experiments.suites import capture_ratios, load_ratios

LOAD_BINS = (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6)
"""Edges of the load-ratio bins ``--causes`` counts falls in (the last bin is open above; a ratio
of exactly 0 is an episode without a load, its own row)."""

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
    p.add_argument("--causes", action="store_true",
                   help="also each episode's push capture ratio and load shift ratio, and the falls by them")
    p.add_argument("--push-edge", type=positive_float, default=0.6,
                   help="with --causes: the push ratio below which an episode counts as within reach (issue 19: 0.6)")
    args = p.parse_args()
    if args.episode is None and args.hold_after:
        p.error("--hold-after needs --episode")
    if args.episode is not None:
        if not args.hold_after or min(args.hold_after) < 0:
            p.error("--episode needs --hold-after with env step counts >= 0")
        if args.policy or args.law_without or args.law_gain or args.causes:
            p.error("--policy, --law-without, --law-gain and --causes are for the suite form, not with --episode")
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
    if args.causes:
        print_causes(loaded, args.suite, args.episodes, args.seed, args.push_edge, falls, arms)


def print_causes(loaded, suite: str, episodes: int, seed: int, push_edge: float, falls: dict[str, np.ndarray],
                 arms: list[str]) -> None:
    """The ``--causes`` tables (module docstring): per episode, then the falls of the episodes
    within reach of the push bound by bins of the load ratio. The ratios are the backbone alone's
    env's (the run's kwargs without the law: the same draws as every arm's)."""
    kwargs = {k: v for k, v in {**loaded.config.env_kwargs, **ALONE}.items() if k != "scenario"}
    push = np.asarray(capture_ratios(suite, episodes, seed, loaded.config.env_id, kwargs))
    load = np.asarray(load_ratios(suite, episodes, seed, loaded.config.env_id, kwargs))
    print("\nper episode (push: strongest push / capture bound; load: heaviest load's COM shift / "
          "distance to the support edge):")
    print(f"  {'episode':>8s} {'push':>5s} {'load':>5s}  falls")
    for i in np.argsort(-load, kind="stable"):
        who = [arm for arm in arms if falls[arm][i]]
        print(f"  {seed + i:8d} {push[i]:5.2f} {load[i]:5.2f}  {', '.join(who) if who else '-'}")
    reach = push < push_edge
    print(f"\nepisodes whose push is below {push_edge:g} of the bound ({reach.sum()} of {episodes}): falls by load ratio")
    print(f"  {'load ratio':>12s} {'episodes':>8s}  " + "  ".join(f"{arm:>12s}" for arm in arms))
    edges = [*LOAD_BINS, np.inf]
    rows = [("no load", load == 0.0)] + [
        (f"{lo:g}-{hi:g}" if np.isfinite(hi) else f">= {lo:g}", (load > 0.0) & (load >= lo) & (load < hi))
        for lo, hi in zip(edges, edges[1:])]
    for label, where in rows:
        sel = reach & where
        if sel.any():
            print(f"  {label:>12s} {sel.sum():8d}  " + "  ".join(f"{falls[arm][sel].sum():12d}" for arm in arms))


if __name__ == "__main__":
    main()
