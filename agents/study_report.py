"""The report of a backbone x policy study (:mod:`agents.study`): a markdown file and its figures.

From the trials' scores (as reported to Tune): per (backbone, suite) the fall rate, mean return
and posture RMS (rad) of the policy and of the backbone alone, mean ± standard error over the
training seeds (s.e. = std (ddof 1) / sqrt(seeds); the backbone alone is deterministic given the
paired episode seeds, so its s.e. is 0); the episodes the policy made fall that the backbone
alone survived; learning curves (fall rate on the curve suite vs env steps, mean ± s.e. over
seeds per backbone, ``<stem>_curves.png``); a bar chart per suite (``<stem>_<suite>.png``); and
a conclusion written from the numbers. Every file is written atomically.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

import numpy as np

from propgc_env.atomic import replacing, write_text

METRICS = (("fall_rate", "falls", "{:.0%}"), ("mean_return", "return", "{:.1f}"),
           ("posture_rms", "posture RMS (rad)", "{:.4f}"))
"""(score key, column name, format of the mean and the s.e.)."""

PROPORTIONAL = ("proportional_blend", "proportional")
"""The proportional backbones, the stabilised one first."""


def mean_se(values: Sequence[float]) -> tuple[float, float]:
    """Mean and standard error (nan with one value)."""
    v = np.asarray([x for x in values if x is not None], dtype=float)
    if v.size == 0:
        return float("nan"), float("nan")
    return float(v.mean()), float(v.std(ddof=1) / np.sqrt(v.size)) if v.size > 1 else float("nan")


def cell(results: list[dict[str, Any]], backbone: str, suite: str, arm: str, key: str) -> tuple[float, float]:
    return mean_se([r["suites"][suite][arm][key] for r in results if r["backbone"] == backbone])


def _fmt(fmt: str, m: float, se: float) -> str:
    if np.isnan(m):
        return "n/a"
    return fmt.format(m) + ("" if np.isnan(se) else " ± " + fmt.format(se))


def _backbones(results: list[dict[str, Any]]) -> list[str]:
    return list(dict.fromkeys(r["backbone"] for r in results))


def table(results: list[dict[str, Any]], suites: Sequence[str]) -> str:
    lines = ["| backbone | suite | policy falls | backbone falls | policy return | backbone return "
             "| policy posture RMS (rad) | backbone posture RMS (rad) | fell, backbone alone did not |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for b in _backbones(results):
        for s in suites:
            row = [b, s]
            for key, _, fmt in METRICS:
                row += [_fmt(fmt, *cell(results, b, s, "policy", key)), _fmt(fmt, *cell(results, b, s, "backbone", key))]
            worse = [sum(p and not z for p, z in zip(r["suites"][s]["policy"]["falls"], r["suites"][s]["backbone"]["falls"]))
                     for r in results if r["backbone"] == b]
            row.append(" / ".join(str(w) for w in worse))
            lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def _pyplot():
    """matplotlib.pyplot on the Agg backend (files only, no display)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> Path:
    """Write ``fig`` as a PNG at ``path`` atomically, close it, return ``path``."""
    fig.tight_layout()
    with replacing(path) as tmp:
        fig.savefig(tmp, format="png", dpi=110)
    _pyplot().close(fig)
    return path


def _curves(results: list[dict[str, Any]], backbone: str) -> tuple[np.ndarray, np.ndarray] | None:
    """``backbone``'s periodic evaluations: the steps and the fall rates, (seeds, points), cut to
    the shortest curve; None without one."""
    curves = [r["curve"] for r in results if r["backbone"] == backbone and r["curve"]["timesteps"]]
    if not curves:
        return None
    n = min(len(c["timesteps"]) for c in curves)
    return np.asarray(curves[0]["timesteps"][:n]), np.asarray([c["fall_rate"][:n] for c in curves], dtype=float)


