"""Microseconds per call of each estimator and of tau_gc, against one mj_step of the same model.

    python benchmarks/bench_core.py [--robots hrp4_class jvrc1] [--number 2000] [--repeat 7]

Every figure is the median over ``--repeat`` runs of ``--number`` calls, all in one process,
so the ratio to ``mj_step`` is measured under the same load. Issue #2's target: the
proportional estimate plus tau_gc for all joints <= 0.25 x one mj_step. The backbone update is
the env's 200 Hz tick: sensors read from ``MjData``, faults, contact rule, estimate, tau_gc.
"""

from __future__ import annotations

import argparse
import statistics
import timeit

import mujoco
import numpy as np

from numba import njit

from propgc_env import compensation, estimation, robots, sim
from propgc_env.cli import positive_int
from propgc_env.controller import Backbone, apply_torque
from propgc_env.standing import settle
from propgc_env.faults import GaussianNoise
from propgc_env.optimisation import optimisation
from propgc_env.robots import Robot, RobotFileError


@njit(cache=True)
def _pinv_shares(A):  # pragma: no cover - compiled
    """What ``estimation._lever_shares`` replaced for two feet: the SVD least squares."""
    return np.linalg.pinv(A) @ np.array([1.0, 0.0, 0.0, 0.0])


def load_robot(name: str) -> Robot | None:
    """The robot, or None (after a message) when its model files are absent (e.g. JVRC-1 not
    beside the checkout); any other problem with the robot is an error (as ``propgc reproduce``)."""
    try:
        return robots.load(name)
    except RobotFileError as e:
        if "does not exist" in str(e):
            print(f"\n{name}: skipped, its model files are absent ({e})")
            return None
        raise


def median_us(fn, number: int, repeat: int, setup=lambda: None) -> float:
    """Median over ``repeat`` runs of ``number`` calls, ``setup()`` before each run."""
    fn()  # compile / warm caches
    runs = []
    for _ in range(repeat):
        setup()
        runs.append(timeit.timeit(fn, number=number))
    return statistics.median(runs) / number * 1e6


def bench(robot: Robot, number: int, repeat: int) -> list[tuple[str, float]]:
    """(label, median us per call) of mj_step first, then of each estimator and backbone stage."""
    m = robot.model
    data = settle(robot, 1.0)
    bb = Backbone(robot, "proportional")
    bb.reset(np.random.default_rng(0), data)
    r = sim.read(m, data, bb.idx)
    mask = np.ones(len(r.F_s), dtype=bool)
    M, com = compensation.supported_mass_and_com(bb.mm, r.body_com, mask)
    g = r.to_base(r.gravity)
    r_sc = r.to_base(r.sensor_pos - com)
    R_sole = np.einsum("ji,mjk->mik", r.R_base, r.sole_rotation)
    offset = r.to_base(r.sole_pos - r.sensor_pos)
    half = np.array([c.sole_half_extent for c in robot.config.contacts])
    F_p, T_p = estimation.proportional(r.F_s, r.T_s, M, g, r_sc, mask)
    F_w, T_w = r.to_world(F_p), r.to_world(T_p)
    out = np.empty(len(robot.joints))
    noisy = Backbone(robot, "proportional", faults=GaussianNoise(1.0, 0.1))
    noisy.reset(np.random.default_rng(0), data)
    blend = Backbone(robot, "proportional_blend")
    banded = Backbone(robot, "proportional_blend", direct_band_hz=robot.config.direct_band_hz, rate_hz=200.0)
    for b in (blend, banded):
        b.reset(np.random.default_rng(0), data)
    # mj_step baseline: the settled robot holding its standing torques (it stays standing
    # for the ``number`` steps of one run; each run starts again from the settled state)
    step_data = mujoco.MjData(m)
    tau_hold, _, _ = bb.step(r, robot.q_nominal, np.zeros(len(robot.joints)), robot.kp, robot.kd)

    def restart() -> None:
        step_data.qpos[:], step_data.qvel[:] = data.qpos, data.qvel
        apply_torque(step_data, bb.idx, tau_hold)
        mujoco.mj_forward(m, step_data)

    up = -g / np.linalg.norm(g)
    lever = np.ones((4, len(r_sc)))
    lever[1:] = (r_sc - np.outer(r_sc @ up, up)).T          # the sensors' horizontal offsets
    cases = [
        ("direct", lambda: estimation.direct(r.F_s, r.T_s, mask)),
        ("proportional", lambda: estimation.proportional(r.F_s, r.T_s, M, g, r_sc, mask)),
        ("model_only", lambda: estimation.model_only(M, g, r_sc, mask)),
        ("  its lever shares, closed form", lambda: estimation._lever_shares(lever)),
        ("  the same by pinv (the SVD it replaced)", lambda: _pinv_shares(lever)),
        ("optimisation", lambda: optimisation(M, g, r_sc, offset, R_sole, half, mask, F_s=r.F_s, T_s=r.T_s)),
        ("tau_gc, all joints", lambda: compensation.gravity_torque(bb.mm, r.anchors, r.axes, r.body_com,
                                                                    r.sensor_pos, F_w, T_w, mask, r.gravity, out)),
        ("proportional + tau_gc (backbone, compiled)", lambda: bb.estimate(r, r.F_s, r.T_s, in_contact=mask)),
        ("sim.read", lambda: sim.read(m, data, bb.idx)),
        ("backbone update (Backbone.update)", lambda: bb.update(data)),
        ("  with a Gaussian noise fault", lambda: noisy.update(data)),
        ("  proportional_blend (v2's backbone)", lambda: blend.update(data)),
        ("  blend + direct band (v3's backbone)", lambda: banded.update(data)),
    ]
    step = ("mj_step", median_us(lambda: mujoco.mj_step(m, step_data), number, repeat, restart))
    return [step] + [(label, median_us(fn, number, repeat)) for label, fn in cases]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--robots", nargs="+", default=["hrp4_class", "jvrc1"])
    parser.add_argument("--number", type=positive_int, default=2000, help="calls per timed run")
    parser.add_argument("--repeat", type=positive_int, default=7, help="timed runs; the median is reported")
    args = parser.parse_args()
    for name in args.robots:
        robot = load_robot(name)
        if robot is None:
            continue
        rows = bench(robot, args.number, args.repeat)
        step = rows[0][1]
        print(f"\n{name} (nv = {robot.model.nv})")
        print(f"{'':44s} {'us/call':>9s} {'x mj_step':>10s}")
        for label, us in rows:
            print(f"{label:44s} {us:9.2f} {us / step:10.3f}")


if __name__ == "__main__":
    main()
