"""Write a :class:`~propgc_env.stability.analysis.StabilityReport`: JSON, markdown tables, maps."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..atomic import replacing, write_text
from .analysis import StabilityReport


def _physics(rep: StabilityReport) -> str:
    return f"{rep.dt * 1e3:g} ms" + ("" if rep.integrator == "euler" else f" {rep.integrator}")


def _design(rep: StabilityReport) -> str:
    """The design step where it is not the physics step (the gains are the env's at any step)."""
    if rep.design_dt is None or rep.design_dt == rep.dt:
        return ""
    return f", dt = {rep.design_dt * 1e3:g} ms: the step the gains are designed at, as in the env"


def markdown(rep: StabilityReport) -> str:
    """The report's tables (growth rates in 1/s, frequencies in Hz, gains N·m/rad, N·m·s/rad)."""
    lines = [f"## {rep.robot}: linearised standing loop", "",
             f"Physics step {_physics(rep)}. Compliant gains (legs and torso): K = {rep.stiffness_ratio:g} x m g l, "
             f"D = {rep.damping_time:g} s x K (capped at 0.5 M_ii / dt{_design(rep)}); other joints stiff.", "",
             "| joint | K (N·m/rad) | D (N·m·s/rad) |", "| --- | --- | --- |"]
    lines += [f"| {j} | {rep.kp[j]:.1f} | {rep.kd[j]:.2f} |" for j in rep.kp]
    lines += ["", "| backbone | spectral radius (per update) | growth rate (1/s) | frequency (Hz) "
              "| dominant mode: largest joint components | feet Fz ratio, phase |",
              "| --- | --- | --- | --- | --- | --- |"]
    for r in rep.default:
        joints = ", ".join(f"{k} {v:.2f}" for k, v in (r.mode.joints if r.mode else {}).items())
        feet = f"{r.mode.foot_load_ratio:.2f}, {r.mode.foot_load_phase_deg:.0f}°" if r.mode else ""
        lines.append(f"| {r.variant} | {r.radius:.5f} | {r.growth_rate:+.3f} | {r.frequency:.2f} | {joints} | {feet} |")
    if rep.mechanism:
        lines += ["", "Which input of the proportional estimate feeds the mode (200 Hz; J_y: the sensor readings, "
                  "J_q: the posture, i.e. the model COM of Eq. 12, the gravity direction, the lever arms):", "",
                  "| loop | growth rate (1/s) | frequency (Hz) |", "| --- | --- | --- |"]
        for r in rep.mechanism:
            if np.isnan(r["frequency"]):
                lines.append(f"| {r['loop']} | {r['growth_rate']:.1e} | |")
            else:
                lines.append(f"| {r['loop']} | {r['growth_rate']:+.3f} | {r['frequency']:.2f} |")
    lines += ["", "Linear prediction vs the nonlinear loop "
              "(a small lateral push, the response projected on the dominant mode):", "",
              "| backbone | linear growth rate (1/s) | measured (1/s) | relative difference |", "| --- | --- | --- | --- |"]
    for c in rep.check:
        rel = abs(c["nonlinear"] - c["linear"]) / abs(c["linear"]) if c["linear"] else float("nan")
        lines.append(f"| {c['variant']} | {c['linear']:+.3f} | {c['nonlinear']:+.3f} | {100 * rel:.0f} % |")
    if rep.grid:
        variants = [r.variant for r in rep.default]
        lines += ["", "Stability map: dominant growth rate (1/s; > 0 unstable) over the compliant gains and joint friction:",
                  "", "| friction (N·m) | K / m g l | D / K (s) | " + " | ".join(variants) + " |",
                  "| --- | --- | --- | " + " | ".join("---" for _ in variants) + " |"]
        for g in rep.grid:
            if "error" in g:
                lines.append(f"| {g['friction']:g} | {g['stiffness_ratio']:g} | {g['damping_time']:g} | " + g["error"] + " |")
                continue
            lines.append(f"| {g['friction']:g} | {g['stiffness_ratio']:g} | {g['damping_time']:g} | "
                         + " | ".join(f"{g['growth_rate'][v]:+.2f}" for v in variants) + " |")
    if rep.basin:
        lines += ["", "Basin: pushes at the base for 0.1 s from the settled stance (outcome after 6 s):", ""]
        forces = sorted({b["force"] for b in rep.basin})
        lines += ["| backbone | direction | " + " | ".join(f"{f:g} N" for f in forces) + " |",
                  "| --- | --- | " + " | ".join("---" for _ in forces) + " |"]
        keys = []
        for b in rep.basin:
            if (b["variant"], b["direction_deg"]) not in keys:
                keys.append((b["variant"], b["direction_deg"]))
        for v, a in keys:
            cells = {b["force"]: b["outcome"] for b in rep.basin if b["variant"] == v and b["direction_deg"] == a}
            side = "lateral" if abs(a - 90) < 1e-9 else "fore-aft" if abs(a) < 1e-9 else f"{a:g}°"
            lines.append(f"| {v} | {side} | " + " | ".join(cells.get(f, "") for f in forces) + " |")
    return "\n".join(lines) + "\n"


def plot_map(rep: StabilityReport, path: Path) -> None:
    """One panel per backbone: growth rate over (K / m g l, D / K) at zero friction."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    grid = [g for g in rep.grid if "error" not in g and g["friction"] == 0.0]
    if not grid:
        return
    variants = [r.variant for r in rep.default]
    ks = sorted({g["stiffness_ratio"] for g in grid})
    ds = sorted({g["damping_time"] for g in grid})
    cols = min(4, len(variants))
    rows = int(np.ceil(len(variants) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(3.4 * cols, 3.1 * rows), squeeze=False, layout="constrained")
    lim = 2.0
    for ax, v in zip(axes.flat, variants):
        Z = np.full((len(ds), len(ks)), np.nan)
        for g in grid:
            Z[ds.index(g["damping_time"]), ks.index(g["stiffness_ratio"])] = g["growth_rate"][v]
        im = ax.imshow(Z, origin="lower", cmap="coolwarm", vmin=-lim, vmax=lim, aspect="auto")
        for (i, j), z in np.ndenumerate(Z):
            ax.text(j, i, f"{z:+.2f}" if np.isfinite(z) else "", ha="center", va="center", fontsize=7,
                    fontweight="bold" if z > 0 else "normal")
        ax.set_xticks(range(len(ks)), [f"{k:g}" for k in ks])
        ax.set_yticks(range(len(ds)), [f"{d:g}" for d in ds])
        ax.set_title(v, fontsize=9)
        if ax in axes[-1] or ax is axes.flat[len(variants) - 1]:
            ax.set_xlabel("K / (m g l)")
        if ax in axes[:, 0]:
            ax.set_ylabel("D / K (s)")
    for ax in list(axes.flat)[len(variants):]:
        ax.axis("off")
    fig.colorbar(im, ax=axes, shrink=0.8, label="dominant growth rate (1/s), > 0 unstable")
    fig.suptitle(f"{rep.robot}: standing closed loop, linearised (physics {_physics(rep)}, no friction)")
    with replacing(path) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)


def write(rep: StabilityReport, out: Path) -> list[Path]:
    """``stability.json``, ``stability.md`` and ``stability_map.png`` under ``out/<robot>/``."""
    folder = Path(out) / rep.robot
    folder.mkdir(parents=True, exist_ok=True)
    js, md, png = folder / "stability.json", folder / "stability.md", folder / "stability_map.png"
    write_text(js, json.dumps(rep.to_json(), indent=1, default=float))
    write_text(md, markdown(rep))
    plot_map(rep, png)
    return [js, md, png]


def from_json(path: Path) -> StabilityReport:
    """A report read back from its ``stability.json`` (to redraw it without recomputing)."""
    from .analysis import ModeShape, SpectrumRecord
    raw = json.loads(Path(path).read_text())
    raw["default"] = [SpectrumRecord(**{**r, "mode": ModeShape(**r["mode"]) if r.get("mode") else None})
                      for r in raw["default"]]
    return StabilityReport(**raw)
