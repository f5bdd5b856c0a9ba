"""Force/torque sensor fault models, composable and seeded.

A reading is ``F`` of shape ``(m, 3)`` in N and ``T`` of shape ``(m, 3)`` in N·m: one row per
sensor, each the wrench the supported part receives through that sensor, in the robot's base
frame (DESIGN.md section 1). A fault maps a reading to a faulty one:

    F_bad, T_bad = fault.apply(F, T, rng)

``apply`` returns new arrays and never mutates its inputs; ``reset(rng)`` starts an episode
(clears buffers, resamples any per-episode randomness). Randomness comes only from the
``numpy.random.Generator`` passed in, so a fault chain driven by the same seed is
bit-identical across runs. Every per-sensor fault has a ``sensors`` field: the indices of
the rows it affects (``None``, the default, means all sensors); other rows pass through.

The paper's three sensor error cases (Sec. III-B, Table I) are available via
:func:`paper_case`; :func:`make_fault` builds a fault from a kind string and parameters,
as they come from YAML. ``apply`` runs at 200-1000 Hz inside RL loops: it does no
validation (parameters are checked at construction) and works on whole rows at once.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections import deque
from dataclasses import MISSING, dataclass, field, fields
from typing import Sequence

import numpy as np


def _non_negative(name: str, value) -> float:
    """Return ``value`` as a finite float >= 0, else ValueError naming ``name``."""
    value = float(value)
    if not (np.isfinite(value) and value >= 0):
        raise ValueError(f"{name} must be finite and non-negative, got {value}")
    return value


def _finite(name: str, value) -> float:
    """Return ``value`` as a finite float, else ValueError naming ``name``."""
    value = float(value)
    if not np.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value}")
    return value


def _vector3(name: str, value) -> np.ndarray:
    """Return ``value`` as a read-only finite float vector of shape (3,), else ValueError."""
    arr = np.array(value, dtype=float)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be a finite vector of shape (3,), got {value!r}")
    arr.flags.writeable = False
    return arr


class Fault(ABC):
    """A sensor fault: maps an ``(m, 3)`` force and torque reading to a faulty one."""

    def reset(self, rng: np.random.Generator) -> None:
        """Start an episode: resample per-episode randomness and clear internal buffers."""

    @abstractmethod
    def apply(
        self, F: np.ndarray, T: np.ndarray, rng: np.random.Generator
    ) -> tuple[np.ndarray, np.ndarray]:
        """Return the faulty ``(F, T)``, new ``(m, 3)`` float arrays in N and N·m.

        The inputs are not modified. ``rng`` supplies any per-sample randomness.
        """


@dataclass(eq=False, kw_only=True)
class SensorFault(Fault):
    """A fault acting on the rows ``sensors`` of the reading (``None``: every sensor).

    Subclasses implement :meth:`_transform` on the selected rows only.
    """

    sensors: tuple[int, ...] | None = None
    _rows: slice | np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if self.sensors is None:
            self._rows = slice(None)
            return
        sensors = tuple(int(s) for s in self.sensors)
        if any(s < 0 for s in sensors) or len(set(sensors)) != len(sensors):
            raise ValueError(f"sensors must be distinct non-negative indices, got {self.sensors}")
        self.sensors = sensors
        self._rows = np.array(sensors, dtype=int)

    def apply(self, F, T, rng):
        F = np.array(F, dtype=float)
        T = np.array(T, dtype=float)
        F[self._rows], T[self._rows] = self._transform(F[self._rows], T[self._rows], rng)
        return F, T

    @abstractmethod
    def _transform(
        self, F: np.ndarray, T: np.ndarray, rng: np.random.Generator
    ) -> tuple[np.ndarray, np.ndarray]:
        """Faulty ``(F, T)`` of the selected rows, ``(k, 3)`` each; may reuse the inputs."""


@dataclass(eq=False)
class UniformNoise(SensorFault):
    """Additive zero-mean uniform noise, ``U(-pp/2, pp/2)`` on every component, every sample.

    Attributes:
        force_pp: peak-to-peak amplitude on force components, N.
        torque_pp: peak-to-peak amplitude on torque components, N·m.
    """

    force_pp: float
    torque_pp: float

    def __post_init__(self) -> None:
        super().__post_init__()
        self.force_pp = _non_negative("force_pp", self.force_pp)
        self.torque_pp = _non_negative("torque_pp", self.torque_pp)

    def _transform(self, F, T, rng):
        F += rng.uniform(-0.5 * self.force_pp, 0.5 * self.force_pp, size=F.shape)
        T += rng.uniform(-0.5 * self.torque_pp, 0.5 * self.torque_pp, size=T.shape)
        return F, T


@dataclass(eq=False)
class GaussianNoise(SensorFault):
    """Additive zero-mean Gaussian noise on every component, every sample.

    Attributes:
        force_std: standard deviation on force components, N.
        torque_std: standard deviation on torque components, N·m.
    """

    force_std: float
    torque_std: float

    def __post_init__(self) -> None:
        super().__post_init__()
        self.force_std = _non_negative("force_std", self.force_std)
        self.torque_std = _non_negative("torque_std", self.torque_std)

    def _transform(self, F, T, rng):
        F += rng.normal(0.0, self.force_std, size=F.shape)
        T += rng.normal(0.0, self.torque_std, size=T.shape)
        return F, T


def rotation_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """``R = Rz(yaw) @ Ry(pitch) @ Rx(roll)``, shape ``(3, 3)``; angles in rad, right-handed."""
    cr, sr = np.cos(roll), np.sin(roll)
    cp, sp = np.cos(pitch), np.sin(pitch)
    cy, sy = np.cos(yaw), np.sin(yaw)
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    return rz @ ry @ rx


@dataclass(eq=False)
class Rotation(SensorFault):
    """Fixed rotation offset (mis-mounted or mis-calibrated sensor): ``F' = R F``, ``T' = R T``.

    ``R = Rz(yaw) Ry(pitch) Rx(roll)`` (:func:`rotation_matrix`), precomputed at construction.

    Attributes:
        roll, pitch, yaw: rotation angles about x, y, z, rad.
    """

    roll: float
    pitch: float
    yaw: float
    _rt: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        super().__post_init__()
        self.roll = _finite("roll", self.roll)
        self.pitch = _finite("pitch", self.pitch)
        self.yaw = _finite("yaw", self.yaw)
        self._rt = rotation_matrix(self.roll, self.pitch, self.yaw).T  # rows @ R.T == R @ each row

    def _transform(self, F, T, rng):
        return F @ self._rt, T @ self._rt


@dataclass(eq=False)
class Scale(SensorFault):
    """Gain error: ``F' = factor F``, ``T' = factor T``.

    Attributes:
        factor: dimensionless scale factor, finite.
    """

    factor: float

    def __post_init__(self) -> None:
        super().__post_init__()
        self.factor = _finite("factor", self.factor)

    def _transform(self, F, T, rng):
        F *= self.factor
        T *= self.factor
        return F, T


@dataclass(eq=False)
class Bias(SensorFault):
    """Constant offset: ``F' = F + force``, ``T' = T + torque``.

    Attributes:
        force: offset, shape ``(3,)``, N, in the reading's (base) frame.
        torque: offset, shape ``(3,)``, N·m, in the reading's (base) frame.
    """

    force: np.ndarray = (0.0, 0.0, 0.0)
    torque: np.ndarray = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        super().__post_init__()
        self.force = _vector3("force", self.force)
        self.torque = _vector3("torque", self.torque)

    def _transform(self, F, T, rng):
        F += self.force
        T += self.torque
        return F, T


@dataclass(eq=False)
class Dropout(SensorFault):
    """Lost samples: each sample, each affected sensor independently reads all zeros
    (``value="zero"``) or all NaN (``value="nan"``) in F and T with ``probability``.

    Attributes:
        probability: per-sensor, per-sample dropout probability in [0, 1].
        value: ``"zero"`` or ``"nan"``.
    """

    probability: float
    value: str = "zero"
    _fill: float = field(init=False, repr=False)

    def __post_init__(self) -> None:
        super().__post_init__()
        self.probability = float(self.probability)
        if not 0.0 <= self.probability <= 1.0:
            raise ValueError(f"probability must be in [0, 1], got {self.probability}")
        fills = {"zero": 0.0, "nan": np.nan}
        if self.value not in fills:
            raise ValueError(f"value must be 'zero' or 'nan', got {self.value!r}")
        self._fill = fills[self.value]

    def _transform(self, F, T, rng):
        lost = rng.random(F.shape[0]) < self.probability  # per sensor: Bernoulli(probability)
        F[lost] = self._fill
        T[lost] = self._fill
        return F, T


@dataclass(eq=False)
class Latency(SensorFault):
    """Transport delay: returns the reading from ``samples`` calls ago.

    Until ``samples`` readings have been seen since :meth:`reset`, returns the first one.
    ``samples=0`` is the identity.

    Attributes:
        samples: delay in calls to :meth:`apply` (sensor samples), integer >= 0.
    """

    samples: int
    _buffer: deque = field(init=False, repr=False)

    def __post_init__(self) -> None:
        super().__post_init__()
        if isinstance(self.samples, bool) or not isinstance(self.samples, (int, np.integer)):
            raise ValueError(f"samples must be an integer, got {self.samples!r}")
        if self.samples < 0:
            raise ValueError(f"samples must be non-negative, got {self.samples}")
        self.samples = int(self.samples)
        self._buffer = deque(maxlen=self.samples + 1)

    def reset(self, rng):
        self._buffer.clear()

    def _transform(self, F, T, rng):
        self._buffer.append((F.copy(), T.copy()))
        return self._buffer[0]


@dataclass(eq=False)
class Saturation(SensorFault):
    """Range limit: clips every component to ``[-limit, limit]``.

    Attributes:
        force_limit: limit on force components, N, > 0 (``inf``: none).
        torque_limit: limit on torque components, N·m, > 0 (``inf``: none).
    """

    force_limit: float
    torque_limit: float

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("force_limit", "torque_limit"):
            limit = float(getattr(self, name))
            if not limit > 0:
                raise ValueError(f"{name} must be positive, got {limit}")
            setattr(self, name, limit)

    def _transform(self, F, T, rng):
        np.clip(F, -self.force_limit, self.force_limit, out=F)
        np.clip(T, -self.torque_limit, self.torque_limit, out=T)
        return F, T


class FaultChain(Fault):
    """Faults applied in order, each to the previous one's output; empty is the identity.

    Every member chooses its own sensors.
    """

    def __init__(self, faults: Sequence[Fault] = ()) -> None:
        self.faults = tuple(faults)

    def __repr__(self) -> str:
        return f"FaultChain({list(self.faults)!r})"

    def reset(self, rng):
        for fault in self.faults:
            fault.reset(rng)

    def apply(self, F, T, rng):
        F = np.array(F, dtype=float)
        T = np.array(T, dtype=float)
        for fault in self.faults:
            F, T = fault.apply(F, T, rng)
        return F, T


FAULT_KINDS: dict[str, type[SensorFault]] = {
    "uniform_noise": UniformNoise,
    "gaussian_noise": GaussianNoise,
    "rotation": Rotation,
    "scale": Scale,
    "bias": Bias,
    "dropout": Dropout,
    "latency": Latency,
    "saturation": Saturation,
}


def make_fault(kind: str, **params) -> SensorFault:
    """Build a fault from its kind name and parameters, e.g. as read from YAML.

    ``make_fault("rotation", roll=0.087, pitch=0.087, yaw=0.087, sensors=[0])``.

    Raises:
        ValueError: unknown kind, unknown or missing parameter (each named), or a parameter
            out of range.
    """
    if kind not in FAULT_KINDS:
        raise ValueError(f"unknown fault kind {kind!r}; known kinds: {sorted(FAULT_KINDS)}")
    cls = FAULT_KINDS[kind]
    accepted = {f.name: f for f in fields(cls) if f.init}
    unknown = sorted(set(params) - set(accepted))
    if unknown:
        raise ValueError(f"unknown parameter(s) {unknown} for fault kind {kind!r}")
    missing = sorted(
        name
        for name, f in accepted.items()
        if name not in params and f.default is MISSING and f.default_factory is MISSING
    )
    if missing:
        raise ValueError(f"missing parameter(s) {missing} for fault kind {kind!r}")
    return cls(**params)


PAPER_CASES = ("baseline", "noise", "rotation", "rotation_neg", "scaling", "common_scaling")


def paper_case(name: str, right_index: int = 0) -> FaultChain:
    """The paper's sensor error cases (Sec. III-B, Table I), applied one at a time.

    - ``"baseline"``: no fault (empty chain).
    - ``"noise"``: zero-mean uniform noise on every sensor, 20 N peak-to-peak on forces and
      3 N·m peak-to-peak on torques (the paper says "3 Nm amplitude"; we read it as
      peak-to-peak like the force).
    - ``"rotation"``: the right sensor rotated by +5° in roll, pitch and yaw.
      ``"rotation_neg"``: the same with -5°. The paper does not give the rotation's sign
      (nor its order; we use ``Rz Ry Rx``), so both signs are offered.
    - ``"scaling"``: the right sensor's force and torque x1.2.
    - ``"common_scaling"``: every sensor x1.2, the paper's "special property" check (a common
      error leaves the proportional estimate unchanged).

    Args:
        name: one of :data:`PAPER_CASES`.
        right_index: row of the right foot's sensor in the ``(m, 3)`` reading.

    Raises:
        ValueError: for an unknown name.
    """
    angle = np.deg2rad(5.0)
    right = (right_index,)
    cases = {
        "baseline": lambda: [],
        "noise": lambda: [UniformNoise(20.0, 3.0)],
        "rotation": lambda: [Rotation(angle, angle, angle, sensors=right)],
        "rotation_neg": lambda: [Rotation(-angle, -angle, -angle, sensors=right)],
        "scaling": lambda: [Scale(1.2, sensors=right)],
        "common_scaling": lambda: [Scale(1.2)],
    }
    if name not in cases:
        raise ValueError(f"unknown paper case {name!r}; known cases: {list(PAPER_CASES)}")
    return FaultChain(cases[name]())
