"""External loads and pushes on a schedule, as pure data plus evaluation.

Times are simulation time in s, masses in kg, forces in N in the world frame (z up, gravity
``[0, 0, -9.81]`` m/s^2). Each schedule names the MuJoCo body ids it acts on (``bodies``) and
returns forces as an array of shape ``(len(bodies), 3)`` aligned with them; the simulation
side writes those rows into ``xfrc_applied[bodies, :3]`` (forces at the bodies' centres of
mass, no torque). Nothing here touches MuJoCo.

- :class:`LoadSchedule`: a mass hung on the robot, piecewise constant in time, its weight
  split equally over ``bodies`` (e.g. both elbows for the paper's bar, Sec. III-C).
- :class:`PushSchedule`: short constant-force pushes on single bodies.

Randomised episodes use :func:`sample_load_schedule` and :func:`sample_pushes`, which draw
from the ``numpy.random.Generator`` passed in; the distributions are stated beside the code.
"""

from __future__ import annotations

from bisect import bisect_right
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from . import checks

GRAVITY = (0.0, 0.0, -9.81)
"""World gravity, m/s^2."""


@dataclass(frozen=True)
class LoadStep:
    """From ``t_start`` (s) on, a total mass of ``mass`` (kg, >= 0) hangs on the robot."""

    t_start: float
    mass: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "t_start", checks.finite("t_start", self.t_start))
        object.__setattr__(self, "mass", checks.non_negative("mass", self.mass))