def curve_flatness(results: list[dict[str, Any]]) -> str:
    """Per backbone, whether its learning curve is flat over its last quarter (issue 19's budget
    criterion): the fall rate at the first and the last periodic evaluation of the last quarter of
    the steps (mean ± s.e. over seeds), their difference, and "flat" when the difference is within
    twice its s.e. (the s.e. of the per-seed differences; n/a with one seed). A backbone whose last
    quarter holds fewer than two evaluations is left out."""
    lines = ["| backbone | seeds | steps | fall rate at the start of the last quarter | at the end | difference | flat |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for b in _backbones(results):
        got = _curves(results, b)
        if got is None:
            continue
        steps, falls = got
        first = int(np.searchsorted(steps, 0.75 * steps[-1]))
        if first >= len(steps) - 1:
            continue
        start, end = mean_se(falls[:, first]), mean_se(falls[:, -1])
        diff = mean_se(falls[:, -1] - falls[:, first])
        flat = "n/a" if np.isnan(diff[1]) else ("yes" if abs(diff[0]) <= 2 * diff[1] else "no")
        lines.append(f"| {b} | {len(falls)} | {steps[first]:.0f} to {steps[-1]:.0f} | {_fmt('{:.2f}', *start)} "
                     f"| {_fmt('{:.2f}', *end)} | {diff[0]:+.2f}{'' if np.isnan(diff[1]) else f' ± {diff[1]:.2f}'} | {flat} |")
    return "\n".join(lines)


def plot_curves(results: list[dict[str, Any]], curve_suite: str, path: Path) -> Path:
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6, 4))
    for b in _backbones(results):
        got = _curves(results, b)
        if got is None:
            continue
        steps, falls = got
        m = falls.mean(axis=0)
        se = falls.std(axis=0, ddof=1) / np.sqrt(len(falls)) if len(falls) > 1 else np.zeros(len(steps))
        ax.plot(steps, m, marker="o", label=f"{b} ({len(falls)} seeds)")
        ax.fill_between(steps, m - se, m + se, alpha=0.2)
    ax.set_xlabel("env steps")
    ax.set_ylabel(f"fall rate on {curve_suite}")
    ax.set_ylim(-0.02, 1.02)
    ax.legend(fontsize=8)
    ax.set_title("learning curves (mean ± s.e. over seeds)")
    return _save(fig, path)


def plot_suite(results: list[dict[str, Any]], suite: str, path: Path) -> Path:
    plt = _pyplot()
    bbs = _backbones(results)
    x = np.arange(len(bbs))
    fig, ax = plt.subplots(figsize=(1.4 * len(bbs) + 2, 3.5))
    for k, (arm, label) in enumerate((("policy", "backbone + policy"), ("backbone", "backbone alone"))):
        ms = [cell(results, b, suite, arm, "fall_rate") for b in bbs]
        ax.bar(x + (k - 0.5) * 0.38, [m for m, _ in ms], 0.38, yerr=[0 if np.isnan(s) else s for _, s in ms],
               capsize=3, label=label)
    ax.set_xticks(x, bbs, rotation=20, fontsize=8)
    ax.set_ylabel("fall rate")
    ax.set_ylim(0, 1.05)
    ax.set_title(f"{suite}: falls (mean ± s.e. over seeds)")
    ax.legend(fontsize=8)
    return _save(fig, path)


def _rank(results: list[dict[str, Any]], suite: str) -> list[tuple[str, float, float, float]]:
    """Backbones by the policy's fall rate on ``suite`` (then by higher return): (name, falls, s.e., return)."""
    rows = []
    for b in _backbones(results):
        f, se = cell(results, b, suite, "policy", "fall_rate")
        rows.append((b, f, se, cell(results, b, suite, "policy", "mean_return")[0]))
    return sorted(rows, key=lambda r: (r[1], -r[3]))


def _versus(results, suite: str, a: str, b: str) -> str:
    """One sentence comparing backbone ``a`` + policy with ``b`` + policy on ``suite``."""
    fa, sa = cell(results, a, suite, "policy", "fall_rate")
    fb, sb = cell(results, b, suite, "policy", "fall_rate")
    ra, rb = cell(results, a, suite, "policy", "mean_return")[0], cell(results, b, suite, "policy", "mean_return")[0]
    noise = np.hypot(np.nan_to_num(sa), np.nan_to_num(sb))
    if fa == fb:
        verdict = "the same fall rate; by return " + ("the first is ahead" if ra > rb
                                                      else "the second is ahead" if rb > ra else "they tie")
    elif abs(fa - fb) > 2 * noise and noise > 0:
        verdict = ("fewer" if fa < fb else "more") + " falls, by more than twice the combined s.e."
    else:
        verdict = ("fewer" if fa < fb else "more") + " falls, but within twice the combined s.e. (not a clear difference)"
    return (f"on `{suite}`, {a} + policy falls in {_fmt('{:.0%}', fa, sa)} of episodes against {_fmt('{:.0%}', fb, sb)} "
            f"for {b} + policy: {verdict}")


