"""The ``propgc`` command.

``propgc reproduce EXPERIMENT [--robot NAME] [--seeds N] [--out DIR] [--quick]`` runs one of
the paper's experiments (or all of them) and writes, under ``DIR/NAME/``, a markdown section
(``EXPERIMENT.md``), a JSON file with every number (``EXPERIMENT.json``), CSV time series and a
PNG figure. ``all`` also writes ``report.md`` with every section.

Experiments: ``table1`` (Table I), ``knee-load`` (Fig. 3), ``hip-load`` (Fig. 4), ``startup``
(Sec. III-C start-up ramp), ``push`` (a lateral-push stability diagnostic of ours), ``all``.

``propgc analyse stability [--robot NAME] [--out DIR] [--quick] [--timestep MS] [--integrator I]`` linearises the standing
closed loop (plant x backbone, sample and hold) for every backbone, maps its stability over the
compliant gains and joint friction, checks the linear prediction against the nonlinear loop
and maps the push basin (:mod:`propgc_env.stability`); writes ``DIR/NAME/stability.{md,json}``
and ``stability_map.png``.

``propgc analyse basin [--robot NAME] [--seeds N] [--random-seeds N] [--out DIR] [--quick]`` maps
the zero-action push basin of the backbones (direction x magnitude, settled and perturbed
stance), traces the forward push behind v2's gap to direct compensation and v3's fix, and runs
the random-azimuth 120 N test (:mod:`propgc_env.experiments.basin`); writes
``DIR/NAME/basin.{md,json,png}``, ``forward_push.png`` (v2) and ``forward_push_v3.png``, and
the heel-off traces ``heel_off_v3.png`` and ``heel_off_v4.png`` (``--heel-off AZIMUTH FORCE
SEED``, default the held-out hrp4_class cell v3 fell in: 315°, 160 N, seed 100).

A robot that cannot be loaded (an unknown name, a bad robot file, model files that are absent)
is a one-line error on stderr and exit code 1; nothing is written.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from .atomic import write_text

EXPERIMENTS = ("table1", "knee-load", "hip-load", "startup", "push")


def _robot(name: str, command: str = "reproduce"):
    """Load the robot; None (after a one-line message on stderr) when it cannot be loaded."""
    from .robots import load
    try:
        return load(name)
    except ValueError as e:             # RobotFileError (a bad or absent file) or an unknown name
        print(f"propgc {command}: cannot load robot {name!r}: {' '.join(str(e).split())}", file=sys.stderr)
        return None


def _run_one(exp: str, robot, args, out: Path) -> str:
    from .experiments import hip_load, knee_load, plots, push, report, startup, table1
    q = args.quick
    if exp == "table1":
        res = table1.run(robot, seeds=args.seeds, duration=1.0 if q else 3.0, progress=True)
        md, summary = report.table1_report(res, out)
        plots.table1_figure(res, out / "table1.png")
    elif exp == "knee-load":
        parts, summary = [], {}
        for tag in ("elbows", "pelvis"):
            res = knee_load.run(robot, load_at=tag, duration=8.0 if q else 12.0, steady_s=2.0 if q else 4.0,
                                progress=True)
            m, s = report.knee_load_report(res, out, tag)
            parts.append(m)
            summary[tag] = s
            plots.knee_load_figure(res, out / f"knee_load_{tag}.png")
        md = "\n\n".join(parts)
    elif exp == "hip-load":
        res = hip_load.run(robot, hold=4.0 if q else 10.0, still_s=2.0 if q else 5.0, progress=True)
        md, summary = report.hip_load_report(res, out)
        plots.hip_load_figure(res, out / "hip_load.png")
    elif exp == "startup":
        res = startup.run(robot, duration=8.0 if q else 15.0, progress=True)
        md, summary = report.startup_report(res, out)
        plots.startup_figure(res, out / "startup.png")
    elif exp == "push":
        res = push.run(robot, forces=(5.0, 20.0) if q else push.FORCES, run_s=5.0 if q else 8.0, progress=True)
        md, summary = report.push_report(res, out)
        plots.push_figure(res, out / "push.png")
    else:
        raise ValueError(exp)
    report.write_json(out / f"{exp}.json", summary)
    write_text(out / f"{exp}.md", md + "\n")
    return md


def reproduce(args: argparse.Namespace) -> int:
    from .standing import SETTLE_SECONDS
    from .standing import stand
    robot = _robot(args.robot)
    if robot is None:
        return 1
    try:
        stand(robot, SETTLE_SECONDS)         # a robot the env refuses (it cannot stand) is refused here too
    except ValueError as e:
        print(f"propgc reproduce: {' '.join(str(e).split())}", file=sys.stderr)
        return 1
    out = Path(args.out) / robot.config.name
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        print(f"propgc reproduce: --out {args.out}: cannot create {out}: {e.strerror or e}", file=sys.stderr)
        return 1
    exps = EXPERIMENTS if args.experiment == "all" else (args.experiment,)
    sections = []
    for exp in exps:
        t0 = time.perf_counter()
        md = _run_one(exp, robot, args, out)
        sections.append(md)
        print(md + "\n")
        print(f"[{exp} on {robot.config.name}: {time.perf_counter() - t0:.0f} s, files in {out}]\n", flush=True)
    if args.experiment == "all":
        cmd = f"propgc reproduce all --robot {args.robot} --seeds {args.seeds}" + (" --quick" if args.quick else "")
        write_text(out / "report.md", f"# Reproduction on {robot.config.name}\n\nCommand: `{cmd}`\n\n"
                                       + "\n\n".join(sections) + "\n")
    return 0


def analyse(args: argparse.Namespace) -> int:
    from .sim import INTEGRATORS
    from .stability import analysis, report
    robot = _robot(args.robot, "analyse")
    if robot is None:
        return 1
    t0 = time.perf_counter()
    physics = None
    if args.timestep is not None or args.integrator is not None:
        physics = (robot.model.opt.timestep if args.timestep is None else args.timestep * 1e-3,
                   robot.model.opt.integrator if args.integrator is None else
                   int(INTEGRATORS[args.integrator]))
    try:
        if args.quick:
            rep = analysis.run(robot, stiffness_ratios=(), damping_times=(), frictions=(),
                               forces=(10.0,), directions_deg=(90.0,), basin_variants=analysis.basin_variants(),
                               physics=physics)
        else:
            rep = analysis.run(robot, stiffness_ratios=(4.0, 8.0, 12.0), damping_times=(0.02, 0.05, 0.1),
                               frictions=(0.0, 1.0), basin_variants=analysis.basin_variants(), physics=physics)
    except ValueError as e:             # a robot that cannot stand, a backbone rate its step does not take
        print(f"propgc analyse stability: {' '.join(str(e).split())}", file=sys.stderr)
        return 1
    files = report.write(rep, Path(args.out or "out/stability"))
    print(report.markdown(rep))
    print(f"[stability of {robot.config.name}: {time.perf_counter() - t0:.0f} s, files: {', '.join(map(str, files))}]")
    return 0


def backbones(args: argparse.Namespace) -> int:
    import json
    from .experiments import suites
    try:
        cells = suites.run(suites=tuple(args.suites), episodes=args.episodes, seed=args.seed or 0, robot=args.robot,
                           env_id=args.env_id)
    except ValueError as e:             # an unknown robot or suite, a robot that cannot stand
        print(f"propgc analyse backbones: {' '.join(str(e).split())}", file=sys.stderr)
        return 1
    md = suites.markdown(cells, args.robot, args.env_id)
    out = Path(args.out or "out/backbones")
    out.mkdir(parents=True, exist_ok=True)
    write_text(out / "backbones.md", md)
    write_text(out / "backbones.json", json.dumps(suites.to_json(cells), indent=1))
    print(md)
    print(f"[files in {out}]")
    return 0


HEEL_OFF = [315.0, 160.0, 100.0]
"""``--heel-off``'s default: azimuth (degrees), force (N) and seed of the held-out hrp4_class
push v3 fell from in a heel-off stance (issue 16)."""


def basin(args: argparse.Namespace) -> int:
    import json
    from .experiments import basin as bn, plots
    robot = _robot(args.robot, "analyse")
    if robot is None:
        return 1
    t0 = time.perf_counter()
    seed = args.seed or 0
    grid = dict(directions=(0.0, 90.0, 180.0, 270.0), forces=(80.0, 120.0, 160.0), seeds=1) if args.quick else \
        dict(seeds=args.seeds)
    try:
        bm = bn.run(args.robot, seed=seed, **grid)
        blend, direct, banded = (bn.forward_push(args.robot, arm, seed=seed)
                                 for arm in (bn.BLEND_V2, bn.DIRECT, bn.BANDED_V3))
        az, force, heel_seed = args.heel_off
        heel_off = {arm.label: bn.forward_push(args.robot, arm, force=force, azimuth_deg=az, seed=int(heel_seed))
                    for arm in (bn.BANDED_V3, bn.DEFAULT, bn.DIRECT)}
        windows = {w: bn.direct_window(args.robot, *w, seed=seed) for w in bn.WINDOWS}
        falls = bn.random_pushes(args.robot, seeds=10 if args.quick else args.random_seeds, seed=seed)
    except ValueError as e:             # a robot that cannot stand
        print(f"propgc analyse basin: {' '.join(str(e).split())}", file=sys.stderr)
        return 1
    out = Path(args.out or "out/basin") / robot.config.name
    out.mkdir(parents=True, exist_ok=True)
    heel_direct = heel_off[bn.DIRECT.label]
    md = "\n".join([bn.markdown(bm), bn.mechanism_markdown(blend, direct, windows),
                    bn.mechanism_markdown(banded, direct), bn.mechanism_markdown(heel_off[bn.BANDED_V3.label], heel_direct),
                    bn.mechanism_markdown(heel_off[bn.DEFAULT.label], heel_direct), bn.random_markdown(falls)])
    write_text(out / "basin.md", md + "\n")
    write_text(out / "basin.json", json.dumps({"map": bm.to_json(), "summary": bn.summary(bm),
                                               "windows": {f"{a:g}-{b:g}": t for (a, b), t in windows.items()},
                                               "random_pushes": falls}, indent=1, default=float) + "\n")
    plots.basin_figure(bm, out / "basin.png")
    plots.basin_mechanism_figure(blend, direct, out / "forward_push.png")
    plots.basin_mechanism_figure(banded, direct, out / "forward_push_v3.png")
    plots.basin_mechanism_figure(heel_off[bn.BANDED_V3.label], heel_direct, out / "heel_off_v3.png")
    plots.basin_mechanism_figure(heel_off[bn.DEFAULT.label], heel_direct, out / "heel_off_v4.png")
    print(md)
    print(f"[basin of {robot.config.name}: {time.perf_counter() - t0:.0f} s, files in {out}]")
    return 0


def edges(args: argparse.Namespace) -> int:
    import json
    from .experiments import edges as ed, plots
    robot = _robot(args.robot, "analyse")
    if robot is None:
        return 1
    t0 = time.perf_counter()
    grid = dict(directions=(0.0, 90.0, 180.0, 270.0), seeds=1) if args.quick else dict(seeds=args.seeds)
    seed = ed.EDGE_SEED if args.seed is None else args.seed
    try:
        em = ed.run(args.robot, seed=seed, workers=args.workers, **grid)
    except ValueError as e:             # a robot that cannot stand
        print(f"propgc analyse edges: {' '.join(str(e).split())}", file=sys.stderr)
        return 1
    out = Path(args.out or "out/edges") / robot.config.name
    out.mkdir(parents=True, exist_ok=True)
    md = ed.markdown(em)
    write_text(out / "edges.md", md)
    write_text(out / "edges.json", json.dumps({"map": em.to_json(), "compare": ed.compare(em)}, indent=1,
                                              default=float) + "\n")
    plots.edges_figure(em, out / "edges.png")
    print(md)
    print(f"[edges of {robot.config.name}: {time.perf_counter() - t0:.0f} s, files in {out}]")
    return 0


def build_parser() -> argparse.ArgumentParser:
    from .sim import INTEGRATORS

    p = argparse.ArgumentParser(prog="propgc", description="Proportional gravity compensation: experiments.")
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("reproduce", help="run the paper's experiments and write tables, data and figures")
    r.add_argument("experiment", choices=(*EXPERIMENTS, "all"))
    r.add_argument("--robot", default="hrp4_class", help="robot name or YAML path (default: hrp4_class)")
    r.add_argument("--seeds", type=positive_int, default=5, help="noise seeds for Table I (default: 5)")
    r.add_argument("--out", default="out/reproduce", help="output folder (default: out/reproduce)")
    r.add_argument("--quick", action="store_true", help="shorter runs, for a smoke test (not for reporting)")
    r.set_defaults(func=reproduce)
    a = sub.add_parser("analyse", help="closed-loop analyses of the backbone")
    a.add_argument("analysis", choices=("stability", "backbones", "basin", "edges"))
    a.add_argument("--robot", default="hrp4_class", help="robot name or YAML path (default: hrp4_class)")
    a.add_argument("--out", default=None, help="output folder (default: out/stability, out/backbones or out/basin)")
    a.add_argument("--quick", action="store_true",
                   help="stability: default gains only, one push; basin: 4 directions x 3 forces, one seed (smoke tests)")
    a.add_argument("--timestep", type=positive_float, default=None,
                   help="stability: physics step, ms (default: the robot model's own; the gains stay the env's)")
    a.add_argument("--integrator", choices=tuple(INTEGRATORS), default=None,
                   help="stability: MuJoCo integrator (default: the robot model's own)")
    a.add_argument("--suites", nargs="+", default=["default", "pushes", "faults", "loads", "paper", "hard"],
                   help="backbones: scenario suites (default: default pushes faults loads paper hard)")
    a.add_argument("--episodes", type=positive_int, default=30, help="backbones: paired episodes per cell (30)")
    a.add_argument("--env-id", default="propgc_env/HumanoidBalance-v1",
                   help="backbones: the env (default: v1, whose 1 ms step direct at 1 kHz needs; "
                        "propgc_env/HumanoidBalance-v3: the default env's 5 ms step, without direct at 1 kHz)")
    a.add_argument("--seed", type=int, default=None,
                   help="backbones, basin, edges: seed of episode 0 (episode i: seed + i; default 0, edges: 300)")
    a.add_argument("--seeds", type=positive_int, default=3,
                   help="basin: seeded episodes per cell on the perturbed stance (default: 3)")
    a.add_argument("--random-seeds", type=positive_int, default=50,
                   help="basin: episodes of the random-azimuth 120 N push test (default: 50; --quick: 10)")
    a.add_argument("--heel-off", type=float, nargs=3, default=HEEL_OFF, metavar=("AZIMUTH", "FORCE", "SEED"),
                   help="basin: the push (degrees, N, seed) of the heel-off traces (default: %(default)s, the "
                        "held-out hrp4_class cell where v3 fell)")
    a.add_argument("--workers", type=positive_int, default=None, help="basin, edges: processes (default: the cores)")
    a.set_defaults(func=lambda args: {"stability": analyse, "backbones": backbones, "basin": basin,
                                      "edges": edges}[args.analysis](args))
    return p


def positive_int(text: str) -> int:
    """argparse type: an integer >= 1 (the benchmarks' count options use it too)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value


def positive_float(text: str) -> float:
    """argparse type: a finite number > 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number > 0, got {text!r}") from None
    if not 0 < value < float("inf"):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {value}")
    return value


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    raise SystemExit(main())
