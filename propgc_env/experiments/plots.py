"""Figures of the experiments (matplotlib, Agg backend: no display needed).

Each function takes an experiment's result and a path, draws one PNG (about 100 dpi, small
enough to commit) and returns the path. Angles are shown in degrees, torques in N·m.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..atomic import replacing  # noqa: E402
from .basin import BasinMap  # noqa: E402
from .common import ROCKING_PTP  # noqa: E402
from .edges import EdgeMap  # noqa: E402
from .hip_load import PHASES, HipLoad, variance_reduction  # noqa: E402
from .knee_load import KneeLoad  # noqa: E402
from .push import PushResult  # noqa: E402
from .startup import GAIN_SETS, Startup  # noqa: E402
from .table1 import CASES, ESTIMATORS, Table1  # noqa: E402

DPI = 100
COLORS = {"actual": "k", "direct": "tab:red", "proportional": "tab:blue", "proportional_blend": "tab:cyan",
          "banded": "tab:olive",
          "model_only": "tab:gray",
          "optimisation": "tab:green", "imp": "tab:orange", "sum": "tab:purple"}


def _save(fig, path: Path) -> Path:
    """Save as PNG, then reduce it to a 128-colour palette (a few times smaller, same look)."""
    from PIL import Image

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with replacing(path) as tmp:                  # the finished PNG appears under its name, or none
        fig.savefig(tmp, dpi=DPI)
        plt.close(fig)
        with Image.open(tmp) as im:
            small = im.convert("RGB").quantize(colors=128, method=Image.Quantize.MEDIANCUT)
        small.save(tmp, optimize=True)
    return path


def table1_figure(res: Table1, path: Path) -> Path:
    """(a) right-knee torque under noise, first 1 s; (b) mean error vs the actual torque per case."""
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2), gridspec_kw={"width_ratios": [1.1, 1]})
    s = res.series["noise"]
    w = res.t <= res.t[0] + 1.0
    t = res.t[w] - res.t[0]
    for name, lw in (("direct", 0.8), ("proportional", 0.8), ("actual", 1.6)):
        a.plot(t, s[name][w], color=COLORS[name], lw=lw, label={"actual": "actual τ"}.get(name, f"τgc {name}"))
    a.set(xlabel="t [s]", ylabel="right knee torque [N·m]", title=f"{res.robot}: noise case (seed 0)")
    a.legend(loc="lower right", fontsize=8)
    cases = [c for c in CASES if c != "noise"] + ["noise"]
    x = np.arange(len(cases))
    ests = [e for e in ESTIMATORS if e in res.stats["baseline"]]
    width = 0.8 / len(ests)
    for i, e in enumerate(ests):
        err = [res.stats[c][e]["mean"] - res.stats[c]["actual"]["mean"] for c in cases]
        b.bar(x + (i - (len(ests) - 1) / 2) * width, err, width, color=COLORS[e], label=e)
    b.axhline(0.0, color="k", lw=0.8)
    b.set_xticks(x, [c.replace("_", "\n") for c in cases], fontsize=8)
    b.set(ylabel="mean τgc − actual τ [N·m]", title="mean error per sensor-error case")
    b.legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, path)


def knee_load_figure(res: KneeLoad, path: Path) -> Path:
    """The paper's Fig. 3: (a) right knee angle in both runs, (b) torques of the proportional
    run with tau_gc^p + tau_imp against tau_gc^s, (c) the same torques of the direct run."""
    fig, axes = plt.subplots(3, 1, figsize=(8, 8.4), sharex=True)
    a = axes[0]
    for est, run in res.runs.items():
        a.plot(run.t, np.rad2deg(run.q[:, 0] - run.q_des[0]), color=COLORS[est], label=f"{est} in the loop")
    a.axvline(res.t_load, color="0.6", ls=":")
    a.set(ylabel="q − q_des, right knee [deg]",
          title=f"{res.robot}: knees K = {res.K:g} N·m/rad, D = {res.D:g} N·m·s/rad, "
                f"{res.mass:g} kg at the {res.load_at} at t = {res.t_load:g} s")
    a.legend(fontsize=8)
    for ax, est in zip(axes[1:], ("proportional", "direct")):
        if est not in res.runs:
            ax.set_visible(False)
            continue
        run = res.runs[est]
        ax.plot(run.t, run.tau_imp[:, 0], color=COLORS["imp"], label="τimp")
        ax.plot(run.t, run.tau_p[:, 0], color=COLORS["proportional"], label="τgc^p")
        ax.plot(run.t, run.tau_s[:, 0], color=COLORS["direct"], label="τgc^s")
        ax.plot(run.t, run.tau_p[:, 0] + run.tau_imp[:, 0], color=COLORS["sum"], ls="--", lw=1.2,
                label="τgc^p + τimp")
        ax.axvline(res.t_load, color="0.6", ls=":")
        ax.set(ylabel="right knee [N·m]", title=f"{est} in the loop (the other side by side)")
        ax.legend(fontsize=8, ncol=4, loc="best")
    axes[-1].set_xlabel("t [s]")
    fig.tight_layout()
    return _save(fig, path)


def _before_fall(t: np.ndarray, fell_at: float) -> np.ndarray:
    return t < fell_at if np.isfinite(fell_at) else np.ones(len(t), dtype=bool)


def hip_load_figure(res: HipLoad, path: Path) -> Path:
    """The paper's Fig. 4: (a) hip angles, (b) right hip torques of the proportional run,
    (c) deflection per load step, (d) tau_gc variance under noise per still phase. Runs that
    fell are drawn up to the fall, marked with an x."""
    fig = plt.figure(figsize=(11, 8))
    gs = fig.add_gridspec(3, 2, height_ratios=[1.2, 1.2, 1])
    a = fig.add_subplot(gs[0, :])
    style = {"proportional": ("tab:blue", "-"), "direct": ("tab:red", "-"),
             "proportional_step": ("tab:cyan", "--"), "noise": ("tab:purple", "-"),
             "proportional_blend": (COLORS["proportional_blend"], "-"), "banded": (COLORS["banded"], "-")}
    for name, run in res.runs.items():
        c, ls = style.get(name, ("k", "-"))
        w = _before_fall(run.t, run.fell_at)
        dq = np.rad2deg(run.q[w, 0] - run.q_des[0])
        lab = name + (f" (fell at {run.fell_at:.1f} s)" if np.isfinite(run.fell_at) else "")
        a.plot(run.t[w], dq, color=c, ls=ls, lw=1.0, label=lab)
        if np.isfinite(run.fell_at):
            a.plot(run.t[w][-1], dq[-1], "x", color=c, ms=9, mew=2)
    lo, hi = a.get_ylim()
    for i, ph in enumerate(PHASES):
        a.axvline(i * res.hold, color="0.8", lw=0.8)
        a.text(i * res.hold + 0.3, hi, f"{ph}\n{res.phase_mass[i]:g} kg", va="top", fontsize=7)
    a.set_ylim(lo, hi + 0.25 * (hi - lo))
    a.set(ylabel="right hip q − q_des [deg]",
          title=f"{res.robot}: hips K = {res.K:g}, D = {res.D:g}; loads at the elbows")
    a.legend(fontsize=8, loc="lower left", ncol=2)
    b = fig.add_subplot(gs[1, :], sharex=a)
    if "proportional" in res.runs:
        run = res.runs["proportional"]
        w = _before_fall(run.t, run.fell_at)
        b.plot(run.t[w], run.tau_imp[w, 0], color=COLORS["imp"], label="τimp")
        b.plot(run.t[w], run.tau_gc[w, 0], color=COLORS["proportional"], label="τgc^p (in the loop)")
        b.plot(run.t[w], run.tau_side[w, 0], color=COLORS["direct"], label="τgc^s (side by side)")
        if np.isfinite(run.fell_at):
            b.axvline(run.fell_at, color="k", ls=":", label="fell")
        b.legend(fontsize=8, ncol=4)
    b.set(xlabel="t [s]", ylabel="right hip torque [N·m]", title="proportional in the loop, clean sensors")
    c = fig.add_subplot(gs[2, 0])
    for name in ("proportional", "direct"):
        if name in res.runs:
            run = res.runs[name]
            c.plot(res.phase_mass[:6], run.deflection_deg[:6, 0], "o-", color=style[name][0], label=name)
    c.set(xlabel="hung mass [kg]", ylabel="hip deflection [deg]", title="deflection per load step (still windows)")
    c.legend(fontsize=8)
    d = fig.add_subplot(gs[2, 1])
    if "noise" in res.runs:
        red = 100 * variance_reduction(res.runs["noise"])
        d.bar(np.arange(len(PHASES)), np.nan_to_num(red), color="tab:purple")
        for i in np.flatnonzero(~np.isfinite(red)):
            d.text(i, 0, "fell", ha="center", va="bottom", fontsize=7)
        d.axhspan(33, 85, color="0.85", zorder=0, label="paper: 33–85 %")
        d.set_xticks(np.arange(len(PHASES)), PHASES, fontsize=8)
        d.legend(fontsize=8)
    d.set(ylabel="1 − var_p / var_s [%]", title="τgc variance reduction, noise, still phases")
    fig.tight_layout()
    return _save(fig, path)


def startup_figure(res: Startup, path: Path) -> Path:
    """Per gain set (columns): foot-load asymmetry, leg deviation, support and mass scale."""
    gains = sorted({g for g, _ in res.runs}, key=GAIN_SETS.index)
    fig, axes = plt.subplots(3, len(gains), figsize=(5 * len(gains), 7.2), sharex=True, squeeze=False)
    style = {"ramp": "tab:blue", "no_ramp": "tab:red", "direct": "0.4", "blend_no_ramp": "tab:cyan"}
    for j, g in enumerate(gains):
        for (gg, v), run in res.runs.items():
            if gg != g:
                continue
            lab = {"ramp": "proportional, 40→100 % ramp", "no_ramp": "proportional, no ramp",
                   "direct": "direct", "blend_no_ramp": "proportional_blend, no ramp"}[v]
            w = _before_fall(run.t, run.fell_at)
            if np.isfinite(run.fell_at):
                lab += f" (fell at {run.fell_at:.1f} s)"
            axes[0, j].plot(run.t[w], run.asymmetry[w].clip(-1.2, 1.2), color=style[v], lw=0.8, label=lab)
            axes[1, j].plot(run.t[w], run.leg_dev_deg[w].clip(0, 20), color=style[v], lw=0.8, label=lab)
            if np.isfinite(run.fell_at):
                axes[1, j].plot(run.t[w][-1], min(run.leg_dev_deg[w][-1], 20), "x", color=style[v], ms=9, mew=2)
        run = next(r for (gg, _), r in res.runs.items() if gg == g)
        axes[2, j].plot(run.t, run.support, color="k", label="crane support fraction")
        ramp = res.runs.get((g, "ramp"))
        if ramp is not None:
            axes[2, j].plot(ramp.t, ramp.mass_scale, color="tab:blue", label="model-mass scale (ramp run)")
        axes[0, j].set(ylabel="load asymmetry", ylim=(-1.25, 1.6),
                       title=f"{res.robot}, {g} gains: (Fz_R − Fz_L)/(Fz_R + Fz_L)")
        axes[1, j].set(ylabel="legs max |q − q_des| [deg]", title="largest leg-joint deviation (clipped at 20°)")
        axes[2, j].set(ylabel="fraction", xlabel="t [s]", ylim=(-0.05, 1.3))
        axes[0, j].legend(fontsize=7, loc="upper right", ncol=2)
        axes[2, j].legend(fontsize=7, loc="upper right", ncol=2)
    fig.tight_layout()
    return _save(fig, path)


def push_figure(res: PushResult, path: Path) -> Path:
    """Late foot-load asymmetry after a lateral push, per force and estimator (log scale)."""
    fig, ax = plt.subplots(figsize=(6, 4))
    for est, v in res.asymmetry_ptp.items():
        ax.semilogy(res.forces, np.maximum(v, 1e-12), "o-", color=COLORS.get(est, "k"), label=f"{est} in the loop")
    ax.axhline(ROCKING_PTP, color="0.6", ls=":", label="rocking threshold")
    ax.set(xlabel=f"lateral push on the base [N] for {res.duration:g} s",
           ylabel=f"asymmetry peak-to-peak, last {res.late_s:g} s",
           title=f"{res.robot}: stiff gains, {res.run_s:g} s runs")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, path)


def basin_figure(bm: BasinMap, path: Path) -> Path:
    """Polar maps, one per arm (columns) and stance (rows): the fraction of seeds that fell at
    each direction (angle, 0 = forward) and push force (radius)."""
    arms = list(dict.fromkeys(c.arm for c in bm.cells))
    stances = list(dict.fromkeys(c.stance for c in bm.cells))
    fig, axes = plt.subplots(len(stances), len(arms), subplot_kw={"projection": "polar"},
                             figsize=(3.2 * len(arms), 3.4 * len(stances)), squeeze=False)
    th = np.radians(bm.directions)
    width = 2 * np.pi / max(len(th), 1)
    edges = np.concatenate([[0.0], np.asarray(bm.forces)])
    for r, s in enumerate(stances):
        for c, arm in enumerate(arms):
            ax, f = axes[r, c], bm.falls(arm, s)
            for j in range(len(bm.forces)):
                ax.bar(th, edges[j + 1] - edges[j], width=width, bottom=edges[j], color=plt.cm.Reds(0.1 + 0.85 * f[:, j]),
                       edgecolor="white", linewidth=0.3)
            ax.set_theta_zero_location("N")       # forward up, left to the left
            ax.set_title(f"{arm}\n{s}", fontsize=8)
            ax.set_xticks(np.radians([0, 90, 180, 270]), ["fwd", "left", "back", "right"], fontsize=7)
            ax.set_yticks(bm.forces, [f"{x:.0f}" for x in bm.forces], fontsize=6)
            ax.set_rlabel_position(112.5)         # the force labels between left and back
    fig.suptitle(f"{bm.robot}: falls after one {bm.duration:g} s torso push (red: every seed fell; radius: N)",
                 fontsize=9)
    fig.tight_layout()
    return _save(fig, path)


def edges_figure(em: EdgeMap, path: Path) -> Path:
    """Polar plot of each arm's basin edge (radius: the push magnitude that fells it, N) by
    direction (angle, 0 = forward, 90 = left): the mean over the seeds as a line, the seeds' range shaded."""
    fig, ax = plt.subplots(subplot_kw={"projection": "polar"}, figsize=(6, 6))
    th = np.radians(np.append(em.directions, em.directions[0]))

    def close(x: np.ndarray) -> np.ndarray:            # the line back to its start
        return np.append(x, x[0])

    for k, arm in enumerate(em.edges):
        m = em.middle(arm)
        ax.plot(th, close(m.mean(axis=1)), f"C{k}", lw=1.5, label=arm)
        ax.fill_between(th, close(m.min(axis=1)), close(m.max(axis=1)), color=f"C{k}", alpha=0.2, lw=0)
    ax.set_theta_zero_location("N")
    ax.set_xticks(np.radians([0, 90, 180, 270]), ["fwd", "left", "back", "right"])
    low = min(float(em.middle(arm).min()) for arm in em.edges)
    ax.set_ylim(0.8 * low, None)                  # the radius starts near the weakest edge: differences show
    ax.set_rlabel_position(112.5)
    seeds = f"seed {em.seed}" if em.seeds == 1 else f"seeds {em.seed}-{em.seed + em.seeds - 1}"
    ax.set_title(f"{em.robot}: basin edge, N (0.1 s torso push, {seeds}, +-{em.tolerance / 2:g} N)", fontsize=9)
    ax.legend(loc="lower center", bbox_to_anchor=(0.5, -0.18), fontsize=8)
    fig.tight_layout()
    return _save(fig, path)


