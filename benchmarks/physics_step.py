"""The physics step of ``HumanoidBalance``, chosen by measurement (issue 9; v2 is its result).

Three studies against the same reference, the env at a 1 ms Euler step with the backbone at its
default 200 Hz, on the same seeds:

``steps``   every timestep x integrator of the grid (default 1, 2, 2.5, 4, 5 ms x euler,
            implicitfast, implicit). The backbone keeps its rate where it divides the physics
            rate (200 Hz at 1, 2.5 and 5 ms) and takes the next rate >= 200 Hz that does and
            that the policy rate divides otherwise (250 Hz at 2 and 4 ms); a control row runs
            the reference at that rate, so what the backbone rate does and what the step does
            can be told apart, and another starts the reference 1e-6 rad/s faster (the noise
            floor of the checks). MuJoCo computes the sensors at every physics step.
``solver``  one solver setting at a time changed on top of a base setting (``--timestep`` ms,
            ``--integrator``): Newton iterations, tolerance, line-search and noslip iterations,
            the solver, the friction cone, the Jacobian, and contacts limited to the feet and
            the floor.
``profile`` raw ``mj_step`` (no env around it) of the reference, the base, and the solver
            changes that do not change the physics, from the same standing start: µs per step
            and MuJoCo's timers.

Every setting is also held against a converged run (``--truth``, default 0.25 ms implicitfast,
backbone 200 Hz; ``none`` to skip): where the compliant joints' ``kd * dt / I_eff`` is not small
at 1 ms (on JVRC-1's ankles it exceeds 1), the 1 ms Euler reference is itself far from the
continuous dynamics, and the converged run tells a setting that departs from the reference
towards the truth from one that departs from both.

Per setting and robot (``steps``, ``solver``):

* fidelity, zero action, ``--episodes`` seeded episodes of each suite (default, paper, hard):
  fall rate, the share of paired episodes (same seed) with the reference's fall/no-fall
  outcome, posture RMS (all controlled joints, rad, from the nominal posture) and mean base tilt
  (rad) over each pair's common time (until the earlier fall), and episodes with MuJoCo's
  bad-qacc warning. Passing means: fall rates within 5 points, the same outcome in >= 90 % of the
  pairs, posture RMS and tilt within 10 %, no bad-qacc, in every suite.
* speed: env steps/s with a zero action on the default suite, every setting of a robot timed in
  blocks interleaved in random order, ``--repeats`` rounds; the speed-up is the median over the
  rounds of the reference's block time over the setting's (same round, so machine load hits
  both alike). Simulated seconds per wall second = steps/s x 0.02 s.
* where ``mj_step`` spends its time: MuJoCo's timers (``data.timer``), µs per ``mj_step``,
  the median over the timed blocks.

    python benchmarks/physics_step.py steps [--robots hrp4_class jvrc1 gym_humanoid booster_t1]
        [--timesteps 1 2 2.5 4 5] [--integrators euler implicitfast implicit] [--episodes 30]
        [--suites default paper hard] [--jobs 2] [--block 100] [--repeats 7]
        [--truth 0.25:implicitfast] [--env-kwargs '{"backbone": "direct"}'] [--out out/physics_step]
    python benchmarks/physics_step.py solver --timestep 5 --integrator implicitfast --truth none [...]
    python benchmarks/physics_step.py profile --timestep 5 --integrator implicitfast --block 1000 --repeats 15

Robots whose model files are absent (a third-party model not beside the checkout, a robot file
not written yet) are skipped with a message. The env's own defaults (backbone, gains, direct band)
are used unless ``--env-kwargs`` says otherwise, so the study reruns unchanged when they change.
They are v4's now; docs/physics.md's runs had v1's controller, without the band: rerun them with
``--env-kwargs '{"direct_band_hz": null, "direct_band_hold_deg": null}'`` (``V2_KWARGS``). Writes
``<mode>.md`` and ``<mode>.json`` under ``--out`` (each through a temporary file and a rename).
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing
import os
import sys
import tempfile
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import mujoco
import numpy as np

from propgc_env.cli import positive_int
from propgc_env.sim import INTEGRATORS as ALL_INTEGRATORS

SUITES = ("default", "paper", "hard")
ROBOTS = ("hrp4_class", "jvrc1", "gym_humanoid", "booster_t1")
INTEGRATORS = ("euler", "implicitfast", "implicit")
"""The grid's default integrators (of :data:`ALL_INTEGRATORS`)."""
TIMESTEPS_MS = (1.0, 2.0, 2.5, 4.0, 5.0)
MIN_BACKBONE_HZ = 200
JITTER = 1e-6
"""rad/s: the start change of the noise-floor control (1e-10 rad/s changed no outcome)."""

