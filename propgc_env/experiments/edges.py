"""The edge of the push basin, direction by direction: the push magnitude at which a backbone
stops standing.

The basin map (:mod:`propgc_env.experiments.basin`) asks, on a grid of magnitudes, whether an
arm falls where direct compensation stands. Near the edge that question is decided by where the
grid's lines happen to fall: two backbones whose edges lie 5 N apart on either side of a 160 N
line differ in that cell and nowhere else. ``propgc analyse edges --robot R`` measures the edge
itself instead: for each arm, azimuth and seed, the largest magnitude of a ``duration`` s torso
push at ``push_time`` s found to stand and the smallest found to fall, bracketed by bisection to
:data:`TOLERANCE` N inside :data:`FORCE_RANGE` (zero action, the ``perturbed`` stance of the
basin map, episode ``seconds`` s; seed ``seed + k`` for episode ``k``, the same draws for every
arm). Bisection assumes a single crossing per direction (a stronger push never helps), which the
basin maps show on every robot tried.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from .. import checks
from .basin import BLEND_V2, DEFAULT, DIRECT, DIRECTIONS_DEG, Arm, episode, parallel_map

FORCE_RANGE = (40.0, 320.0)
"""Bracket of the bisection, N: every arm stands a 40 N push and falls after a 320 N one on the
built-in robots."""

TOLERANCE = 5.0
"""Width of the final bracket, N (six bisections of :data:`FORCE_RANGE`)."""

EDGE_SEED = 300
"""Seed of the first episode by default: the basin map's fresh seeds, on which no choice of the
backbone was made (docs/reproduction.md §8)."""

EDGE_ARMS = (DEFAULT, BLEND_V2, DIRECT)
"""The arms by default: the env's default backbone (v4), v2's blend (before issue 16) and direct at
200 Hz on the same 5 ms step."""


def edge(arm: Arm, robot: str, azimuth_deg: float, seed: int, force_range: tuple[float, float] = FORCE_RANGE,
         tolerance: float = TOLERANCE, duration: float = 0.1, push_time: float = 2.0,
         seconds: float = 6.0) -> tuple[float, float]:
    """``(stood, fell)``, N: the largest push found to stand and the smallest found to fall in
    one direction, at most ``tolerance`` apart. ``(0, lo)`` if it falls at ``lo`` already,
    ``(hi, inf)`` if it stands at ``hi``. A bad bracket or tolerance is a ``ValueError`` naming it
    (a tolerance of 0 would never end the bisection)."""
    (lo, hi), tolerance = _bracket(force_range, tolerance)

    def stands(force: float) -> bool:
        return math.isnan(episode(arm, robot, "perturbed", force, azimuth_deg, seed, duration, push_time, seconds))

    if not stands(lo):
        return 0.0, lo
    if stands(hi):
        return hi, math.inf
    while hi - lo > tolerance:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stands(mid) else (lo, mid)
    return lo, hi


def _bracket(force_range: tuple[float, float], tolerance: float) -> tuple[tuple[float, float], float]:
    """``(lo, hi), tolerance`` checked: finite, ``0 < lo < hi`` N, ``tolerance > 0`` N."""
    lo, hi = (checks.positive("force_range", f) for f in force_range)
    if not lo < hi:
        raise ValueError(f"force_range must be (low, high) with low < high, got {force_range!r}")
    return (lo, hi), checks.positive("tolerance", tolerance)


def _edge(job: tuple) -> tuple[float, float]:
    return edge(*job)


@dataclass
class EdgeMap:
    """One robot's edges: ``edges[arm][i][k]`` = ``(stood, fell)`` N at ``directions[i]``, seed ``seed + k``."""

    robot: str
    directions: list
    seed: int
    seeds: int
    force_range: tuple
    tolerance: float
    edges: dict = field(default_factory=dict)

    def middle(self, arm: str) -> np.ndarray:
        """(directions, seeds) the middle of each bracket, N (the bracket's finite end where it is open)."""
        e = np.asarray(self.edges[arm], dtype=float)
        stood, fell = e[..., 0], e[..., 1]
        return np.where(np.isinf(fell), stood, np.where(stood == 0.0, fell, 0.5 * (stood + fell)))

    def to_json(self) -> dict:
        return asdict(self)