def conclusion(results: list[dict[str, Any]], suites: Sequence[str]) -> str:
    bbs = _backbones(results)
    seeds = sorted({r["seed"] for r in results})
    prop = next((p for p in PROPORTIONAL if p in bbs), None)
    out = []
    for suite, what in (("faults", "Under sensor faults"), ("loads", "Under loads")):
        if suite not in suites:
            out.append(f"{what}: suite `{suite}` was not evaluated.")
            continue
        ranked = _rank(results, suite)
        best = ranked[0]
        if all(r[1] == 0 for r in ranked):
            by_return = sorted(ranked, key=lambda r: -r[3])
            out.append(f"{what}: no backbone + policy falls on `{suite}`, so the suite does not separate them by "
                       f"falls; by return: {', '.join(f'{r[0]} {r[3]:.0f}' for r in by_return)}.")
            continue
        text = f"{what}, the best backbone + policy is {best[0]} ({_fmt('{:.0%}', best[1], best[2])} falls)"
        if prop and "direct" in bbs:
            text += "; " + _versus(results, suite, prop, "direct")
        out.append(text + ".")
    if "none" in bbs:
        parts = []
        for s in suites:
            best = next((r for r in _rank(results, s) if r[0] != "none"), None)
            if best is not None:
                parts.append(_versus(results, s, best[0], "none"))
        out.append("Against a policy on plain PD (`none`): " + "; ".join(parts) + ".")
        if prop:
            out.append("The proportional backbone against plain PD: "
                       + "; ".join(_versus(results, s, prop, "none") for s in suites if s in ("faults", "loads", "hard"))
                       + ".")
    else:
        out.append("No policy on plain PD (`none`) was trained in this study.")
    calm = [(b, su) for b in bbs for su in suites if cell(results, b, su, "backbone", "fall_rate")[0] == 0]
    lower = [(b, su) for b, su in calm
             if cell(results, b, su, "policy", "mean_return")[0] < cell(results, b, su, "backbone", "mean_return")[0]]
    if calm:
        out.append(f"Where the backbone alone never falls ({len(calm)} backbone x suite cells), the policy's return is "
                   f"below the backbone alone's in {len(lower)}: what a residual policy costs where it is not needed.")
    out.append(f"Seeds {seeds}; every cell trained for the same budget; the evaluation episodes are paired "
               "(the same draws for every backbone, seed and arm) and were not used for training or tuning.")
    return "\n\n".join(out)


TARGETS = {"falls": 0.05, "posture_ratio": 0.5, "worse": 0}
"""Issue 11's policy targets on ``hard``, per seed: falls <= 5 %, posture RMS <= 0.5 x the
backbone alone's, and no episode that falls where the backbone alone stands."""

KL_TARGET, CLIP_TARGET = 0.05, 0.3
"""Sane PPO updates: approx_kl mostly below 0.05, clip fraction below 0.3."""


def targets_suite(study) -> str | None:
    """The suite the policy targets are checked on: ``hard``, else the curve suite, if the study
    scores it; None otherwise."""
    return next((s for s in ("hard", study.curve_suite) if s in study.suites), None)


def targets(results: list[dict[str, Any]], suite: str = "hard") -> str:
    """Per backbone and seed on ``suite``: the policy's falls, its posture RMS over the backbone
    alone's, the episodes it made fall, and whether each target is met."""
    lines = [f"| backbone | seed | falls (target <= {TARGETS['falls']:.0%}) | posture RMS / backbone alone's "
             f"(target <= {TARGETS['posture_ratio']:g}) | fell, backbone alone did not (target 0) | all met |",
             "| --- | --- | --- | --- | --- | --- |"]
    for r in results:
        sc = r["suites"].get(suite)
        if sc is None:
            continue
        pol, bb = sc["policy"], sc["backbone"]
        ratio = pol["posture_rms"] / bb["posture_rms"] if bb["posture_rms"] else float("nan")
        worse = sum(p and not z for p, z in zip(pol["falls"], bb["falls"]))
        met = pol["fall_rate"] <= TARGETS["falls"] and ratio <= TARGETS["posture_ratio"] and worse <= TARGETS["worse"]
        lines.append(f"| {r['backbone']} | {r['seed']} | {pol['fall_rate']:.0%} | {ratio:.2f} | {worse} | "
                     f"{'yes' if met else 'no'} |")
    return "\n".join(lines)


