"""Numbers out of the experiments: markdown tables, a JSON summary and CSV time series.

Each ``*_report`` function takes an experiment's result and an output folder, writes the CSV
files of its time series there, and returns ``(markdown, summary)``: a markdown section and a
JSON-ready dict holding every number the section shows (and more).
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

from ..atomic import replacing, write_text
from .hip_load import PHASES, HipLoad, variance_reduction
from .knee_load import KneeLoad
from .push import PushResult
from .startup import Startup
from .table1 import CASES, ESTIMATORS, PAPER, VAR_UNIT, Table1, paper_headline


def _num(x, fmt: str = "{:.3f}") -> str:
    """Format a number; NaN (not measured: e.g. after a fall) as "n/a"."""
    return "n/a" if x is None or (isinstance(x, float) and not math.isfinite(x)) else fmt.format(x)


def _fell(t) -> str:
    """A fall time, s, or "no" when the robot stood throughout (NaN)."""
    return "no" if not math.isfinite(t) else f"{t:.2f}"


def _jsonable(x):
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, (np.floating, float)):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    return x


def write_json(path: Path, obj) -> Path:
    """Write ``obj`` as JSON (numpy arrays as lists, NaN/inf as null)."""
    return write_text(path, json.dumps(_jsonable(obj), indent=1))


def write_csv(path: Path, columns: dict[str, np.ndarray]) -> Path:
    """Write equal-length 1-D columns as a CSV with a header row."""
    names = list(columns)
    rows = zip(*(np.asarray(columns[n]) for n in names), strict=True)
    with replacing(Path(path)) as tmp, open(tmp, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(names)
        for row in rows:
            w.writerow([f"{v:.9g}" for v in row])
    return Path(path)


def _table(header: list[str], rows: list[list[str]]) -> str:
    """A markdown table; a ``|`` inside a cell (absolute values) is escaped."""
    cell = (lambda c: str(c).replace("|", "\\|"))
    lines = ["| " + " | ".join(map(cell, header)) + " |", "| " + " | ".join("---" for _ in header) + " |"]
    lines += ["| " + " | ".join(map(cell, r)) + " |" for r in rows]
    return "\n".join(lines)


# ------------------------------------------------------------------------------- Table I
def table1_report(res: Table1, out: Path) -> tuple[str, dict]:
    cols = ["actual"] + [e for e in ESTIMATORS if e in res.stats["baseline"]]
    header = ["sensor error"] + [f"{c} {k}" for c in cols for k in ("mean", "var ×1e-5")]
    rows = []
    for case in CASES:
        row = [case]
        for c in cols:
            s = res.stats[case][c]
            spread = case == "noise" and len(res.seeds) > 1
            m = f"{s['mean']:.3f}" + (f" ± {s['mean_spread']:.3f}" if spread else "")
            v = f"{s['var'] / VAR_UNIT:.4g}" + (f" ± {s['var_spread'] / VAR_UNIT:.2g}" if spread else "")
            row += [m, v]
        rows.append(row)
    paper_rows = [[case] + [f"{v:g}" for v in vals] for case, vals in PAPER.items()]
    h, ph = res.headline, paper_headline()
    head_rows = [
        ["baseline: |direct − actual| / |actual|", f"{100 * h['baseline_direct_rel_err']:.2g} %",
         f"{100 * ph['baseline_direct_rel_err']:.2g} %"],
        ["baseline: |prop − actual| / |actual|", f"{100 * h['baseline_prop_rel_err']:.2g} %",
         f"{100 * ph['baseline_prop_rel_err']:.2g} %"],
        ["noise: variance reduction 1 − var_p / var_s",
         f"{100 * h['noise_var_reduction']:.1f} ± {100 * h['noise_var_reduction_spread']:.1f} %",
         f"{100 * ph['noise_var_reduction']:.1f} %"],
        [f"rotation ({res.rotation_case}, the paper's sign): |prop err| / |direct err|",
         f"{h['rotation_err_ratio']:.3f}", f"{ph['rotation_err_ratio']:.3f}"],
        ["rotation +5°: |prop err| / |direct err|", f"{h['rotation_pos_err_ratio']:.3f}", "—"],
        ["rotation −5°: |prop err| / |direct err|", f"{h['rotation_neg_err_ratio']:.3f}", "—"],
        ["scaling ×1.2 right: |prop err| / |direct err|", f"{h['scaling_err_ratio']:.3f}",
         f"{ph['scaling_err_ratio']:.3f}"],
        ["×1.2 on both sensors: relative change of prop", f"{h['common_scaling_prop_rel_change']:.2g}", "≈ 0 (claimed)"],
        ["×1.2 on both sensors: relative change of direct", f"{h['common_scaling_direct_rel_change']:.3f}", "—"],
    ]
    for key, name in (("blend", "stabilised (proportional_blend)"), ("banded", "v4 default (blend + held direct band)")):
        if f"{key}_noise_var_reduction" in h:
            head_rows += [
                [f"{name}: noise variance reduction vs direct", f"{100 * h[f'{key}_noise_var_reduction']:.1f} %", "—"],
                [f"{name}: rotation |err| / |direct err|", f"{h[f'{key}_rotation_err_ratio']:.3f}", "—"],
                [f"{name}: scaling |err| / |direct err|", f"{h[f'{key}_scaling_err_ratio']:.3f}", "—"],
                [f"{name}: ×1.2 on both sensors, relative change", f"{h[f'{key}_common_scaling_rel_change']:.2g}", "—"],
            ]
    md = "\n\n".join([
        f"### Table I — {res.robot}, right knee `{res.joint}` (N·m; variances ×1e-5 N²·m²; "
        f"noise: mean ± spread over {len(res.seeds)} seeds)",
        _table(header, rows),
        "Paper (HRP-4, Choreonoid): actual mean, var, direct mean, var, proportional mean, var",
        _table(["sensor error", "actual mean", "actual var", "direct mean", "direct var", "prop mean", "prop var"],
               paper_rows),
        _table(["headline", "ours", "paper"], head_rows),
    ])
    write_csv(Path(out) / "table1_noise_series.csv",
              {"t": res.t, **{k: v for k, v in res.series["noise"].items()}})
    summary = {"robot": res.robot, "joint": res.joint, "seeds": list(res.seeds), "stats": res.stats,
               "noise_per_seed": res.per_seed, "headline": res.headline, "paper_headline": ph,
               "rotation_case": res.rotation_case, "paper": PAPER}
    return md, summary


# ---------------------------------------------------------------------------- knee load
def knee_load_report(res: KneeLoad, out: Path, tag: str) -> tuple[str, dict]:
    rows, summary = [], {"robot": res.robot, "K": res.K, "D": res.D, "mass": res.mass, "load_at": res.load_at,
                         "load_bodies": list(res.load_bodies), "t_load": res.t_load, "runs": {}}
    for est, run in res.runs.items():
        rows.append([est, f"{run.deflection_deg[0]:+.3f} / {run.deflection_deg[1]:+.3f}",
                     f"{run.peak_deflection_deg[0]:.3f}", f"{run.load_torque[0]:+.3f}",
                     f"{run.prop_change[0]:+.3f}", f"{run.tilt_change_deg:+.3f}", f"{run.residual_rms:.4f}",
                     f"{run.residual_rms_steady:.4f}",
                     f"{run.rocking['asymmetry_ptp']:.3g}", "yes" if run.fell else "no"])
        summary["runs"][est] = {k: getattr(run, k) for k in (
            "deflection_deg", "peak_deflection_deg", "residual_rms", "residual_rms_steady", "load_torque",
            "prop_change", "tilt_change_deg", "rocking", "fell")}
        write_csv(Path(out) / f"knee_load_{tag}_{est}.csv", {
            "t": run.t, "q_R": run.q[:, 0], "q_L": run.q[:, 1], "tau_imp_R": run.tau_imp[:, 0],
            "tau_p_R": run.tau_p[:, 0], "tau_s_R": run.tau_s[:, 0], "tau_imp_L": run.tau_imp[:, 1],
            "tau_p_L": run.tau_p[:, 1], "tau_s_L": run.tau_s[:, 1]})
    md = "\n\n".join([
        f"### Knee load ({tag}) — {res.robot}: knees K = {res.K:g} N·m/rad, D = {res.D:g} N·m·s/rad, "
        f"{res.mass:g} kg at {', '.join(res.load_bodies)} from t = {res.t_load:g} s",
        _table(["in the loop", f"knee deflection R / L, last {res.steady_s:g} s [deg]", "peak |dq| R [deg]",
                "Δτgc^s R [N·m]", "Δτgc^p R [N·m]", "Δ base tilt [deg]", "RMS τs − (τp + τimp), after load [N·m]",
                f"same, last {res.steady_s:g} s [N·m]", f"foot-load asymmetry p-p, last {res.steady_s:g} s",
                "fell"], rows),
        f"Δ: steady (last {res.steady_s:g} s) minus the second before the load. With proportional in the loop, "
        "τs − (τp + τimp) is the paper's identity (0 when static); with direct in the loop the same "
        "difference is the load torque that τp leaves out.",
    ])
    return md, summary


# ----------------------------------------------------------------------------- hip load
def hip_load_report(res: HipLoad, out: Path) -> tuple[str, dict]:
    header = ["run"] + [f"{p} ({m:g} kg)" for p, m in zip(PHASES, res.phase_mass)] + ["fell at t [s]"]
    rows, summary = [], {"robot": res.robot, "K": res.K, "D": res.D, "hold": res.hold, "ramp": res.ramp,
                         "still_s": res.still_s, "phase_mass": res.phase_mass, "phases": PHASES, "runs": {}}
    for name, run in res.runs.items():
        rows.append([name] + [_num(d, "{:+.3f}") for d in run.deflection_deg[:, 0]] + [_fell(run.fell_at)])
        summary["runs"][name] = {k: getattr(run, k) for k in (
            "in_loop", "faults", "side", "deflection_deg", "var_in_loop", "var_side", "rocking", "fell_at")}
        write_csv(Path(out) / f"hip_load_{name}.csv", {
            "t": run.t, "mass": run.mass, "q_R": run.q[:, 0], "q_L": run.q[:, 1], "tau_imp_R": run.tau_imp[:, 0],
            f"tau_gc_{run.in_loop}_R": run.tau_gc[:, 0], f"tau_gc_{run.side}_R": run.tau_side[:, 0]})
    rock_rows = [[name] + [_num(r, "{:.3g}") for r in run.rocking] for name, run in res.runs.items()]
    parts = [
        f"### Hip load — {res.robot}: hips K = {res.K:g} N·m/rad, D = {res.D:g} N·m·s/rad; loads at "
        f"the elbows, {res.hold:g} s per phase, changes ramped over {res.ramp:g} s except `proportional_step`",
        "Right hip deflection q − q_des [deg], mean over the last "
        f"{res.still_s:g} s of each phase (negative: the hip flexes)",
        _table(header, rows),
        "Foot-load asymmetry peak-to-peak in the same windows (0 still; 2 = the load swings fully "
        "from foot to foot)",
        _table(["run"] + list(PHASES), rock_rows),
    ]
    if "noise" in res.runs:
        run = res.runs["noise"]
        red = variance_reduction(run)
        summary["noise_variance_reduction"] = red
        parts += [
            "Right hip τgc variance in the still windows, noise on both sensors, proportional in the "
            "loop, direct from the same readings (N²·m²)",
            _table(["quantity"] + list(PHASES), [
                ["var τgc^p"] + [_num(v, "{:.4g}") for v in run.var_in_loop],
                ["var τgc^s"] + [_num(v, "{:.4g}") for v in run.var_side],
                ["1 − var_p / var_s"] + [_num(100 * v, "{:.1f} %") for v in red]]),
        ]
    return "\n\n".join(parts), summary


# ------------------------------------------------------------------------------ start-up
def startup_report(res: Startup, out: Path) -> tuple[str, dict]:
    rows, summary = [], {"robot": res.robot, "drop": res.drop, "t_release": res.t_release,
                         "release_s": res.release_s, "t_ramp": res.t_ramp, "ramp_s": res.ramp_s,
                         "duration": res.duration, "late_s": res.late_s, "runs": {}}
    for (g, v), run in res.runs.items():
        rows.append([g, v, _num(run.t_both, "{:.2f}"), f"{run.peak_leg_dev_deg:.2f}", _num(run.late_leg_dev_deg, "{:.3f}"),
                     f"{run.peak_tilt_deg:.2f}", f"{run.base_excursion_mm:.1f}",
                     _num(run.late_rocking['asymmetry_ptp'], "{:.3g}"),
                     _num(100 * run.late_rocking['single_support_fraction'], "{:.0f} %"),
                     f"{run.ankle_gap.max():.1f}", _fell(run.fell_at)])
        summary["runs"][f"{g}/{v}"] = {k: getattr(run, k) for k in (
            "in_loop", "t_touch", "t_both", "peak_leg_dev_deg", "late_leg_dev_deg", "peak_tilt_deg",
            "late_tilt_deg", "base_excursion_mm", "late_rocking", "fell_at")}
        summary["runs"][f"{g}/{v}"]["peak_ankle_gap"] = float(run.ankle_gap.max())
        write_csv(Path(out) / f"startup_{g}_{v}.csv", {
            "t": run.t, "support": run.support, "mass_scale": run.mass_scale, "Fz_R": run.Fz[:, 0],
            "Fz_L": run.Fz[:, 1], "asymmetry": run.asymmetry, "base_x": run.base_pos[:, 0],
            "base_y": run.base_pos[:, 1], "base_z": run.base_pos[:, 2], "tilt": run.tilt,
            "leg_dev_deg": run.leg_dev_deg, "ankle_gap": run.ankle_gap})
    md = "\n\n".join([
        f"### Start-up — {res.robot}: soles {1000 * res.drop:g} mm above the floor, crane lets go over "
        f"{res.t_release:g}–{res.t_release + res.release_s:g} s; ramp 40→100 % over "
        f"{res.t_ramp:g}–{res.t_ramp + res.ramp_s:g} s; {res.duration:g} s runs",
        _table(["gains", "variant", "both feet down [s]", "peak leg |dq| [deg]",
                f"leg |dq| last {res.late_s:g} s [deg]", "peak tilt [deg]", "base excursion [mm]",
                f"asymmetry p-p last {res.late_s:g} s", f"time on one foot, last {res.late_s:g} s",
                "peak ankle |τgc − other| [N·m]", "fell at t [s]"], rows),
        "`ankle |τgc − other|`: largest difference at the ankle joints between the estimate in the "
        "loop and the other estimator (direct ↔ proportional) from the same readings.",
    ])
    return md, summary


# ---------------------------------------------------------------------------------- push
def push_report(res: PushResult, out: Path) -> tuple[str, dict]:
    rows = []
    for est in res.asymmetry_ptp:
        for i, f in enumerate(res.forces):
            rows.append([est, f"{f:g}", f"{f * res.duration:g}", _num(res.asymmetry_ptp[est][i], "{:.3g}"),
                         _num(100 * res.single_support[est][i], "{:.0f} %"), _fell(res.fell_at[est][i])])
    md = "\n\n".join([
        f"### Lateral push — {res.robot}: stiff gains everywhere, push at t = {res.t_push:g} s for "
        f"{res.duration:g} s, {res.run_s:g} s runs, numbers over the last {res.late_s:g} s",
        _table(["in the loop", "force [N]", "impulse [N·s]", "asymmetry p-p", "time on one foot", "fell at t [s]"],
               rows),
    ])
    summary = {"robot": res.robot, "forces": res.forces, "t_push": res.t_push, "duration": res.duration,
               "run_s": res.run_s, "late_s": res.late_s, "asymmetry_ptp": res.asymmetry_ptp,
               "single_support": res.single_support, "fell_at": res.fell_at}
    return md, summary