# Pass thresholds (issue 9).
MAX_FALL_POINTS = 5.0
MIN_SAME_OUTCOME = 0.9
MAX_RELATIVE = 0.10

TIMERS = ("STEP", "FORWARD", "POSITION", "POS_KINEMATICS", "POS_INERTIA", "POS_COLLISION", "POS_MAKE",
          "POS_PROJECT", "VELOCITY", "ACTUATION", "CONSTRAINT", "ADVANCE")
"""MuJoCo timers reported (``mujoco.mjtTimer.mjTIMER_<name>``); STEP holds the others."""


@dataclass(frozen=True)
class Setting:
    """One physics configuration of the env.

    Attributes:
        timestep: physics step, s. integrator: MuJoCo integrator name. backbone_hz: backbone rate.
        opt: ``MjOption`` fields changed on the env's private model, as (name, value) pairs.
        contacts: ``"all"`` (the model's) or ``"feet"`` (only the geoms at and below each F/T
            sensor body collide, with the floor).
        jitter: rad/s added to every controlled joint's velocity after each reset: a change of
            the start far below the sensor noise, whose outcomes show how chaotic the episodes are.
        role: ``"reference"``, ``"control"`` (the reference at another backbone rate, or
            jittered: the noise floor of the checks), ``"base"`` or ``""``.
    """

    timestep: float
    integrator: str
    backbone_hz: int
    opt: tuple[tuple[str, float], ...] = ()
    contacts: str = "all"
    jitter: float = 0.0
    role: str = ""

    @property
    def label(self) -> str:
        parts = [f"{self.timestep * 1e3:g} ms {self.integrator} @{self.backbone_hz} Hz"]
        parts += [f"{k}={_option_text(k, v)}" for k, v in self.opt]
        if self.contacts != "all":
            parts.append(f"contacts={self.contacts}")
        if self.jitter:
            parts.append(f"start qvel +{self.jitter:g} rad/s")
        return ", ".join(parts)


REFERENCE = Setting(0.001, "euler", 200, role="reference")

_ENUM_OPTIONS = {"solver": mujoco.mjtSolver, "cone": mujoco.mjtCone, "jacobian": mujoco.mjtJacobian}


def _option_text(name: str, value: float) -> str:
    if name in _ENUM_OPTIONS:
        return _ENUM_OPTIONS[name](int(value)).name.split("_", 1)[1].lower()
    return f"{value:g}"


def backbone_rate(timestep: float, policy_hz: int = 50, preferred: int = MIN_BACKBONE_HZ) -> int:
    """The backbone rate for ``timestep``: ``preferred`` where it divides the physics rate, else
    the lowest rate >= 200 Hz that divides the physics rate and that ``policy_hz`` divides."""
    physics_hz = 1.0 / timestep

    def divides(hz: float) -> bool:
        return hz <= physics_hz + 1e-9 and abs(physics_hz / hz - round(physics_hz / hz)) < 1e-9

    if divides(preferred):
        return preferred
    for hz in range(MIN_BACKBONE_HZ, int(round(physics_hz)) + 1, policy_hz):
        if divides(hz):
            return hz
    raise ValueError(f"no backbone rate >= {MIN_BACKBONE_HZ} Hz divides the physics rate {physics_hz:g} Hz")


# ------------------------------------------------------------------ the env at a setting


