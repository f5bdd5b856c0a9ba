"""The push basin of the backbones: which single torso pushes, by direction and magnitude, the
robot survives with a zero action; and the forward-push mechanism behind the gap between the
stabilised backbone and direct compensation.

``propgc analyse basin --robot R`` runs, per arm (:data:`ARMS`: backbone, rate, env version) and
stance (:data:`STANCES`), one zero-action episode per (azimuth, magnitude, seed) cell: one
horizontal push of ``duration`` s on the torso at ``push_time`` s, episode ``seconds`` long.
Episode ``k`` of a cell is reset with seed ``seed + k``, so every arm meets the same draws of
the stance's perturbations (paired). The push is the only disturbance: no loads.

Stances:

* ``settled``: the settled standing state, exact model, no sensor or observation noise, no
  reset noise (deterministic: one seed is enough);
* ``perturbed``: the ``default`` scenario's sensor noise and bias, 3 % link-mass errors,
  observation noise and reset noise, its loads and its own pushes removed.

:func:`forward_push` traces one push (default: forward, 120 N, 0.1 s, the case the blend falls
in) with every estimator's ``tau_gc`` from the same readings (the env's ``diagnostics``), each
foot's centre of pressure and the COM against the soles' toe edge; :func:`direct_window`
replays it with direct compensation substituted in a time window only, which locates when the
fall is decided. Azimuths are world-frame degrees: 0 forward (+x), 90 left (+y).
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from tqdm import tqdm

from .. import checks
from ..controller import Backbone
from ..envs.config import DIRECT_BAND_HOLD_DEG
from ..sim import read

STANCES = ("settled", "perturbed")


@dataclass(frozen=True)
class Arm:
    """A backbone as the env runs it: ``label``, the env id and the keywords that differ."""

    label: str
    env_id: str
    kwargs: tuple[tuple[str, Any], ...]


ARMS = (
    Arm("blend + held direct band @ 200 Hz (v4)", "propgc_env/HumanoidBalance-v4", (("backbone", "proportional_blend"),)),
    Arm("blend + direct band @ 200 Hz (v3)", "propgc_env/HumanoidBalance-v3", (("backbone", "proportional_blend"),)),
    Arm("proportional_blend @ 200 Hz (v2)", "propgc_env/HumanoidBalance-v2", (("backbone", "proportional_blend"),)),
    Arm("direct @ 200 Hz", "propgc_env/HumanoidBalance-v2", (("backbone", "direct"),)),
    Arm("direct @ 1 kHz (v1, 1 ms)", "propgc_env/HumanoidBalance-v1", (("backbone", "direct"), ("backbone_hz", 1000))),
    Arm("proportional @ 200 Hz", "propgc_env/HumanoidBalance-v2", (("backbone", "proportional"),)),
)
DEFAULT, BANDED_V3, BLEND_V2, DIRECT = ARMS[:4]
"""The arms of the map: the env's default backbone (v4: the blend with its direct band, held
while a sole is tilted), v3's band without the hold, v2's blend without the band, direct on the
same 5 ms step, direct at 1 kHz on v1's 1 ms step, and the paper's proportional.
:data:`DEFAULT`, :data:`BANDED_V3`, :data:`BLEND_V2` and :data:`DIRECT` name the first four."""

DIRECTIONS_DEG = tuple(float(a) for a in range(0, 360, 15))
FORCES = (40.0, 80.0, 120.0, 160.0, 200.0)


def push_scenario(stance: str, force: float, azimuth_deg: float, duration: float = 0.1,
                  push_time: float = 2.0) -> dict[str, Any]:
    """The scenario of one basin cell: one torso push of ``force`` N along ``azimuth_deg``
    (world, degrees) for ``duration`` s at ``push_time`` s, on the ``stance``."""
    if stance not in STANCES:
        raise ValueError(f"stance must be one of {STANCES}, got {stance!r}")
    a = math.radians(azimuth_deg)
    sc: dict[str, Any] = {"name": f"basin_{stance}", "description": "one torso push, no loads",
                          "pushes": {"probability": 1.0, "body": "torso", "n": [1, 1],
                                     "force_range": [force, force], "duration_range": [duration, duration],
                                     "t_range": [push_time, push_time], "azimuth_range": [a, a]}}
    if stance == "perturbed":                     # the default scenario's perturbations, no loads
        from ..envs.scenario import SCENARIO_DIR
        from ..yamlfile import read as read_yaml
        default = read_yaml(SCENARIO_DIR / "default.yaml")
        for key in ("faults", "link_mass", "obs_noise"):
            sc[key] = default[key]
    else:
        sc["link_mass"] = {"probability": 0.0, "relative": 0.0}
    return sc


@dataclass
class Cell:
    """One (arm, stance, azimuth, force) cell: ``fell`` (0/1 per seed) and the fall times, s
    (NaN where it stood)."""

    arm: str
    stance: str
    azimuth: float
    force: float
    fell: list
    fall_time: list


def episode(arm: Arm, robot: str, stance: str, force: float, azimuth_deg: float, seed: int,
            duration: float = 0.1, push_time: float = 2.0, seconds: float = 6.0) -> float:
    """One zero-action episode of a basin cell: the time of the fall, s, or NaN if it stood."""
    env = _push_env(arm.env_id, dict(arm.kwargs), robot, stance, force, azimuth_deg, duration, push_time, seconds)
    return _fall_time(env, seed)


def _push_env(env_id: str, kwargs: dict[str, Any], robot: str, stance: str, force: float, azimuth_deg: float,
              duration: float = 0.1, push_time: float = 2.0, seconds: float = 6.0, diagnostics: bool = False):
    """The env of one basin cell (:func:`push_scenario`; no reset noise on the settled stance)."""
    return _env(env_id, kwargs, robot, push_scenario(stance, force, azimuth_deg, duration, push_time), stance,
                seconds, diagnostics)


def _env(env_id: str, kwargs: dict[str, Any], robot: str, scenario: dict[str, Any], stance: str, seconds: float,
         diagnostics: bool = False):
    """``gym.make`` of an arm's env on ``scenario`` (no reset noise on the settled stance)."""
    from ..envs import make_version           # registers the ids in a worker process

    kw = {**kwargs, "reset_noise_scale": 0.0} if stance == "settled" else dict(kwargs)
    return make_version(env_id, robot=robot, scenario=scenario, max_episode_seconds=seconds,
                        diagnostics=diagnostics, **kw)


