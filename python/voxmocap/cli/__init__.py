"""The voxmocap command line: one module a command, each with add_parser(subparsers) and
run(args); this module builds the parser, sets up logging and turns errors into messages."""

from __future__ import annotations

import argparse
import importlib
import shlex
import sys

# Modules of this package, in the order `voxmocap --help` lists their commands.
COMMANDS = ("demo", "devices", "record", "import_recording", "simulate", "train", "fit_offsets", "evaluate", "score",
            "train_baseline", "calibrate", "calibrate_confidence", "capture", "export", "view")


def _version() -> str:
    from voxmocap import __version__

    return __version__


def _global_options(suppress: bool) -> argparse.ArgumentParser:
    """--verbose and --quiet, accepted before the command and after it. After it, the
    defaults are suppressed so that a flag given before the command is not reset."""
    p = argparse.ArgumentParser(add_help=False)
    default = argparse.SUPPRESS if suppress else False
    p.add_argument("--verbose", action="store_true", default=default,
                   help="log each stage (training levels, ...) and what libraries report")
    p.add_argument("--quiet", action="store_true", default=default, help="no progress bars")
    return p


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="voxmocap", description=__doc__.split("\n\n")[0],
                                     parents=[_global_options(suppress=False)])
    parser.add_argument("--version", action="version", version=f"voxmocap {_version()}")
    sub = parser.add_subparsers(dest="command", required=True)
    common = _global_options(suppress=True)
    add_parser = sub.add_parser

    def add_with_common(*args, **kwargs):
        kwargs.setdefault("parents", []).append(common)
        return add_parser(*args, **kwargs)

    sub.add_parser = add_with_common
    for name in COMMANDS:
        importlib.import_module(f"voxmocap.cli.{name}").add_parser(sub)
    sub.add_parser = add_parser
    return parser


def main(argv: list[str] | None = None) -> int:
    from voxmocap.terminal import setup_logging

    argv = sys.argv[1:] if argv is None else list(argv)
    args = build_parser().parse_args(argv)
    args.command_line = "voxmocap " + shlex.join(argv)
    setup_logging(verbose=args.verbose)
    try:
        return args.func(args)
    except (ValueError, RuntimeError, OSError) as e:
        print(f"voxmocap: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
