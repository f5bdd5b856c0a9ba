"""A zero-action episode of each env id on each physics step: when it falls, or its peak tilt.

    .venv/bin/python scripts/zero_action_steps.py --robot booster_t1 --ids v3 v4 \
        --timesteps 0.005 0.0025 robot --seed 0

Each (id, timestep) is one ``gym.make(f"propgc_env/HumanoidBalance-{id}", robot=R, timestep=T)``
episode reset with ``--seed``, zero action to the time limit (10 s), default scenario. ``robot``
is the robot file's ``env_timestep`` (v4's default). The figures of the Booster T1 in the README
and in ``configs/robots/booster_t1.yaml`` come from this command.
"""

from __future__ import annotations

import argparse
import warnings

import numpy as np

import propgc_env  # noqa: F401  (registers the ids)
from propgc_env.envs import make_version


def _timestep(text: str) -> float | str:
    return text if text == "robot" else float(text)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--robot", default="booster_t1")
    p.add_argument("--ids", nargs="+", default=["v2", "v3", "v4"], help="versions, e.g. v3 v4")
    p.add_argument("--timesteps", nargs="+", type=_timestep, default=[0.005, 0.0025, "robot"],
                   help="physics steps, s, or 'robot' (the robot file's env_timestep)")
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args()
    for version in args.ids:
        for ts in args.timesteps:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")          # the T1's converted servos, the 5 ms step's warning
                env = make_version(f"propgc_env/HumanoidBalance-{version}", robot=args.robot, timestep=ts)
            env.reset(seed=args.seed)
            tilt, zero = 0.0, np.zeros(env.action_space.shape)
            while True:
                _, _, term, trunc, info = env.step(zero)
                tilt = max(tilt, info["tilt"])
                if term or trunc:
                    break
            step = env.unwrapped.model.opt.timestep * 1e3
            outcome = f"falls at {info['time']:.2f} s" if term else f"stands {info['time']:.0f} s"
            print(f"{version} timestep={ts} ({step:g} ms): {outcome}, peak tilt {tilt:.3f} rad")
            env.close()


if __name__ == "__main__":
    main()
