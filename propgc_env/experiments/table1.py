"""Table I of the paper: the right knee's gravity compensation under sensor errors (Sec. III-B).

Protocol. The robot stands still in its neutral posture (settled for
:data:`~propgc_env.experiments.common.SETTLE_SECONDS` s) under stiff position control plus the
direct estimator fed with **clean** sensors, so the physical loop is the same for every case.
For 3 s at 200 Hz the right knee's actual torque (``qfrc_actuator``, the paper's joint torque
readout) is recorded and every estimator is evaluated side by side from the **faulted**
readings of that case (the paper: "both use the same modified F/T sensor values"). The faults
are :func:`propgc_env.faults.paper_case` (applied in the base frame, which is the sensor frame
up to the small tilt of a standing robot).

Only the noise case is random; it is repeated for ``seeds`` generators and reported as the
mean and the spread (sample standard deviation) over seeds. The other cases are deterministic
(one run; spread 0).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import gains
from ..controller import Backbone
from ..faults import PAPER_CASES, paper_case
from ..robots.base import Robot
from . import common

CASES = PAPER_CASES
"""Rows of our Table I: the paper's four cases plus the opposite rotation sign and the same
x1.2 error on both sensors (the paper's "special property")."""

ESTIMATORS = ("direct", "proportional", "proportional_blend", common.BANDED, "model_only", "optimisation")
"""Columns after the actual torque (``banded``: the blend with the robot's direct band and the default env's hold, env v4's
backbone, filtered at the 200 Hz sampling)."""

VAR_UNIT = 1e-5
"""Variances are reported in units of 1e-5 N²·m², as in the paper."""

PAPER = {
    # case: (actual mean, actual var, direct mean, direct var, prop mean, prop var); var x1e-5
    "baseline": (-20.03, 3.33, -20.11, 11.0, -20.02, 0.091),
    "noise": (-20.03, 97.8, -19.33, 498774, -20.16, 186787),
    "rotation": (-20.07, 0.78, -25.58, 14.90, -22.57, 3.18),
    "scaling": (-19.95, 2.05, -24.55, 15.13, -21.96, 5.32),
}
"""The paper's Table I (HRP-4 in Choreonoid), N·m and 1e-5 N²·m²."""


@dataclass
class Table1:
    """Our Table I for one robot.

    Attributes:
        robot: robot name. joint: the knee reported (right knee).
        seeds: noise seeds used.
        stats: case -> column ("actual" or an estimator) -> {"mean", "var", "mean_spread",
            "var_spread"}: N·m and N²·m² (not scaled); spreads are the standard deviation over
            seeds (0 for deterministic cases).
        per_seed: column -> {"mean": (seeds,), "var": (seeds,)} of the noise case.
        headline: name -> value, the ratios the paper states (see :func:`headline`).
        rotation_case: which of "rotation" / "rotation_neg" moves the direct mean the paper's
            way (more negative than the actual torque); the headline uses it.
        t: (k,) sample times, s; series: case -> column -> (k,) knee torque of the first seed.
    """

    robot: str
    joint: str
    seeds: tuple[int, ...]
    stats: dict[str, dict[str, dict[str, float]]]
    per_seed: dict[str, dict[str, np.ndarray]]
    headline: dict[str, float]
    rotation_case: str
    t: np.ndarray = field(repr=False)
    series: dict[str, dict[str, np.ndarray]] = field(repr=False)


def run(robot: Robot, seeds: int = 5, duration: float = 3.0, settle_s: float = common.SETTLE_SECONDS,
        estimators: tuple[str, ...] = ESTIMATORS, progress: bool = False) -> Table1:
    """Measure Table I on ``robot`` (right knee), the noise case over seeds ``0 .. seeds-1``.

    Args:
        robot: the robot. seeds: number of noise seeds (>= 1).
        duration: measurement time, s (paper: 3 s at 200 Hz).
        settle_s: stiff standing before the measurement, s.
        estimators: estimators to evaluate (drop "optimisation" for speed).
        progress: show a tqdm bar.
    """
    if seeds < 1:
        raise ValueError(f"seeds must be >= 1, got {seeds}")
    right = 0                                            # contacts are ordered right first
    data = common.settled(robot, settle_s)
    loop = Backbone(robot, "direct")
    loop.reset(np.random.default_rng(0), data)
    observers = {}
    rate = 1.0 / (robot.model.opt.timestep * common.SAMPLE_EVERY)
    for case in CASES:
        for seed in (range(seeds) if case == "noise" else (0,)):
            obs = Backbone(robot, "proportional_blend", faults=paper_case(case, right_index=right),
                           direct_band_hz=robot.config.direct_band_hz, rate_hz=rate,
                           band_hold_tilt=common.BAND_HOLD_TILT)
            obs.reset(np.random.default_rng(seed), data)
            observers[f"{case}/{seed}"] = (obs, tuple(estimators))
    trace = common.run(robot, data, loop, duration, *gains.stiff(robot), observers=observers,
                       progress="Table I" if progress else None)
    knee = robot.config.knees[0]
    col = trace.col(knee)
    actual = trace.tau_act[:, col]
    stats, series, per_seed = {}, {}, {}
    for case in CASES:
        labels = [lab for lab in observers if lab.split("/")[0] == case]
        cols = {"actual": [actual] * len(labels)}
        for e in estimators:
            cols[e] = [trace.observed[lab][e][:, col] for lab in labels]
        stats[case] = {name: _stats(xs) for name, xs in cols.items()}
        series[case] = {name: xs[0] for name, xs in cols.items()}
        if case == "noise":
            per_seed = {name: {"mean": np.array([x.mean() for x in xs]),
                               "var": np.array([x.var(ddof=1) for x in xs])} for name, xs in cols.items()}
    rot = _paper_rotation_sign(stats)
    return Table1(robot=robot.config.name, joint=knee, seeds=tuple(range(seeds)), stats=stats,
                  per_seed=per_seed, headline=headline(stats, per_seed, rot), rotation_case=rot,
                  t=trace.t, series=series)


def _stats(xs: list[np.ndarray]) -> dict[str, float]:
    """Mean and (sample) variance of each series, then mean and spread of those over series."""
    means = np.array([x.mean() for x in xs])
    vars_ = np.array([x.var(ddof=1) for x in xs])
    spread = (lambda v: float(v.std(ddof=1)) if len(v) > 1 else 0.0)
    return {"mean": float(means.mean()), "var": float(vars_.mean()),
            "mean_spread": spread(means), "var_spread": spread(vars_)}


def _paper_rotation_sign(stats) -> str:
    """The rotation case whose direct mean lies below the actual torque (the paper's -25.58 vs
    -20.07: more negative); ties go to "rotation"."""
    err = {c: stats[c]["direct"]["mean"] - stats[c]["actual"]["mean"] for c in ("rotation", "rotation_neg")}
    return "rotation" if err["rotation"] <= err["rotation_neg"] else "rotation_neg"


def error_ratio(stats, case: str) -> float:
    """``|prop mean - actual mean| / |direct mean - actual mean|`` for ``case``."""
    s = stats[case]
    a = s["actual"]["mean"]
    d = abs(s["direct"]["mean"] - a)
    return abs(s["proportional"]["mean"] - a) / d if d > 0 else float("nan")


def headline(stats, per_seed, rotation_case: str) -> dict[str, float]:
    """The paper's headline numbers, ours.

    Keys: ``baseline_direct_rel_err`` / ``baseline_prop_rel_err`` (|est - actual| / |actual|);
    ``noise_var_reduction`` (1 - var_p / var_d, mean over seeds) and its spread;
    ``rotation_err_ratio`` (the paper-sign rotation), ``rotation_neg_err_ratio`` /
    ``rotation_pos_err_ratio`` (both signs), ``scaling_err_ratio`` (|prop err| / |direct err|);
    ``common_scaling_prop_rel_change`` (|p(common x1.2) - p(baseline)| / |p(baseline)|) and
    ``common_scaling_direct_rel_change`` (the same for direct).
    """
    b = stats["baseline"]
    a = b["actual"]["mean"]
    red = 1.0 - per_seed["proportional"]["var"] / per_seed["direct"]["var"]
    out = {
        "baseline_direct_rel_err": abs(b["direct"]["mean"] - a) / abs(a),
        "baseline_prop_rel_err": abs(b["proportional"]["mean"] - a) / abs(a),
        "noise_var_reduction": float(red.mean()),
        "noise_var_reduction_spread": float(red.std(ddof=1)) if len(red) > 1 else 0.0,
        "rotation_err_ratio": error_ratio(stats, rotation_case),
        "rotation_pos_err_ratio": error_ratio(stats, "rotation"),
        "rotation_neg_err_ratio": error_ratio(stats, "rotation_neg"),
        "scaling_err_ratio": error_ratio(stats, "scaling"),
    }
    for e in ("proportional", "direct"):
        p0 = stats["baseline"][e]["mean"]
        key = "prop" if e == "proportional" else e
        out[f"common_scaling_{key}_rel_change"] = abs(stats["common_scaling"][e]["mean"] - p0) / abs(p0)
    for col, key in (("proportional_blend", "blend"), (common.BANDED, "banded")):   # the stabilised backbones
        if col not in stats["baseline"]:
            continue
        alt = {c: {**stats[c], "proportional": stats[c][col]} for c in stats}
        red_b = 1.0 - per_seed[col]["var"] / per_seed["direct"]["var"]
        p0 = stats["baseline"][col]["mean"]
        out.update({
            f"{key}_noise_var_reduction": float(red_b.mean()),
            f"{key}_rotation_err_ratio": error_ratio(alt, rotation_case),
            f"{key}_scaling_err_ratio": error_ratio(alt, "scaling"),
            f"{key}_common_scaling_rel_change": abs(stats["common_scaling"][col]["mean"] - p0) / abs(p0),
        })
    return out


def paper_headline() -> dict[str, float]:
    """The same headline numbers computed from the paper's Table I."""
    p = PAPER
    ratio = (lambda c: abs(p[c][4] - p[c][0]) / abs(p[c][2] - p[c][0]))
    return {
        "baseline_direct_rel_err": abs(p["baseline"][2] - p["baseline"][0]) / abs(p["baseline"][0]),
        "baseline_prop_rel_err": abs(p["baseline"][4] - p["baseline"][0]) / abs(p["baseline"][0]),
        "noise_var_reduction": 1.0 - p["noise"][5] / p["noise"][3],
        "rotation_err_ratio": ratio("rotation"),
        "scaling_err_ratio": ratio("scaling"),
    }
