"""`gaitstudio`: one command, one subcommand per module in app/commands/."""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import sys
from collections.abc import Sequence

from engine.errors import StudioError

log = logging.getLogger("gaitstudio")

# Subcommand modules, each with `register(subparsers)` that sets `func(args) -> int` as default.
COMMANDS = [
    "app.commands.enhance",
    "app.commands.models",
    "app.commands.motion",
    "app.commands.export",
    "app.commands.import_",
    "app.commands.upload",
    "app.commands.serve",
    "app.commands.simulate",
    "app.commands.jobs",
    "app.commands.worker",
    "app.commands.bench",
    "app.commands.calibrate",
]


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every subcommand registered."""
    parser = argparse.ArgumentParser(
        prog="gaitstudio",
        description="Author, simulate, enhance and export keyframe gaits for humanoid robots.",
    )
    parser.add_argument("-v", "--verbose", action="count", default=0, help="more log output")
    parser.add_argument(
        "--data-dir",
        default=os.environ.get("GAITSTUDIO_DATA"),
        help="data directory (job store, autosaves); default $GAITSTUDIO_DATA, else the user's",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in COMMANDS:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the process exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    level = logging.WARNING - 10 * min(args.verbose, 2) if args.verbose else logging.INFO
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s")
    try:
        return int(args.func(args) or 0)
    except StudioError as e:
        print(f"gaitstudio {args.command}: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"gaitstudio {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
