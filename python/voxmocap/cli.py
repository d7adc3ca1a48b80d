"""The voxmocap command line."""

from __future__ import annotations

import argparse
import sys


def _cmd_demo(args: argparse.Namespace) -> int:
    from voxmocap.demo import run_demo

    run_demo(num_sensors=args.sensors, seed=args.seed)
    return 0


def _cmd_version(args: argparse.Namespace) -> int:
    import voxmocap

    print(voxmocap.__version__)
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="voxmocap", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    demo = sub.add_parser("demo", help="run the built-in demonstration on defaults")
    demo.add_argument("--sensors", type=int, default=3, help="number of sensors in the ring (default 3)")
    demo.add_argument("--seed", type=int, default=0, help="seed of the rig jitter")
    demo.set_defaults(func=_cmd_demo)
    version = sub.add_parser("version", help="print the version")
    version.set_defaults(func=_cmd_version)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, RuntimeError, OSError) as e:
        print(f"voxmocap: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