RANDOM_PUSH = {"force": 120.0, "duration": 0.1, "t_range": (2.0, 8.0), "seconds": 10.0}
"""The random-azimuth test of issue 16: one push of ``force`` N for ``duration`` s at a time
U(t_range) s and an azimuth U(0, 2 pi), perturbed stance, ``seconds`` s episodes."""


def random_push_scenario(force: float = RANDOM_PUSH["force"], duration: float = RANDOM_PUSH["duration"],
                         t_range: tuple[float, float] = RANDOM_PUSH["t_range"]) -> dict[str, Any]:
    """The perturbed stance's scenario with one push of ``force`` N at a random time and azimuth."""
    sc = push_scenario("perturbed", force, 0.0, duration, t_range[0])
    sc["name"] = "basin_random_push"
    sc["pushes"].update(t_range=list(t_range), azimuth_range=[0.0, 2.0 * math.pi])
    return sc


def random_pushes(robot: str = "hrp4_class", arms: tuple[Arm, ...] = ARMS, seeds: int = 50, seed: int = 0,
                  force: float = RANDOM_PUSH["force"], workers: int | None = None,
                  progress: bool = True) -> dict[str, list[float]]:
    """Per arm, the fall times (s; NaN: stood) of ``seeds`` zero-action episodes of
    :func:`random_push_scenario`, reset with seeds ``seed .. seed + seeds - 1`` (every arm meets
    the same pushes and perturbations)."""
    checks.integer("seeds", seeds, 1)
    if not arms:
        raise ValueError("arms must name at least one arm, got ()")
    force = checks.non_negative("force", force)
    jobs = [(arm, robot, force, seed + k) for arm in arms for k in range(seeds)]
    times = parallel_map(_random_episode, jobs, workers, f"random pushes {robot}", progress)
    return {arm.label: times[i * seeds:(i + 1) * seeds] for i, arm in enumerate(arms)}


def _random_episode(args: tuple) -> float:
    arm, robot, force, seed = args
    return _fall_time(_env(arm.env_id, dict(arm.kwargs), robot, random_push_scenario(force), "perturbed",
                           RANDOM_PUSH["seconds"]), seed)


def _check_workers(workers) -> None:
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise ValueError(f"workers must be an integer >= 1 or None, got {workers!r}")