SMOOTH_TARGETS = {"chatter": 0.03, "high_freq_power": 0.20, "calm_return": 0.99, "loads_posture": 0.5,
                  "faults_posture": 0.7, "hard_falls": 0.5, "reach_push": 0.6, "reach_falls": 0.02}
"""Issue 19's targets: chatter (mean |a_t - a_{t-1}|) at most 0.03 and under 20 % of the action power
above 5 Hz on every suite; ``default`` and ``faults`` return at least 99 % of the backbone alone's;
posture RMS at most 0.5 x the backbone alone's on ``loads`` and 0.7 x on ``faults``, with no more
falls than it on both; on ``hard`` at most half its falls, no episode lost that it survives, and at
most 2 % falls among the episodes whose strongest push is below 0.6 of the capture bound."""


def smooth_targets(results: list[dict[str, Any]], suites: Sequence[str], capture: Sequence[float] | None = None,
                   hard_loads: Sequence[float] | None = None) -> str:
    """Per trial, issue 19's targets (:data:`SMOOTH_TARGETS`) on the suites the study scored, each
    figure with whether it is met; criteria on a suite the study did not score are left out.
    ``capture`` (per ``hard`` episode, its strongest push's capture ratio) adds the within-reach
    criterion; ``hard_loads`` (per ``hard`` episode, its load ratio) adds beside it, as information,
    the same count without the episodes whose load reaches :data:`LOAD_EDGE` of the margin."""
    t = SMOOTH_TARGETS
    head = ["backbone", "seed", f"chatter, worst suite (<= {t['chatter']:g})",
            f"power above 5 Hz, worst suite (< {t['high_freq_power']:.0%})"]
    have = set(suites)
    sized = any(r["suites"][s]["policy"].get("high_freq_rms") is not None for r in results for s in suites)
    if sized:                                    # not a target: the size of that motion (studies since it is scored)
        head += ["RMS above 5 Hz, worst suite (action units)"]
    head += [f"{s} return / alone's (>= {t['calm_return']:g})" for s in ("default", "faults") if s in have]
    head += [f"{s} posture / alone's (<= {t[s + '_posture']:g}), falls vs alone" for s in ("loads", "faults") if s in have]
    reach = light = None
    if "hard" in have:
        head += [f"hard falls vs alone (<= {t['hard_falls']:g} x), fell where alone stood (0)"]
        if capture is not None:
            reach, light = _reach_masks(capture, hard_loads)
            head += [f"hard falls, push < {t['reach_push']:g} of the bound (<= {t['reach_falls']:.0%})"]
            if light is not None:
                head += [f"the same without loads past {LOAD_EDGE:g} of the margin (not a target)"]
    lines = ["| " + " | ".join(head) + " | all met |", "|" + " --- |" * (len(head) + 1)]

    def mark(value: str, ok: bool) -> str:
        return f"{value} {'yes' if ok else 'no'}"

    for r in results:
        sc, cells, met = r["suites"], [r["backbone"], str(r["seed"])], []
        chatter = [sc[s]["policy"].get("chatter") for s in suites if sc[s]["policy"].get("chatter") is not None]
        hf = [sc[s]["policy"].get("high_freq_power") for s in suites if sc[s]["policy"].get("high_freq_power") is not None]
        for values, key, ok, fmt in ((chatter, "chatter", lambda v: v <= t["chatter"], "{:.3f}"),
                                     (hf, "high_freq_power", lambda v: v < t["high_freq_power"], "{:.0%}")):
            worst = max(values) if values else float("nan")
            met.append(bool(values) and ok(worst))
            cells.append(mark(fmt.format(worst), met[-1]))
        if sized:
            size = [sc[s]["policy"].get("high_freq_rms") for s in suites if sc[s]["policy"].get("high_freq_rms") is not None]
            cells.append(f"{max(size):.4f}" if size else "n/a")
        for s in ("default", "faults"):
            if s in have:
                ratio = sc[s]["policy"]["mean_return"] / sc[s]["backbone"]["mean_return"]
                met.append(ratio >= t["calm_return"])
                cells.append(mark(f"{ratio:.3f}", met[-1]))
        for s in ("loads", "faults"):
            if s in have:
                pol, bb = sc[s]["policy"], sc[s]["backbone"]
                ratio = pol["posture_rms"] / bb["posture_rms"]
                met.append(ratio <= t[s + "_posture"] and pol["fall_rate"] <= bb["fall_rate"])
                cells.append(mark(f"x{ratio:.2f}, {pol['fall_rate']:.0%} vs {bb['fall_rate']:.0%}", met[-1]))
        if "hard" in have:
            hard_cells, hard_met = _hard_targets(sc["hard"], reach, light)
            cells += hard_cells
            met += hard_met
        lines.append("| " + " | ".join(cells) + f" | {'yes' if all(met) else 'no'} |")
    return "\n".join(lines)