def make_env(robot: str, setting: Setting, suite: str, env_kwargs: dict):
    """The env of ``robot`` on ``suite`` at ``setting`` (solver options and the contact filter
    written into its private model)."""
    from propgc_env.envs.humanoid_balance import HumanoidBalanceEnv
    from propgc_env.robots.base import subtree_mask

    env = HumanoidBalanceEnv(robot=robot, scenario=suite, timestep=setting.timestep,
                             integrator=setting.integrator, backbone_hz=setting.backbone_hz, **env_kwargs)
    m = env.model
    for name, value in setting.opt:
        if name not in ("iterations", "tolerance", "ls_iterations", "ls_tolerance", "noslip_iterations",
                        "noslip_tolerance", "solver", "cone", "jacobian"):
            raise ValueError(f"option {name!r} is not a solver option this study changes")
        setattr(m.opt, name, type(getattr(m.opt, name))(value))
    if setting.contacts == "feet":
        keep = np.zeros(m.nbody, dtype=bool)
        keep[0] = True                                   # the world: the floor
        for b in env.backbone.idx.sensor_body:
            keep |= subtree_mask(m, int(b))
        off = ~keep[m.geom_bodyid]
        m.geom_contype[off] = 0
        m.geom_conaffinity[off] = 0
    elif setting.contacts != "all":
        raise ValueError(f"contacts must be 'all' or 'feet', got {setting.contacts!r}")
    return env


def run_episodes(task: tuple) -> tuple:
    """Zero-action episodes of one (robot, setting, suite) on ``seeds``; per episode: fell,
    steps, bad-qacc warnings, and per step the mean squared joint deviation (rad²) and the
    base tilt (rad). Runs in a worker process."""
    robot, setting, suite, seeds, env_kwargs = task
    env = make_env(robot, setting, suite, env_kwargs)
    d, idx = env.data, env.backbone.idx
    q_nom = env.robot.q_nominal
    zero = np.zeros(env.action_space.shape, np.float32)
    badqacc = d.warning[mujoco.mjtWarning.mjWARN_BADQACC]
    out = []
    for seed in seeds:
        env.reset(seed=int(seed))
        d.qvel[idx.dof_ids] += setting.jitter
        sq, tilt, fell = [], [], False
        for _ in range(env.max_episode_steps):
            _, _, term, trunc, info = env.step(zero)
            sq.append(float(np.mean((d.qpos[idx.qpos_ids] - q_nom) ** 2)))
            tilt.append(info["tilt"])
            if term:
                fell = True
                break
            if trunc:
                break
        out.append({"seed": int(seed), "fell": fell, "steps": len(sq), "badqacc": int(badqacc.number),
                    "sq": np.array(sq), "tilt": np.array(tilt)})
    env.close()
    return robot, setting, suite, out


def fidelity(ref: list[dict], run: list[dict]) -> dict:
    """The checks of one suite: ``run`` against ``ref``, paired by seed."""
    assert [e["seed"] for e in ref] == [e["seed"] for e in run]
    n = len(ref)
    fall_ref = 100.0 * sum(e["fell"] for e in ref) / n
    fall = 100.0 * sum(e["fell"] for e in run) / n
    same = sum(a["fell"] == b["fell"] for a, b in zip(ref, run)) / n
    sq_ref, sq, tilt_ref, tilt = [], [], [], []
    for a, b in zip(ref, run):
        k = min(a["steps"], b["steps"])               # the pair's common time
        sq_ref.append(a["sq"][:k].mean())
        sq.append(b["sq"][:k].mean())
        tilt_ref.append(a["tilt"][:k].mean())
        tilt.append(b["tilt"][:k].mean())
    rms_ref, rms = math.sqrt(np.mean(sq_ref)), math.sqrt(np.mean(sq))
    t_ref, t = float(np.mean(tilt_ref)), float(np.mean(tilt))
    bad = sum(e["badqacc"] > 0 for e in run)
    res = {"episodes": n, "fall_ref": fall_ref, "fall": fall, "same_outcome": same,
           "posture_rms_ref": rms_ref, "posture_rms": rms, "tilt_ref": t_ref, "tilt": t, "badqacc_episodes": bad}
    res["rel_posture"] = rms / rms_ref - 1.0 if rms_ref > 0 else 0.0
    res["rel_tilt"] = t / t_ref - 1.0 if t_ref > 0 else 0.0
    res["passes"] = {"fall": bool(abs(fall - fall_ref) <= MAX_FALL_POINTS),
                     "same_outcome": bool(same >= MIN_SAME_OUTCOME),
                     "posture": bool(abs(res["rel_posture"]) <= MAX_RELATIVE),
                     "tilt": bool(abs(res["rel_tilt"]) <= MAX_RELATIVE), "badqacc": bool(bad == 0)}
    return res


