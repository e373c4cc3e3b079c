"""The ``wheelchair-assist`` command line: ``main(argv=None) -> int``.

Subcommands import their modules lazily so that ``--help`` is fast and optional extras are only
needed by the commands that use them. A bad configuration file gives one line on stderr naming the
file and the key, and exit status 2.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any, TypeVar

from . import __version__
from .config import POLICIES, ConfigError

Handler = Callable[[argparse.Namespace], int]
T = TypeVar("T")


def _cmd_demo(args: argparse.Namespace) -> int:
    from .experiments.demo import format_trace, run_demo

    trace = run_demo(seed=args.seed, policy=args.policy)
    print(format_trace(trace))
    if args.plot is not None:
        try:
            from .viz.demo_plot import plot_demo
        except ImportError as exc:
            print(f"no plot: {exc}", file=sys.stderr)
            return 0
        out = plot_demo(trace, args.plot)
        print(f"wrote {out}")
    return 0


def _cmd_bench(args: argparse.Namespace) -> int:
    from . import bench
    from .bench.common import write_json

    if args.name == "list":
        for name, (_, desc) in bench.BENCHMARKS.items():
            print(f"{name:14s} {desc}")
        return 0
    run, render = bench.get(args.name)
    kwargs: dict[str, object] = {}
    if args.quick:
        kwargs["quick"] = True
    for option, only in (("hours", "soak"), ("seconds", "fuzz-scenarios")):  # reliability (issue 8)
        value = getattr(args, option)
        if value is not None:
            if args.name != only:
                print(f"wheelchair-assist: error: --{option} is an option of bench {only}", file=sys.stderr)
                return 2
            kwargs[option] = value
    if args.tracemalloc:
        if args.name != "soak":
            print("wheelchair-assist: error: --tracemalloc is an option of bench soak", file=sys.stderr)
            return 2
        kwargs["traced"] = True
    report = run(**kwargs) if kwargs else run()
    print(render(report))
    write_json(report, args.json)
    if args.json:
        print(f"wrote {args.json}")
    return 0


def _cmd_check_config(args: argparse.Namespace) -> int:
    from .config import AssistantConfig, load_config, to_mapping

    cfg = load_config(args.file, AssistantConfig)
    if args.show:
        import yaml

        print(yaml.safe_dump(to_mapping(cfg), sort_keys=False), end="")
    else:
        print(f"{args.file}: ok")
    return 0


# --- eval: perception on recorded data (issue 5) ------------------------------------------------


def _cmd_eval(args: argparse.Namespace) -> int:
    from .config import load_config
    from .experiments import evaluation as ev
    from .io.trajectories import DataFormatError
    from .perception.config import PerceptionConfig

    cfg = load_config(args.config, PerceptionConfig) if args.config is not None else PerceptionConfig()
    try:
        if args.what == "legs":
            report = ev.eval_legs(
                args.bags,
                classifier=args.classifier,
                label_topic=args.label_topic,
                scan_topics=args.scan_topic,
                radius=args.radius,
                cfg=cfg.legs,
            )
            text = ev.render_legs(report)
        elif args.what == "tracking":
            report = ev.eval_tracking(
                args.bag,
                scan_topic=args.scan_topic,
                gt_topic=args.gt_topic,
                odom_topic=args.odom_topic,
                odom_child_frame=args.odom_child_frame,
                gt_frame=args.gt_frame,
                sensor_pose=args.sensor_pose,
                radius=args.radius,
                classifier=args.classifier,
                max_seconds=args.max_seconds,
                detector_cfg=cfg.legs,
                tracker_cfg=cfg.tracker,
            )
            text = ev.render_tracking(report)
        elif args.what == "scanmatch":
            x, y, th = args.noise
            report = ev.eval_scanmatch(
                args.log,
                peers=args.peers,
                seed=args.seed,
                noise=(x, y, math.radians(th)),
                fov_deg=args.fov_deg,
                no_return_range=args.no_return_range,
                recast=args.recast,
                cfg=cfg.icp,
            )
            text = ev.render_scanmatch(report)
        elif args.what == "velocity":
            report = ev.eval_velocity(
                seconds=args.seconds,
                walkers=args.walkers,
                standing=args.standing,
                seed=args.seed,
                classifier=args.classifier,
                cfg=cfg,
            )
            text = ev.render_velocity(report)
        elif args.what == "walls":
            report = ev.eval_walls(
                distance=args.distance, scans=args.scans, seed=args.seed, classifier=args.classifier, cfg=cfg
            )
            text = ev.render_walls(report)
        elif args.what == "localization":
            report = ev.eval_localization(
                args.log,
                args.map,
                seed=args.seed,
                fov_deg=args.fov_deg,
                no_return_range=args.no_return_range,
                icp=cfg.icp,
            )
            text = ev.render_localization(report)
        elif args.what == "localization-cv":
            from .experiments import localization_cv as lcv

            cv = lcv.CrossValidation(
                args.folds, tuple(args.seeds), tuple(args.test_seeds), lcv.ThresholdGrid.parse(args.grid), args.tie_m
            )
            report = lcv.eval_localization_cv(
                args.log,
                args.map,
                cv,
                defaults=lcv.thresholds_from(args.defaults),
                icp=cfg.icp,
                grid_cfg=cfg.grid,
                fov_deg=args.fov_deg,
                no_return_range=args.no_return_range,
            )
            text = lcv.render_localization_cv(report)
        else:
            report = ev.eval_groups(args.traj, args.groups, frame_period=args.frame_period, cfg=cfg.groups)
            text = ev.render_groups(report)
    except DataFormatError as exc:
        print(f"wheelchair-assist: error: {exc}", file=sys.stderr)
        return 2
    except ImportError as exc:
        hint = "the bench extra has the peers: pip install 'wheelchair-assist[bench]'"
        print(f"wheelchair-assist: error: {exc} ({hint})", file=sys.stderr)
        return 2
    print(text)
    ev.write_json(report, args.json)
    if args.json is not None:
        print(f"wrote {args.json}")
    return 0


def _add_eval_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("eval", help="perception on recorded data: legs, tracking, scanmatch, localization, groups")
    what = p.add_subparsers(dest="what", metavar="WHAT", required=True)
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--json", type=Path, default=None, metavar="OUT", help="write the numbers as JSON")
    common.add_argument("--config", type=Path, default=None, metavar="YAML", help="perception parameters")
    classifier = argparse.ArgumentParser(add_help=False)
    classifier.add_argument(
        "--classifier", default="combined", metavar="combined|model|motion|rule|NPZ", help="leg classifier"
    )

    q = what.add_parser("legs", parents=[common, classifier], help="leg detection on labelled and people-free bags")
    q.add_argument("bags", nargs="+", type=Path, metavar="BAG")
    q.add_argument("--label-topic", default="/leg_cluster_positions")
    q.add_argument("--scan-topic", action="append", default=None, help="scan topic (repeatable; default: all)")
    q.add_argument("--radius", type=float, default=0.15, help="a leg within this of a label is found (m)")

    q = what.add_parser("tracking", parents=[common, classifier], help="people tracks against a ground truth")
    q.add_argument("bag", type=Path, metavar="BAG")
    q.add_argument("--scan-topic", default="/scan_base2")
    q.add_argument("--gt-topic", default="/ground_truth_people_tracks")
    q.add_argument("--odom-topic", default=None, help="odometry (nav_msgs/Odometry, PoseStamped or tf)")
    q.add_argument("--odom-child-frame", default=None, help="with a tf topic: the robot frame to follow")
    q.add_argument("--gt-frame", default="sensor", choices=["sensor", "fixed"])
    q.add_argument("--sensor-pose", type=float, nargs=3, default=(0.0, 0.0, 0.0), metavar=("X", "Y", "THETA"))
    q.add_argument("--radius", type=float, default=0.35, help="a track within this of the truth finds it (m)")
    q.add_argument("--max-seconds", type=float, default=None, help="only the first seconds of the bag")

    q = what.add_parser("scanmatch", parents=[common], help="scan matching of consecutive scans, with peers")
    q.add_argument("log", type=Path, metavar="LOG")
    q.add_argument("--peers", action="store_true", help="also run kiss-icp and small-gicp (bench extra)")
    q.add_argument("--seed", type=int, default=0)
    q.add_argument("--noise", type=float, nargs=3, default=(0.1, 0.1, 5.0), metavar=("X_M", "Y_M", "THETA_DEG"))
    q.add_argument("--fov-deg", type=float, default=180.0, help="CARMEN FLASER field of view")
    q.add_argument("--no-return-range", type=float, default=50.0, help="CARMEN reading meaning no echo (m)")
    q.add_argument("--recast", type=int, default=25, help="a log without true poses: re-cast pairs per scan")

    q = what.add_parser("velocity", parents=[common, classifier], help="tracked velocities on simulated walkers")
    q.add_argument("--seconds", type=float, default=60.0)
    q.add_argument("--walkers", type=int, default=4)
    q.add_argument("--standing", type=int, default=2)
    q.add_argument("--seed", type=int, default=0)

    q = what.add_parser("walls", parents=[common, classifier], help="a standing person found in front of walls")
    q.add_argument("--distance", type=float, default=2.5, help="the person's distance from the laser (m)")
    q.add_argument("--scans", type=int, default=60, help="scans per wall distance")
    q.add_argument("--seed", type=int, default=0)

    q = what.add_parser("localization", parents=[common], help="odometry with drift, alone and corrected by ICP")
    q.add_argument("log", type=Path, metavar="LOG", help="CARMEN log with corrected poses")
    q.add_argument("--map", type=Path, required=True, metavar="MAP.yaml", help="map_server map (wheelchair-assist map)")
    q.add_argument("--seed", type=int, default=0, help="seed of the odometry's drift")
    q.add_argument("--fov-deg", type=float, default=180.0, help="CARMEN FLASER field of view")
    q.add_argument("--no-return-range", type=float, default=50.0, help="CARMEN reading meaning no echo (m)")

    q = what.add_parser(
        "localization-cv", parents=[common], help="the localisation thresholds chosen by cross-validation over blocks"
    )
    q.add_argument("log", type=Path, metavar="LOG", help="CARMEN log with corrected poses")
    q.add_argument("--map", type=Path, default=None, metavar="MAP.yaml", help="map_server map (default: of the log)")
    q.add_argument("--folds", type=int, default=5, help="contiguous blocks of scans, each held out once")
    q.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2], help="drift seeds of the selection")
    q.add_argument(
        "--test-seeds", type=int, nargs="+", default=list(range(100, 110)), help="drift seeds of the held-out score"
    )
    q.add_argument(
        "--grid",
        action="append",
        default=[],
        metavar="NAME=V1,V2,...",
        help="candidate values of min_fitness, min_constraint, max_jump or max_turn (repeatable)",
    )
    q.add_argument(
        "--defaults",
        action="append",
        default=[],
        metavar="NAME=V",
        help="a threshold of the setting compared with and tied toward (default: the shipped one; repeatable)",
    )
    q.add_argument("--tie-m", type=float, default=1e-3, help="training ATEs this close are tied (m)")
    q.add_argument("--fov-deg", type=float, default=180.0, help="CARMEN FLASER field of view")
    q.add_argument("--no-return-range", type=float, default=50.0, help="CARMEN reading meaning no echo (m)")

    q = what.add_parser("groups", parents=[common], help="group detection against a group file")
    q.add_argument("traj", type=Path, metavar="TRAJ")
    q.add_argument("groups", type=Path, metavar="GROUPS")
    q.add_argument("--frame-period", type=float, default=0.04, help="seconds per frame number")
    p.set_defaults(handler=_cmd_eval)


def _cmd_map(args: argparse.Namespace) -> int:
    from .config import load_config
    from .experiments import evaluation as ev
    from .io.trajectories import DataFormatError
    from .perception.config import PerceptionConfig

    cfg = load_config(args.config, PerceptionConfig) if args.config is not None else PerceptionConfig()
    if args.resolution is not None:
        cfg = dataclasses.replace(cfg, grid=dataclasses.replace(cfg.grid, resolution=args.resolution))
    try:
        report = ev.build_map(
            args.log,
            args.out,
            cfg=cfg.grid,
            image_format=args.format,
            fov_deg=args.fov_deg,
            no_return_range=args.no_return_range,
        )
    except DataFormatError as exc:
        print(f"wheelchair-assist: error: {exc}", file=sys.stderr)
        return 2
    print(ev.render_map(report))
    return 0


def _add_map_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("map", help="a map_server map (YAML + PGM/PNG) from a CARMEN log's corrected poses")
    p.add_argument("log", type=Path, metavar="LOG")
    p.add_argument("--out", type=Path, required=True, metavar="MAP.yaml")
    p.add_argument("--format", choices=["pgm", "png"], default="pgm", help="the image's format")
    p.add_argument("--resolution", type=float, default=None, help="cell size (m; default grid.resolution, 0.05)")
    p.add_argument("--config", type=Path, default=None, metavar="YAML", help="perception parameters (grid)")
    p.add_argument("--fov-deg", type=float, default=180.0, help="CARMEN FLASER field of view")
    p.add_argument("--no-return-range", type=float, default=50.0, help="CARMEN reading meaning no echo (m)")
    p.set_defaults(handler=_cmd_map)


# --- end eval ------------------------------------------------------------------------------------


# ---- simulator and experiments (issue 4) ---------------------------------------------------------


def _experiment_options(args: argparse.Namespace, scenario: str, policies: tuple[str, ...]) -> object:

    from .experiments.reproduce import ExperimentOptions

    workers = _engine_workers(args)
    return ExperimentOptions(
        scenario=scenario,
        policies=policies,
        user=args.user,
        planner=args.planner,
        trials=args.trials,
        seed=args.seed,
        workers=workers,
        out=args.out,
        data_dir=args.data_dir,
        timeout=args.timeout,
        figures=not args.no_figures,
        animations=not (args.no_animations or args.no_figures),
        profile=args.profile,
        engine=args.engine,
        address=args.address,
        resume=args.resume,
        record=args.record,
        settings=tuple(args.settings),
    )


def _setting(text: str) -> tuple[str, Any]:
    """``--set PATH=VALUE``: a dotted configuration path and its value read as YAML (``0.4``, ``[0.6,
    0.8]``, ``user_path``)."""
    import yaml

    path, sep, raw = text.partition("=")
    if not sep or not path.strip():
        raise argparse.ArgumentTypeError(f"expected PATH=VALUE (for example intention.prior_range=3), got {text!r}")
    try:
        value = yaml.safe_load(raw)
    except yaml.YAMLError as exc:
        raise argparse.ArgumentTypeError(f"{path.strip()}: the value {raw!r} is not YAML: {exc}") from None
    return path.strip(), value


def _run_and_report(opts: object) -> int:
    from .experiments.reproduce import ExperimentOptions, run_experiment, summary_lines

    assert isinstance(opts, ExperimentOptions)
    try:
        batch, written = run_experiment(opts)
    except (ValueError, ImportError) as exc:
        return _one_line_error(exc)
    return _print_outcome(summary_lines(batch), written)


def _one_line_error(exc: ValueError | ImportError) -> int:
    """A bad option or a missing extra: one line on stderr, exit code 2 (a ConfigError goes to main)."""
    if isinstance(exc, ConfigError):
        raise exc
    print(f"wheelchair-assist: error: {exc}", file=sys.stderr)
    return 2


def _print_outcome(lines: Iterable[str], written: Iterable[Path]) -> int:
    for line in lines:
        print(line)
    for p in written:
        print(f"wrote {p}")
    return 0


def _policy_list(text: str) -> tuple[str, ...]:
    """``all`` (every policy, the paper's first), ``paper`` (none, uniform, proposed, confidence), or a
    comma-separated list of policy names."""
    from .config import PAPER_POLICIES, POLICIES

    words = _csv(text)
    out: list[str] = []
    for w in words:
        out += list(POLICIES) if w == "all" else list(PAPER_POLICIES) if w == "paper" else [w]
    return tuple(dict.fromkeys(out))


def _cmd_reproduce(args: argparse.Namespace) -> int:
    return _run_and_report(_experiment_options(args, "corridor_group", _policy_list(args.policies)))


def _cmd_run(args: argparse.Namespace) -> int:
    return _run_and_report(_experiment_options(args, str(args.scenario), _policy_list(args.policy)))


def _add_batch_options(p: argparse.ArgumentParser, trials: int) -> None:
    p.add_argument("--trials", type=int, default=trials, help=f"trials per policy (default {trials})")
    p.add_argument("--seed", type=int, default=0, help="master seed; per-trial seeds derive from it")
    _add_engine_options(p)
    p.add_argument("--out", type=Path, default=Path("results"), metavar="DIR", help="output folder")
    p.add_argument(
        "--resume", action="store_true", help="keep the trials stored in --out by an interrupted run; run the rest"
    )
    p.add_argument("--record", action="store_true", help="record every trial (DIR/recordings/, linked in report.html)")
    p.add_argument(
        "--user",
        default=None,
        help="impairment: right-weak, left-weak, tremor, lag, oversteer, understeer, none (a+b chains)",
    )
    p.add_argument("--planner", default=None, help="planner name (default: riskrrt when available, else direct)")
    p.add_argument("--data-dir", type=Path, default=None, metavar="DIR", help="where replayed trajectory files are")
    p.add_argument("--timeout", type=float, default=None, metavar="S", help="shorter trials (s)")
    p.add_argument("--no-figures", action="store_true", help="only results.json and table.md")
    p.add_argument("--no-animations", action="store_true", help="no GIFs")
    p.add_argument(
        "--profile", type=Path, default=None, metavar="PROFILE", help="a user profile (wheelchair-assist learn)"
    )
    p.add_argument(
        "--set", dest="settings", type=_setting, action="append", default=[], metavar="PATH=VALUE",
        help="set a configuration value of the scenario before the run, as a sweep's parameter "
        "(intention.prior_range=3, danger.mode=user_path, planner.v_max=0.6, user.speed=0.7); repeatable",
    )  # fmt: skip


def _engine_workers(args: argparse.Namespace) -> int | None:
    """``--workers``, by default min(2, CPUs); ``None`` (the cluster's CPUs) with Ray on a cluster."""
    import os

    if args.workers is not None:
        return int(args.workers)
    if args.engine == "ray" and (args.address or os.environ.get("RAY_ADDRESS")):
        return None
    return max(1, min(2, os.cpu_count() or 1))


def _add_engine_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--workers", type=int, default=None,
        help="trials at once (default: min(2, CPUs); with --engine ray on a cluster: its CPUs)",
    )  # fmt: skip
    p.add_argument(
        "--engine", choices=("local", "ray"), default="local",
        help="local: worker processes on this machine; ray: Ray tasks (the scale extra)",
    )  # fmt: skip
    p.add_argument(
        "--address", default=None, metavar="ADDR",
        help="with --engine ray: a cluster's address (host:port, auto, ray://...; default $RAY_ADDRESS, "
        "else Ray is started on this machine)",
    )  # fmt: skip


def _add_sim_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("reproduce", help="the paper's experiment (Table I) in simulation: corridor_group")
    _add_batch_options(p, 30)
    # --frameworks: the option's earlier name, kept so that existing scripts run.
    p.add_argument(
        "--policies", "--policy", "--frameworks", dest="policies", default="all", metavar="P,...",
        help=f"sharing policies, comma-separated: {_POLICY_HELP} (default all)",
    )  # fmt: skip
    p.set_defaults(handler=_cmd_reproduce)
    p = sub.add_parser("run", help="trials of any scenario file (or a shipped scenario's name)")
    p.add_argument("scenario", help="a scenario YAML file or a shipped name (corridor_group, doorway, ...)")
    p.add_argument(
        "--policy", "--policies", dest="policy", default="all", metavar="P,...",
        help=f"sharing policies, comma-separated: {_POLICY_HELP} (default all)",
    )  # fmt: skip
    _add_batch_options(p, 10)
    p.set_defaults(handler=_cmd_run)


def _on_engine(args: argparse.Namespace, out: Path, label: str, run: Callable[[Any, Any], T]) -> tuple[T, Any]:
    """``run(engine, store)`` on the engine of ``--engine``/``--workers``/``--address`` with the results
    store of ``out`` (kept with ``--resume``); the engine closed after. Returns the result and the store."""
    from .experiments.engine import make_engine
    from .experiments.store import ResultStore

    engine = make_engine(args.engine, _engine_workers(args), args.address)
    store = ResultStore(out, resume=args.resume)
    if store.removed:
        print(f"{out}: replacing the {store.removed} trial(s) stored there (no --resume)", file=sys.stderr)
    try:
        print(f"{label}: engine {engine.name} with {engine.concurrency()} worker(s)", file=sys.stderr)
        return run(engine, store), store
    finally:
        engine.close()


def _cmd_sweep(args: argparse.Namespace) -> int:

    from .experiments.sweep import headline, load_sweep, run_sweep, write_sweep

    try:
        spec = load_sweep(args.spec)
        out = args.out if args.out is not None else Path("results") / f"sweep-{spec.name}"
        result, store = _on_engine(args, out, f"sweep {spec.name}", lambda e, st: run_sweep(spec, engine=e, store=st))
        written = [store.compact(), *write_sweep(result, out, figures=not args.no_figures)]
    except (ValueError, ImportError) as exc:
        return _one_line_error(exc)
    return _print_outcome(headline(result), written)


def _add_sweep_command(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "sweep", help="a grid or an Optuna search over configuration values: best settings, Pareto front, report"
    )
    p.add_argument("spec", type=Path, help="the sweep's YAML file (see the README: scenarios, parameters, objective)")
    p.add_argument("--out", type=Path, default=None, metavar="DIR", help="output folder (default results/sweep-NAME)")
    _add_engine_options(p)
    p.add_argument("--resume", action="store_true", help="keep the trials stored in --out; run the rest")
    p.add_argument("--no-figures", action="store_true", help="no front.png")
    p.set_defaults(handler=_cmd_sweep)


def _cmd_plot_mechanism(args: argparse.Namespace) -> int:
    from .experiments.mechanism import MechanismAxes, write_mechanism

    axes = MechanismAxes(args.a, args.b, args.x, args.line, args.panel)
    try:
        written = write_mechanism(args.folder, axes, out=args.out, figure=not args.no_figures)
    except (ValueError, ImportError) as exc:
        return _one_line_error(exc)
    return _print_outcome([], written)


def _cmd_sweep_table(args: argparse.Namespace) -> int:
    from .experiments.mechanism import TABLE_METRICS, point_table, point_table_markdown, stored_runs

    metrics = _csv(args.metrics) if args.metrics else TABLE_METRICS
    for flag, given in (("--reference", args.reference), ("--plot", args.plot)):
        if given is not None and args.versus is None:
            return _one_line_error(ValueError(f"{flag} needs --versus POLICY (the policy to pair with)"))
    try:
        reference = stored_runs(args.reference) if args.reference is not None else []
        rows = point_table(
            stored_runs(args.folder), metrics, by_family=args.by_family, versus=args.versus, reference=reference
        )
        text = point_table_markdown(rows, metrics)
        written = []
        if args.plot is not None:
            from .viz.mechanism import plot_versus

            written.append(plot_versus(rows, metrics, args.plot))
    except (ValueError, ImportError) as exc:
        return _one_line_error(exc)
    print(text, end="")
    if args.out is not None:
        args.out.write_text(text, encoding="utf-8")
        written.insert(0, args.out)
    return _print_outcome([], written) if written else 0


def _add_mechanism_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "plot-mechanism",
        help="a sweep's paired difference of two policies' exertion (per second and summed) against a parameter",
    )
    p.add_argument("folder", type=Path, help="a sweep's output folder (its store/)")
    p.add_argument("--a", default="proposed", help="the first policy (default proposed)")
    p.add_argument("--b", default="uniform", help="the policy subtracted (default uniform)")
    p.add_argument("--x", default="planner.v_max", help="the parameter on the x axis (default planner.v_max)")
    p.add_argument("--line", default="user.speed", help="one line per value of (default user.speed)")
    p.add_argument("--panel", default="danger.mode", help="one panel per value of (default danger.mode)")
    p.add_argument("--out", type=Path, default=None, metavar="PNG", help="the figure (default FOLDER/mechanism.png)")
    p.add_argument("--no-figures", action="store_true", help="only mechanism.json and mechanism.md")
    p.set_defaults(handler=_cmd_plot_mechanism)
    p = sub.add_parser("sweep-table", help="mean [95%% interval] of metrics per point and policy of a stored sweep")
    p.add_argument("folder", type=Path, help="a sweep's (or run's, suite's) output folder (its store/)")
    p.add_argument("--metrics", default=None, metavar="M,...", help="metrics (default: the d_A modes' table)")
    p.add_argument("--by-family", action="store_true", help="one row per scene family too")
    p.add_argument(
        "--versus",
        default=None,
        metavar="POLICY",
        help="also each metric's paired difference from this policy (say none) over the same scenes and seeds",
    )
    p.add_argument(
        "--reference",
        type=Path,
        default=None,
        metavar="DIR",
        help="with --versus: take that policy's trials from DIR's store where FOLDER has none (e.g. a sweep of "
        "examples/sweep_arms.yaml)",
    )
    p.add_argument("--out", type=Path, default=None, metavar="MD", help="also write the table there")
    p.add_argument(
        "--plot", type=Path, default=None, metavar="PNG", help="with --versus: the paired differences as a figure"
    )
    p.set_defaults(handler=_cmd_sweep_table)


