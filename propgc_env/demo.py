"""A one-minute demo of proportional gravity compensation on the built-in HRP-4-class robot.

    python -m propgc_env.demo [--robot hrp4_class] [--out out/demo]

1. Exactness: standing still, direct and proportional tau_gc of the right knee against the
   torque MuJoCo needs to hold the posture.
2. Sensor errors (the paper's Table I cases), estimators side by side on the same readings.
3. Impedance under load (the paper's Fig. 4 idea): hips compliant (K = 100 N·m/rad,
   D = 5 N·m·s/rad), 10 kg hung at the elbows; with proportional compensation in the loop the
   hips yield to the load, with direct they do not (direct swallows the load).
4. Stability (ours, ``propgc analyse stability``): with the env's compliant legs a sideways push
   leaves the paper's loop rocking from foot to foot; the stabilised ``proportional_blend``
   (v1's and v2's backbone) and direct at 1 kHz come back to rest.
5. The push basin (ours, ``propgc analyse basin``): on the env, with a zero action, a 120 N
   forward push fells v2's blend and not direct compensation; v4's default, the blend with its
   direct band (held while a sole is tilted), stands too.
Prints a table and writes ``demo.png``. The full reproduction is ``propgc reproduce``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from . import estimation, gains, robots, sim  # noqa: E402
from .controller import Backbone, apply_torque  # noqa: E402
from .standing import settle  # noqa: E402
from .faults import paper_case  # noqa: E402
from .stability.analysis import Variant, compliant_mask, outcome, own_equilibrium, push_response  # noqa: E402
from .stability.plant import equilibrium, make_plant  # noqa: E402

ALL_IN = np.ones(2, dtype=bool)


def sensor_errors(robot, data, bb, knee: int, samples: int = 200) -> dict[str, dict[str, tuple[float, float]]]:
    """Right-knee tau_gc mean and variance per estimator, for each paper case, from
    ``samples`` faulted readings of one static state."""
    r = sim.read(robot.model, data, bb.idx)
    out = {}
    for case in ("baseline", "noise", "rotation", "scaling"):
        fault, rng = paper_case(case), np.random.default_rng(0)
        fault.reset(rng)
        taus = {"direct": [], "proportional": []}
        for _ in range(samples):
            F, T = fault.apply(r.F_s, r.T_s, rng)
            for e in taus:
                taus[e].append(bb.estimate(r, F, T, e, ALL_IN).tau_gc[knee])
        out[case] = {e: (float(np.mean(v)), float(np.var(v))) for e, v in taus.items()}
    return out


def hip_load(robot, estimator: str, seconds: float = 4.0, load_kg: float = 10.0):
    """Hip-pitch angle change (rad) over time with hips compliant and ``load_kg`` hung at the
    elbows from t = 1 s (ramped over 1 s), ``estimator`` in the loop."""
    m = robot.model
    data = settle(robot, 2.0)
    bb = Backbone(robot, estimator)
    bb.reset(np.random.default_rng(0), data)
    hips = np.array([robot.joints.index(j) for j in robot.config.hips])
    kp, kd = robot.kp.copy(), robot.kd.copy()
    kp[hips], kd[hips] = 100.0, 5.0
    elbows = np.array([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, b) for b in robot.config.load_bodies])
    zeros = np.zeros(len(robot.joints))
    q0 = data.qpos[bb.idx.qpos_ids[hips]].copy()
    t, dq = [], []
    for k in range(int(seconds / m.opt.timestep)):
        elapsed = k * m.opt.timestep
        mass = load_kg * min(max(elapsed - 1.0, 0.0), 1.0)
        sim.apply_body_forces(data, elbows, np.tile([0.0, 0.0, -0.5 * mass * 9.81], (2, 1)))
        tau, _, _ = bb.step(sim.read(m, data, bb.idx), robot.q_nominal, zeros, kp, kd)
        apply_torque(data, bb.idx, tau)
        mujoco.mj_step(m, data)
        if k % 10 == 0:
            t.append(elapsed)
            dq.append(data.qpos[bb.idx.qpos_ids[hips]] - q0)
    return np.array(t), np.array(dq)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description="Short demo of proportional gravity compensation.")
    parser.add_argument("--robot", default="hrp4_class")
    parser.add_argument("--out", default="out/demo")
    args = parser.parse_args(argv)
    robot = robots.load(args.robot)
    knee = robot.joints.index(robot.config.knees[0])

    data = settle(robot, 3.0)
    sim.make_static(robot.model, data)
    bb = Backbone(robot, "proportional")
    r = sim.read(robot.model, data, bb.idx)
    truth = sim.static_joint_torque(robot.model, data, bb.idx)[knee]
    print(f"{robot.config.name}: {bb.mm.total_mass:.1f} kg, {len(robot.joints)} joints\n")
    print("1. Standing still, right knee (N·m):")
    print(f"   MuJoCo static torque {truth:9.4f}")
    for e in ("direct", "proportional", "model_only"):
        print(f"   {e:20s} {bb.estimate(r, r.F_s, r.T_s, e, ALL_IN).tau_gc[knee]:9.4f}")

    errors = sensor_errors(robot, data, bb, knee)
    print("\n2. Sensor errors, right knee tau_gc, 200 samples (mean N·m / variance x1e-5):")
    print(f"   {'case':10s} {'direct':>22s} {'proportional':>22s}")
    for case, row in errors.items():
        cells = "".join(f"{row[e][0]:10.3f} / {row[e][1] * 1e5:9.1f}" for e in ("direct", "proportional"))
        print(f"   {case:10s} {cells}")

    print("\n3. Hips compliant (K=100, D=5), 10 kg hung at the elbows from t = 1 s:")
    traces = {e: hip_load(robot, e) for e in ("proportional", "direct")}
    for e, (t, dq) in traces.items():
        print(f"   {e:12s} in the loop: hip deflection {np.degrees(np.abs(dq[-1])).max():5.2f} deg")

    print("\n4. The env's compliant legs (v1 gains), a 20 N sideways push for 0.1 s, then 6 s:")
    plant = make_plant(robot, *gains.compliant(robot, compliant_mask(robot), gains.DynamicGains()))
    rest = equilibrium(plant, robot)
    for v in (Variant("proportional", 200), Variant("proportional_blend", 200, estimation.DEFAULT_BLEND_WEIGHT),
              Variant("direct", 1000)):
        resp = push_response(plant, own_equilibrium(plant, robot, v, rest), v, 20.0, np.pi / 2, 6.0)
        late = resp["asymmetry"][resp["t"] > 4.0]
        print(f"   {v.label:24s} foot-load asymmetry, last 2 s, peak-to-peak {np.nanmax(late) - np.nanmin(late):5.3f}"
              f"  ({outcome(resp)})")

    if robot.config.name == "hrp4_class":          # the measured case of docs/reproduction.md §8
        from .experiments import basin
        print("\n5. The env, zero action, one 120 N forward push for 0.1 s at t = 2 s (seed 0, the default "
              "scenario's\n   sensor noise and mass errors), 6 s:")
        for arm in (basin.BLEND_V2, basin.DIRECT, basin.DEFAULT):
            t = basin.episode(arm, robot.config.name, "perturbed", 120.0, 0.0, seed=0)
            print(f"   {arm.label:36s} {'stands' if np.isnan(t) else f'falls at {t:.2f} s'}")

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 3.6))
    cases = list(errors)
    x = np.arange(len(cases))
    for i, e in enumerate(("direct", "proportional")):
        a1.bar(x + 0.38 * (i - 0.5), [abs(errors[c][e][0] - truth) for c in cases], 0.38, label=e)
    a1.set_xticks(x, cases)
    a1.set_ylabel("|mean tau_gc - truth|, right knee (N·m)")
    a1.set_title("Sensor errors")
    a1.legend()
    for e, (t, dq) in traces.items():
        a2.plot(t, np.degrees(dq[:, 0]), label=f"{e} in the loop")
    a2.set_xlabel("time (s)")
    a2.set_ylabel("right hip pitch change (deg)")
    a2.set_title("10 kg at the elbows, hips K = 100")
    a2.legend()
    fig.tight_layout()
    fig.savefig(out / "demo.png", dpi=110)
    print(f"\nfigure: {out / 'demo.png'}")


if __name__ == "__main__":
    main()