# ------------------------------------------------------------------ speed


def time_settings(robot: str, settings: list[Setting], env_kwargs: dict, block: int, repeats: int,
                  seed: int = 0) -> dict[Setting, dict]:
    """Steps/s of every setting (zero action, default suite), blocks interleaved in a random
    order per round; the speed-up over the reference per round; MuJoCo's timers per mj_step (the
    median over the blocks: the machine may be shared) and the solver iterations of the last
    mj_step of each env step."""
    rng = np.random.default_rng(seed)
    envs = {s: make_env(robot, s, "default", env_kwargs) for s in settings}
    zero = {s: np.zeros(e.action_space.shape, np.float32) for s, e in envs.items()}
    timer_ids = {name: int(getattr(mujoco.mjtTimer, f"mjTIMER_{name}")) for name in TIMERS}
    timers = {s: [] for s in settings}               # per timed block: timer -> µs per mj_step
    per_round = {s: [] for s in settings}
    niter = {s: [] for s in settings}

    def blockrun(s: Setting, timed: bool) -> float:
        e, d = envs[s], envs[s].data
        before = {k: (d.timer[i].duration, d.timer[i].number) for k, i in timer_ids.items()}
        total, reset = 0.0, False
        for _ in range(block):
            t0 = time.perf_counter()
            _, _, term, trunc, _ = e.step(zero[s])
            total += time.perf_counter() - t0
            if timed:
                niter[s].append(int(d.solver_niter[0]))
            if term or trunc:
                e.reset(seed=int(rng.integers(2 ** 31)))
                reset = True
        n_step = d.timer[timer_ids["STEP"]].number - before["STEP"][1]
        if timed and not reset and n_step > 0:      # a reset clears the timers: skip that block
            timers[s].append({k: (d.timer[i].duration - before[k][0]) / n_step * 1e6 for k, i in timer_ids.items()})
        return total / block

    for s, e in envs.items():
        e.reset(seed=0)
        blockrun(s, timed=False)                      # warm-up: compiled kernels, caches
    for _ in range(repeats):
        for i in rng.permutation(len(settings)):
            s = settings[i]
            per_round[s].append(blockrun(s, timed=True))
    ref = next(s for s in settings if s.role == "reference")
    out = {}
    for s in settings:
        t = np.array(per_round[s])
        ratios = np.array(per_round[ref]) / t
        out[s] = {"steps_per_s": float(1.0 / np.median(t)), "sim_s_per_s": float(envs[s].dt / np.median(t)),
                  "speedup": float(np.median(ratios)), "speedup_range": [float(ratios.min()), float(ratios.max())],
                  "mj_steps_per_env_step": envs[s].frame_skip,
                  "solver_iterations": float(np.mean(niter[s])) if niter[s] else float("nan"),
                  "timers_us": {k: (float(np.median([b[k] for b in timers[s]])) if timers[s] else float("nan"))
                                for k in TIMERS}}
    for e in envs.values():
        e.close()
    return out