def _csv(text: str) -> tuple[str, ...]:
    return tuple(t.strip() for t in text.split(",") if t.strip())


#: What a list of policies may hold (the help of --policy/--policies).
_POLICY_HELP = (
    "none, uniform, proposed, confidence, collision-monitor, blend-timid, blend-aggressive, gate, shared-dwa, "
    "vfh-assist; 'paper' for the first four, 'all' for every one"
)


def _cmd_suite(args: argparse.Namespace) -> int:
    import time

    from .experiments.report import suite_report
    from .experiments.suite import SuiteOptions, headline_lines, run_suite, suite_scenes, write_suite
    from .sim.families import FAMILY_NAMES, USER_KINDS, write_scene

    workers = _engine_workers(args) or 1  # the options' count, for the reports (a cluster says its own)
    try:
        opts = SuiteOptions(
            families=_csv(args.families) if args.families else FAMILY_NAMES,
            scenes=args.scenes,
            trials=args.trials,
            policies=_policy_list(args.policies),
            users=_csv(args.users) if args.users else USER_KINDS,
            seed=args.seed,
            workers=workers,
            planner=args.planner,
            out=args.out,
            write=args.write,
            data_dir=args.data_dir,
            figures=not args.no_figures,
            timeout=args.timeout,
            unimpaired=not args.no_unimpaired,
            only=None if args.only is None else tuple(int(i) for i in _csv(args.only)),
            animate=args.animate,
        )
        if args.dry_run:
            for sc in suite_scenes(opts):
                print(f"{sc.spec.name}: {sc.spec.description}")
                if opts.write is not None:
                    print(f"wrote {write_scene(sc.spec, opts.write / sc.family / f'{sc.spec.name}.yaml')}")
            return 0
        start = time.perf_counter()
        result, store = _on_engine(args, opts.out, "suite", lambda e, st: run_suite(opts, engine=e, store=st))
    except (ValueError, ImportError) as exc:
        return _one_line_error(exc)
    written = [store.compact(), *write_suite(result, opts.out, figures=opts.figures)]
    written.append(suite_report(result, opts.out, written))
    for line in headline_lines(result):
        print(line)
    print(f"wall time {time.perf_counter() - start:.0f} s ({workers} worker(s))")
    if opts.write is not None:
        print(f"wrote the scenes into {opts.write}")
    for path in written:
        print(f"wrote {path}")
    return 0