def parallel_map(fn, jobs: list, workers: int | None, desc: str, progress: bool) -> list:
    """``[fn(j) for j in jobs]`` in ``workers`` processes (default: the machine's cores), with a bar."""
    _check_workers(workers)
    workers = workers or min(len(jobs), os.cpu_count() or 1)
    if workers > 1:
        with ProcessPoolExecutor(workers) as pool:
            return list(tqdm(pool.map(fn, jobs, chunksize=4), total=len(jobs), desc=desc, disable=not progress))
    return [fn(j) for j in tqdm(jobs, desc=desc, disable=not progress)]


def random_markdown(falls: dict[str, list[float]]) -> str:
    """The random-azimuth test as a table: falls per arm."""
    n = len(next(iter(falls.values())))
    p = RANDOM_PUSH
    lines = [f"### One {p['force']:g} N x {p['duration']:g} s push at a random azimuth and time "
             f"U({p['t_range'][0]:g}, {p['t_range'][1]:g}) s, perturbed stance, zero action, {n} seeds", "",
             "| arm | falls |", "| --- | --- |"]
    lines += [f"| {arm} | {sum(not math.isnan(t) for t in ts)} / {n} |" for arm, ts in falls.items()]
    return "\n".join(lines) + "\n"


def _fall_time(env, seed: int) -> float:
    """Play ``env`` from ``reset(seed=seed)`` with a zero action to its end, then close it:
    the time of the fall, s, or NaN if it stood to the truncation."""
    zero = np.zeros(env.action_space.shape, dtype=np.float32)
    try:
        env.reset(seed=seed)
        while True:
            _, _, term, trunc, info = env.step(zero)
            if term:
                return float(info["time"])
            if trunc:
                return float("nan")
    finally:
        env.close()


def _episode(args: tuple) -> float:
    return episode(*args)


@dataclass
class BasinMap:
    """Every cell of one robot's map, and the grid it was run on."""

    robot: str
    directions: list
    forces: list
    seeds: dict
    duration: float
    push_time: float
    seconds: float
    cells: list = field(default_factory=list)

    def falls(self, arm: str, stance: str) -> np.ndarray:
        """(directions, forces) fraction of the seeds that fell."""
        out = np.full((len(self.directions), len(self.forces)), np.nan)
        for c in self.cells:
            if c.arm == arm and c.stance == stance:
                out[self.directions.index(c.azimuth), self.forces.index(c.force)] = np.mean(c.fell)
        return out

    def to_json(self) -> dict:
        return asdict(self)


def run(robot: str = "hrp4_class", arms: tuple[Arm, ...] = ARMS, stances: tuple[str, ...] = STANCES,
        directions: tuple[float, ...] = DIRECTIONS_DEG, forces: tuple[float, ...] = FORCES,
        seeds: int = 3, seed: int = 0, duration: float = 0.1, push_time: float = 2.0, seconds: float = 6.0,
        workers: int | None = None, progress: bool = True) -> BasinMap:
    """The map: every arm x stance x direction x force, ``seeds`` paired episodes per cell
    (one on the deterministic ``settled`` stance), in ``workers`` processes (default: the
    machine's cores)."""
    checks.integer("seeds", seeds, 1)
    if not (0 < duration and push_time + duration < seconds):
        raise ValueError(f"need 0 < duration and push_time + duration < seconds, got {duration}, {push_time}, {seconds}")
    if not directions or not forces:
        raise ValueError(f"directions and forces must be non-empty, got {directions!r}, {forces!r}")
    directions = tuple(checks.finite("directions", a) for a in directions)
    forces = tuple(checks.non_negative("forces", f) for f in forces)
    for s in stances:
        push_scenario(s, 0.0, 0.0)                # an unknown stance is an error before any work
    n_seeds = {s: 1 if s == "settled" else seeds for s in stances}
    keys = [(arm, s, a, f) for arm in arms for s in stances for a in directions for f in forces]
    jobs = [(arm, robot, s, f, a, seed + k, duration, push_time, seconds)
            for arm, s, a, f in keys for k in range(n_seeds[s])]
    times = parallel_map(_episode, jobs, workers, f"basin {robot}", progress)
    out = BasinMap(robot, [float(a) for a in directions], [float(f) for f in forces], n_seeds, duration, push_time,
                   seconds)
    i = 0
    for arm, s, a, f in keys:
        t = times[i:i + n_seeds[s]]
        i += n_seeds[s]
        out.cells.append(Cell(arm.label, s, float(a), float(f), [int(not math.isnan(x)) for x in t], t))
    return out