def run(robot: str = "hrp4_class", arms: tuple[Arm, ...] = EDGE_ARMS, directions: tuple[float, ...] = DIRECTIONS_DEG,
        seeds: int = 3, seed: int = EDGE_SEED, force_range: tuple[float, float] = FORCE_RANGE, tolerance: float = TOLERANCE,
        workers: int | None = None, progress: bool = True) -> EdgeMap:
    """Every arm's edge in every direction for ``seeds`` seeds, in ``workers`` processes."""
    seeds = checks.integer("seeds", seeds, 1)
    (lo, hi), tolerance = _bracket(force_range, tolerance)
    if not directions:
        raise ValueError("directions must be non-empty")
    directions = tuple(checks.finite("directions", a) for a in directions)
    jobs = [(arm, robot, a, seed + k, (lo, hi), tolerance) for arm in arms for a in directions for k in range(seeds)]
    found = parallel_map(_edge, jobs, workers, f"edges {robot}", progress)
    out = EdgeMap(robot, [float(a) for a in directions], seed, seeds, (lo, hi), tolerance)
    it = iter(found)
    for arm in arms:
        out.edges[arm.label] = [[list(next(it)) for _ in range(seeds)] for _ in directions]
    return out


def compare(em: EdgeMap, arm: str = DEFAULT.label, reference: str = DIRECT.label) -> dict:
    """``arm``'s edges against ``reference``'s, paired by direction and seed: the mean ratio of
    their middles, the worst ratio, and the counts of (direction, seed) pairs where ``arm``'s
    bracket lies wholly below, overlaps or lies wholly above ``reference``'s."""
    a, r = np.asarray(em.edges[arm], dtype=float), np.asarray(em.edges[reference], dtype=float)
    below = a[..., 1] <= r[..., 0]
    above = a[..., 0] >= r[..., 1]
    ratio = em.middle(arm) / em.middle(reference)
    return {"arm": arm, "reference": reference, "mean_ratio": float(ratio.mean()), "min_ratio": float(ratio.min()),
            "below": int(below.sum()), "same": int((~below & ~above).sum()), "above": int(above.sum()),
            "pairs": int(ratio.size)}


def markdown(em: EdgeMap, arm: str = DEFAULT.label, reference: str = DIRECT.label) -> str:
    """The edges per direction (mean of the bracket middles over the seeds) and the comparison."""
    arms = list(em.edges)
    c = compare(em, arm, reference) if {arm, reference} <= set(arms) else None
    lines = [f"### Basin edge — {em.robot}: the push that fells the robot, by direction", "",
             f"One torso push of 0.1 s at t = 2 s, zero action, perturbed stance (the basin map's), "
             f"{_seeds(em)}; each edge bracketed by bisection in "
             f"{em.force_range[0]:g}-{em.force_range[1]:g} N to {em.tolerance:g} N. Azimuth 0 = forward, 90 = left.", ""]
    if c is not None:
        lines += [f"{arm} against {reference}, paired by direction and seed ({c['pairs']} pairs): its bracket lies "
                  f"wholly below in {c['below']}, overlaps in {c['same']}, lies wholly above in {c['above']}; "
                  f"edge ratio mean {c['mean_ratio']:.3f}, lowest {c['min_ratio']:.3f}.", ""]
    lines += ["Each arm's edge, N (the mean over the seeds of its brackets' middles):", "",
              "| azimuth | " + " | ".join(arms) + " |", "| --- |" + " --- |" * len(arms)]
    mids = {a: em.middle(a) for a in arms}
    for i, az in enumerate(em.directions):
        lines.append(f"| {az:.0f} | " + " | ".join(f"{mids[a][i].mean():.0f}" for a in arms) + " |")
    return "\n".join(lines) + "\n"


def _seeds(em: EdgeMap) -> str:
    return f"seed {em.seed}" if em.seeds == 1 else f"seeds {em.seed}-{em.seed + em.seeds - 1}"