def _cmd_suite_diff(args: argparse.Namespace) -> int:
    import json

    from .experiments.suite import compare_documents, comparison_markdown

    try:
        old, new = (json.loads(Path(f).read_text(encoding="utf-8")) for f in (args.old, args.new))
        cmp = compare_documents(old, new)
    except (OSError, ValueError, KeyError, TypeError) as exc:
        print(f"wheelchair-assist: error: cannot compare {args.old} and {args.new}: {exc!r}", file=sys.stderr)
        return 2
    text = comparison_markdown(cmp, str(args.old), str(args.new))
    print(text, end="")
    if args.out is not None:
        Path(args.out).write_text(text, encoding="utf-8")
        print(f"wrote {args.out}")
    return 0


def _add_suite_command(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "suite", help="every policy over generated scenes of every family (issue 19): suite.json, .md, .png"
    )
    p.add_argument("--families", default=None, help="comma-separated families (default: all)")
    p.add_argument("--scenes", type=int, default=10, help="scenes per family (default 10)")
    p.add_argument(
        "--only", default=None, metavar="I,J", help="only the scenes of these numbers (as in the whole suite)"
    )
    p.add_argument("--trials", type=int, default=1, help="trials per scene and policy (default 1)")
    p.add_argument(
        "--policies", "--policy", dest="policies", default="all", metavar="P,...",
        help=f"sharing policies, comma-separated: {_POLICY_HELP} (default all)",
    )  # fmt: skip
    p.add_argument("--users", default=None, help="the user kinds scenes draw from, comma-separated (default: all)")
    p.add_argument("--seed", type=int, default=0, help="master seed: the scenes and the trials' seeds derive from it")
    _add_engine_options(p)
    p.add_argument("--resume", action="store_true", help="keep the trials stored in --out; run the rest")
    p.add_argument("--planner", default=None, help="planner name (default: riskrrt when available, else direct)")
    p.add_argument("--out", type=Path, default=Path("results/suite"), metavar="DIR", help="output folder")
    p.add_argument("--write", type=Path, default=None, metavar="DIR", help="also write every scene as a scenario file")
    p.add_argument("--data-dir", type=Path, default=None, metavar="DIR", help="where replayed trajectory files are")
    p.add_argument("--timeout", type=float, default=None, metavar="S", help="cap every trial at S s (quick looks)")
    p.add_argument("--no-figures", action="store_true", help="only suite.json and suite.md")
    p.add_argument("--animate", action="store_true", help="a GIF of every trial (with --only, to watch a few)")
    p.add_argument(
        "--no-unimpaired", action="store_true", help="without the reference arm (an unimpaired user, no assistance)"
    )
    p.add_argument("--dry-run", action="store_true", help="only generate (and with --write, write) the scenes")
    p.set_defaults(handler=_cmd_suite)
    p = sub.add_parser("suite-diff", help="two suite.json of the same scenes and seeds: new - old, paired per trial")
    p.add_argument("old", type=Path, help="the suite.json before (e.g. the baseline)")
    p.add_argument("new", type=Path, help="the suite.json after")
    p.add_argument("--out", type=Path, default=None, metavar="MD", help="also write the comparison as markdown")
    p.set_defaults(handler=_cmd_suite_diff)
    p = sub.add_parser(
        "oracle",
        help="could anyone have got through? each scene with the people's future known (the suite's failures)",
    )
    p.add_argument("--from", dest="from_suite", type=Path, default=None, metavar="SUITE_JSON",
                   help="the scenes where --policy failed in this suite.json (its seed and users)")  # fmt: skip
    p.add_argument("--policy", default="proposed", help="with --from: whose failures (default proposed)")
    p.add_argument("--families", default=None, help="comma-separated families (default: all; without --from)")
    p.add_argument("--scenes", type=int, default=10, help="scenes per family (default 10; without --from)")
    p.add_argument("--only", default=None, metavar="I,J", help="only the scenes of these numbers")
    p.add_argument("--seed", type=int, default=0, help="the suite's master seed (without --from)")
    p.add_argument("--speed", default="0.4,0.8", metavar="V,...",
                   help="the grid chair's speeds in m/s (default 0.4,0.8: the plans' pace and a user's)")  # fmt: skip
    p.add_argument("--predictive", action="store_true",
                   help="know only what the assistant knows: replan every step on people's positions and "
                        "velocities now (constant velocity), contacts counted against their real motion")  # fmt: skip
    p.add_argument("--kinematic", action="store_true",
                   help="with --predictive: the real chair's motions (speed, turn and acceleration limits), "
                        "planned by the space-time lattice every 0.5 s, no guard; not the grid chair")  # fmt: skip
    p.add_argument("--margin", type=float, default=None,
                   help="with --predictive: the room (m) kept round the predicted people (default 0.2)")  # fmt: skip
    p.add_argument("--horizon", type=float, default=None,
                   help="with --predictive: how far ahead (s) each search looks (default 10)")  # fmt: skip
    p.add_argument("--data-dir", type=Path, default=None, metavar="DIR", help="where replayed trajectory files are")
    p.add_argument("--json", type=Path, default=None, metavar="OUT", help="also write the answers as JSON")
    p.add_argument("--plot", type=Path, default=None, metavar="DIR",
                   help="a figure per scene: the way found at the first speed beside --policy's trial")  # fmt: skip
    p.set_defaults(handler=_cmd_oracle)