CAPTURE_BINS = (0.25, 0.5, 0.75, 1.0)
"""Edges of the capture-ratio bins of :func:`capture_table` (1: the capture-point bound)."""


CAPTURE_LABELS = ("no push", *(f"{lo:g}-{hi:g}" for lo, hi in zip((0.0, *CAPTURE_BINS), CAPTURE_BINS)),
                  f">= {CAPTURE_BINS[-1]:g}")
"""The bins' labels, in order: ratio 0, then [lo, hi) between the edges, then the last edge and up."""


def _fell_fractions(results: list[dict[str, Any]], suite: str) -> tuple[np.ndarray, np.ndarray]:
    """Per episode of ``suite``: the fraction of trials whose policy fell, and of backbones alone
    (one per backbone: deterministic given the paired seeds) that fell."""
    pol = np.array([r["suites"][suite]["policy"]["falls"] for r in results], dtype=float)
    first = {r["backbone"]: r for r in results}
    alone = np.array([r["suites"][suite]["backbone"]["falls"] for r in first.values()], dtype=float)
    return pol.mean(axis=0), alone.mean(axis=0)


def capture_table(results: list[dict[str, Any]], suite: str, ratios: Sequence[float]) -> str:
    """Falls of ``suite``'s episodes binned by their strongest push's capture ratio (``ratios``,
    one per episode, :func:`propgc_env.experiments.suites.capture_ratios`): episodes per bin and
    the share of (trial, episode) pairs that fell, policies and backbones alone."""
    pol, alone = _fell_fractions(results, suite)
    r = np.asarray(ratios, dtype=float)
    if r.shape != pol.shape or np.isnan(r).any() or (r < 0).any():
        raise ValueError(f"ratios: one per episode of {suite!r} ({len(pol)}), each >= 0 (inf allowed), got {list(ratios)!r}")
    bins = np.where(r == 0.0, 0, 1 + np.searchsorted(CAPTURE_BINS, r, side="right"))
    lines = ["| strongest push / capture bound | episodes | policy falls (all trials) "
             "| backbone-alone falls (all backbones) |",
             "| --- | --- | --- | --- |"]
    for i, label in enumerate(CAPTURE_LABELS):
        k = bins == i
        if k.any():
            lines.append(f"| {label} | {int(k.sum())} | {pol[k].mean():.0%} | {alone[k].mean():.0%} |")
    return "\n".join(lines)


def plot_capture(results: list[dict[str, Any]], suite: str, ratios: Sequence[float], path: Path) -> Path:
    """Per episode of ``suite``: the share of policies and of backbones alone that fell, against
    the strongest push's capture ratio."""
    plt = _pyplot()
    pol, alone = _fell_fractions(results, suite)
    r = np.asarray(ratios, dtype=float)
    fig, ax = plt.subplots(figsize=(6, 3.8))
    ax.scatter(r, pol, s=30, label=f"policies ({len(results)} trials)")
    ax.scatter(r, alone, s=60, facecolors="none", edgecolors="C3", label="backbones alone")
    ax.axvline(1.0, color="k", lw=0.8, ls="--")
    ax.set_xlabel("strongest push / capture-point bound (0: no push)")
    ax.set_ylabel("share that fell")
    ax.set_ylim(-0.05, 1.05)
    ax.set_title(f"{suite}: falls per episode against the push's capture ratio")
    ax.legend(fontsize=8)
    return _save(fig, path)