def basin_mechanism_figure(blend: dict, direct: dict, path: Path) -> Path:
    """Three panels over the push episode, a backbone (``blend``, solid) and direct in the loop (dashed):
    tilt, the soles' tilt and the COM against the toe edge; each foot's CoP against the sole's half length; the
    leg's pitch ``tau_gc``, with direct's estimate from the blend's own readings (dotted) and
    MuJoCo's static torque (thin)."""
    fig, ax = plt.subplots(3, 1, figsize=(8, 9), sharex=True)
    t0 = blend["push_time"]
    for a in ax:
        a.axvspan(t0, t0 + blend["push_duration"], color="0.85")
    for tr, ls in ((blend, "-"), (direct, "--")):
        lab = f"{tr['backbone']} ({'falls' if tr['fell'] else 'stands'})"
        ax[0].plot(tr["t"], tr["tilt"], "k" + ls, label=f"tilt, rad: {lab}")
        ax[0].plot(tr["t"], tr["com_past_edge"], "C3" + ls, label=f"COM x - soles' front edge, m: {lab}")
        ax[0].plot(tr["t"], tr["sole_tilt"].max(axis=1), "C2" + ls, label=f"larger sole tilt, rad: {lab}")
        ax[1].plot(tr["t"], tr["cop"][:, 0] / tr["half_length"][0], "C0" + ls, label=f"right CoP / half length: {lab}")
    ax[0].axhline(0, color="0.5", lw=0.5)
    ax[1].axhline(1, color="0.5", lw=0.5)
    ax[1].set_ylim(-1.5, 1.5)                     # a lifted foot's near-zero load makes its CoP meaningless
    for k, name in enumerate(blend["joints"]):
        ax[2].plot(blend["t"], blend["tau_gc"][:, k], f"C{k}-", label=f"{name}: {blend['backbone']} in the loop")
        ax[2].plot(blend["t"], blend["direct"][:, k], f"C{k}:", label=f"{name}: direct, same readings")
        ax[2].plot(blend["t"], blend["true"][:, k], f"C{k}-", lw=0.5, alpha=0.7)
    ax[0].set_title(f"{blend['robot']}: {blend['force']:g} N x {blend['push_duration']:g} s push "
                    f"at azimuth {blend['azimuth']:g}° (grey), zero action, seed {blend['seed']}, {blend['stance']} stance",
                    fontsize=9)
    ax[2].set_ylabel("tau_gc, N·m (thin: MuJoCo static)")
    ax[2].set_xlabel("t, s")
    for a in ax:
        a.legend(fontsize=6, loc="upper left")
    t_end = max(blend["t"][-1], t0) + 0.3
    ax[2].set_xlim(t0 - 0.5, min(t_end, direct["t"][-1]))
    fig.tight_layout()
    return _save(fig, path)