def profile_mj_step(robot: str, settings: list[Setting], env_kwargs: dict, steps: int, repeats: int,
                    seed: int = 0) -> dict[Setting, dict]:
    """Raw ``mj_step`` of every setting's model from the same standing start (an env reset, the
    reset's holding command kept): ``steps`` steps per block, blocks interleaved in a random
    order per round; µs per mj_step and MuJoCo's timers, medians over the rounds."""
    rng = np.random.default_rng(seed)
    timer_ids = {name: int(getattr(mujoco.mjtTimer, f"mjTIMER_{name}")) for name in TIMERS}
    cases = {}
    for s in settings:
        env = make_env(robot, s, "default", env_kwargs)
        env.reset(seed=0)
        start = mujoco.MjData(env.model)
        mujoco.mj_copyData(start, env.model, env.data)
        cases[s] = (env, start, mujoco.MjData(env.model))
    per = {s: [] for s in settings}
    for _ in range(repeats + 1):                      # the first round warms up
        for i in rng.permutation(len(settings)):
            s = settings[i]
            env, start, d = cases[s]
            mujoco.mj_copyData(d, env.model, start)
            for k in timer_ids.values():
                d.timer[k].duration, d.timer[k].number = 0.0, 0
            n = max(1, int(round(steps * REFERENCE.timestep / s.timestep)))   # the same simulated time
            t0 = time.perf_counter()
            mujoco.mj_step(env.model, d, n)
            wall = time.perf_counter() - t0
            per[s].append((wall / n * 1e6, {k: d.timer[i].duration / n * 1e6 for k, i in timer_ids.items()}))
    out = {}
    for s in settings:
        runs = per[s][1:] if len(per[s]) > 1 else per[s]
        out[s] = {"us_per_mj_step": float(np.median([r[0] for r in runs])),
                  "timers_us": {k: float(np.median([r[1][k] for r in runs])) for k in TIMERS}}
    ref = out[settings[0]]["us_per_mj_step"]
    for s in settings:
        out[s]["relative"] = out[s]["us_per_mj_step"] / ref
    for env, _, _ in cases.values():
        env.close()
    return out


