"""Scenario suites for the balance env: typed config, YAML loading, per-episode sampling.

A scenario says what happens to the robot in an episode, drawn afresh at every ``reset``:
external loads hung at the elbows or hands on a step schedule, pushes on the torso, sensor
faults on the F/T sensors (every kind in :data:`propgc_env.faults.FAULT_KINDS`), errors in the
simulated link masses and joint friction (the controller keeps the nominal model) and noise on
the policy's observation. Files live in ``configs/scenarios/<name>.yaml``; the format is the dataclasses
below, field for field (``configs/scenarios/hard.yaml`` uses every field)::

    name: mild
    loads: {probability: 0.5, attach: [elbows], mass_range: [0.0, 5.0], n_steps: [1, 2]}
    pushes: {probability: 0.3, force_range: [10.0, 30.0]}
    faults:
      - {kind: gaussian_noise, params: {force_std: [0.0, 2.0], torque_std: [0.0, 0.2]}}
    link_mass: {probability: 1.0, relative: 0.03}
    joint_friction: {probability: 0.5, base: 0.5, scale_range: [0.5, 2.0]}
    obs_noise: {joint_pos: 0.001}

Units SI (kg, N, s, rad). A range ``[lo, hi]`` is drawn uniformly per episode (integers: every
integer in ``[lo, hi]`` equally likely). The dataclasses are built by :func:`propgc_env.fields.build`:
unknown or ill-typed fields raise ``ValueError`` naming the field (``scenario 'x': field
'loads.mass_range[1]' must be a finite number, got 'ten'``). Sizes are bounded, the bound in the
message (:data:`RULES`): every integer (a count: pushes and load steps per episode, latency
samples, or a sensor index) is in ``[0, MAX_COUNT]``, every list has at most ``MAX_LIST``
entries, and files are read by :func:`propgc_env.yamlfile.read` (at most 64 KiB, no YAML
aliases, no key given twice). Messages quote at most a short excerpt of a value.

Public API: :class:`ScenarioConfig` (and its parts), :func:`load_scenario`,
:func:`available_scenarios`, :func:`sample_episode` -> :class:`Episode`.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Union

import numpy as np

from .. import checks, fields
from ..yamlfile import excerpt, read as read_yaml
from ..disturbances import LoadSchedule, PushSchedule, sample_load_schedule, sample_pushes
from ..faults import FAULT_KINDS, SensorFault, make_fault

SCENARIO_DIR = Path(__file__).resolve().parents[2] / "configs" / "scenarios"
"""Where named scenario files live (the checkout's ``configs/scenarios``)."""

ATTACH_POINTS = ("elbows", "hands", "right_elbow", "left_elbow", "right_hand", "left_hand")
"""Where a load can hang: both elbows / both hands (weight split equally) or one of them."""

PUSH_BODIES = ("torso", "base")
"""Symbolic push bodies (any body name of the model is accepted too; see the env)."""

MAX_COUNT = 100
"""Largest integer in a scenario: pushes or load steps per episode, latency samples (0.5 s at
200 Hz), a sensor index. With 100 pushes and 100 load steps a reset takes ~7 ms and a step
~2.3 ms (2.0 without) on HRP-4-class; 1000 of each made a step 20 times slower."""

MAX_LIST = 100
"""Most entries of any list in a scenario (fault entries, levels, attach points, sensor
indices, the choices of a string parameter)."""

RULES = fields.Rules(int_range=(0, MAX_COUNT), max_list=MAX_LIST)
"""The bounds of every integer and list of a scenario, for :func:`propgc_env.fields.build`."""

SENSOR_SELECTIONS = ("all", "one", "each")
"""``all``: one fault on every sensor; ``one``: on one sensor drawn per episode; ``each``: an
independent draw (parameters and ``probability``) per sensor."""


# ------------------------------------------------------------------ value checks


def _is_count(v: Any) -> bool:
    """An int (not a bool) in ``[0, MAX_COUNT]``."""
    return isinstance(v, int) and not isinstance(v, bool) and 0 <= v <= MAX_COUNT


def _count_range(name: str, value: Any) -> None:
    """``value`` is ``[lo, hi]``, integers with ``0 <= lo <= hi <= MAX_COUNT``."""
    if not (len(value) == 2 and all(_is_count(v) for v in value) and value[0] <= value[1]):
        raise ValueError(f"{name} must be integers [lo, hi] with 0 <= lo <= hi <= {MAX_COUNT}, "
                         f"got {excerpt(list(value))}")


@dataclass(frozen=True)
class LoadConfig:
    """Loads hung on the arms: a piecewise-constant weight at the bodies' centres of mass.

    Attributes:
        probability: chance per episode that a load schedule is drawn at all.
        attach: where the load hangs, one of :data:`ATTACH_POINTS` drawn uniformly per episode.
        mass_range: total hung mass of each step, kg, U(lo, hi) (unless ``levels``).
        levels: if not empty, each step's mass is drawn uniformly from these, kg.
        staircase: sort the step masses ascending (the paper's Fig. 4 protocol, NL, L0..L4).
        n_steps: number of load steps, integer U[lo, hi].
        t_range: step times, sorted U(lo, hi), s from the episode start.
    """

    probability: float = 0.0
    attach: tuple[str, ...] = ("elbows",)
    mass_range: tuple[float, float] = (0.0, 10.0)
    levels: tuple[float, ...] = ()
    staircase: bool = False
    n_steps: tuple[int, int] = (1, 1)
    t_range: tuple[float, float] = (1.0, 8.0)

    def __post_init__(self) -> None:
        checks.probability("field 'probability'", self.probability)
        if not self.attach or any(a not in ATTACH_POINTS for a in self.attach):
            raise ValueError(f"field 'attach' must list some of {list(ATTACH_POINTS)}, got {excerpt(list(self.attach))}")
        checks.interval("field 'mass_range'", self.mass_range, low=0.0, bound=checks.MASS)
        for m in self.levels:
            checks.at_most("field 'levels' (masses)", m, checks.MASS)
        _count_range("field 'n_steps'", self.n_steps)
        checks.interval("field 't_range'", self.t_range)


@dataclass(frozen=True)
class PushConfig:
    """Horizontal pushes (constant force during a short interval) on one body.

    Attributes:
        probability: chance per episode that pushes are drawn.
        body: ``torso`` (the body of the last torso joint), ``base`` or a body name.
        n: number of pushes, integer U[lo, hi].
        force_range: push magnitude, N, U(lo, hi); direction horizontal.
        duration_range: push duration, s, U(lo, hi), lo > 0.
        t_range: push start times, s, U(lo, hi).
        azimuth_range: push direction, rad, world frame (0: +x, forward; pi/2: +y, left),
            U(lo, hi); default every direction, U(0, 2 pi). A fixed direction: ``[a, a]``.
    """

    probability: float = 0.0
    body: str = "torso"
    n: tuple[int, int] = (1, 1)
    force_range: tuple[float, float] = (0.0, 50.0)
    duration_range: tuple[float, float] = (0.05, 0.2)
    t_range: tuple[float, float] = (1.0, 8.0)
    azimuth_range: tuple[float, float] = (0.0, 2.0 * math.pi)

    def __post_init__(self) -> None:
        checks.probability("field 'probability'", self.probability)
        _count_range("field 'n'", self.n)
        checks.interval("field 'force_range'", self.force_range, low=0.0, bound=checks.FORCE)
        checks.interval("field 'duration_range'", self.duration_range, low=1e-6)
        checks.interval("field 't_range'", self.t_range)
        checks.interval("field 'azimuth_range'", self.azimuth_range)


@dataclass(frozen=True)
class FaultConfig:
    """One sensor fault (kind and parameter ranges), active with ``probability`` per episode.

    Attributes:
        kind: one of :data:`propgc_env.faults.FAULT_KINDS`.
        probability: chance per episode (per sensor with ``sensors: each``) that it is active;
            with the scenario's ``fault_selection: one``, the weight of this entry instead.
        sensors: ``all``, ``one``, ``each`` (:data:`SENSOR_SELECTIONS`) or a list of sensor
            indices (0 is the right foot).
        params: the fault's parameters (see :mod:`propgc_env.faults`): a value (fixed), a
            ``[lo, hi]`` pair (uniform; integers for integer parameters), a list of values for
            a string parameter (one drawn). Vector parameters (``bias`` ``force``/``torque``)
            take ``[x, y, z]`` (fixed), ``[lo, hi]`` (each component U(lo, hi)) or three
            ``[lo, hi]`` pairs.
    """

    kind: str
    probability: float = 1.0
    sensors: Union[str, tuple[int, ...]] = "all"
    params: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.kind not in FAULT_KINDS:
            raise ValueError(f"field 'kind' must be one of {sorted(FAULT_KINDS)}, got {excerpt(self.kind)}")
        checks.probability("field 'probability'", self.probability)
        if isinstance(self.sensors, str) and self.sensors not in SENSOR_SELECTIONS:
            raise ValueError(f"field 'sensors' must be one of {list(SENSOR_SELECTIONS)} or a list of "
                             f"indices, got {excerpt(self.sensors)}")
        if not isinstance(self.sensors, str):
            object.__setattr__(self, "sensors", checks.indices("field 'sensors'", self.sensors, nonempty=True))
        object.__setattr__(self, "params", types.MappingProxyType(dict(self.params)))
        specs = _fault_param_specs(self.kind)
        for name, value in self.params.items():
            if name not in specs:
                raise ValueError(f"field 'params.{fields.label(name)}': unknown parameter for fault kind {self.kind!r}; "
                                 f"known: {sorted(specs)}")
            _check_param(self.kind, name, specs[name], value)
        # Build a fault from the lower ends and one from the upper ends of the ranges, and one
        # per choice of a string parameter: make_fault names missing or out-of-range parameters.
        lower = {k: _param_end(specs[k], v, 0) for k, v in self.params.items()}
        trials = [lower, {k: _param_end(specs[k], v, 1) for k, v in self.params.items()}]
        for k, v in self.params.items():
            if specs[k].kind == "str" and not isinstance(v, str):
                trials += [{**lower, k: choice} for choice in dict.fromkeys(v)]
        for params in trials:
            try:
                make_fault(self.kind, **params)
            except (ValueError, TypeError) as e:
                raise ValueError(f"field 'params': {e}") from None

    def sample(self, rng: np.random.Generator, sensors: tuple[int, ...] | None) -> SensorFault:
        """A fault with parameters drawn from the ranges, on ``sensors`` (None: every sensor)."""
        specs = _fault_param_specs(self.kind)
        params = {k: _param_draw(specs[k], v, rng) for k, v in self.params.items()}
        return make_fault(self.kind, sensors=sensors, **params)


@dataclass(frozen=True)
class MassErrorConfig:
    """Model error: the simulated link masses differ from the controller's nominal ones.

    Attributes:
        probability: chance per episode that the masses are perturbed.
        relative: each body's simulated mass (and inertia, same factor) x U(1 - r, 1 + r).
    """

    probability: float = 0.0
    relative: float = 0.0

    def __post_init__(self) -> None:
        checks.probability("field 'probability'", self.probability)
        if not 0.0 <= self.relative < 1.0:
            raise ValueError(f"field 'relative' must be in [0, 1), got {self.relative}")


@dataclass(frozen=True)
class JointFrictionConfig:
    """Model error: dry friction (MuJoCo ``dof_frictionloss``) on the controlled joints of the
    simulated robot; the controller does not know it.

    With ``probability`` per episode, each controlled joint's friction loss is
    ``(nominal + base) x U(lo, hi)`` (``scale_range``, drawn per joint), N·m; otherwise (and at
    every reset before the draw) the model's nominal friction loss (0 on the shipped robots). With
    ``base`` 0 it is MuJoCo Playground's multiplicative randomisation (``scale_range`` [0.5, 2]).
    A scenario with ``probability`` 0 (the default) draws no random number for it.

    Attributes:
        probability: chance per episode that the friction is changed.
        base: friction loss added to the nominal one before scaling, N·m, >= 0.
        scale_range: per-joint factor, U(lo, hi), 0 <= lo <= hi.
    """

    probability: float = 0.0
    base: float = 0.0
    scale_range: tuple[float, float] = (0.5, 2.0)

    def __post_init__(self) -> None:
        checks.probability("field 'probability'", self.probability)
        checks.non_negative("field 'base'", self.base)
        checks.interval("field 'scale_range'", self.scale_range, low=0.0)


@dataclass(frozen=True)
class ObsNoiseConfig:
    """Gaussian noise (standard deviations) on the policy's observation only; the backbone
    sees the true joint state and the faulted F/T readings.

    Attributes:
        joint_pos: rad. joint_vel: rad/s. gyro: rad/s. accelerometer: m/s².
        gravity: on the unit gravity direction (base frame).
    """

    joint_pos: float = 0.0
    joint_vel: float = 0.0
    gyro: float = 0.0
    accelerometer: float = 0.0
    gravity: float = 0.0

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            checks.non_negative(f"field {f.name!r}", getattr(self, f.name))


FAULT_SELECTIONS = ("independent", "one")
"""``independent``: each fault entry is drawn with its own probability; ``one``: at most one
entry per episode, entry i with probability ``p_i`` (none with ``1 - sum p_i``)."""


@dataclass(frozen=True)
class ScenarioConfig:
    """Everything drawn per episode. Defaults: nothing happens (nominal robot, exact sensors).

    Attributes:
        name: scenario name (the file stem for named files).
        description: free text.
        loads: :class:`LoadConfig`. pushes: :class:`PushConfig`.
        faults: sensor faults, applied in this order (a :class:`~propgc_env.faults.FaultChain`).
        fault_selection: one of :data:`FAULT_SELECTIONS`.
        link_mass: :class:`MassErrorConfig`. joint_friction: :class:`JointFrictionConfig`.
        obs_noise: :class:`ObsNoiseConfig`.
    """

    name: str = "custom"
    description: str = ""
    loads: LoadConfig = LoadConfig()
    pushes: PushConfig = PushConfig()
    faults: tuple[FaultConfig, ...] = ()
    fault_selection: str = "independent"
    link_mass: MassErrorConfig = MassErrorConfig()
    joint_friction: JointFrictionConfig = JointFrictionConfig()
    obs_noise: ObsNoiseConfig = ObsNoiseConfig()

    def __post_init__(self) -> None:
        if self.fault_selection not in FAULT_SELECTIONS:
            raise ValueError(f"field 'fault_selection' must be one of {list(FAULT_SELECTIONS)}, "
                             f"got {self.fault_selection!r}")
        if self.fault_selection == "one" and sum(f.probability for f in self.faults) > 1.0 + 1e-9:
            raise ValueError("field 'faults': with fault_selection 'one' the probabilities must sum to <= 1")


# ------------------------------------------------------------------ fault parameter specs


@dataclass(frozen=True)
class _ParamSpec:
    kind: str        # "float", "int", "str" or "vector"


@functools.cache
def _fault_param_specs(kind: str) -> dict[str, _ParamSpec]:
    cls = FAULT_KINDS[kind]
    hints = typing.get_type_hints(cls)
    specs = {}
    for f in dataclasses.fields(cls):
        if not f.init or f.name == "sensors":
            continue
        t = hints[f.name]
        if isinstance(f.default, tuple) and len(f.default) == 3:
            specs[f.name] = _ParamSpec("vector")
        elif t is int:
            specs[f.name] = _ParamSpec("int")
        elif t is str:
            specs[f.name] = _ParamSpec("str")
        else:
            specs[f.name] = _ParamSpec("float")
    return specs


def _is_pair(v: Any) -> bool:
    """A finite ``[lo, hi]`` with lo <= hi (a range to draw from)."""
    return (isinstance(v, (list, tuple)) and len(v) == 2 and all(fields.is_number(x) and math.isfinite(x) for x in v)
            and v[0] <= v[1])


def _check_param(kind: str, name: str, spec: _ParamSpec, value: Any) -> None:
    where = f"field 'params.{name}'"
    if spec.kind == "str":
        ok = isinstance(value, str) or (isinstance(value, (list, tuple)) and 0 < len(value) <= MAX_LIST
                                        and all(isinstance(v, str) for v in value))
        what = f"a string or a list of 1 to {MAX_LIST} strings"
    elif spec.kind == "int":
        ok = _is_count(value) or (_is_pair(value) and all(_is_count(v) for v in value))
        what = f"an integer in [0, {MAX_COUNT}] or a [lo, hi] pair of them"
    elif spec.kind == "float":
        ok = fields.is_number(value) or _is_pair(value)
        what = "a number or a [lo, hi] pair"
    else:
        ok = _is_pair(value) or (isinstance(value, (list, tuple)) and len(value) == 3 and (
            all(fields.is_number(v) for v in value) or all(_is_pair(v) for v in value)))
        what = "[x, y, z], a [lo, hi] pair or three [lo, hi] pairs"
    if not ok:
        raise ValueError(f"{where} of fault kind {kind!r} must be {what}, got {excerpt(value)}")


def _param_end(spec: _ParamSpec, value: Any, end: int) -> Any:
    """A fixed value at one end of the ranges (``end`` 0: lower ends, 1: upper ends; for a
    string list, its first or last entry), used to validate the ranges."""
    i = -1 if end else 0
    if spec.kind == "str":
        return value if isinstance(value, str) else value[i]
    if spec.kind == "vector":
        if _is_pair(value):
            return [value[i]] * 3
        return [v[i] if isinstance(v, (list, tuple)) else v for v in value]
    return value[i] if isinstance(value, (list, tuple)) else value


def _param_draw(spec: _ParamSpec, value: Any, rng: np.random.Generator) -> Any:
    if spec.kind == "str":
        return value if isinstance(value, str) else value[int(rng.integers(len(value)))]
    if spec.kind == "int":
        return value if isinstance(value, int) else int(rng.integers(value[0], value[1] + 1))
    if spec.kind == "float":
        return float(value) if fields.is_number(value) else float(rng.uniform(value[0], value[1]))
    if _is_pair(value):
        return rng.uniform(value[0], value[1], size=3)              # each component U(lo, hi)
    if all(fields.is_number(v) for v in value):
        return np.array(value, dtype=float)
    return np.array([rng.uniform(lo, hi) for lo, hi in value])    # component k: U(lo_k, hi_k)


# --------------------------------------------------------------------------- YAML loading


class ScenarioError(ValueError):
    """A scenario that cannot be used; the message names the scenario and the field."""


def available_scenarios() -> list[str]:
    """Names :func:`load_scenario` accepts without a path."""
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.yaml"))


def load_scenario(spec: str | Path | Mapping | ScenarioConfig) -> ScenarioConfig:
    """A :class:`ScenarioConfig` from a name under ``configs/scenarios``, a YAML path, a dict
    (the YAML's content) or a config (returned as is).

    Raises:
        ScenarioError (a ValueError): unknown name, unreadable file, unknown or ill-typed field.
    """
    if isinstance(spec, ScenarioConfig):
        return spec
    if isinstance(spec, Mapping):
        return _from_dict(dict(spec), fields.label(spec.get("name", "custom")))
    key = str(spec)
    path = Path(key)
    if path.suffix not in (".yaml", ".yml"):
        path = SCENARIO_DIR / f"{key}.yaml"
        if not path.is_file():
            raise ScenarioError(f"unknown scenario {excerpt(key)}; available: {available_scenarios()} "
                                "or a path to a .yaml scenario file")
    try:
        raw = read_yaml(path)
    except (OSError, ValueError) as e:
        raise ScenarioError(f"scenario file {str(path)!r}: cannot read: {e}") from None
    if raw is None:
        raw = {}
    if not isinstance(raw, dict):
        raise ScenarioError(f"scenario file {str(path)!r}: expected a mapping at the top level")
    raw.setdefault("name", path.stem)
    return _from_dict(raw, str(path))


def _from_dict(raw: dict, where: str) -> ScenarioConfig:
    try:
        return fields.build(ScenarioConfig, raw, f"scenario {where!r}", rules=RULES)
    except fields.FieldError as e:
        raise ScenarioError(str(e)) from None


# ------------------------------------------------------------------------------ sampling


@dataclass
class Episode:
    """One episode's draw from a scenario.

    Attributes:
        loads: the load schedule (None: no load).
        pushes: the push schedule (possibly empty).
        faults: the active sensor faults, in chain order.
        mass_factor: (nb,) simulated / nominal mass of each body.
        friction_factor: (n,) factor on (nominal + ``joint_friction.base``) friction loss of each
            controlled joint, in the robot's joint order; None: nominal friction.
    """

    loads: LoadSchedule | None
    pushes: PushSchedule
    faults: list[SensorFault]
    mass_factor: np.ndarray
    friction_factor: np.ndarray | None = None


def check_sensors(cfg: ScenarioConfig, n_sensors: int) -> None:
    """Raise ``ScenarioError`` naming the field if a fault lists a sensor the robot lacks."""
    for i, fc in enumerate(cfg.faults):
        if not isinstance(fc.sensors, str) and max(fc.sensors) >= n_sensors:
            raise ScenarioError(f"scenario {excerpt(cfg.name)}: field 'faults[{i}].sensors': {excerpt(list(fc.sensors))} "
                                f"out of range for a robot with {n_sensors} F/T sensors")


def sample_episode(cfg: ScenarioConfig, rng: np.random.Generator, attach_bodies: Mapping[str, tuple[int, ...]],
                   push_body: int, n_sensors: int, n_bodies: int, n_joints: int) -> Episode:
    """Draw one episode from ``cfg``. The draws are made in a fixed order (loads, pushes,
    faults, masses, joint friction), so one generator state gives one episode; a scenario
    without joint friction (``probability`` 0) makes no draw for it.

    Args:
        cfg: the scenario. rng: the episode's generator.
        attach_bodies: body ids for each of :data:`ATTACH_POINTS`.
        push_body: body id pushed. n_sensors: number of F/T sensors. n_bodies: model nbody.
        n_joints: number of controlled joints (the friction factors drawn).
    """
    loads = None
    lc = cfg.loads
    if rng.random() < lc.probability:
        attach = lc.attach[int(rng.integers(len(lc.attach)))]
        n = int(rng.integers(lc.n_steps[0], lc.n_steps[1] + 1))
        loads = sample_load_schedule(rng, attach_bodies[attach], lc.mass_range[1], n, lc.t_range,
                                     min_mass=lc.mass_range[0], levels=lc.levels, staircase=lc.staircase)

    pc = cfg.pushes
    if rng.random() < pc.probability:
        n = int(rng.integers(pc.n[0], pc.n[1] + 1))
        pushes = sample_pushes(rng, push_body, n, pc.force_range, pc.duration_range, pc.t_range, pc.azimuth_range)
    else:
        pushes = PushSchedule()

    faults: list[SensorFault] = []
    if cfg.fault_selection == "one":
        u, acc = rng.random(), 0.0
        for fc in cfg.faults:
            acc += fc.probability
            if u < acc:
                faults.extend(_sample_fault(fc, rng, n_sensors, gate=False))
                break
    else:
        for fc in cfg.faults:
            faults.extend(_sample_fault(fc, rng, n_sensors, gate=True))

    mass_factor = np.ones(n_bodies)
    mc = cfg.link_mass
    if rng.random() < mc.probability and mc.relative > 0:
        mass_factor[1:] = rng.uniform(1 - mc.relative, 1 + mc.relative, size=n_bodies - 1)  # U(1-r, 1+r)
    friction = None
    jf = cfg.joint_friction
    if jf.probability > 0 and rng.random() < jf.probability:   # no draw at all without the field
        friction = rng.uniform(jf.scale_range[0], jf.scale_range[1], size=n_joints)
    return Episode(loads, pushes, faults, mass_factor, friction)


def _sample_fault(fc: FaultConfig, rng: np.random.Generator, n_sensors: int, gate: bool) -> list[SensorFault]:
    if fc.sensors == "each":
        out = []
        for s in range(n_sensors):
            if not gate or rng.random() < fc.probability:
                out.append(fc.sample(rng, (s,)))
        return out
    if gate and not rng.random() < fc.probability:
        return []
    if fc.sensors == "all":
        sensors = None
    elif fc.sensors == "one":
        sensors = (int(rng.integers(n_sensors)),)
    else:
        sensors = fc.sensors                      # in range: checked against the robot (check_sensors)
    return [fc.sample(rng, sensors)]

