"""Backbones alone (zero action) on scenario suites: falls, return, posture, tilt.

``propgc analyse backbones`` runs :class:`~propgc_env.envs.humanoid_balance.HumanoidBalanceEnv`
with a zero action for ``episodes`` seeded episodes per (backbone, suite) cell. Episode ``i`` of
every cell is reset with seed ``seed + i``, so every backbone meets the same draws (paired).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any, Iterator, Mapping

import numpy as np
from tqdm import tqdm


BACKBONES = (("proportional_blend", 200, "robot"), ("proportional_blend", 200, None), ("proportional", 200, None),
             ("direct", 1000, None), ("direct", 200, None))
"""(backbone, backbone_hz, direct_band_hz) cells of the default comparison: the first is v3's
default backbone (the robot's direct band)."""

SUITES = ("default", "pushes", "faults", "loads", "paper", "hard")


@dataclass
class Cell:
    """One (backbone, suite) cell over ``episodes`` paired episodes.

    Attributes:
        backbone, hz, suite, episodes; band: the env's ``direct_band_hz`` (Hz, "robot" or None).
        falls: fraction of episodes that fell.
        fell: (episodes,) 0/1 per episode (paired across cells). ret_mean, ret_se: return.
        posture_rms: RMS of q - q_nom over the action joints and the episode, rad (mean over
            episodes). tilt_mean: mean base tilt, rad. implausible_steps: fraction of steps with
            a limb's reading replaced by the model's wrench.
    """

    backbone: str
    hz: int
    suite: str
    episodes: int
    falls: float
    fell: list
    ret_mean: float
    ret_se: float
    posture_rms: float
    tilt_mean: float
    implausible_steps: float
    band: tuple[float, float] | str | None = None

    @property
    def label(self) -> str:
        band = ("" if self.band is None else " + direct band" if isinstance(self.band, str)
                else f" + band {self.band[0]:g}-{self.band[1]:g} Hz")
        return f"{self.backbone}{band} @ {self.hz} Hz"


ENV_ID = "propgc_env/HumanoidBalance-v1"
"""The env of the comparison: v1, on the 1 ms step that direct at 1 kHz needs."""


def run_cell(backbone: str, hz: int, suite: str, episodes: int, seed: int = 0, robot: str = "hrp4_class",
             env_kwargs: dict | None = None, env_id: str = ENV_ID, band: tuple[float, float] | str | None = None) -> Cell:
    from ..envs import make_version

    env = make_version(env_id, robot=robot, backbone=backbone, backbone_hz=hz, direct_band_hz=band,
                       scenario=suite, **(env_kwargs or {}))
    a = np.zeros(env.action_space.shape, dtype=np.float32)
    fell, rets, post, tilts, impl = [], [], [], [], []
    for i in range(episodes):
        env.reset(seed=seed + i)
        ret, sq, n, tl, bad = 0.0, 0.0, 0, 0.0, 0
        while True:
            _, r, term, trunc, info = env.step(a)
            ret += r
            sq += info["posture_error"] ** 2
            tl += info["tilt"]
            bad += bool(info["implausible"].any())
            n += 1
            if term or trunc:
                break
        fell.append(int(term))
        rets.append(ret)
        post.append(np.sqrt(sq / n))
        tilts.append(tl / n)
        impl.append(bad / n)
    env.close()
    rets = np.array(rets)
    return Cell(backbone, hz, suite, episodes, float(np.mean(fell)), fell, float(rets.mean()),
                float(rets.std(ddof=1) / np.sqrt(len(rets))) if len(rets) > 1 else 0.0,
                float(np.mean(post)), float(np.mean(tilts)), float(np.mean(impl)), band)


def run(backbones=BACKBONES, suites=SUITES, episodes: int = 30, seed: int = 0, robot: str = "hrp4_class",
        progress: bool = True, env_id: str = ENV_ID) -> list[Cell]:
    """Every (backbone, suite) cell on ``env_id``; a backbone whose rate does not divide that env's
    physics rate (direct at 1 kHz on a 5 ms step) is left out."""
    from ..envs import make_version
    from ..sim import steps_per_update

    dt = make_version(env_id, robot=robot).unwrapped.model.opt.timestep
    usable = [(b, hz, band) for b, hz, band in backbones if steps_per_update(dt, hz) is not None]
    cells = [(b, hz, band, s) for s in suites for b, hz, band in usable]
    return [run_cell(b, hz, s, episodes, seed, robot, band=band, env_id=env_id) for b, hz, band, s in
            tqdm(cells, desc="backbones x suites", disable=not progress)]


def markdown(cells: list[Cell], robot: str, env_id: str = ENV_ID) -> str:
    suites = list(dict.fromkeys(c.suite for c in cells))
    bbs = list(dict.fromkeys(c.label for c in cells))
    n = cells[0].episodes if cells else 0
    lines = [f"Zero action on {robot}, `{env_id}`, {n} paired episodes per cell: falls (fraction of episodes), "
             "and mean posture RMS (rad)", "",
             "| backbone | " + " | ".join(suites) + " |", "| --- | " + " | ".join("---" for _ in suites) + " |"]
    for label in bbs:
        row = []
        for s in suites:
            c = next(c for c in cells if c.suite == s and c.label == label)
            row.append(f"{100 * c.falls:.0f} % ({c.posture_rms:.3f})")
        lines.append(f"| {label} | " + " | ".join(row) + " |")
    return "\n".join(lines) + "\n"


def to_json(cells: list[Cell]) -> list[dict]:
    return [asdict(c) for c in cells]


@dataclass(frozen=True)
class ResetStance:
    """One paired episode's robot as reset, with its draw: what the difficulty figures below read.

    Attributes:
        data: the env's ``MjData`` just after the reset (read it before the next one).
        episode: the episode's draw (``HumanoidBalanceEnv.episode``: loads, pushes, faults).
        polygon: the support polygon of the feet's floor contacts
            (:func:`propgc_env.capture.support_polygon`).
        mass: the robot's simulated mass (with the episode's mass errors), kg.
        com: (3,) its COM, world, m.
        gravity: |g| of the model, m/s^2.
    """

    data: Any
    episode: Any
    polygon: np.ndarray
    mass: float
    com: np.ndarray
    gravity: float

    def load_at(self) -> np.ndarray:
        """(3,) where the episode's load acts: the mean of its bodies' COMs (the env splits it
        equally over them), world, m; needs a load."""
        return self.data.xipos[list(self.episode.loads.bodies)].mean(axis=0)


def reset_stances(suite: str | Mapping[str, Any], episodes: int, seed: int = 0, env_id: str = ENV_ID,
                  env_kwargs: dict | None = None) -> Iterator[ResetStance]:
    """Episode ``i`` of ``suite`` (a scenario name, path or mapping) reset with ``seed + i`` (the
    draws every arm of a comparison meets), as :class:`ResetStance`, one after the other on one env;
    ``episodes`` must be an integer >= 1."""
    from .. import capture, sim
    from ..envs import make_version

    if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
        raise ValueError(f"episodes must be an integer >= 1, got {episodes!r}")
    env = make_version(env_id, scenario=suite, **(env_kwargs or {}))
    u = env.unwrapped
    try:
        for i in range(episodes):
            env.reset(seed=seed + i)
            m, d = u.model, u.data
            yield ResetStance(d, u.episode, capture.support_polygon(sim.floor_contact_points(m, d)),
                              float(m.body_subtreemass[0]), d.subtree_com[0].copy(),
                              float(np.linalg.norm(m.opt.gravity)))
    finally:
        env.close()


def capture_ratios(suite: str | Mapping[str, Any], episodes: int, seed: int = 0, env_id: str = ENV_ID,
                   env_kwargs: dict | None = None) -> list[float]:
    """Per paired episode of ``suite`` (:func:`reset_stances`): the largest
    :func:`propgc_env.capture.capture_ratio` of its pushes, 0 without one.

    Each push is taken alone on the standing robot as reset: its impulse (force x duration,
    horizontal), the robot's simulated mass (with the episode's mass errors) plus the load hung
    when the push starts, the COM shifted by that load (hung at the COMs of its bodies, as the
    env applies it) and the support polygon of the feet's floor contacts at reset.
    """
    from .. import capture

    out = []
    for st in reset_stances(suite, episodes, seed, env_id, env_kwargs):
        worst = 0.0
        for p in st.episode.pushes.pushes:
            load = st.episode.loads.mass_at(p.t_start) if st.episode.loads is not None else 0.0
            c = st.com if load == 0.0 else capture.loaded_com(st.mass, st.com, load, st.load_at())
            worst = max(worst, capture.capture_ratio(np.asarray(p.force[:2]) * p.duration, st.mass + load, c,
                                                     st.polygon, st.gravity))
        out.append(worst)
    return out


def load_ratios(suite: str | Mapping[str, Any], episodes: int, seed: int = 0, env_id: str = ENV_ID,
                env_kwargs: dict | None = None) -> list[float]:
    """Per paired episode of ``suite`` (:func:`reset_stances`): the largest
    :func:`propgc_env.capture.load_shift_ratio` of its load steps (each step's mass, the total hung
    from then on, at the mean of its bodies' COMs, on the robot as reset), 0 without a load."""
    from .. import capture

    out = []
    for st in reset_stances(suite, episodes, seed, env_id, env_kwargs):
        loads = st.episode.loads
        out.append(0.0 if loads is None else max(
            capture.load_shift_ratio(step.mass, st.load_at(), st.mass, st.com, st.polygon) for step in loads.steps))
    return out