@dataclass(frozen=True)
class LoadSchedule:
    """A piecewise-constant hung mass, split equally over ``bodies``.

    Attributes:
        steps: load steps with strictly increasing ``t_start``; the mass is 0 before the
            first one and each step's mass holds until the next step.
        bodies: MuJoCo body ids the load's weight is split over, equally.
    """

    steps: tuple[LoadStep, ...]
    bodies: tuple[int, ...]
    _times: tuple[float, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        steps = tuple(self.steps)
        times = [s.t_start for s in steps]
        if any(b <= a for a, b in zip(times, times[1:])):
            raise ValueError(f"steps must be sorted by strictly increasing t_start, got {times}")
        object.__setattr__(self, "steps", steps)
        object.__setattr__(self, "bodies", checks.indices("bodies", self.bodies, nonempty=True))
        object.__setattr__(self, "_times", tuple(times))

    def mass_at(self, t: float) -> float:
        """Total hung mass at time ``t`` (s), kg; a step applies from its ``t_start`` on."""
        i = bisect_right(self._times, t)
        return self.steps[i - 1].mass if i else 0.0

    def force_world(self, t: float, gravity=GRAVITY) -> np.ndarray:
        """Weight of the load on each body at time ``t``: ``mass_at(t) * g / len(bodies)``.

        Args:
            t: time, s.
            gravity: gravity vector, shape ``(3,)``, m/s^2, world frame.

        Returns:
            Force per body, shape ``(len(bodies), 3)``, N, world frame, rows aligned with
            ``bodies``.
        """
        per_body = self.mass_at(t) / len(self.bodies) * np.asarray(gravity, dtype=float)
        return np.tile(per_body, (len(self.bodies), 1))


PAPER_BAR_MASS = 1.3
"""Mass of the bar across the arms in the paper's hip experiment (Sec. III-C), kg."""

PAPER_BAG_LOADS = (2.5, 5.0, 7.5, 10.0)
"""The paper's loads L1..L4 (Sec. III-C, Fig. 4), kg."""


def paper_hip_load_schedule(
    bodies: Sequence[int], hold: float = 10.0, levels_include_bar: bool = False
) -> LoadSchedule:
    """The load sequence of the paper's hip impedance experiment (Fig. 4, Sec. III-C).

    Phases, each ``hold`` s long, starting at t = 0: NL (0 kg), L0 (the 1.3 kg bar), L1..L4,
    then everything removed (0 kg from ``6 * hold`` on); the experiment lasts ``7 * hold`` s.

    The paper hangs a bag "of negligible mass" from the bar and gives "L1 = 2.5 kg, L2 = 5.0,
    L3 = 7.5, L4 = 10.0 kg". By default we read those as the masses in the bag, the bar
    staying on, so the hung totals are 3.8, 6.3, 8.8 and 11.3 kg. With
    ``levels_include_bar=True`` they are read as the totals instead (2.5 ... 10.0 kg); the
    paper's 1.2 kg and 2.5 kg weights fit that reading too (1.3 + 1.2 = 2.5).

    Args:
        bodies: body ids the weight is split over (the paper hangs the bar at both elbows).
        hold: duration of each phase, s, > 0.
        levels_include_bar: read L1..L4 as total masses rather than bag masses.
    """
    hold = checks.positive("hold", hold)
    bar = 0.0 if levels_include_bar else PAPER_BAR_MASS
    masses = (0.0, PAPER_BAR_MASS, *(bar + m for m in PAPER_BAG_LOADS), 0.0)
    return LoadSchedule(tuple(LoadStep(i * hold, m) for i, m in enumerate(masses)), bodies)


@dataclass(frozen=True, eq=False)
class Push:
    """A constant force on one body during ``[t_start, t_start + duration)``.

    Attributes:
        t_start: start time, s.
        duration: length of the push, s, > 0.
        force: force, shape ``(3,)``, N, world frame, applied at the body's centre of mass.
        body: MuJoCo body id.
    """

    t_start: float
    duration: float
    force: np.ndarray
    body: int

    def __post_init__(self) -> None:
        object.__setattr__(self, "t_start", checks.finite("t_start", self.t_start))
        object.__setattr__(self, "duration", checks.positive("duration", self.duration))
        force = np.array(self.force, dtype=float)
        if force.shape != (3,) or not np.all(np.isfinite(force)):
            raise ValueError(f"force must be a finite vector of shape (3,), got {self.force!r}")
        force.flags.writeable = False
        object.__setattr__(self, "force", force)
        if int(self.body) < 0:
            raise ValueError(f"body must be a non-negative body id, got {self.body}")
        object.__setattr__(self, "body", int(self.body))


class PushSchedule:
    """A set of pushes, possibly overlapping (forces on the same body add up).

    Attributes:
        pushes: the pushes, as given.
        bodies: the distinct body ids pushed, sorted; rows of :meth:`force_at`.
    """

    def __init__(self, pushes: Sequence[Push] = ()) -> None:
        self.pushes = tuple(pushes)
        self.bodies = tuple(sorted({p.body for p in self.pushes}))
        self._start = np.array([p.t_start for p in self.pushes], dtype=float)
        self._end = self._start + np.array([p.duration for p in self.pushes], dtype=float)
        self._force = np.array([p.force for p in self.pushes], dtype=float).reshape(-1, 3)
        self._row = np.array([self.bodies.index(p.body) for p in self.pushes], dtype=int)

    def __repr__(self) -> str:
        return f"PushSchedule({list(self.pushes)!r})"

    def force_at(self, t: float) -> np.ndarray:
        """Total push force on each body at time ``t`` (s).

        Returns:
            Shape ``(len(bodies), 3)``, N, world frame, rows aligned with ``bodies``; zero
            rows for bodies with no active push.
        """
        active = (self._start <= t) & (t < self._end)
        out = np.zeros((len(self.bodies), 3))
        np.add.at(out, self._row[active], self._force[active])
        return out


def sample_load_schedule(
    rng: np.random.Generator,
    bodies: Sequence[int],
    max_mass: float,
    n_steps: int,
    t_range: tuple[float, float],
    min_mass: float = 0.0,
    levels: Sequence[float] = (),
    staircase: bool = False,
) -> LoadSchedule:
    """A random load schedule of ``n_steps`` steps for a randomised episode.

    Draws, in this order: the step times, sorted U(t_range) (equal draws nudged 1 µs apart);
    the masses, U(min_mass, max_mass) or, with ``levels``, uniformly among the levels.

    Args:
        rng: the random generator.
        bodies: body ids the load is split over.
        max_mass: largest hung mass, kg, >= ``min_mass``; min_mass: smallest, kg, >= 0.
        n_steps: number of load steps, >= 0.
        t_range: ``(lo, hi)`` window of the step times, s.
        levels: masses to choose from, kg (instead of the range).
        staircase: sort the masses, so the load only grows.
    """
    lo, hi = checks.interval("mass range (min_mass, max_mass)", (checks.non_negative("min_mass", min_mass),
                             checks.non_negative("max_mass", max_mass)))
    if n_steps < 0:
        raise ValueError(f"n_steps must be non-negative, got {n_steps}")
    t_lo, t_hi = checks.interval("t_range", t_range)
    times = np.sort(rng.uniform(t_lo, t_hi, size=n_steps))  # step times: sorted U(t_lo, t_hi)
    for i in range(1, n_steps):                             # LoadSchedule wants strictly increasing
        times[i] = max(times[i], times[i - 1] + 1e-6)
    if levels:
        masses = np.asarray(levels, dtype=float)[rng.integers(len(levels), size=n_steps)]   # U{levels}
    else:
        masses = rng.uniform(lo, hi, size=n_steps)          # mass per step: U(min_mass, max_mass)
    if staircase:
        masses = np.sort(masses)
    steps = tuple(LoadStep(float(t), float(m)) for t, m in zip(times, masses))
    return LoadSchedule(steps, bodies)


def sample_pushes(
    rng: np.random.Generator,
    body: int,
    n: int,
    force_range: tuple[float, float],
    duration_range: tuple[float, float],
    t_range: tuple[float, float],
    azimuth_range: tuple[float, float] = (0.0, 2.0 * np.pi),
) -> PushSchedule:
    """``n`` random horizontal pushes on ``body`` for a randomised episode.

    Args:
        rng: the random generator.
        body: body id pushed.
        n: number of pushes, >= 0; they may overlap.
        force_range: ``(lo, hi)`` of the push magnitude, N, ``0 <= lo``.
        duration_range: ``(lo, hi)`` of the push duration, s, ``0 < lo``.
        t_range: ``(lo, hi)`` window of the push start times, s.
        azimuth_range: ``(lo, hi)`` of the push direction's azimuth, rad, world frame (0: +x,
            the robot's forward; pi/2: +y, its left); the default draws every direction.
    """
    if n < 0:
        raise ValueError(f"n must be non-negative, got {n}")
    f_lo, f_hi = checks.interval("force_range", force_range, low=0.0)
    d_lo, d_hi = checks.interval("duration_range", duration_range)
    if d_lo <= 0.0:
        raise ValueError(f"duration_range must have a positive lower bound, got {duration_range!r}")
    t_lo, t_hi = checks.interval("t_range", t_range)
    a_lo, a_hi = checks.interval("azimuth_range", azimuth_range)
    starts = np.sort(rng.uniform(t_lo, t_hi, size=n))  # start times: sorted U(t_lo, t_hi)
    durations = rng.uniform(d_lo, d_hi, size=n)  # duration: U(d_lo, d_hi)
    magnitudes = rng.uniform(f_lo, f_hi, size=n)  # magnitude: U(f_lo, f_hi)
    azimuths = rng.uniform(a_lo, a_hi, size=n)  # direction: horizontal, azimuth U(azimuth_range)
    forces = magnitudes[:, None] * np.stack(
        [np.cos(azimuths), np.sin(azimuths), np.zeros(n)], axis=1
    )
    return PushSchedule(
        tuple(Push(float(s), float(d), f, body) for s, d, f in zip(starts, durations, forces))
    )