def _cmd_oracle(args: argparse.Namespace) -> int:
    import json

    from .experiments.oracle import (
        kinematic_oracle,
        oracle,
        oracle_markdown,
        predictive_markdown,
        predictive_oracle,
    )
    from .experiments.suite import trial_seed
    from .sim.families import FAMILY_NAMES, build_scene, generate_scene

    try:
        speeds = tuple(float(v) for v in _csv(args.speed))
        if not args.predictive and (args.margin is not None or args.horizon is not None or args.kinematic):
            raise ValueError("--margin, --horizon and --kinematic are the predictive chair's: add --predictive")
        if args.kinematic and (args.margin is not None or args.horizon is not None):
            raise ValueError("--margin and --horizon are the grid chair's; --kinematic plans with the lattice's")
        margin = 0.2 if args.margin is None else args.margin
        horizon = 10.0 if args.horizon is None else args.horizon
        if args.from_suite is not None:
            doc = json.loads(Path(args.from_suite).read_text(encoding="utf-8"))
            seed = int(doc["suite"]["seed"])
            users = tuple(doc["suite"]["users"])
            cases = [
                (t["family"], int(t["scene"]), int(t["seed"]), f"{args.policy}: {t['outcome']}")
                for t in doc["per_trial"]
                if t["policy"] == args.policy and t["outcome"] != "success"
            ]
            if not any(t["policy"] == args.policy for t in doc["per_trial"]):
                raise ValueError(f"{args.from_suite} has no trial of policy {args.policy!r}")
        else:
            seed, users = args.seed, None
            families = _csv(args.families) if args.families else FAMILY_NAMES
            indices = [int(i) for i in _csv(args.only)] if args.only else list(range(args.scenes))
            cases = [(f, i, trial_seed(seed, f, i, 0), "") for f in families for i in indices]
        rows = []
        plots: list[Path] = []
        for family, index, trial_seed_, note in cases:
            kw = {} if users is None else {"users": users}
            spec = generate_scene(family, index, seed, data_dir=args.data_dir, **kw)
            world = build_scene(spec, args.data_dir)
            for v in speeds:
                if args.kinematic:
                    got: Any = kinematic_oracle(world, trial_seed_, v)
                elif args.predictive:
                    got = predictive_oracle(world, trial_seed_, v, margin=margin, horizon=horizon)
                else:
                    got = oracle(world, trial_seed_, v)
                rows.append((spec.name, note, got))
                print(f"{spec.name}: {v:g} m/s: {rows[-1][2].arrival_s}", file=sys.stderr, flush=True)
            if args.plot is not None:
                from .experiments.oracle import trial_tracks
                from .viz.oracle import plot_oracle_way

                first = rows[-len(speeds)][2]
                xy, tracks = trial_tracks(world, args.policy, trial_seed_)
                if args.predictive:
                    way = first.track
                    legend = "the predictive chair, real motions" if args.kinematic else "the predictive grid chair"
                    reached = "did not arrive" if first.arrival_s is None else f"arrived in {first.arrival_s:.1f} s"
                    arrival = f"knowing only the present,\n{reached} ({first.contacts} contacts)"
                else:
                    way, legend = first.way, "a way with no contact"
                    arrival = "no way" if first.arrival_s is None else f"a way in {first.arrival_s:.1f} s"
                title = f"{spec.name} ({spec.user.impairment}): {arrival} at {first.speed:g} m/s; {args.policy} in grey"
                plots.append(
                    plot_oracle_way(world.walls.segments, world.chair_start, world.chair_goal, way, xy, tracks,
                                    args.plot / f"{spec.name}.png", title, f"{args.policy}, its trial", legend)
                )  # fmt: skip
    except (OSError, KeyError, TypeError) as exc:
        print(f"wheelchair-assist: error: {exc!r}", file=sys.stderr)
        return 2
    except (ValueError, ImportError) as exc:
        return _one_line_error(exc)
    if not rows:
        print("no scene to check (no failure of that policy)")
        return 0
    print((predictive_markdown if args.predictive else oracle_markdown)(rows), end="")
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        lines = [json.dumps({**r.as_dict(), "trial": note}) for _, note, r in rows]  # one answer a line
        args.json.write_text("[\n" + ",\n".join(lines) + "\n]\n")
        print(f"wrote {args.json}")
    for f in plots:
        print(f"wrote {f}")
    return 0