def profile_markdown(results: list[dict], args, command: str) -> str:
    lines = [f"Command: `{command}`", "",
             f"Raw `mj_step` from the standing start of an env reset (seed 0, default suite), the simulated time "
             f"of {args.block} steps of 1 ms per block, {args.repeats} interleaved rounds; medians. "
             "µs per mj_step; `relative` = / the first row's (per mj_step; the larger steps also need fewer of them).", ""]
    for res in results:
        lines += [f"### {res['robot']}", ""]
        head = ["setting", "µs / mj_step", "relative"] + list(TIMERS)
        lines += ["| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
        for r in res["rows"]:
            tm = r["profile"]["timers_us"]
            lines.append("| " + " | ".join([_name(r), f"{r['profile']['us_per_mj_step']:.1f}",
                                            f"{r['profile']['relative']:.3f}"] + [f"{tm[k]:.1f}" for k in TIMERS]) + " |")
        lines.append("")
    return "\n".join(lines)


# ------------------------------------------------------------------ the studies


def grid(timesteps_ms, integrators) -> list[Setting]:
    """The reference, the grid (reference excluded), a control row per other backbone rate and
    the jittered reference (the noise floor)."""
    out = [REFERENCE]
    for ms in timesteps_ms:
        dt = ms * 1e-3
        hz = backbone_rate(dt)
        for integ in integrators:
            s = Setting(dt, integ, hz)
            if (s.timestep, s.integrator, s.backbone_hz) != (REFERENCE.timestep, REFERENCE.integrator,
                                                            REFERENCE.backbone_hz):
                out.append(s)
    for hz in sorted({s.backbone_hz for s in out} - {REFERENCE.backbone_hz}):
        out.append(replace(REFERENCE, backbone_hz=hz, role="control"))
    out.append(replace(REFERENCE, jitter=JITTER, role="control"))
    return out


def solver_variants(base: Setting, model_opt) -> list[Setting]:
    """The reference, the base and one solver change at a time on top of the base."""
    S, C, J = mujoco.mjtSolver, mujoco.mjtCone, mujoco.mjtJacobian
    changes = [("iterations", 10), ("iterations", 3), ("iterations", 1), ("tolerance", 1e-6), ("tolerance", 1e-3),
               ("ls_iterations", 5), ("noslip_iterations", 3), ("solver", int(S.mjSOL_CG)),
               ("solver", int(S.mjSOL_PGS)), ("cone", int(C.mjCONE_ELLIPTIC)),
               ("jacobian", int(J.mjJAC_SPARSE)), ("jacobian", int(J.mjJAC_DENSE))]
    out = [REFERENCE]
    if (base.timestep, base.integrator, base.backbone_hz) != (REFERENCE.timestep, REFERENCE.integrator,
                                                             REFERENCE.backbone_hz):
        out.append(replace(base, role="base"))
    else:
        base = REFERENCE
    for name, value in changes:
        if getattr(model_opt, name) != value:
            out.append(replace(base, opt=((name, value),), role=""))
    out.append(replace(base, contacts="feet", role=""))
    return out


def profile_variants(base: Setting) -> list[Setting]:
    """The reference (with the sparse Jacobian too), the base and the solver changes that left the
    physics unchanged in ``solver`` (the Jacobian's layout, the contact filter), alone and
    together."""
    J = mujoco.mjtJacobian
    sparse = (("jacobian", int(J.mjJAC_SPARSE)),)
    dense = (("jacobian", int(J.mjJAC_DENSE)),)
    return [REFERENCE, replace(REFERENCE, opt=sparse, role=""), replace(base, role="base"), replace(base, opt=dense),
            replace(base, opt=sparse), replace(base, contacts="feet"), replace(base, opt=sparse, contacts="feet")]


def study(robot: str, settings: list[Setting], truth: Setting | None, args, env_kwargs: dict, pool) -> dict:
    """Episodes of every setting (and of ``truth``) on every suite, the checks against the
    reference and against ``truth``, and the timing of every setting."""
    seeds = list(range(args.episodes))
    runs_of = settings + ([truth] if truth is not None else [])
    tasks = [(robot, s, suite, seeds, env_kwargs) for s in runs_of for suite in args.suites]
    runs = {}
    t0 = time.perf_counter()
    for k, (_, s, suite, eps) in enumerate(pool.imap_unordered(run_episodes, tasks)):
        runs[(s, suite)] = eps
        print(f"  [{robot}] {k + 1}/{len(tasks)} {s.label} / {suite}: falls {sum(e['fell'] for e in eps)}"
              f"/{len(eps)} ({time.perf_counter() - t0:.0f} s)", flush=True)
    print(f"  [{robot}] timing {len(settings)} settings ...", flush=True)
    speed = time_settings(robot, settings, env_kwargs, args.block, args.repeats)
    rows = []
    for s in settings:
        row = {"setting": {**asdict(s), "label": s.label}, "speed": speed[s]}
        for key, against in (("reference", REFERENCE), ("truth", truth)):
            if against is None:
                continue
            fid = {suite: fidelity(runs[(against, suite)], runs[(s, suite)]) for suite in args.suites}
            row[f"vs_{key}"] = fid
            row[f"passes_vs_{key}"] = all(all(f["passes"].values()) for f in fid.values())
        rows.append(row)
    out = {"robot": robot, "rows": rows, "truth": truth.label if truth is not None else None}
    out["fastest_passing"] = _fastest(r for r in rows if r["passes_vs_reference"])
    if truth is not None:
        ref_row = next(r for r in rows if r["setting"]["role"] == "reference")
        for r in rows:
            r["as_close_to_truth_as_reference"] = _as_close(r["vs_truth"], ref_row["vs_truth"])
        out["fastest_as_close_to_truth"] = _fastest(r for r in rows if r["as_close_to_truth_as_reference"])
    return out


def _fastest(rows) -> str | None:
    rows = [r for r in rows if r["setting"]["role"] in ("", "base")]
    best = max(rows, key=lambda r: r["speed"]["speedup"], default=None)
    return best["setting"]["label"] if best else None


def _as_close(fid: dict, ref_fid: dict) -> bool:
    """Every check against the converged run passes, or misses by no more than the reference
    (1 ms Euler) itself misses it, in every suite; and no bad-qacc."""
    for suite, f in fid.items():
        r = ref_fid[suite]
        if f["badqacc_episodes"]:
            return False
        if abs(f["fall"] - f["fall_ref"]) > max(MAX_FALL_POINTS, abs(r["fall"] - r["fall_ref"])):
            return False
        if f["same_outcome"] < min(MIN_SAME_OUTCOME, r["same_outcome"]):
            return False
        for k in ("rel_posture", "rel_tilt"):
            if abs(f[k]) > max(MAX_RELATIVE, abs(r[k])):
                return False
    return True


def _checks_table(rows: list[dict], key: str, suites) -> list[str]:
    head = ["setting"] + list(suites) + ["bad-qacc", "fails"]
    lines = ["| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
    for r in rows:
        fid = r[f"vs_{key}"]
        cells = [_name(r)]
        for suite in suites:
            f = fid[suite]
            cells.append(f"{f['fall_ref']:.0f} → {f['fall']:.0f} · {f['same_outcome']:.0%} · "
                         f"{100 * f['rel_posture']:+.1f} / {100 * f['rel_tilt']:+.1f}")
        failed = [f"{suite}: {c}" for suite in suites for c, ok in fid[suite]["passes"].items() if not ok]
        cells += [str(sum(f["badqacc_episodes"] for f in fid.values())), ", ".join(failed) or "none"]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def _name(r: dict) -> str:
    role = r["setting"]["role"]
    return r["setting"]["label"] + (f" ({role})" if role else "")


def markdown(results: list[dict], args, command: str) -> str:
    lines = [f"Command: `{command}`", "",
             f"Zero action, {args.episodes} seeded episodes per suite. Reference: 1 ms Euler, backbone 200 Hz. "
             f"Speed: zero action, default suite, {args.repeats} interleaved rounds of {args.block} env steps; "
             "speed-up = median (min-max) over rounds of the reference's block time / the setting's. "
             "Checks, per suite: `falls % of the run compared against → falls % of the setting · share of "
             "paired episodes with the same outcome · posture RMS / mean tilt, % change`. "
             f"Pass: falls within {MAX_FALL_POINTS:g} points, same outcome >= {MIN_SAME_OUTCOME:.0%}, "
             f"posture RMS and tilt within {MAX_RELATIVE:.0%}, no bad-qacc, every suite.", ""]
    for res in results:
        rows = res["rows"]
        lines += [f"### {res['robot']}", "", "Speed:", "",
                  "| setting | steps/s | sim s/s | speed-up | mj_step per env step | solver iterations |",
                  "| --- | --- | --- | --- | --- | --- |"]
        for r in rows:
            sp = r["speed"]
            lines.append(f"| {_name(r)} | {sp['steps_per_s']:.0f} | {sp['sim_s_per_s']:.1f} | {sp['speedup']:.2f} "
                         f"({sp['speedup_range'][0]:.2f}-{sp['speedup_range'][1]:.2f}) | "
                         f"{sp['mj_steps_per_env_step']} | {sp['solver_iterations']:.2f} |")
        lines += ["", "Against the reference (1 ms Euler):", ""] + _checks_table(rows, "reference", args.suites)
        lines += ["", f"Fastest setting passing every check against the reference: **{res['fastest_passing']}**", ""]
        if res["truth"] is not None:
            lines += [f"Against a converged run ({res['truth']}):", ""] + _checks_table(rows, "truth", args.suites)
            close = [_name(r) for r in rows if r["as_close_to_truth_as_reference"]]
            lines += ["", "Passing against the converged run, or missing a check by no more than the reference "
                      f"misses it: {', '.join(close) or 'none'}; the fastest of them: "
                      f"**{res['fastest_as_close_to_truth']}**", ""]
        lines += ["Where `mj_step` spends its time (µs per mj_step, MuJoCo's timers, median over the timed "
                  "blocks):", ""]
        head = ["setting"] + list(TIMERS)
        lines += ["| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
        for r in rows:
            tm = r["speed"]["timers_us"]
            lines.append("| " + " | ".join([_name(r)] + [f"{tm[k]:.1f}" for k in TIMERS]) + " |")
        lines.append("")
    return "\n".join(lines)


def _strict(obj):
    """``obj`` with every non-finite float as None (strict JSON)."""
    if isinstance(obj, dict):
        return {k: _strict(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_strict(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def write_atomic(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    with os.fdopen(fd, "w") as f:
        f.write(text)
    os.chmod(tmp, 0o644)                                 # mkstemp makes it private
    os.replace(tmp, path)


def _load_robot(name: str):
    """The robot, or None (after a message) when its model or robot file is absent."""
    from propgc_env import robots
    try:
        return robots.load(name)
    except robots.RobotFileError as e:
        if "does not exist" in str(e):
            print(f"skipping robot {name!r}: its model files are absent ({e})", file=sys.stderr)
            return None
        raise
    except ValueError as e:
        if str(e).startswith("unknown robot"):
            print(f"skipping robot {name!r}: no such robot file ({e})", file=sys.stderr)
            return None
        raise


def _truth(text: str) -> tuple[float, str] | None:
    """argparse type of --truth: ``MS:INTEGRATOR`` -> (timestep s, integrator), or ``none``."""
    if text == "none":
        return None
    ms, _, integrator = text.partition(":")
    try:
        dt = float(ms) * 1e-3
    except ValueError:
        dt = float("nan")
    if not dt > 0 or integrator not in ALL_INTEGRATORS:
        raise argparse.ArgumentTypeError(f"must be MS:INTEGRATOR (e.g. 0.25:implicitfast) or none, got {text!r}")
    return dt, integrator


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("mode", choices=("steps", "solver", "profile"))
    p.add_argument("--robots", nargs="+", default=list(ROBOTS), help="robot names or robot YAML paths")
    p.add_argument("--timesteps", nargs="+", type=float, default=list(TIMESTEPS_MS), help="steps: ms")
    p.add_argument("--integrators", nargs="+", choices=ALL_INTEGRATORS,
                   default=list(INTEGRATORS), help="steps: integrators")
    p.add_argument("--timestep", type=float, default=1.0, help="solver: the base setting's step, ms")
    p.add_argument("--integrator", default="euler", help="solver: the base setting's integrator")
    p.add_argument("--truth", type=_truth, default=_truth("0.25:implicitfast"), metavar="MS:INTEGRATOR",
                   help="a converged run every setting is also compared with ('none': no such run)")
    p.add_argument("--suites", nargs="+", default=list(SUITES))
    p.add_argument("--episodes", type=positive_int, default=30, help="seeded episodes per suite")
    p.add_argument("--jobs", type=positive_int, default=2, help="worker processes for the episodes")
    p.add_argument("--block", type=positive_int, default=100, help="env steps per timed block")
    p.add_argument("--repeats", type=positive_int, default=7, help="timed rounds")
    p.add_argument("--env-kwargs", type=json.loads, default={}, help="JSON: further env keywords")
    p.add_argument("--out", type=Path, default=Path("out/physics_step"))
    args = p.parse_args(argv)
    for k in ("robot", "scenario", "timestep", "integrator", "backbone_hz"):
        if k in args.env_kwargs:
            p.error(f"--env-kwargs must not set {k!r}: the study sets it")
    command = "python benchmarks/physics_step.py " + " ".join(sys.argv[1:] if argv is None else argv)

    results = []
    ctx = multiprocessing.get_context("fork")
    with ctx.Pool(args.jobs) as pool:
        for name in args.robots:
            robot = _load_robot(name)
            if robot is None:
                continue
            dt = args.timestep * 1e-3
            base = Setting(dt, args.integrator, backbone_rate(dt))
            if args.mode == "profile":
                settings = profile_variants(base)
                prof = profile_mj_step(name, settings, args.env_kwargs, args.block, args.repeats)
                results.append({"robot": robot.config.name, "rows": [
                    {"setting": {**asdict(s), "label": s.label}, "profile": prof[s]} for s in settings]})
                md = profile_markdown(results, args, command)
                write_atomic(args.out / "profile.md", md + "\n")
                write_atomic(args.out / "profile.json", json.dumps(_strict({"command": command, "results": results}),
                                                                   indent=1, allow_nan=False))
                continue
            if args.mode == "steps":
                settings = grid(args.timesteps, args.integrators)
            else:
                settings = solver_variants(base, robot.model.opt)
            print(f"{robot.config.name}: {len(settings)} settings x {len(args.suites)} suites x "
                  f"{args.episodes} episodes", flush=True)
            truth = None
            if args.truth is not None:
                truth = Setting(args.truth[0], args.truth[1], backbone_rate(args.truth[0]), role="truth")
            res = study(name, settings, truth, args, args.env_kwargs, pool)
            res["robot"] = robot.config.name
            results.append(res)
            md = markdown(results, args, command)            # after every robot: a long run keeps what it did
            write_atomic(args.out / f"{args.mode}.md", md + "\n")
            write_atomic(args.out / f"{args.mode}.json", json.dumps(_strict({"command": command, "args": {
                k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items()}, "results": results}),
                indent=1, allow_nan=False))
    if not results:
        print("no robot could be loaded", file=sys.stderr)
        return 1
    print(md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
