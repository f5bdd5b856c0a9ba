"""A diagnostic the paper does not have: how large a sideways push the closed loop survives.

Our start-up and loading runs show that, with the proportional estimator in the loop, a
standing robot can fall into a sustained foot-to-foot rocking that the direct estimator does
not show. This experiment measures the threshold: from a settled stance under stiff position
control (every joint), with the estimator in the loop, a lateral force of ``force`` N is applied
at the base COM for ``duration`` s (impulse ``force * duration`` N·s); after ``late_s`` s the
foot-load asymmetry tells whether the stance came back to rest.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from .. import gains
from ..controller import Backbone
from ..robots.base import Robot
from . import common

FORCES = (0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 40.0)
"""Lateral push forces, N (for 0.1 s)."""


@dataclass
class PushResult:
    """Per estimator, per force: late asymmetry peak-to-peak, single-support fraction, fall time.

    Attributes:
        robot, forces (N), t_push (s), duration (s), run_s (s), late_s (s).
        asymmetry_ptp, single_support, fell_at: estimator -> (len(forces),) arrays.
    """

    robot: str
    forces: tuple[float, ...]
    t_push: float
    duration: float
    run_s: float
    late_s: float
    asymmetry_ptp: dict[str, np.ndarray]
    single_support: dict[str, np.ndarray]
    fell_at: dict[str, np.ndarray]


def run(robot: Robot, forces: tuple[float, ...] = FORCES, estimators: tuple[str, ...] = ("proportional", "direct"),
        t_push: float = 0.5, duration: float = 0.1, run_s: float = 8.0, late_s: float = 3.0,
        progress: bool = False) -> PushResult:
    """Push the settled robot sideways (+y, world) once per force and estimator."""
    base = mujoco.mj_name2id(robot.model, mujoco.mjtObj.mjOBJ_BODY, robot.config.base_body)
    asym, single, fell = {}, {}, {}
    for est in estimators:
        a, s, f = [], [], []
        for force in forces:
            data = common.settled(robot)
            loop = Backbone(robot, est)
            loop.reset(np.random.default_rng(0), data)

            def push(t, d, force=force):
                d.xfrc_applied[base, :3] = (0.0, force if t_push <= t < t_push + duration else 0.0, 0.0)
            tr = common.run(robot, data, loop, run_s, *gains.stiff(robot), external=push,
                            progress=f"push {est} {force:g} N" if progress else None)
            r = common.rocking(tr, tr.t >= run_s - late_s)
            a.append(r["asymmetry_ptp"])
            s.append(r["single_support_fraction"])
            f.append(common.fall_time(tr))
        asym[est], single[est], fell[est] = np.array(a), np.array(s), np.array(f)
    return PushResult(robot=robot.config.name, forces=tuple(forces), t_push=t_push, duration=duration,
                      run_s=run_s, late_s=late_s, asymmetry_ptp=asym, single_support=single, fell_at=fell)