# ---- end of the simulator block ------------------------------------------------------------------


# ---- interactive window: drive and replay (issue 7) ----------------------------------------------


def _window_size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT in pixels, got {text!r}") from None
    if w < 320 or h < 240:
        raise argparse.ArgumentTypeError(f"the window needs at least 320x240 px, got {text!r}")
    return w, h


def _cmd_drive(args: argparse.Namespace) -> int:
    from .recording import RecordingError

    try:
        from .interactive.inputs import GamepadMapping
        from .interactive.scripts import load_script
        from .interactive.session import DriveOptions, DriveSession, default_recording
        from .viz.window import run_drive
    except ImportError as exc:
        print(f"wheelchair-assist: error: {exc}", file=sys.stderr)
        return 2
    if args.headless and args.script is None:
        print("wheelchair-assist: error: --headless needs --script FILE (nobody is there to drive)", file=sys.stderr)
        return 2
    try:
        script = load_script(args.script) if args.script is not None else None
    except RecordingError as exc:
        print(f"wheelchair-assist: error: {exc}", file=sys.stderr)
        return 2
    record = None if args.no_record else (args.record or default_recording(args.scenario))
    source = "script" if script is not None else "keyboard/gamepad"
    opts = DriveOptions(args.scenario, args.policy, args.impairment, args.planner, args.seed, args.timeout, record,
                        source, args.profile)  # fmt: skip
    try:
        session = DriveSession(opts)
    except (ValueError, RecordingError) as exc:
        if isinstance(exc, ConfigError):
            raise
        print(f"wheelchair-assist: error: {exc}", file=sys.stderr)
        return 2
    mapping = GamepadMapping.from_axes(args.axes, args.dead_zone)
    report = run_drive(session, script=script, headless=args.headless, size=args.size, fps=args.fps,
                       mapping=mapping, screenshot=args.screenshot, max_seconds=args.max_seconds)  # fmt: skip
    print(report.render())
    for p in report.recordings:
        print(f"recorded {p}")
    if args.screenshot is not None:
        print(f"wrote {args.screenshot}")
    return 0


