"""The ``wheelchair-assist`` command line: ``main(argv=None) -> int``.

Subcommands import their modules lazily so that ``--help`` is fast and optional extras are only
needed by the commands that use them. A bad configuration file gives one line on stderr naming the
file and the key, and exit status 2.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

from . import __version__
from .config import ConfigError

Handler = Callable[[argparse.Namespace], int]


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
    kwargs = {}
    if args.quick:
        kwargs["quick"] = True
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


# ---- simulator and experiments (issue 4) ---------------------------------------------------------


def _experiment_options(args: argparse.Namespace, scenario: str, frameworks: tuple[str, ...]) -> object:
    import os

    from .experiments.reproduce import ExperimentOptions

    workers = args.workers if args.workers is not None else max(1, min(2, os.cpu_count() or 1))
    return ExperimentOptions(
        scenario=scenario,
        frameworks=frameworks,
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
    )


def _run_and_report(opts: object) -> int:
    from .experiments.reproduce import ExperimentOptions, run_experiment, summary_lines

    assert isinstance(opts, ExperimentOptions)
    try:
        batch, written = run_experiment(opts)
    except ValueError as exc:
        if isinstance(exc, ConfigError):
            raise
        print(f"wheelchair-assist: error: {exc}", file=sys.stderr)
        return 2
    for line in summary_lines(batch):
        print(line)
    for p in written:
        print(f"wrote {p}")
    return 0


def _cmd_reproduce(args: argparse.Namespace) -> int:
    frameworks = tuple(f.strip() for f in args.frameworks.split(",") if f.strip())
    return _run_and_report(_experiment_options(args, "corridor_group", frameworks))


def _cmd_run(args: argparse.Namespace) -> int:
    policy = args.policy
    frameworks = (
        ("none", "uniform", "proposed", "confidence")
        if policy == "all"
        else tuple(p.strip() for p in policy.split(",") if p.strip())
    )
    return _run_and_report(_experiment_options(args, str(args.scenario), frameworks))


def _add_batch_options(p: argparse.ArgumentParser, trials: int) -> None:
    p.add_argument("--trials", type=int, default=trials, help=f"trials per framework (default {trials})")
    p.add_argument("--seed", type=int, default=0, help="master seed; per-trial seeds derive from it")
    p.add_argument("--workers", type=int, default=None, help="worker processes (default: min(2, CPUs))")
    p.add_argument("--out", type=Path, default=Path("results"), metavar="DIR", help="output folder")
    p.add_argument("--user", default=None, help="impairment: right-weak, left-weak, tremor, lag, none (a+b chains)")
    p.add_argument("--planner", default=None, help="planner name (default: riskrrt when available, else direct)")
    p.add_argument("--data-dir", type=Path, default=None, metavar="DIR", help="where replayed trajectory files are")
    p.add_argument("--timeout", type=float, default=None, metavar="S", help="shorter trials (s)")
    p.add_argument("--no-figures", action="store_true", help="only results.json and table.md")
    p.add_argument("--no-animations", action="store_true", help="no GIFs")


def _add_sim_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("reproduce", help="the paper's experiment (Table I) in simulation: corridor_group")
    _add_batch_options(p, 30)
    p.add_argument("--frameworks", default="none,uniform,proposed,confidence", help="comma-separated sharing policies")
    p.set_defaults(handler=_cmd_reproduce)
    p = sub.add_parser("run", help="trials of any scenario file (or a shipped scenario's name)")
    p.add_argument("scenario", help="a scenario YAML file or a shipped name (corridor_group, doorway, ...)")
    p.add_argument("--policy", default="all", help="none, uniform, proposed, confidence, all, or a comma list")
    _add_batch_options(p, 10)
    p.set_defaults(handler=_cmd_run)


# ---- end of the simulator block ------------------------------------------------------------------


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
    p.add_argument("--policy", default="proposed", choices=["none", "uniform", "proposed", "confidence"])
    p.add_argument("--plot", type=Path, default=None, metavar="PNG", help="write a figure (needs the viz extra)")
    p.set_defaults(handler=_cmd_demo)

    p = sub.add_parser("bench", help="benchmarks, ours beside a peer, as ratios (list: the names)")
    p.add_argument("name", choices=[*bench.BENCHMARKS, "list"])
    p.add_argument("--json", type=Path, default=None, metavar="OUT", help="write the report as JSON")
    p.add_argument("--quick", action="store_true", help="a shorter run (fewer repeats)")
    p.set_defaults(handler=_cmd_bench)

    p = sub.add_parser("check-config", help="validate an assistant parameter file (YAML)")
    p.add_argument("file", type=Path)
    p.add_argument("--show", action="store_true", help="print the full configuration with defaults")
    p.set_defaults(handler=_cmd_check_config)
    _add_sim_commands(sub)  # simulator and experiments (issue 4)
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