def summary(bm: BasinMap, reference: str = DIRECT.label) -> list[dict[str, Any]]:
    """Per arm and stance: cells with a fall, and cells where it falls but ``reference`` (direct
    at 200 Hz on the same env) stands in every seed, with their (azimuth, force)."""
    rows = []
    stances = list(dict.fromkeys(c.stance for c in bm.cells))
    for arm in dict.fromkeys(c.arm for c in bm.cells):
        for s in stances:
            f = bm.falls(arm, s)
            ref = bm.falls(reference, s) if any(c.arm == reference for c in bm.cells) else np.zeros_like(f)
            worse = [(bm.directions[i], bm.forces[j]) for i, j in zip(*np.nonzero((f > 0) & (ref == 0)))]
            rows.append({"arm": arm, "stance": s, "cells": int(f.size), "cells_with_fall": int((f > 0).sum()),
                         "episodes_fell": float(np.nanmean(f)), "falls_where_reference_stands": worse})
    return rows


def markdown(bm: BasinMap) -> str:
    """Tables: per arm and stance, the fraction of seeds that fell per (direction, force)."""
    lines = [f"### Push basin — {bm.robot}: one torso push of {bm.duration:g} s at t = {bm.push_time:g} s, "
             f"zero action, {bm.seconds:g} s episodes, no loads", "",
             "Cells with a fall, and those where direct @ 200 Hz on the same env stands in every seed:", "",
             "| arm | stance | cells with a fall | episodes fell | falls where direct @ 200 Hz stands (azimuth°, N) |",
             "| --- | --- | --- | --- | --- |"]
    for r in summary(bm):
        worse = ", ".join(f"({a:.0f}, {f:.0f})" for a, f in r["falls_where_reference_stands"]) or "none"
        lines.append(f"| {r['arm']} | {r['stance']} | {r['cells_with_fall']} / {r['cells']} | "
                     f"{100 * r['episodes_fell']:.0f} % | {worse} |")
    lines += ["", "Falls per cell (perturbed: fraction of the seeds; `.` stood in every seed, `#` fell in every seed; "
              "rows: azimuth, 0 = forward, 90 = left; columns: N):", ""]
    for s in dict.fromkeys(c.stance for c in bm.cells):
        for arm in dict.fromkeys(c.arm for c in bm.cells):
            f = bm.falls(arm, s)
            lines += [f"{arm}, {s} ({bm.seeds[s]} seed{'s' if bm.seeds[s] > 1 else ''} per cell):", "",
                      "| azimuth | " + " | ".join(f"{x:.0f}" for x in bm.forces) + " |",
                      "| --- | " + " | ".join("---" for _ in bm.forces) + " |"]
            for i, a in enumerate(bm.directions):
                lines.append(f"| {a:.0f} | " + " | ".join(_mark(x) for x in f[i]) + " |")
            lines.append("")
    return "\n".join(lines)


def _mark(x: float) -> str:
    return "." if x == 0 else "#" if x == 1 else f"{x:.2f}"


# ---------------------------------------------------------------------------- the mechanism


def _pitch_leg_joints(u) -> np.ndarray:
    """Indices (in the robot's joint order) of the first foot's leg joints whose axis is the
    base's pitch axis (y) at reset."""
    d, idx = u.data, u.backbone.idx
    R = d.xmat[idx.base_body].reshape(3, 3)
    axes = read(u.model, d, idx).axes @ R                      # base frame
    leg = u.backbone.mm.joint_sensor[:, 0]
    return np.flatnonzero(leg & (np.abs(axes[:, 1]) > 0.9))