def _cmd_replay_window(args: argparse.Namespace) -> int:
    """``replay FILE``: the window; ``--render OUT`` a GIF/MP4; ``--plots DIR`` Fig. 10 plots; ``--resim``
    re-simulates the scenario; ``--rerun`` re-runs the core (both in ``wheelchair_assist.interactive.replay``)."""
    from .interactive.replay import ReplayData, recorded_world, rerun, resimulate
    from .recording import RecordingError, read_recording

    try:
        rec = read_recording(args.file)
        if rec.damage is not None:
            note = f"{rec.damage.render()}\n(wheelchair-assist repair FILE rewrites it whole)"
            print(f"wheelchair-assist: warning: {rec.file} is damaged; reading what is intact: {note}", file=sys.stderr)
        if args.rerun:
            report = rerun(rec, planner_name=args.planner, tolerance=args.tolerance)
            print(report.render())
            switched = [s for s in rec.meta.get("switches", []) if s.get("kind") == "policy"]
            if switched:
                print(f"note: the policy was switched live at t = {switched[0]['t']:.2f} s; the core re-runs with the "
                      "recorded configuration's policy throughout (--resim follows the switches)")  # fmt: skip
            return 0 if report.identical else 1
        if args.resim:
            sim_report = resimulate(rec, args.data_dir)
            print(sim_report.render())
            return 0 if sim_report.identical else 1
        world = recorded_world(rec, args.data_dir)
        data = ReplayData(rec, world)
        if args.render is not None or args.plots is not None:
            if args.render is not None:
                from .viz.window import render_recording

                print(f"wrote {render_recording(data, args.render, size=args.size, fps=args.fps)}")
            if args.plots is not None:
                from .viz.experiment import plot_commands, plot_trajectories

                name = str(rec.meta.get("policy", rec.config.sharing.policy))
                print(f"wrote {plot_commands({name: data.trace()}, args.plots / 'commands.png')}")
                if world is not None:
                    out = plot_trajectories(world, {name: [data.xy]}, args.plots / "trajectory.png", rec.path.name)
                    print(f"wrote {out}")
            return 0
        from .viz.window import run_replay

        frames = run_replay(data, headless=args.headless, size=args.size, speed=args.speed,
                            screenshot=args.screenshot)  # fmt: skip
        print(f"{frames} frames of {len(data)} steps ({data.t[-1] - data.t[0]:.1f} s)")
    except RecordingError as exc:
        print(f"wheelchair-assist: error: {exc}", file=sys.stderr)
        return 2
    except ImportError as exc:
        print(f"wheelchair-assist: error: {exc}", file=sys.stderr)
        return 2
    return 0


def _cmd_repair(args: argparse.Namespace) -> int:
    from .recording import RecordingError, repair_recording

    try:
        file, damage = repair_recording(args.file)
    except RecordingError as exc:
        print(f"wheelchair-assist: error: {exc}", file=sys.stderr)
        return 2
    if damage is None:
        print(f"{file}: whole, nothing to repair")
    else:
        print(f"{file}: repaired ({damage.render()})\nthe original is kept as {file.name}.orig")
    return 0


def _add_interactive_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    from .control import IMPAIRMENTS

    p = sub.add_parser("drive", help="drive a scenario yourself in a window (gamepad or keyboard), assistance live")
    p.add_argument("scenario", nargs="?", default="corridor_group", help="a scenario file or a shipped name")
    p.add_argument("--policy", default="proposed", choices=list(POLICIES), help="the sharing policy at the start")
    p.add_argument("--impairment", default=None, choices=list(IMPAIRMENTS),
                   help="between your hand and the joystick (default: the scenario's)")  # fmt: skip
    p.add_argument("--planner", default=None, help="planner name (default: the scenario's, else riskrrt)")
    p.add_argument("--seed", type=int, default=0, help="the trial's seed (people, laser, goals)")
    p.add_argument("--timeout", type=float, default=None, metavar="S", help="end the trial after S s (default 1 h)")
    p.add_argument("--record", type=Path, default=None, metavar="FILE.mcap",
                   help="where to record (default results/recordings/drive-SCENARIO-TIME.mcap)")  # fmt: skip
    p.add_argument("--no-record", action="store_true", help="record nothing")
    p.add_argument("--script", type=Path, default=None, metavar="FILE",
                   help="joystick from a script (.yaml, .csv) or a recording (.mcap) instead of a person")  # fmt: skip
    p.add_argument("--headless", action="store_true", help="no window, as fast as possible (needs --script)")
    p.add_argument("--axes", default="0,-1", metavar="X,Y", help="gamepad stick axes; a leading - inverts (F310: 0,-1)")
    p.add_argument("--dead-zone", type=float, default=0.1, help="the gamepad stick's own radial dead zone")
    p.add_argument("--fps", type=float, default=30.0, help="frames per second (headless: per simulated second)")
    p.add_argument("--size", type=_window_size, default=(1280, 800), metavar="WxH", help="window size in px")
    p.add_argument("--screenshot", type=Path, default=None, metavar="PNG", help="save the last frame")
    p.add_argument("--max-seconds", type=float, default=None, metavar="S", help="stop after S simulated seconds")
    p.add_argument(
        "--profile", type=Path, default=None, metavar="PROFILE", help="a user profile (wheelchair-assist learn)"
    )
    p.set_defaults(handler=_cmd_drive)

    p = sub.add_parser("replay", help="play a recording in the window, render it (GIF/MP4, plots), or re-run it")
    p.add_argument("file", type=Path, metavar="FILE", help="a recording (.mcap or its bag directory)")
    p.add_argument("--render", type=Path, default=None, metavar="OUT", help="write a .gif or .mp4, no window")
    p.add_argument("--plots", type=Path, default=None, metavar="DIR", help="write the Fig. 10-style plots")
    p.add_argument("--resim", action="store_true", help="re-simulate the recorded scenario and compare the states")
    p.add_argument("--rerun", action="store_true", help="re-run the core on the recorded inputs and compare")
    p.add_argument("--planner", default=None, help="with --rerun: another planner")
    p.add_argument("--tolerance", type=float, default=1e-6, help="with --rerun: |dv|, |domega| counted as a difference")
    p.add_argument("--data-dir", type=Path, default=None, metavar="DIR", help="where replayed trajectory files are")
    p.add_argument("--headless", action="store_true", help="play through once without a window")
    p.add_argument("--fps", type=float, default=5.0, help="frames per second of --render")
    p.add_argument("--speed", type=float, default=1.0, help="playback speed")
    p.add_argument("--size", type=_window_size, default=(800, 500), metavar="WxH", help="frame size in px")
    p.add_argument("--screenshot", type=Path, default=None, metavar="PNG", help="save the last frame")
    p.set_defaults(handler=_cmd_replay_window)

    p = sub.add_parser("repair", help="rewrite a recording cut short by a crash (or with corrupt chunks) whole")
    p.add_argument("file", type=Path, metavar="FILE", help="a recording (.mcap or its bag directory)")
    p.set_defaults(handler=_cmd_repair)


# ---- end of the interactive block ----------------------------------------------------------------


# ---- ROS 2: the node, the simulated chair over ROS, replay (issue 6) -----------------------------

_ROS_HINT = "the ROS 2 commands need the ros extra: pip install 'wheelchair-assist[ros]'"


def _ros_import_error(exc: ImportError) -> int:
    print(f"wheelchair-assist: error: {exc} ({_ROS_HINT})", file=sys.stderr)
    return 2


def _cmd_ros(args: argparse.Namespace) -> int:
    try:
        from .ros.node import run_node
    except ImportError as exc:
        return _ros_import_error(exc)
    from .recording import RecordingError

    try:
        return run_node(args.params, args.record, args.ros_args, args.profile, autostart=not args.no_autostart)
    except RecordingError as exc:
        print(f"wheelchair-assist: error: {exc}", file=sys.stderr)
        return 2
    except RuntimeError as exc:  # the planner process did not start
        print(f"wheelchair-assist: error: {exc}", file=sys.stderr)
        return 1


def _cmd_ros_setup(args: argparse.Namespace) -> int:
    # Imports nothing of rclpy: it generates message packages for it.
    from .ros.interfaces import ros_setup

    names = tuple(n for n in args.packages.split(",") if n) if args.packages else None
    try:
        return ros_setup(args.prefix, force=args.force, names=names, keep=args.keep)
    except KeyError as exc:
        print(f"wheelchair-assist: error: {exc.args[0]}", file=sys.stderr)
        return 2


