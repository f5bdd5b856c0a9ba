"""``propgc analyse stability``: the standing closed loop, linearised and simulated.

For one robot this computes

1. **the spectrum at the env's default compliant gains** for each backbone variant (estimator
   and rate): spectral radius, growth rate, frequency and the dominant mode's shape (joints,
   the two feet's vertical loads);
2. **a stability map**: the dominant growth rate over a grid of compliant gains (stiffness
   ratio x damping time, see :class:`propgc_env.gains.DynamicGains`) and joint friction loss;
3. **the linear prediction checked against the nonlinear simulation**: the decay (or growth)
   rate of a small push's response, projected on the dominant mode, vs ``ln|lambda| / T``;
4. **the basin**: pushes (0.1 s, several sizes and directions) on the nonlinear loop, and
   whether the stance comes back to rest, keeps rocking or falls.

Every number is written to ``stability.json``; tables to ``stability.md``; maps to PNGs.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import asdict, dataclass, field

import mujoco
import numpy as np
from tqdm import tqdm

from ..controller import Backbone
from ..robots.base import Robot
from . import linear
from .. import checks, gains
from ..sim import integrator_name, steps_per_update
from .plant import Plant, equilibrium, make_plant


@dataclass(frozen=True)
class Variant:
    """A backbone as the analysis runs it: estimator, update rate, blend weight and direct band
    (Hz, ``"robot"``: the robot file's, or None)."""

    estimator: str
    hz: int = 200
    weight: float = 1.0
    band: tuple[float, float] | str | None = None

    @property
    def label(self) -> str:
        name = self.estimator if self.estimator != "proportional_blend" else f"blend w={self.weight:g}"
        if isinstance(self.band, str):
            name += " + direct band"
        elif self.band is not None:
            name += f" + band {self.band[0]:g}-{self.band[1]:g} Hz"
        return f"{name} @ {self.hz} Hz"

    def backbone(self, robot: Robot) -> Backbone:
        return Backbone(robot, self.estimator, blend_weight=self.weight if self.estimator == "proportional_blend" else 1.0,
                        direct_band_hz=robot.config.direct_band_hz if self.band == "robot" else self.band,
                        rate_hz=self.hz)

    def substeps(self, dt: float) -> int:
        n = steps_per_update(dt, self.hz)
        if n is None:
            raise ValueError(f"{self.hz} Hz does not divide the physics rate {1 / dt:g} Hz")
        return n


BANDED = Variant("proportional_blend", 200, 0.5, "robot")
"""The env's default backbone (HumanoidBalance-v3): the blend with the robot's direct band."""


def default_variants(weights: tuple[float, ...] = (0.75, 0.5, 0.25)) -> tuple[Variant, ...]:
    """direct at 1 kHz and 200 Hz, proportional, model-only, optimisation and blends at 200 Hz,
    and the default blend with v3's direct band."""
    return (Variant("direct", 1000), Variant("direct", 200), Variant("proportional", 200),
            Variant("model_only", 200), Variant("optimisation", 200),
            *(Variant("proportional_blend", 200, w) for w in weights), BANDED)


def basin_variants() -> tuple[Variant, ...]:
    """The backbones the basin is mapped for (each push is a 6 s nonlinear run)."""
    return (Variant("direct", 1000), Variant("proportional", 200), Variant("model_only", 200),
            Variant("proportional_blend", 200, 0.75), Variant("proportional_blend", 200, 0.5), BANDED)


def compliant_mask(robot: Robot) -> np.ndarray:
    """The env's default compliant joints: legs and torso (legs alone without a torso group)."""
    groups = [g for g in ("legs", "torso") if g in robot.config.groups]
    return robot.joint_mask(*groups)


@dataclass
class ModeShape:
    """The dominant mode: its largest joint components (|dq| normalised to 1) and the
    vertical loads of the feet (magnitude ratio second/first, phase, degrees)."""

    joints: dict[str, float]
    foot_load_ratio: float
    foot_load_phase_deg: float


@dataclass
class SpectrumRecord:
    variant: str
    radius: float
    growth_rate: float
    frequency: float
    mode: ModeShape | None = None


@dataclass
class Point:
    """One variant at one set of gains: its equilibrium, linearisation, tick map and spectrum."""

    variant: Variant
    data: mujoco.MjData
    lin: linear.Linearisation
    M: np.ndarray
    spectrum: linear.Spectrum


def analyse_point(robot: Robot, kp: np.ndarray, kd: np.ndarray, variants: tuple[Variant, ...],
                  friction: float | None = None, shapes: bool = False, physics: tuple[float, int] | None = None
                  ) -> tuple[Plant, mujoco.MjData, list[SpectrumRecord], list[Point]]:
    """The spectrum of each variant at one set of gains and friction (records for the report,
    and the points themselves for the checks that reuse them); ``physics``: (timestep s,
    ``mjtIntegrator``) of the plant, None for the robot model's own."""
    plant = make_plant(robot, kp, kd, friction, *(physics or (None, None)))
    data = equilibrium(plant, robot)
    out, points = [], []
    for v in variants:
        bb = v.backbone(plant.robot)
        d_v = own_equilibrium(plant, robot, v, data)
        lin = linear.linearise(plant, d_v, bb)
        M, sp = linear.loop_spectrum(plant, d_v, lin, v.substeps(lin.dt))
        rec = SpectrumRecord(v.label, sp.radius, sp.growth_rate, sp.frequency)
        if shapes:
            rec.mode = mode_shape(plant, bb, lin, sp)
        out.append(rec)
        points.append(Point(v, d_v, lin, M, sp))
    return plant, data, out, points


def _divides(variant: Variant, dt: float) -> bool:
    """Whether ``variant``'s backbone rate divides the physics rate of a ``dt`` s step."""
    try:
        variant.substeps(dt)
    except ValueError:
        return False
    return True


EXACT = ("direct", "proportional", "optimisation", "none")
"""Estimators that are exact in a static state: they share the direct equilibrium."""


def own_equilibrium(plant: Plant, robot: Robot, variant: Variant, shared: mujoco.MjData) -> mujoco.MjData:
    """The equilibrium ``variant`` stands at: ``shared`` (direct's) for an exact estimator,
    else the one it settles to itself (model-only and blends ignore internal forces)."""
    if variant.estimator in EXACT or (variant.estimator == "proportional_blend" and variant.weight == 1.0):
        return shared
    return equilibrium(plant, robot, variant.estimator, weight=variant.weight)


def mode_shape(plant: Plant, bb: Backbone, lin: linear.Linearisation, sp: linear.Spectrum, top: int = 6) -> ModeShape:
    """Describe the dominant eigenvector (see :class:`ModeShape`)."""
    m = plant.model
    v = sp.eigvecs[:, 0]
    nx = 2 * m.nv
    dq = np.abs(v[:m.nv][bb.idx.dof_ids])
    dq = dq / dq.max() if dq.max() > 0 else dq
    order = np.argsort(-dq)[:top]
    y = lin.C @ v[:nx] + lin.D @ v[nx:nx + m.nu]
    fz = np.array([y[a + 2] for a in bb.idx.force_adr])
    ratio = float(abs(fz[1]) / abs(fz[0])) if len(fz) > 1 and abs(fz[0]) > 0 else float("nan")
    phase = float(np.degrees(np.angle(fz[1] / fz[0]))) if len(fz) > 1 and abs(fz[0]) > 0 else float("nan")
    return ModeShape({plant.robot.joints[i]: round(float(dq[i]), 3) for i in order}, ratio, phase)


# ---------------------------------------------------------------------------- nonlinear runs

def push_response(plant: Plant, data0: mujoco.MjData, variant: Variant, force: float, direction: float,
                  seconds: float, duration: float = 0.1, t_push: float = 0.2,
                  record_every: int | None = None) -> dict:
    """Push the base (world horizontal force, ``direction`` rad from +x) for ``duration`` s and
    run the loop for ``seconds``. Returns the foot-load asymmetry over time, whether it fell
    (base tilt > 30 deg or height < 70 %), and the tick states (deviation z) if asked."""
    m = plant.model
    d = mujoco.MjData(m)
    mujoco.mj_copyData(d, m, data0)
    bb = variant.backbone(plant.robot)
    bb.reset(np.random.default_rng(0), d)
    n = variant.substeps(m.opt.timestep)
    base = plant.base_body
    f = force * np.array([math.cos(direction), math.sin(direction), 0.0])
    k0, k1 = int(round(t_push / m.opt.timestep)), int(round((t_push + duration) / m.opt.timestep))
    steps = int(round(seconds / m.opt.timestep))
    z0 = data0.qpos[2]
    kpq = plant.kp * plant.q_des
    asym, t, states = [], [], []
    fell = False
    band0 = None                                  # the band's state at the equilibrium (first tick)
    for i in range(steps):
        if i % n == 0:
            try:
                tau = bb.update(d)
            except ValueError:
                fell = True
                break
            d.ctrl[:] = kpq + tau
            if band0 is None:
                band0 = bb.band_state
        if record_every and (i + 1) % n == 0 and ((i + 1) // n) % record_every == 0:
            dq = np.zeros(m.nv)                   # z = (x_a, u_a): the state and ctrl of the
            mujoco.mj_differentiatePos(m, dq, 1.0, data0.qpos, d.qpos)   # step before a tick
            band = (bb.band_state - band0).ravel()            # the direct band's (b_prev, h, w)
            states.append(((i + 1) * m.opt.timestep,
                           np.concatenate([dq, d.qvel - data0.qvel, d.ctrl - data0.ctrl, band])))
        d.xfrc_applied[base, :3] = f if k0 <= i < k1 else 0.0
        mujoco.mj_step(m, d)
        if i % 5 == 0:
            F, _ = bb.raw_readings
            fz = F[:, 2]
            tot = fz.sum()
            asym.append((fz[0] - fz[1]) / tot if len(fz) > 1 and tot > 0.05 * bb.mm.total_mass * 9.81 else np.nan)
            t.append(i * m.opt.timestep)
            R = d.xmat[base].reshape(3, 3)
            if R[2, 2] < math.cos(math.radians(30)) or d.qpos[2] < 0.7 * z0:
                fell = True
                break
    return {"t": np.array(t), "asymmetry": np.array(asym), "fell": fell, "states": states}


def outcome(resp: dict, late_s: float = 2.0) -> str:
    """'fell', 'rocking' (late asymmetry peak-to-peak > 0.05) or 'settled'."""
    if resp["fell"]:
        return "fell"
    t, a = resp["t"], resp["asymmetry"]
    late = a[t >= t[-1] - late_s]
    if not np.isfinite(late).any():
        return "fell"
    return "rocking" if np.nanmax(late) - np.nanmin(late) > 0.05 else "settled"


def measured_rate(plant: Plant, data0: mujoco.MjData, variant: Variant, M: np.ndarray,
                  sp: linear.Spectrum, force: float = 0.5, window: tuple[float, float] = (1.0, 4.0)) -> float:
    if sp.growth_rate > 0:                # a growing mode: a window it grows e^5 over, a push
        end = min(window[1], 5.0 / sp.growth_rate)       # small enough to stay linear there
        window = (end / 4.0, end)
        force *= math.exp(-sp.growth_rate * end)
    """Growth rate (1/s) of a small lateral push's response along the dominant mode: the
    log-amplitude slope of ``|w^H z(t)|`` (``w`` the dominant left eigenvector) over ``window``
    s after the push, with ``z`` the tick state's deviation from the equilibrium less its
    neutral part (the push leaves the robot a little displaced and turned, which is no mode)."""
    lam, W = np.linalg.eig(M.T)
    w = W[:, np.argmin(np.abs(lam - sp.eigvals[0]))]
    t_push, duration = 0.2, 0.1
    resp = push_response(plant, data0, variant, force, math.pi / 2, window[1] + t_push + duration,
                         duration=duration, t_push=t_push, record_every=1)
    ts = np.array([t for t, _ in resp["states"]]) - (t_push + duration)
    V = linear.neutral_modes(plant, data0, M.shape[0])        # the push also moves the robot:
    amps = np.array([abs(w @ (z - V @ (V.T @ z))) for _, z in resp["states"]])   # drop that drift
    sel = (ts >= window[0]) & (ts <= window[1]) & (amps > 0)
    if sel.sum() < 10:
        return float("nan")
    return float(np.polyfit(ts[sel], np.log(amps[sel]), 1)[0])


class CommonModeFromModel(Backbone):
    """Direct compensation with the feet's summed (common-mode) wrench replaced by the model's
    static one (Eq. 8's ``-M g`` and Eq. 12's ``-sum r_j x F_j``), shared equally: the
    proportional estimate's linearisation at a symmetric stance (tested), written out."""

    def estimate(self, readout, F_s, T_s, estimator=None, in_contact=None):
        from ..compensation import supported_mass_and_com
        mask = self.contacts.state.copy() if in_contact is None else np.asarray(in_contact, bool)
        M, com = supported_mass_and_com(self.mm, readout.body_com, mask)
        g, r = readout.to_base(readout.gravity), readout.to_base(readout.sensor_pos - com)
        F = F_s - F_s.mean(axis=0) - M * g / len(F_s)
        T = T_s - T_s.mean(axis=0) - np.cross(r, F).sum(axis=0) / len(F_s)
        return super().estimate(readout, F, T, estimator="direct", in_contact=in_contact)


def mechanism(plant: Plant, data: mujoco.MjData, hz: int = 200) -> list[dict]:
    """Which channel of the proportional estimate feeds the rocking: growth rates of loops that
    take each of the backbone's two inputs, the sensor readings (``J_y``) and the posture
    (``J_q``: the model COM of Eq. 12, the gravity direction, the lever arms), from the
    proportional or the direct estimator, and of the common-mode rewrite of direct."""
    lin = {e: linear.linearise(plant, data, Backbone(plant.robot, e)) for e in ("direct", "proportional")}
    lin["common mode from the model"] = linear.linearise(plant, data, CommonModeFromModel(plant.robot, "direct"))
    n = Variant("direct", hz).substeps(lin["direct"].dt)

    def rate(J_y, J_q) -> tuple[float, float]:
        _, sp = linear.loop_spectrum(plant, data, dataclasses.replace(lin["direct"], J_y=J_y, J_q=J_q), n)
        return sp.growth_rate, sp.frequency

    P, D, H = lin["proportional"], lin["direct"], lin["common mode from the model"]
    rows = [("direct", D.J_y, D.J_q), ("proportional", P.J_y, P.J_q),
            ("readings as proportional, posture as direct", P.J_y, D.J_q),
            ("readings as direct, posture as proportional", D.J_y, P.J_q),
            ("direct, common-mode wrench from the model", H.J_y, H.J_q)]
    out = []
    for label, J_y, J_q in rows:
        g, f = rate(J_y, J_q)
        out.append({"loop": label, "growth_rate": g, "frequency": f})
    out.append({"loop": "J_y difference, proportional vs common mode from the model (max abs / max abs)",
                "growth_rate": float(np.abs(P.J_y - H.J_y).max() / np.abs(P.J_y).max()), "frequency": float("nan")})
    return out


@dataclass
class StabilityReport:
    robot: str
    dt: float
    stiffness_ratio: float
    damping_time: float
    kp: dict[str, float]
    kd: dict[str, float]
    default: list[SpectrumRecord]
    grid: list[dict] = field(default_factory=list)
    check: list[dict] = field(default_factory=list)
    basin: list[dict] = field(default_factory=list)
    mechanism: list[dict] = field(default_factory=list)
    integrator: str = "euler"
    design_dt: float | None = None
    """The step the gains are designed at, s (None: ``dt``)."""

    def to_json(self) -> dict:
        return asdict(self)


def run(robot: Robot, variants: tuple[Variant, ...] | None = None,
        stiffness_ratios: tuple[float, ...] = (1.0, 2.0, 4.0, 8.0),
        damping_times: tuple[float, ...] = (0.01, 0.02, 0.05, 0.1),
        frictions: tuple[float, ...] = (0.0, 1.0), forces: tuple[float, ...] = (5.0, 10.0, 20.0, 40.0, 80.0, 120.0),
        directions_deg: tuple[float, ...] = (90.0, 0.0), basin_variants: tuple[Variant, ...] | None = None,
        progress: bool = True, physics: tuple[float, int] | None = None) -> StabilityReport:
    """The whole analysis for one robot (module docstring). ``physics``: (timestep s,
    ``mjtIntegrator``) to run the loop at instead of the robot model's own; the gains stay
    designed at the model's own step (as the env's), and the variants whose backbone rate the
    new step does not divide (direct at 1 kHz on a 5 ms step) are left out."""
    variants = default_variants() if variants is None else variants
    design_dt = float(robot.model.opt.timestep)
    dt = design_dt if physics is None else checks.positive("timestep", physics[0])
    integrator = int(robot.model.opt.integrator if physics is None else physics[1])
    variants = tuple(v for v in variants if _divides(v, dt))
    if basin_variants is not None:
        basin_variants = tuple(v for v in basin_variants if _divides(v, dt))
    mask = compliant_mask(robot)
    rule = gains.DynamicGains()
    kp, kd = gains.compliant(robot, mask, rule, design_dt)
    plant, data, default, checked = analyse_point(robot, kp, kd, variants, shapes=True, physics=physics)
    rep = StabilityReport(robot.config.name, dt, rule.stiffness_ratio, rule.damping_time,
                          {j: float(k) for j, k, c in zip(robot.joints, kp, mask) if c},
                          {j: float(k) for j, k, c in zip(robot.joints, kd, mask) if c}, default)
    rep.integrator = integrator_name(integrator)
    rep.design_dt = design_dt
    rep.mechanism = mechanism(plant, data)
    points = [(s, tau, fr) for fr in frictions for s in stiffness_ratios for tau in damping_times]
    for s, tau, fr in tqdm(points, desc=f"{robot.config.name} map", disable=not progress, leave=False):
        kpg, kdg = gains.compliant(robot, mask, gains.DynamicGains(s, tau), design_dt)
        try:
            _, d, recs, _ = analyse_point(robot, kpg, kdg, variants, fr, physics=physics)
            settled = float(np.abs(d.qvel).max())
        except ValueError as e:            # a gain set the robot cannot even stand on (standing.stand)
            rep.grid.append({"stiffness_ratio": s, "damping_time": tau, "friction": fr, "error": str(e)})
            continue
        rep.grid.append({"stiffness_ratio": s, "damping_time": tau, "friction": fr, "equilibrium_qvel": settled,
                         "growth_rate": {r.variant: r.growth_rate for r in recs},
                         "frequency": {r.variant: r.frequency for r in recs}})
    for p in tqdm(checked, desc=f"{robot.config.name} check", disable=not progress, leave=False):
        rep.check.append({"variant": p.variant.label, "linear": p.spectrum.growth_rate,
                          "nonlinear": measured_rate(plant, p.data, p.variant, p.M, p.spectrum)})
    bvars = variants if basin_variants is None else basin_variants
    rest = {p.variant: p.data for p in checked}          # each variant's equilibrium, settled once
    for v in bvars:
        if v not in rest:
            rest[v] = own_equilibrium(plant, robot, v, data)
    cases = [(v, f, a) for v in bvars for a in directions_deg for f in forces]
    for v, f, a in tqdm(cases, desc=f"{robot.config.name} basin", disable=not progress, leave=False):
        resp = push_response(plant, rest[v], v, f, math.radians(a), 6.0)
        rep.basin.append({"variant": v.label, "force": f, "direction_deg": a, "outcome": outcome(resp)})
    return rep