def forward_push(robot: str = "hrp4_class", arm: Arm = BLEND_V2, force: float = 120.0,
                 azimuth_deg: float = 0.0, seed: int = 0, stance: str = "perturbed",
                 seconds: float = 6.0) -> dict[str, Any]:
    """One zero-action push episode, traced every 20 ms step: base tilt (rad), each sole's tilt
    from the floor (rad; heel or toe off when it grows), the distance along
    world x of the COM ahead of the soles' front edge (m; > 0: past the toes), each
    foot's centre of pressure from its (faulted) reading along the sole's x axis (m from the
    sole centre) and the sole's half length, and, for the first foot's pitch joints of the leg,
    the ``tau_gc`` in the loop beside direct's and MuJoCo's static torque from the same state
    and readings (N·m). ``arm`` (one of :data:`ARMS`) is the backbone in the loop."""
    env = _push_env(arm.env_id, dict(arm.kwargs), robot, stance, force, azimuth_deg, seconds=seconds,
                    diagnostics=True)
    u = env.unwrapped
    zero = np.zeros(env.action_space.shape, dtype=np.float32)
    env.reset(seed=seed)
    joints = _pitch_leg_joints(u)
    half = np.array([c.sole_half_extent[0] for c in u.robot.config.contacts])
    rows: dict[str, list] = {k: [] for k in ("t", "tilt", "sole_tilt", "com_past_edge", "cop", "tau_gc", "direct",
                                             "true", "q")}
    fell = False
    while True:
        _, _, term, trunc, info = env.step(zero)
        d, m = u.data, u.model
        r = read(m, d, u.backbone.idx, soles=True)
        F, T = u.backbone.held_readings
        rows["t"].append(info["time"])
        rows["tilt"].append(info["tilt"])
        rows["sole_tilt"].append(np.arccos(np.clip(r.sole_rotation[:, 2, 2], -1.0, 1.0)))
        toe = r.sole_pos[:, 0] + r.sole_rotation[:, 0, 0] * half       # the soles' front edges, world x
        rows["com_past_edge"].append(float(d.subtree_com[0, 0] - toe.max()))
        rows["cop"].append(_cop_x(r, F, T))
        rows["tau_gc"].append(info["tau_gc"][joints])
        rows["direct"].append(info["diagnostics"].get("direct", info["tau_gc"])[joints])
        rows["true"].append(info["diagnostics"]["true"][joints])
        rows["q"].append(d.qpos[u.backbone.idx.qpos_ids[joints]].copy())
        if term or trunc:
            fell = bool(term)
            break
    names = [u.robot.joints[i] for i in joints]
    env.close()
    out = {k: np.asarray(v, dtype=float) for k, v in rows.items()}
    push = u.episode.pushes.pushes[0]
    out.update(joints=names, half_length=half, fell=fell, backbone=arm.label, force=force, azimuth=azimuth_deg,
               seed=seed, robot=robot, stance=stance, push_time=push.t_start, push_duration=push.duration)
    return out


def _cop_x(r, F_s: np.ndarray, T_s: np.ndarray) -> np.ndarray:
    """(m,) each foot's centre of pressure along its sole's x axis, m from the sole centre, from
    base-frame readings (the wrench the supported part receives = the one the ground gives the
    foot, below-sensor mass neglected); NaN for an unloaded foot."""
    out = np.full(len(F_s), np.nan)
    for j in range(len(F_s)):
        Fw, Tw = r.R_base @ F_s[j], r.R_base @ T_s[j]
        Tc = Tw + np.cross(r.sensor_pos[j] - r.sole_pos[j], Fw)      # moment about the sole centre
        f, t = r.sole_rotation[j].T @ Fw, r.sole_rotation[j].T @ Tc
        if f[2] > 1e-6:
            out[j] = -t[1] / f[2]
    return out


def direct_window(robot: str = "hrp4_class", t_on: float = 2.0, t_off: float = 2.1, force: float = 120.0,
                  azimuth_deg: float = 0.0, seed: int = 0, stance: str = "perturbed", seconds: float = 6.0) -> float:
    """The blend's push episode with direct compensation substituted for ``t_on <= t < t_off``
    only (same readings, same contact state): the time of the fall, s, or NaN if it stood."""
    t_on, t_off = checks.interval("window (t_on, t_off)", (t_on, t_off))
    env = _push_env(BLEND_V2.env_id, {"backbone": "proportional_blend"}, robot, stance, force, azimuth_deg,
                    seconds=seconds)
    u = env.unwrapped
    u.backbone.__class__ = _DirectDuring          # the same object, one overridden method
    u.backbone.window = (t_on, t_off)
    return _fall_time(env, seed)


class _DirectDuring(Backbone):
    """The backbone with direct compensation, from the same held readings and contact state, in
    the time window :attr:`window` (s) of the simulation."""

    window = (0.0, 0.0)

    def update(self, data):
        tau = super().update(data)
        if self.window[0] <= data.time < self.window[1]:
            est = self.estimate(read(self.robot.model, data, self.idx), self._last_F.copy(), self._last_T.copy(),
                                estimator="direct", in_contact=self.contacts.state.copy())
            tau[:] = est.tau_gc
        return tau