def _reach_masks(capture: Sequence[float], hard_loads: Sequence[float] | None) -> tuple[np.ndarray, np.ndarray | None]:
    """Per ``hard`` episode, checked: within reach (push ratio below ``SMOOTH_TARGETS["reach_push"]``)
    and, with ``hard_loads``, within reach with no load at :data:`LOAD_EDGE` of the margin or past it."""
    push = np.asarray(capture, dtype=float)
    if push.ndim != 1 or np.isnan(push).any() or (push < 0).any():
        raise ValueError(f"capture: one ratio per hard episode, each >= 0 (inf allowed), got {list(capture)!r}")
    reach = push < SMOOTH_TARGETS["reach_push"]
    if hard_loads is None:
        return reach, None
    load = np.asarray(hard_loads, dtype=float)
    if load.shape != push.shape or not np.isfinite(load).all() or (load < 0).any():
        raise ValueError(f"hard_loads: one finite ratio >= 0 per hard episode ({push.size}), got {list(hard_loads)!r}")
    return reach, reach & (load < LOAD_EDGE)


def _hard_targets(hard: dict[str, Any], reach: np.ndarray | None, light: np.ndarray | None
                  ) -> tuple[list[str], list[bool]]:
    """:func:`smooth_targets`' ``hard`` cells of one trial (its scores ``hard``) and whether each
    target is met: falls against the backbone alone's; with ``reach`` (bool per episode) the falls
    among those episodes; with ``light`` the same among those, as information (no target)."""
    t = SMOOTH_TARGETS
    pol, bb = hard["policy"], hard["backbone"]
    worse = sum(p and not z for p, z in zip(pol["falls"], bb["falls"]))
    met = [pol["fall_rate"] <= t["hard_falls"] * bb["fall_rate"] and worse == 0]
    cells = [f"{pol['fall_rate']:.0%} vs {bb['fall_rate']:.0%}, {worse} {'yes' if met[-1] else 'no'}"]
    if reach is not None:
        falls = np.asarray(pol["falls"], dtype=bool)
        if reach.shape != falls.shape:
            raise ValueError(f"capture: one ratio per hard episode ({falls.size}), got {reach.size}")
        share = falls[reach].mean() if reach.any() else 0.0
        met.append(bool(share <= t["reach_falls"]))
        cells.append(f"{falls[reach].sum()} of {reach.sum()} ({share:.0%}) {'yes' if met[-1] else 'no'}")
        if light is not None:
            cells.append(f"{falls[light].sum()} of {light.sum()} ({falls[light].mean() if light.any() else 0.0:.0%})")
    return cells, met


LOAD_EDGE = 0.5
"""The load ratio (:func:`propgc_env.experiments.suites.load_ratios`) that splits :func:`load_table`'s
episodes: past it the backbone alone fell in 35 of 35 episodes of `hard` and `loads` (issue 19,
evaluation and validation seeds), below it in 7 of 92."""


