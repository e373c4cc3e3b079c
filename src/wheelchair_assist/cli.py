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