WINDOWS = ((2.0, 2.1), (2.0, 2.3), (2.1, 6.0), (2.3, 6.0))
"""Windows (s) of :func:`direct_window` for the default push at t = 2 s for 0.1 s: during the
push, the push and 0.2 s after it, and from its end (or 0.2 s after it) on."""


def _tilted_for(tr: dict[str, Any], deg: float = DIRECT_BAND_HOLD_DEG) -> float:
    """Seconds of a trace (20 ms samples) with some sole tilted beyond ``deg`` degrees (default:
    v4's band hold)."""
    dt = float(np.diff(tr["t"]).mean()) if len(tr["t"]) > 1 else 0.0
    return float((tr["sole_tilt"].max(axis=1) > math.radians(deg)).sum() * dt)


def mechanism_markdown(blend: dict[str, Any], direct: dict[str, Any],
                       windows: dict[tuple[float, float], float] | None = None) -> str:
    """The forward-push trace of a backbone (``blend``) beside direct's, and the direct-window
    replays (if any), in words and numbers."""
    def when(tr, key, cond):
        x = tr[key]
        hit = np.flatnonzero(cond(x))
        return f"{tr['t'][hit[0]]:.2f} s" if len(hit) else "never"

    def outcome(tr):
        return f"falls at {tr['t'][-1]:.2f} s" if tr["fell"] else "stands"

    t0, t1 = blend["push_time"], blend["push_time"] + blend["push_duration"]
    push = (blend["t"] >= t0) & (blend["t"] <= t1 + 0.02)       # the push and the tick after it
    lines = [f"### Push trace — {blend['robot']}: {blend['force']:g} N x {blend['push_duration']:g} s at azimuth "
             f"{blend['azimuth']:g}° at t = {t0:g} s, zero action, seed {blend['seed']}, {blend['stance']} stance", "",
             f"| | {blend['backbone']} in the loop | {direct['backbone']} in the loop |", "| --- | --- | --- |",
             f"| outcome | {outcome(blend)} | {outcome(direct)} |",
             f"| right foot's CoP first at >= 95 % of the sole's half length (heel lifting) | "
             f"{when(blend, 'cop', lambda c: c[:, 0] / blend['half_length'][0] >= 0.95)} | "
             f"{when(direct, 'cop', lambda c: c[:, 0] / direct['half_length'][0] >= 0.95)} |",
             f"| COM first ahead of the soles' front edge | {when(blend, 'com_past_edge', lambda x: x > 0)} | "
             f"{when(direct, 'com_past_edge', lambda x: x > 0)} |",
             f"| peak tilt, rad | {blend['tilt'].max():.3f} | {direct['tilt'].max():.3f} |",
             f"| peak sole tilt, degrees | {np.degrees(blend['sole_tilt'].max()):.1f} | "
             f"{np.degrees(direct['sole_tilt'].max()):.1f} |",
             f"| time with a sole tilted beyond {DIRECT_BAND_HOLD_DEG:g}° (heel or toe off), s | {_tilted_for(blend):.2f} | "
             f"{_tilted_for(direct):.2f} |", "",
             f"{blend['backbone']}: the leg pitch `tau_gc` against direct's estimate from the same readings (N·m; "
             f"mean |difference| during the push, t = {t0:g}-{t1 + 0.02:g} s):", "",
             "| joint | in the loop - direct, during the push | in the loop - MuJoCo static, during the push |",
             "| --- | --- | --- |"]
    for k, name in enumerate(blend["joints"]):
        lines.append(f"| {name} | {np.abs(blend['tau_gc'][push, k] - blend['direct'][push, k]).mean():.1f} | "
                     f"{np.abs(blend['tau_gc'][push, k] - blend['true'][push, k]).mean():.1f} |")
    if not windows:
        return "\n".join(lines) + "\n"
    lines += ["", "The same episode with direct compensation substituted in a window only "
              "(`basin.direct_window`):", "", "| direct during | outcome |", "| --- | --- |"]
    for (a, b), t in windows.items():
        lines.append(f"| {a:g}-{b:g} s | {'stands' if math.isnan(t) else f'falls at {t:.2f} s'} |")
    return "\n".join(lines) + "\n"