def _cmd_ros_sim(args: argparse.Namespace) -> int:
    if args.write_params is not None or args.write_map is not None:
        import yaml

        # Imports nothing of rclpy: the files can be written where ROS is not installed.
        from .io.maps import write_map
        from .perception.mapping import segment_cells
        from .ros.params import params_from_mapping, scenario_params
        from .sim import load_scenario

        world = load_scenario(args.scenario, data_dir=args.data_dir)
        if args.write_map is not None:
            occupied, free, origin = segment_cells(world.walls.segments)
            image = write_map(args.write_map, occupied, free, 0.05, origin)
            print(f"wrote {args.write_map} and {image}")
        if args.write_params is not None:
            mapping = scenario_params(world, args.policy, args.people)
            if args.write_map is not None:  # the node localises itself in that map
                mapping["node"].update(localization="icp", map=str(Path(args.write_map).resolve()))
            params_from_mapping(mapping, source=str(args.write_params))  # the file must load back
            args.write_params.write_text(yaml.safe_dump(mapping, sort_keys=False), encoding="utf-8")
            print(f"wrote {args.write_params}")
        return 0
    try:
        from .ros.simbridge import run_sim
    except ImportError as exc:
        return _ros_import_error(exc)
    return run_sim(
        str(args.scenario),
        params_path=None if args.params is None else str(args.params),
        seed=args.seed,
        rate=args.rate,
        people=args.people,
        joystick=args.joystick,
        timeout=args.timeout,
        wait=args.wait,
        json_out=None if args.json is None else str(args.json),
        data_dir=None if args.data_dir is None else str(args.data_dir),
        ros_args=args.ros_args,
        odom_drift=args.odom_drift,
    )


def _add_ros_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    ros_args = argparse.ArgumentParser(add_help=False)
    ros_args.add_argument(
        "--ros-args",
        nargs=argparse.REMAINDER,
        dest="ros_args",
        default=[],
        help="everything after it goes to ROS 2 (-p name:=value, -r __ns:=/ns, --params-file F)",
    )
    p = sub.add_parser("ros", parents=[ros_args], help="the ROS 2 node: joy, scan, odom in; cmd_vel, markers out")
    p.add_argument("--params", type=Path, default=None, metavar="FILE", help="parameter file (YAML)")
    p.add_argument("--record", type=Path, default=None, metavar="FILE.mcap", help="record inputs and outputs")
    p.add_argument(
        "--profile", type=Path, default=None, metavar="PROFILE", help="a user profile (wheelchair-assist learn)"
    )
    p.add_argument(
        "--no-autostart", action="store_true", help="stay unconfigured until a lifecycle manager configures the node"
    )
    p.set_defaults(handler=_cmd_ros)

    p = sub.add_parser(
        "ros-setup", help="generate the message packages with no wheels (tf2_msgs, people_msgs, leg_tracker) for rclpy"
    )
    p.add_argument("--prefix", type=Path, default=None, metavar="DIR", help="install prefix (default: this venv)")
    p.add_argument("--force", action="store_true", help="build again packages that already import")
    p.add_argument("--packages", default="", metavar="A,B", help="only these packages (default: all)")
    p.add_argument("--keep", type=Path, default=None, metavar="DIR", help="build in DIR and keep sources and logs")
    p.set_defaults(handler=_cmd_ros_setup)

    p = sub.add_parser("ros-sim", parents=[ros_args], help="a simulated chair over ROS 2 for the node to drive")
    p.add_argument("scenario", help="a scenario YAML file or a shipped name (corridor_group, ...)")
    p.add_argument("--params", type=Path, default=None, metavar="FILE", help="the node's parameter file (topics, joy)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--rate", type=float, default=1.0, help="simulated seconds per wall-clock second (default 1)")
    p.add_argument("--people", action="store_true", help="also publish the people in sight (PoseArray)")
    p.add_argument("--joystick", default="sim", choices=["sim", "real"], help="simulated user, or a real joy driver")
    p.add_argument("--timeout", type=float, default=None, metavar="S", help="end the episode after S simulated s")
    p.add_argument("--wait", type=float, default=30.0, metavar="S", help="how long to wait for the node (wall s)")
    p.add_argument("--json", type=Path, default=None, metavar="OUT", help="write the report as JSON")
    p.add_argument("--data-dir", type=Path, default=None, metavar="DIR", help="where replayed trajectory files are")
    p.add_argument("--write-params", type=Path, default=None, metavar="FILE", help="write the node's parameters, exit")
    p.add_argument(
        "--write-map",
        type=Path,
        default=None,
        metavar="MAP.yaml",
        help="write the scenario's walls as a map_server map, exit (with --write-params: node.localization icp)",
    )
    p.add_argument("--policy", default=None, help="with --write-params: the sharing policy")
    p.add_argument(
        "--odom-drift",
        type=int,
        default=None,
        metavar="SEED",
        help="publish odometry that drifts from the true pose (eval localization's seeded model), as wheels do",
    )
    p.set_defaults(handler=_cmd_ros_sim)


# ---- end of the ROS 2 block ----------------------------------------------------------------------
# ---- reliability: fault injection (issue 8) --------------------------------------------------------


def _cmd_faults(args: argparse.Namespace) -> int:
    from .bench.common import write_json
    from .experiments.faults import FaultOptions, render, run_faults
    from .sim.faults import FAULTS

    faults = tuple(f.strip() for f in args.faults.split(",") if f.strip()) if args.faults else tuple(FAULTS)
    unknown = [f for f in faults if f not in FAULTS]
    if unknown:
        print(f"wheelchair-assist: error: unknown fault {unknown[0]!r}; known: {', '.join(FAULTS)}", file=sys.stderr)
        return 2
    opts = FaultOptions(scenario=args.scenario, policy=args.policy, planner=args.planner, faults=faults,
                        trials=args.trials, seed=args.seed, workers=args.workers,
                        data_dir=None if args.data_dir is None else str(args.data_dir))  # fmt: skip
    report = run_faults(opts)
    print(render(report))
    write_json(report, args.json)
    if args.json is not None:
        print(f"wrote {args.json}")
    return 0


