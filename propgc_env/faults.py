"""Force/torque sensor fault models, composable and seeded.

A reading is ``F`` of shape ``(m, 3)`` in N and ``T`` of shape ``(m, 3)`` in N·m: one row per
sensor, each the wrench the supported part receives through that sensor, in the robot's base
frame (the conventions of :mod:`propgc_env.estimation`). A fault maps a reading to a faulty one:

    F_bad, T_bad = fault.apply(F, T, rng)

``apply`` returns new arrays and never mutates its inputs; ``reset(rng)`` starts an episode
(clears buffers, resamples any per-episode randomness). Randomness comes only from the
``numpy.random.Generator`` passed in, so a fault chain driven by the same seed is
bit-identical across runs. Every per-sensor fault has a ``sensors`` field: the indices of
the rows it affects (``None``, the default, means all sensors); other rows pass through.
Faults are immutable (frozen dataclasses; assigning a field raises
``dataclasses.FrozenInstanceError``): a chain compiled from them stays what they say.
``dataclasses.replace(fault, field=value)`` makes a changed, validated copy.

The fault classes hold and validate parameters; the arithmetic of all kinds is one compiled
kernel over a chain compiled to arrays (:class:`FaultChain`), which the backbone also runs
inside its own compiled tick.

The paper's three sensor error cases (Sec. III-B, Table I) are available via
:func:`paper_case`; :func:`make_fault` builds a fault from a kind string and parameters,
as they come from YAML. ``apply`` runs at 200-1000 Hz inside RL loops: it checks only the
readings' shapes (parameters are checked at construction and cannot change afterwards).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import MISSING, dataclass, field, fields
from typing import NamedTuple, Sequence

import numpy as np
from numba import njit

from . import checks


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


# Kernel codes of the fault kinds (the rows of a compiled chain; see apply_faults_kernel).
_UNIFORM, _GAUSSIAN, _ROTATION, _SCALE, _BIAS, _DROPOUT, _LATENCY, _SATURATION = range(8)
_N_PARAMS = 9


@dataclass(frozen=True, eq=False, kw_only=True)
class SensorFault(Fault):
    """A fault acting on the rows ``sensors`` of the reading (``None``: every sensor).

    The arithmetic of every kind is in one compiled kernel (:func:`apply_faults_kernel`); a subclass
    holds and validates the parameters and says how it is encoded (:meth:`_params`, its
    ``_kind`` code, how many random numbers a sample draws). ``apply`` on a single fault runs
    it as a chain of one.
    """

    sensors: tuple[int, ...] | None = None
    _chain: FaultChain | None = field(init=False, repr=False, default=None)

    _kind = -1
    _normals_per_row = 0       # standard normals drawn per affected sensor and sample
    _uniforms_per_row = 0      # U[0, 1) numbers drawn per affected sensor and sample

    def __post_init__(self) -> None:
        if self.sensors is not None:
            self._set("sensors", checks.indices("sensors", self.sensors))

    def _set(self, name: str, value) -> None:
        """Store a validated field (construction only: the dataclass is frozen)."""
        object.__setattr__(self, name, value)

    def reset(self, rng):
        if self._chain is not None:
            self._chain.reset(rng)

    def apply(self, F, T, rng):
        if self._chain is None:
            self._set("_chain", FaultChain((self,)))
        return self._chain.apply(F, T, rng)

    def rows(self, m: int) -> np.ndarray:
        """(m,) bool: the sensors this fault acts on, in a reading of ``m`` sensors."""
        mask = np.zeros(m, dtype=bool)
        if self.sensors is None:
            mask[:] = True
            return mask
        if any(s >= m for s in self.sensors):
            raise ValueError(f"sensors {self.sensors} out of range for a reading of {m} sensors")
        mask[list(self.sensors)] = True
        return mask

    def _params(self) -> np.ndarray:
        """(_N_PARAMS,) the parameters as the kernel reads them (see :func:`apply_faults_kernel`)."""
        return np.zeros(_N_PARAMS)


def _packed(*values) -> np.ndarray:
    out = np.zeros(_N_PARAMS)
    flat = np.concatenate([np.ravel(v) for v in values])
    out[:len(flat)] = flat
    return out


@dataclass(frozen=True, eq=False)
class UniformNoise(SensorFault):
    """Additive zero-mean uniform noise, ``U(-pp/2, pp/2)`` on every component, every sample.

    Attributes:
        force_pp: peak-to-peak amplitude on force components, N.
        torque_pp: peak-to-peak amplitude on torque components, N·m.
    """

    force_pp: float
    torque_pp: float
    _kind = _UNIFORM
    _uniforms_per_row = 6

    def __post_init__(self) -> None:
        super().__post_init__()
        self._set("force_pp", checks.non_negative("force_pp", self.force_pp))
        self._set("torque_pp", checks.non_negative("torque_pp", self.torque_pp))

    def _params(self):
        return _packed(self.force_pp, self.torque_pp)


@dataclass(frozen=True, eq=False)
class GaussianNoise(SensorFault):
    """Additive zero-mean Gaussian noise on every component, every sample.

    Attributes:
        force_std: standard deviation on force components, N.
        torque_std: standard deviation on torque components, N·m.
    """

    force_std: float
    torque_std: float
    _kind = _GAUSSIAN
    _normals_per_row = 6

    def __post_init__(self) -> None:
        super().__post_init__()
        self._set("force_std", checks.non_negative("force_std", self.force_std))
        self._set("torque_std", checks.non_negative("torque_std", self.torque_std))

    def _params(self):
        return _packed(self.force_std, self.torque_std)


def rotation_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """``R = Rz(yaw) @ Ry(pitch) @ Rx(roll)``, shape ``(3, 3)``; angles in rad, right-handed."""
    cr, sr = np.cos(roll), np.sin(roll)
    cp, sp = np.cos(pitch), np.sin(pitch)
    cy, sy = np.cos(yaw), np.sin(yaw)
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    return rz @ ry @ rx


@dataclass(frozen=True, eq=False)
class Rotation(SensorFault):
    """Fixed rotation offset (mis-mounted or mis-calibrated sensor): ``F' = R F``, ``T' = R T``.

    ``R = Rz(yaw) Ry(pitch) Rx(roll)`` (:func:`rotation_matrix`).

    Attributes:
        roll, pitch, yaw: rotation angles about x, y, z, rad.
    """

    roll: float
    pitch: float
    yaw: float
    _kind = _ROTATION

    def __post_init__(self) -> None:
        super().__post_init__()
        self._set("roll", checks.finite("roll", self.roll))
        self._set("pitch", checks.finite("pitch", self.pitch))
        self._set("yaw", checks.finite("yaw", self.yaw))

    def _params(self):
        return _packed(rotation_matrix(self.roll, self.pitch, self.yaw))     # row-major


@dataclass(frozen=True, eq=False)
class Scale(SensorFault):
    """Gain error: ``F' = factor F``, ``T' = factor T``.

    Attributes:
        factor: dimensionless scale factor, finite.
    """

    factor: float
    _kind = _SCALE

    def __post_init__(self) -> None:
        super().__post_init__()
        self._set("factor", checks.finite("factor", self.factor))

    def _params(self):
        return _packed(self.factor)


@dataclass(frozen=True, eq=False)
class Bias(SensorFault):
    """Constant offset: ``F' = F + force``, ``T' = T + torque``.

    Attributes:
        force: offset, shape ``(3,)``, N, in the reading's (base) frame.
        torque: offset, shape ``(3,)``, N·m, in the reading's (base) frame.
    """

    force: np.ndarray = (0.0, 0.0, 0.0)
    torque: np.ndarray = (0.0, 0.0, 0.0)
    _kind = _BIAS

    def __post_init__(self) -> None:
        super().__post_init__()
        self._set("force", _vector3("force", self.force))
        self._set("torque", _vector3("torque", self.torque))

    def _params(self):
        return _packed(self.force, self.torque)


@dataclass(frozen=True, eq=False)
class Dropout(SensorFault):
    """Lost samples: each sample, each affected sensor independently reads all zeros
    (``value="zero"``) or all NaN (``value="nan"``) in F and T with ``probability``.

    Attributes:
        probability: per-sensor, per-sample dropout probability in [0, 1].
        value: ``"zero"`` or ``"nan"``.
    """

    probability: float
    value: str = "zero"
    _kind = _DROPOUT
    _uniforms_per_row = 1

    def __post_init__(self) -> None:
        super().__post_init__()
        self._set("probability", checks.probability("probability", self.probability))
        if self.value not in ("zero", "nan"):
            raise ValueError(f"value must be 'zero' or 'nan', got {self.value!r}")

    def _params(self):
        return _packed(self.probability, 0.0 if self.value == "zero" else np.nan)


@dataclass(frozen=True, eq=False)
class Latency(SensorFault):
    """Transport delay: returns the reading from ``samples`` calls ago.

    Until ``samples`` readings have been seen since :meth:`reset`, returns the first one.
    ``samples=0`` is the identity.

    Attributes:
        samples: delay in calls to :meth:`apply` (sensor samples), integer >= 0.
    """

    samples: int
    _kind = _LATENCY

    def __post_init__(self) -> None:
        super().__post_init__()
        if isinstance(self.samples, bool) or not isinstance(self.samples, (int, np.integer)):
            raise ValueError(f"samples must be an integer, got {self.samples!r}")
        if self.samples < 0:
            raise ValueError(f"samples must be non-negative, got {self.samples}")
        self._set("samples", int(self.samples))

    def _params(self):
        return _packed(self.samples)


@dataclass(frozen=True, eq=False)
class Saturation(SensorFault):
    """Range limit: clips every component to ``[-limit, limit]``.

    Attributes:
        force_limit: limit on force components, N, > 0 (``inf``: none).
        torque_limit: limit on torque components, N·m, > 0 (``inf``: none).
    """

    force_limit: float
    torque_limit: float
    _kind = _SATURATION

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("force_limit", "torque_limit"):
            limit = float(getattr(self, name))
            if not limit > 0:
                raise ValueError(f"{name} must be positive, got {limit}")
            self._set(name, limit)

    def _params(self):
        return _packed(self.force_limit, self.torque_limit)


class ChainProgram(NamedTuple):
    """A :class:`FaultChain` compiled for readings of ``m`` sensors (``k`` members): the leading
    arguments of :func:`apply_faults_kernel`, in order."""

    kinds: np.ndarray       # (k,) int64, the members' kind codes
    rows: np.ndarray        # (k, m) bool, the sensors each member acts on
    params: np.ndarray      # (k, _N_PARAMS) float, see apply_faults_kernel
    ring: np.ndarray        # latency buffers, flat: capacity[i] readings of m x 6 from offset[i]
    offset: np.ndarray      # (k,) int64
    capacity: np.ndarray    # (k,) int64, samples + 1 for latency members, else 0
    count: np.ndarray       # (k,) int64, readings that entered each latency buffer since reset
    normals: np.ndarray     # one sample's standard normals, refilled by FaultChain.draw
    uniforms: np.ndarray    # one sample's U[0, 1) numbers, refilled by FaultChain.draw


class FaultChain(Fault):
    """Faults applied in order, each to the previous one's output; empty is the identity.

    Every member chooses its own sensors; nested chains are flattened. The chain is compiled,
    per reading size ``m``, into the arrays of :meth:`program`, and a sample is one call of
    :func:`apply_faults_kernel` after :meth:`draw` has drawn its random numbers: one standard-normal
    and one uniform draw from ``rng`` per sample, consumed by the members in order (each
    member's F rows, then its T rows). The latency buffers live in the chain.
    """

    def __init__(self, faults: Sequence[Fault] = ()) -> None:
        flat: list[SensorFault] = []
        for f in faults:
            if isinstance(f, FaultChain):
                flat.extend(f.faults)
            elif isinstance(f, SensorFault):
                flat.append(f)
            else:
                raise TypeError(f"a FaultChain holds SensorFaults and FaultChains, got {type(f).__name__}")
        self._faults: tuple[SensorFault, ...] = tuple(flat)
        self._program: ChainProgram | None = None

    @property
    def faults(self) -> tuple[SensorFault, ...]:
        """The members, in order (fixed at construction: the compiled program depends on them)."""
        return self._faults

    def __repr__(self) -> str:
        return f"FaultChain({list(self.faults)!r})"

    def reset(self, rng):
        if self._program is not None:
            self._program.count[:] = 0

    def program(self, m: int) -> ChainProgram:
        """The chain compiled for readings of ``m`` sensors (built on the first call for this
        ``m``; :meth:`draw` refills its random-number buffers in place)."""
        if isinstance(m, bool) or not isinstance(m, (int, np.integer)) or m < 0:
            raise ValueError(f"m must be a number of sensors (an integer >= 0), got {m!r}")
        if self._program is not None and self._program.rows.shape[1] == m:
            return self._program
        k = len(self.faults)
        kinds = np.array([f._kind for f in self.faults], dtype=np.int64)
        rows = np.array([f.rows(m) for f in self.faults], dtype=bool).reshape(k, m)
        params = np.array([f._params() for f in self.faults]).reshape(k, _N_PARAMS)
        capacity = np.array([f.samples + 1 if f._kind == _LATENCY else 0 for f in self.faults], dtype=np.int64)
        offset = np.cumsum(capacity * m * 6) - capacity * m * 6
        ring = np.zeros(int(capacity.sum()) * m * 6)
        count = np.zeros(k, dtype=np.int64)
        n_rows = rows.sum(axis=1)
        normals = np.zeros(int(sum(f._normals_per_row * r for f, r in zip(self.faults, n_rows))))
        uniforms = np.zeros(int(sum(f._uniforms_per_row * r for f, r in zip(self.faults, n_rows))))
        self._program = ChainProgram(kinds, rows, params, ring, offset, capacity, count, normals, uniforms)
        return self._program

    def draw(self, rng: np.random.Generator) -> None:
        """Draw the random numbers of one sample into the compiled program's buffers (after
        :meth:`program`): its normals, then its uniforms. A compiled tick draws the same numbers
        from the same stream positions with :func:`draw_kernel`."""
        if self._program is None:
            raise RuntimeError("FaultChain.draw before FaultChain.program(m): nothing compiled yet")
        normals, uniforms = self._program.normals, self._program.uniforms
        if normals.size:
            rng.standard_normal(out=normals)
        if uniforms.size:
            rng.random(out=uniforms)

    def apply(self, F, T, rng):
        F = np.array(F, dtype=float)
        T = np.array(T, dtype=float)
        if F.ndim != 2 or F.shape[1] != 3 or T.shape != F.shape:   # the kernel does not bound-check
            raise ValueError(f"F and T must both have shape (m, 3), got {F.shape} and {T.shape}")
        prog = self.program(F.shape[0])
        self.draw(rng)
        apply_faults_kernel(*prog, F, T)
        return F, T


@njit(cache=True, nogil=True, inline="always")
def draw_kernel(rng, normals, uniforms):  # pragma: no cover - compiled
    """:meth:`FaultChain.draw` inside a kernel: ``normals`` then ``uniforms`` (a
    :class:`ChainProgram`'s buffers) filled from the ``numpy.random.Generator`` ``rng``, the same
    numbers from the same stream positions as numpy's fills (numba runs numpy's algorithms on the
    generator's own bit generator, whose state it advances; tested)."""
    for i in range(normals.shape[0]):
        normals[i] = rng.standard_normal()
    for i in range(uniforms.shape[0]):
        uniforms[i] = rng.random()


# C901 waived (noqa below): a numba kernel, one pass over the compiled chain; a helper per kind would cost calls and clarity.
@njit(cache=True, error_model="numpy")
def apply_faults_kernel(kinds, rows, params, ring, offset, capacity, count, normals, uniforms, F, T):  # pragma: no cover  # noqa: C901
    """Apply a compiled chain (:meth:`FaultChain.program`) to ``F``, ``T`` (m, 3) in place.

    ``params`` per kind: uniform (pp_F, pp_T); gaussian (std_F, std_T); rotation (R, 9 entries,
    row-major); scale (factor); bias (F (3), T (3)); dropout (probability, fill); latency
    (samples); saturation (limit_F, limit_T). ``ring`` holds, from ``offset[i]``, ``capacity[i]``
    readings (m x 6) of latency member ``i``; ``count[i]`` readings have entered it.
    """
    m = F.shape[0]
    i_n = i_u = 0
    for i in range(kinds.shape[0]):
        kind, p = kinds[i], params[i]
        if kind == _UNIFORM or kind == _GAUSSIAN:
            for W, scale in ((F, p[0]), (T, p[1])):
                for j in range(m):
                    if rows[i, j]:
                        for c in range(3):
                            if kind == _UNIFORM:
                                W[j, c] += scale * (uniforms[i_u] - 0.5)
                                i_u += 1
                            else:
                                W[j, c] += scale * normals[i_n]
                                i_n += 1
        elif kind == _ROTATION:
            for W in (F, T):
                for j in range(m):
                    if rows[i, j]:
                        x, y, z = W[j, 0], W[j, 1], W[j, 2]
                        for c in range(3):
                            W[j, c] = p[3 * c] * x + p[3 * c + 1] * y + p[3 * c + 2] * z
        elif kind == _SCALE:
            for j in range(m):
                if rows[i, j]:
                    for c in range(3):
                        F[j, c] *= p[0]
                        T[j, c] *= p[0]
        elif kind == _BIAS:
            for j in range(m):
                if rows[i, j]:
                    for c in range(3):
                        F[j, c] += p[c]
                        T[j, c] += p[3 + c]
        elif kind == _DROPOUT:
            for j in range(m):
                if rows[i, j]:
                    if uniforms[i_u] < p[0]:
                        for c in range(3):
                            F[j, c] = p[1]
                            T[j, c] = p[1]
                    i_u += 1
        elif kind == _LATENCY:
            L, n_in = capacity[i], count[i]
            slot = offset[i] + (n_in % L) * m * 6
            for j in range(m):
                for c in range(3):
                    ring[slot + 6 * j + c] = F[j, c]
                    ring[slot + 6 * j + 3 + c] = T[j, c]
            n_in += 1
            count[i] = n_in
            oldest = offset[i] + ((n_in - min(n_in, L)) % L) * m * 6
            for j in range(m):
                if rows[i, j]:
                    for c in range(3):
                        F[j, c] = ring[oldest + 6 * j + c]
                        T[j, c] = ring[oldest + 6 * j + 3 + c]
        elif kind == _SATURATION:
            for j in range(m):
                if rows[i, j]:
                    for c in range(3):
                        F[j, c] = min(max(F[j, c], -p[0]), p[0])
                        T[j, c] = min(max(T[j, c], -p[1]), p[1])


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


# ---- faults as numbers: the env's privileged encoding, the sensors' ranges, descriptions ----------

FAULT_ENCODING = (
    # (fault class, ((column name, value of the fault f given W = M g and WL = W * TORQUE_LENGTH), ...))
    (UniformNoise, (("uniform_force_pp", lambda f, W, WL: f.force_pp / W),
                    ("uniform_torque_pp", lambda f, W, WL: f.torque_pp / WL))),
    (GaussianNoise, (("gaussian_force_std", lambda f, W, WL: f.force_std / W),
                     ("gaussian_torque_std", lambda f, W, WL: f.torque_std / WL))),
    (Rotation, (("rotation_roll", lambda f, W, WL: f.roll), ("rotation_pitch", lambda f, W, WL: f.pitch),
                ("rotation_yaw", lambda f, W, WL: f.yaw))),
    (Scale, (("scale", lambda f, W, WL: f.factor),)),
    (Bias, tuple((f"bias_f{a}", lambda f, W, WL, k=k: f.force[k] / W) for k, a in enumerate("xyz"))
     + tuple((f"bias_t{a}", lambda f, W, WL, k=k: f.torque[k] / WL) for k, a in enumerate("xyz"))),
    (Dropout, (("dropout_probability", lambda f, W, WL: f.probability),)),
    (Latency, (("latency_samples", lambda f, W, WL: f.samples / 10.0),)),
    (Saturation, (("saturation_force", lambda f, W, WL: W / f.force_limit),
                  ("saturation_torque", lambda f, W, WL: WL / f.torque_limit))),
)
"""The faults as numbers (the env's privileged observation), one definition: per fault kind its
columns and how each is computed (scaled by the weight ``W``, N, and ``WL = W * length``, N·m).
Repeated faults of one kind add their values, except the columns of :data:`MULTIPLIED`, which
multiply (and are encoded minus 1)."""

MULTIPLIED = ("scale",)
"""Fault columns that compose by product (a scale on a scale), observed as ``product - 1``."""

FAULT_PARAMS = tuple(name for _, columns in FAULT_ENCODING for name, _ in columns)
"""Per-sensor layout of the privileged fault parameters (see the manual's Observation table),
derived from :data:`FAULT_ENCODING`."""


def encode_faults(faults: Sequence[SensorFault], m: int, weight: float, torque_weight: float,
                  encoding: tuple = FAULT_ENCODING, multiplied: tuple[str, ...] = MULTIPLIED) -> np.ndarray:
    """(m, columns) the per-sensor fault parameters of ``faults`` in the layout of ``encoding``
    (by default :data:`FAULT_ENCODING`, whose columns are :data:`FAULT_PARAMS`): forces over
    ``weight`` (N), torques over ``torque_weight`` (N·m), angles rad, latency samples / 10,
    saturation as weight / limit; zero (the ``multiplied`` columns: 0, i.e. x1) where a sensor
    has no fault of a kind."""
    col = {name: i for i, name in enumerate(name for _, columns in encoding for name, _ in columns)}
    product = [col[name] for name in multiplied]
    v = np.zeros((m, len(col)))
    v[:, product] = 1.0
    for f in faults:
        rows = slice(None) if f.sensors is None else list(f.sensors)
        for kind, columns in encoding:
            if isinstance(f, kind):
                for name, value in columns:
                    if name in multiplied:
                        v[rows, col[name]] *= value(f, weight, torque_weight)
                    else:
                        v[rows, col[name]] += value(f, weight, torque_weight)
    v[:, product] -= 1.0
    return v


def sensor_ranges(faults: Sequence[SensorFault], m: int) -> tuple[np.ndarray, np.ndarray]:
    """(m,) force and torque ranges of the F/T sensors, N and N·m: a saturation fault is a sensor
    whose range is its limit, and a controller knows its sensors' ranges; inf elsewhere."""
    f_lim, t_lim = np.full(m, np.inf), np.full(m, np.inf)
    for f in faults:
        if isinstance(f, Saturation):
            rows = slice(None) if f.sensors is None else list(f.sensors)
            f_lim[rows] = np.minimum(f_lim[rows], f.force_limit)
            t_lim[rows] = np.minimum(t_lim[rows], f.torque_limit)
    return f_lim, t_lim


def describe_fault(f: SensorFault) -> str:
    """A short, deterministic description of a fault: ``kind(param=value, ...)``."""
    kind = next(k for k, c in FAULT_KINDS.items() if type(f) is c)
    parts = []
    for fl in fields(f):
        if not fl.init:
            continue
        v = getattr(f, fl.name)
        if isinstance(v, np.ndarray):
            v = "[" + ", ".join(f"{x:.4g}" for x in v) + "]"
        elif isinstance(v, float):
            v = f"{v:.4g}"
        parts.append(f"{fl.name}={v}")
    return f"{kind}({', '.join(parts)})"
