"""Which episodes of a suite rock from foot to foot: the hip-roll gravity torque's swing per episode.

    python scripts/faults_rocking.py RUN [RUN ...] [--law-of RUN] [--suite faults] [--episodes 50]
        [--seed 20000] [--threshold 10] [--worst K]

Under biased or misaligned foot sensors the stance can fall into a 1-3 Hz cycle from foot to foot
(docs/study_history.md, "Where `faults`' posture error is"); the backbone's hip-roll ``tau_gc`` then swings by
tens of N·m. For each policy run folder (its own env kwargs, deterministic actions, VecNormalize
statistics frozen), and with ``--law-of RUN`` for the zero action in that run's env (the built-in
posture law alone), this plays episodes ``seed + i`` of ``--suite`` and prints, per arm, the
episodes whose larger hip-roll ``tau_gc`` std after the first 2 s exceeds ``--threshold`` N·m,
their stds, and the median over all episodes; then where the arm's posture error lies: the RMS of
``info["posture_error"]`` (rad, the action joints' set-point error) over the rocking and the other
episodes, in the first 2 s and after; with ``--worst K``, the K episodes that carry the most of
the error after 2 s, each with its torso joints' largest angle std (the torso's share of a cycle)
and its faults.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

from agents.evaluate import load_run, make_eval_env, zero_policy
from propgc_env.cli import positive_float, positive_int

SETTLE_S = 2.0
"""Left out of each episode's swing (s): the start-up."""

TORSO = ("WAIST", "CHEST")
"""Name prefixes of the torso's joints (hrp4_class's WAIST_Y, CHEST_P, CHEST_R)."""


def hip_roll_swing(run: Path, suite: str, episodes: int, seed: int,
                   zero_action: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray, list]:
    """``(swing, posture, torso, faults)``: (episodes,) the larger of the two hip-roll joints'
    ``info["tau_gc"]`` std after :data:`SETTLE_S`, N·m; (episodes, 2) the mean square of
    ``info["posture_error"]`` (rad²) before and after it; (episodes,) the largest std after it
    of the torso's action joints' angles (:data:`TORSO`, rad; NaN without them); and each
    episode's ``info["faults"]``; with ``run``'s policy (or the zero action) in ``run``'s env on
    ``suite`` (the run loaded, its env built and normalised as ``agents.evaluate`` does it)."""
    loaded = load_run(run)
    config = loaded.config.replace(env_kwargs={**loaded.config.env_kwargs, "scenario": suite})
    venv = make_eval_env(config, None if zero_action else loaded.files)
    try:
        u = venv.get_attr("unwrapped")[0]
        names = [u.model.joint(int(j)).name for j in u.backbone.idx.joint_ids]
        hips = [i for i, name in enumerate(names) if name.endswith("HIP_R")]
        if len(hips) != 2:
            raise SystemExit(f"{config.env_id}: expected two *HIP_R joints, found {[names[i] for i in hips]}")
        policy = (zero_policy(venv.action_space) if zero_action
                  else lambda obs: loaded.model.predict(obs, deterministic=True)[0])
        qpos_torso = np.array([u.action_joint_qpos[i] for i, name in enumerate(u.action_joints)
                               if name.startswith(TORSO)], dtype=int)
        settle = round(SETTLE_S * u.policy_hz)
        swing, posture, torso, faults = np.zeros(episodes), np.zeros((episodes, 2)), np.full(episodes, np.nan), []
        for i in range(episodes):
            venv.seed(seed + i)
            obs = venv.reset()
            taus, errors, angles = [], [], []
            while True:
                obs, _, dones, infos = venv.step(policy(obs))
                taus.append(infos[0]["tau_gc"][hips])
                errors.append(infos[0]["posture_error"])
                if dones[0]:
                    faults.append(infos[0]["faults"])
                    break
                angles.append(u.data.qpos[qpos_torso].copy())   # before the reset that ends it
            swing[i] = np.array(taus)[settle:].std(axis=0).max() if len(taus) > settle + 1 else np.nan
            sq = np.square(errors)
            posture[i] = sq[:settle].mean(), sq[settle:].mean() if len(sq) > settle else np.nan
            if len(qpos_torso) and len(angles) > settle + 1:
                torso[i] = np.array(angles)[settle:].std(axis=0).max()
    finally:
        venv.close()
    return swing, posture, torso, faults


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("runs", nargs="*", type=Path, help="policy run folders (model.zip, config.yml, ...)")
    p.add_argument("--law-of", type=Path, help="also the zero action in this run's env")
    p.add_argument("--suite", default="faults")
    p.add_argument("--episodes", type=positive_int, default=50)
    p.add_argument("--seed", type=int, default=20000)
    p.add_argument("--threshold", type=positive_float, default=10.0, help="N·m: an episode rocks above it")
    p.add_argument("--worst", type=int, default=0, metavar="K",
                   help="also the K episodes that carry the most posture error after the first 2 s")
    args = p.parse_args()
    if args.worst < 0:
        p.error(f"--worst must be >= 0, got {args.worst}")
    torch.set_num_threads(1)
    arms = ([("zero action, " + str(args.law_of), args.law_of, True)] if args.law_of else []) + \
        [(str(r), r, False) for r in args.runs]
    if not arms:
        raise SystemExit("give at least one run folder or --law-of")
    for label, run, zero in arms:
        swing, posture, torso, faults = hip_roll_swing(run, args.suite, args.episodes, args.seed, zero)
        rocks = swing > args.threshold
        rocking = np.flatnonzero(rocks)
        print(f"{label}\n  rocking ({len(rocking)} of {args.episodes}): episodes {rocking.tolist()}, "
              f"hip-roll tau_gc std {np.round(swing[rocking], 1).tolist()} N·m; median over all "
              f"{np.nanmedian(swing):.2f} N·m")
        for name, rows in (("rocking", rocks), ("the others", ~rocks)):
            if rows.any():
                first, after = np.sqrt(np.nanmean(posture[rows], axis=0)) * 1e3
                print(f"  posture RMS, {name}: {first:.2f} mrad in the first {SETTLE_S:.0f} s, {after:.2f} after")
        after = posture[:, 1]
        for i in np.argsort(-np.nan_to_num(after))[:args.worst]:
            print(f"  episode {i}: {1e3 * np.sqrt(after[i]):.2f} mrad after {SETTLE_S:.0f} s "
                  f"({100 * after[i] / np.nansum(after):.0f} % of the episodes' mean squares), torso joint "
                  f"std {1e3 * torso[i]:.1f} mrad, hip-roll tau_gc std {swing[i]:.1f} N·m; faults {list(faults[i])}")


if __name__ == "__main__":
    main()