def _add_faults_command(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("faults", help="fault injection over seeded trials: sensors, inputs and planner failing")
    p.add_argument("--trials", type=int, default=20, help="trials per fault (and per baseline)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--faults", default=None, help="comma-separated faults (default: all)")
    p.add_argument("--scenario", default="corridor_group", help="a scenario file or a shipped name")
    p.add_argument("--policy", default="proposed", choices=["uniform", "proposed", "confidence"])
    p.add_argument("--planner", default="riskrrt")
    p.add_argument("--workers", type=int, default=1, help="worker processes")
    p.add_argument("--data-dir", type=Path, default=None, metavar="DIR")
    p.add_argument("--json", type=Path, default=None, metavar="OUT", help="write the report as JSON")
    p.set_defaults(handler=_cmd_faults)


# ---- end of the reliability block ------------------------------------------------------------------


# ---- learning the user's habits (issue 9) ---------------------------------------------------------


def _cmd_learn(args: argparse.Namespace) -> int:
    from .config import load_config
    from .learning import LearnConfig, learn_profile, map_grid, read_logs, save_profile
    from .recording import RecordingError

    cfg = load_config(args.config, LearnConfig) if args.config is not None else LearnConfig()
    try:
        logs = read_logs(args.logs)
    except RecordingError as exc:
        print(f"wheelchair-assist: error: {exc}", file=sys.stderr)
        return 2
    except ImportError as exc:
        print(f"wheelchair-assist: error: {exc}", file=sys.stderr)
        return 2
    grid = None
    source = ""
    if not args.no_prior:
        segments = None
        if args.map is not None:
            from .sim import load_scenario

            world = load_scenario(args.map, args.data_dir)
            segments, source = world.walls.segments, f"walls of {world.name}"
        try:
            grid, found = map_grid(logs, cfg, segments)
            source = source or found
        except ConfigError as exc:
            print(f"wheelchair-assist: warning: {exc}; learning the goals only", file=sys.stderr)
    result = learn_profile(
        logs,
        grid=grid,
        grid_source=source,
        cfg=cfg,
        user=args.user,
        fit_assistance=args.fit_assistance,
        sources=[str(p) for p in args.logs],
    )
    print("\n".join(result.report))
    out = save_profile(result.profile, args.out)
    print(f"wrote {out}")
    return 0


def _cmd_habits(args: argparse.Namespace) -> int:
    import os

    from .experiments import habits
    from .learning import load_profile
    from .sim import load_scenario

    workers = args.workers if args.workers is not None else max(1, min(2, os.cpu_count() or 1))
    out = Path(args.out)
    if args.what == "experiment":
        opts = habits.HabitsOptions(
            scenario=args.scenario,
            train_trips=args.train_trips,
            test_trips=args.test_trips,
            seed=args.seed,
            policy=args.policy,
            planner=args.planner,
            workers=workers,
            out=out,
            fit_users=tuple(u.strip() for u in args.users.split(",") if u.strip()),
            fit_sessions=args.sessions,
            fit_trips=args.fit_trips,
            light=not args.full,
        )
        _, written = habits.run_habits(opts)
        for p in written:
            print(f"wrote {p}")
        return 0
    world = load_scenario(args.scenario)
    if args.user is not None:
        world = world.with_user(args.user)
    if args.what == "simulate":
        doc = habits.simulate(
            world,
            args.trips,
            args.seed,
            out,
            policy=args.policy,
            planner=args.planner,
            start=args.start,
            workers=workers,
            light=not args.full,
        )
        print(f"wrote {len(doc['trips'])} recordings and {out / 'session.json'}")
        return 0
    if args.what == "evaluate":
        import json

        profile = load_profile(args.profile)
        conditions = tuple(c.strip() for c in args.conditions.split(",") if c.strip())
        result: dict[str, object] = {"scenario": world.name}
        if args.truth is not None:
            session = json.loads(Path(args.truth).read_text(encoding="utf-8"))
            result["places"] = habits.place_recovery(world, profile, session)
        result["evaluation"] = habits.evaluate(
            world,
            profile,
            args.trips,
            args.seed,
            conditions=conditions,
            policy=args.policy,
            planner=args.planner,
            start=args.start,
            workers=workers,
        )
    else:
        users = [u.strip() for u in args.users.split(",") if u.strip()]
        result = {
            "scenario": world.name,
            "interval": habits.fit_users(
                world,
                users,
                args.sessions,
                args.trips,
                args.seed,
                policy=args.policy,
                planner=args.planner,
                workers=workers,
            ),
        }
    for p in habits.write_doc(result, out):
        print(f"wrote {p}")
    return 0


def _add_learning_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("learn", help="learn a user profile (frequent goals, goal prior, interval) from recordings")
    p.add_argument("logs", nargs="+", type=Path, metavar="LOGS", help="recordings (or folders of recordings)")
    p.add_argument("--out", type=Path, required=True, metavar="PROFILE", help="the profile file to write (YAML)")
    p.add_argument("--map", default=None, metavar="SCENARIO", help="the walls to learn the prior on (a scenario)")
    p.add_argument("--data-dir", type=Path, default=None, metavar="DIR", help="data files the scenario names")
    p.add_argument("--no-prior", action="store_true", help="learn the goals only (no max-ent IRL prior)")
    p.add_argument("--fit-assistance", action="store_true", help="enable the fitted [d_Amin, d_Amax] in the profile")
    p.add_argument("--user", default="", help="the user's name, stored in the profile")
    p.add_argument("--config", type=Path, default=None, metavar="YAML", help="learning parameters (LearnConfig)")
    p.set_defaults(handler=_cmd_learn)

    p = sub.add_parser("habits", help="the habits experiment in simulation: simulate, evaluate, fit, experiment")
    what = p.add_subparsers(dest="what", metavar="WHAT", required=True)
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--seed", type=int, default=0, help="master seed")
    common.add_argument("--out", type=Path, default=Path("results/habits"), metavar="DIR", help="output folder")
    common.add_argument("--policy", default="proposed", help="sharing policy of the trips")
    common.add_argument("--planner", default=None, help="planner name (default: riskrrt when available)")
    common.add_argument("--workers", type=int, default=None, help="worker processes (default: min(2, CPUs))")
    scen = argparse.ArgumentParser(add_help=False)
    scen.add_argument("scenario", nargs="?", default="floor_rooms", help="a scenario with places and a roadmap")
    scen.add_argument("--user", default=None, help="the simulated user's impairment (default: the scenario's)")
    scen.add_argument("--start", default=None, metavar="PLACE", help="the place the session starts at")
    q = what.add_parser("simulate", parents=[common, scen], help="record a session of trips (MCAP) and session.json")
    q.add_argument("--trips", type=int, default=40)
    q.add_argument("--full", action="store_true", help="record the laser too (about 10x larger)")
    q = what.add_parser("evaluate", parents=[common, scen], help="the same test trips without and with a profile")
    q.add_argument("--profile", type=Path, required=True, metavar="PROFILE")
    q.add_argument("--trips", type=int, default=30)
    q.add_argument("--truth", type=Path, default=None, metavar="JSON", help="the training session.json (places)")
    q.add_argument("--conditions", default="none,goals,learned", help="none, goals, learned (comma list)")
    q = what.add_parser("fit", parents=[common, scen], help="the interval fitted to simulated users")
    q.add_argument("--users", default="none,oversteer,understeer", help="impairments, comma-separated")
    q.add_argument("--sessions", type=int, default=6)
    q.add_argument("--trips", type=int, default=4, help="trips per session")
    q = what.add_parser("experiment", parents=[common], help="simulate, learn, evaluate and fit in one run")
    q.add_argument("scenario", nargs="?", default="floor_rooms")
    q.add_argument("--train-trips", type=int, default=40)
    q.add_argument("--test-trips", type=int, default=30)
    q.add_argument("--users", default="none,oversteer,understeer", help="users of the interval fit")
    q.add_argument("--sessions", type=int, default=6, help="sessions per user of the interval fit (0: none)")
    q.add_argument("--fit-trips", type=int, default=4, help="trips per fit session")
    q.add_argument("--full", action="store_true", help="record the laser too")
    p.set_defaults(handler=_cmd_habits)


# ---- end of the learning block --------------------------------------------------------------------


def build_parser() -> argparse.ArgumentParser:
    from . import bench

    parser = argparse.ArgumentParser(
        prog="wheelchair-assist",
        description="Semi-autonomous, human-aware wheelchair driving (Narayanan, Spalanzani, Babel, IROS 2016).",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    p = sub.add_parser("demo", help="a scripted pass along a wall and a person: d_A, alpha_v, alpha_omega")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--policy", default="proposed", choices=list(POLICIES))
    p.add_argument("--plot", type=Path, default=None, metavar="PNG", help="write a figure (needs the viz extra)")
    p.set_defaults(handler=_cmd_demo)

    p = sub.add_parser("bench", help="benchmarks, ours beside a peer, as ratios (list: the names)")
    p.add_argument("name", choices=[*bench.BENCHMARKS, "list"])
    p.add_argument("--json", type=Path, default=None, metavar="OUT", help="write the report as JSON")
    p.add_argument("--quick", action="store_true", help="a shorter run (fewer repeats)")
    p.add_argument("--hours", type=float, default=None, metavar="H", help="soak: hours of simulated time (2)")
    p.add_argument("--seconds", type=float, default=None, metavar="S", help="fuzz-scenarios: time bound (60)")
    p.add_argument("--tracemalloc", action="store_true", help="soak: also trace Python allocations (about 4x slower)")
    p.set_defaults(handler=_cmd_bench)

    p = sub.add_parser("check-config", help="validate an assistant parameter file (YAML)")
    p.add_argument("file", type=Path)
    p.add_argument("--show", action="store_true", help="print the full configuration with defaults")
    p.set_defaults(handler=_cmd_check_config)
    _add_sim_commands(sub)  # simulator and experiments (issue 4)
    _add_sweep_command(sub)  # parameter sweeps (issue 16)
    _add_mechanism_commands(sub)  # what a stored sweep says, point by point (issue 18)
    _add_suite_command(sub)  # scene families and the suite (issue 19)
    _add_eval_parser(sub)  # perception on recorded data (issue 5)
    _add_map_parser(sub)  # maps for localisation (issue 14)
    _add_interactive_commands(sub)  # the interactive window: drive, replay (issue 7)
    _add_ros_commands(sub)  # ROS 2 node, simulated chair, replay (issue 6)
    _add_faults_command(sub)  # fault injection (issue 8)
    _add_learning_commands(sub)  # learning the user's habits (issue 9)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    handler: Handler | None = getattr(args, "handler", None)
    if handler is None:
        parser.print_help()
        return 0
    try:
        return handler(args)
    except ConfigError as exc:
        print(f"wheelchair-assist: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("wheelchair-assist: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