def load_table(results: list[dict[str, Any]], suite: str, ratios: Sequence[float]) -> str:
    """Falls of ``suite``'s episodes split by their heaviest load's static COM shift over the
    support margin (``ratios``, one per episode: no load, below :data:`LOAD_EDGE`, at or past it),
    per backbone: the policy's fall rate in each group (mean ± s.e. over seeds) and the backbone
    alone's."""
    r = np.asarray(ratios, dtype=float)
    n = len(results[0]["suites"][suite]["policy"]["falls"])
    if r.shape != (n,) or not np.isfinite(r).all() or (r < 0).any():
        raise ValueError(f"ratios: one per episode of {suite!r} ({n}), each finite and >= 0, got {list(ratios)!r}")
    groups = [("no load", r == 0.0), (f"load below {LOAD_EDGE:g} of the margin", (r > 0.0) & (r < LOAD_EDGE)),
              (f"load at {LOAD_EDGE:g} of the margin or past it", r >= LOAD_EDGE)]
    groups = [(label, k) for label, k in groups if k.any()]
    lines = ["| backbone | " + " | ".join(f"{label} ({int(k.sum())} episodes): policy; alone" for label, k in groups) + " |",
             "| --- | " + " | ".join("---" for _ in groups) + " |"]
    for b in _backbones(results):
        mine = [x for x in results if x["backbone"] == b]
        cells = []
        for _, k in groups:
            pol = mean_se([float(np.mean(np.asarray(x["suites"][suite]["policy"]["falls"], dtype=float)[k])) for x in mine])
            alone = float(np.mean(np.asarray(mine[0]["suites"][suite]["backbone"]["falls"], dtype=float)[k]))
            cells.append(f"{_fmt('{:.0%}', *pol)}; {alone:.0%}")
        lines.append(f"| {b} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _progress(run_dir: Path) -> dict[str, np.ndarray]:
    """The training log's ``train/approx_kl`` and ``train/clip_fraction`` (one value per update)."""
    import csv

    path = run_dir / "progress.csv"
    cols: dict[str, list[float]] = {"train/approx_kl": [], "train/clip_fraction": []}
    if not path.is_file():
        return {k: np.array([]) for k in cols}
    with path.open(newline="") as f:
        for row in csv.DictReader(f):
            for k in cols:
                if row.get(k) not in (None, ""):
                    cols[k].append(float(row[k]))
    return {k: np.asarray(v) for k, v in cols.items()}


def update_health(results: list[dict[str, Any]], runs_dir: Path | Sequence[Path]) -> str:
    """Per backbone (all seeds' updates together): approx_kl and clip fraction, median and the
    share of updates under the targets; and the training throughput. Each trial's run folder is
    the first ``runs_dir / name`` that exists (``runs_dir`` one folder or several)."""
    dirs = [Path(runs_dir)] if isinstance(runs_dir, (str, Path)) else [Path(d) for d in runs_dir]

    def run_of(name: str) -> Path:
        return next((d / name for d in dirs if (d / name).is_dir()), dirs[0] / name)

    lines = [f"| backbone | updates | approx_kl median | share < {KL_TARGET:g} | clip fraction median | "
             f"share < {CLIP_TARGET:g} | training steps/s (per trial) |", "| --- | --- | --- | --- | --- | --- | --- |"]
    for b in _backbones(results):
        logs = [_progress(run_of(r["name"])) for r in results if r["backbone"] == b]
        kl = np.concatenate([g["train/approx_kl"] for g in logs])
        clip = np.concatenate([g["train/clip_fraction"] for g in logs])
        fps = [r["steps_per_s"] for r in results if r["backbone"] == b and r.get("steps_per_s")]
        if kl.size == 0:
            lines.append(f"| {b} | 0 | n/a | n/a | n/a | n/a | n/a |")
            continue
        lines.append(f"| {b} | {kl.size} | {np.median(kl):.4f} | {np.mean(kl < KL_TARGET):.0%} | "
                     f"{np.median(clip):.3f} | {np.mean(clip < CLIP_TARGET):.0%} | "
                     f"{', '.join(f'{x:.0f}' for x in fps)} |")
    return "\n".join(lines)


def write_report(study, results: list[dict[str, Any]], path: Path, runs_dir: Path | Sequence[Path] | None = None,
                 capture: Sequence[float] | None = None, loads: dict[str, Sequence[float]] | None = None,
                 reproduce: str | None = None, missing: Sequence[str] = ()) -> Path:
    """Write the markdown report and its figures (beside it, named after its stem); returns the
    path. ``runs_dir``: the study's trial run folders (OUT/runs; several for combined studies),
    for the PPO update statistics (left out when None or for another algorithm). ``capture``: per
    episode of the targets' suite, its strongest push's capture ratio (the falls-against-the-bound
    section; left out when None). ``loads``: per suite that hangs loads, per episode its heaviest
    load's ratio to the support margin (the falls-against-the-load section, :func:`load_table`;
    left out when None or empty). ``reproduce``: the command that wrote it, when it is not
    ``agents.study`` on one study file. ``missing``: trials left out because they had not finished
    (named under the introduction: the report is then an interim one)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    suites = list(study.suites)
    results = sorted(results, key=lambda r: (study.backbones.index(r["backbone"]), r["seed"]))
    curves = plot_curves(results, study.curve_suite, path.with_name(f"{path.stem}_curves.png"))
    bars = [plot_suite(results, s, path.with_name(f"{path.stem}_{s}.png")) for s in suites]
    steps = sorted({r["n_timesteps"] for r in results if r["n_timesteps"] is not None})
    wall = [r["wall_time_s"] for r in results if r["wall_time_s"] is not None]
    wall_text = f"Training wall time per trial: {min(wall):.0f}-{max(wall):.0f} s. " if wall else ""
    commits = sorted({str(r["git_commit"]) for r in results})
    baseline = f", env kwargs {study.baseline_env_kwargs}" if study.baseline_env_kwargs else ""
    lines = [
        f"# The backbone x policy study: `{study.name}`", "",
        f"{study.algo.upper()} residual policies on `{study.env_id}` {study.env_kwargs or ''}, trained on the "
        f"`{study.train_scenario}` scenario for {', '.join(map(str, steps))} env steps per cell; backbones "
        f"{', '.join(f'`{b}`' for b in _backbones(results))} x seeds {sorted({r['seed'] for r in results})}. "
        f"Each policy and each backbone alone (zero action{baseline}) is scored on {study.episodes} deterministic episodes "
        f"per suite, episode i of every cell reset with seed {study.eval_seed} + i. Mean ± s.e. over seeds. "
        f"{wall_text}Commits: {', '.join(commits)}.",
        "", f"Reproduce: `{reproduce}` (from the studies' folders)." if reproduce else
        "Reproduce: `python -m agents.study <study file>` (configs/studies/); the trials run on Ray Tune.", "",
        *([f"**Interim report**: {len(missing)} trials had not finished and are left out: "
           f"{', '.join(f'`{m}`' for m in missing)}.", ""] if missing else []),
        "## Results", "", table(results, suites), "",
        "The last column counts, per seed, the episodes in which the policy fell and the backbone alone did not.", "",
        "## Learning curves", "",
        f"Fall rate of the periodic evaluations ({study.curve_episodes} episodes on `{study.curve_suite}` every "
        f"{study.eval_freq} steps; a fall is an episode shorter than the time limit).", "",
        f"![learning curves]({curves.name})", "",
        "Flat over the last quarter of the steps (issue 19's budget criterion; the difference within twice "
        "its s.e. over seeds):", "", curve_flatness(results), "",
        "## Falls per suite", "", *[f"![{s}]({b.name})" for s, b in zip(suites, bars)], "",
        "## Conclusion", "", conclusion(results, suites), "",
    ]
    suite = targets_suite(study)
    if suite is not None:
        lines += ["## Policy targets", "", f"On `{suite}`, per trial (issue 11: every seed of the best backbone "
                  "should meet all three):", "", targets(results, suite), ""]
    if any(r["suites"][s]["policy"].get("chatter") is not None for r in results for s in suites):
        lines += ["## Smoothness and posture targets", "", "Per trial, issue 19's targets (each figure with whether "
                  "it is met; chatter is the policy's mean |a_t - a_{t-1}| in action units, agents.smoothness):", "",
                  smooth_targets(results, suites, capture if suite == "hard" else None,
                                 (loads or {}).get("hard") if suite == "hard" else None), ""]
    if suite is not None and capture is not None:
        fig = plot_capture(results, suite, capture, path.with_name(f"{path.stem}_capture.png"))
        lines += ["## Falls against the push capture bound", "",
                  f"Each `{suite}` episode's strongest push as a fraction of the capture-point bound "
                  "(`propgc_env.capture`: the linear inverted pendulum's capture point reaching the support "
                  "polygon's edge; 1 = a push no ankle strategy stops without a step, under the bound's "
                  "optimistic assumptions: an instantaneous push, the centre of pressure at the edge at once, "
                  "no rotation from the push's height), against the share of trials that fell in that episode:",
                  "", capture_table(results, suite, capture), "", f"![capture]({fig.name})", ""]
    if loads:
        lines += ["## Falls against the load's margin", "",
                  "Each episode's heaviest load step as the static shift it gives the COM's ground projection "
                  "over the distance to the support edge along it (`propgc_env.capture.load_shift_ratio`: the "
                  "lever rule on the robot as reset, the load at its bodies' COMs; the compliant joints' yield "
                  "and the transient of a load hung at once come on top), split at "
                  f"{LOAD_EDGE:g} (`agents.study_report.LOAD_EDGE`); the policy's fall rate per group, mean ± s.e. "
                  "over seeds, and the backbone alone's:", ""]
        for s, ratios in loads.items():
            lines += [f"`{s}`:", "", load_table(results, s, ratios), ""]
    if runs_dir is not None and study.algo == "ppo":
        lines += ["## PPO updates", "", "From each trial's `progress.csv` (every update of every seed):", "",
                  update_health(results, runs_dir), ""]
    write_text(path, "\n".join(lines))
    return path
