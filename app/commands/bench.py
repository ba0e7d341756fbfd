"""`gaitstudio bench`: run the benchmarks of tests/bench/ (the same as `make bench`)."""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path

from app.commands import help_of
from engine.errors import StudioError

ROOT = Path(__file__).resolve().parents[2]


def register(sub: argparse._SubParsersAction) -> None:
    """Add `bench` to the command line."""
    p = sub.add_parser("bench", help=help_of("bench"))
    p.add_argument(
        "names",
        nargs="*",
        help="benchmark modules, e.g. bench_dynamics or sensitivity (default: all)",
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help="short versions where a benchmark has one (sensitivity)",
    )
    p.set_defaults(func=cmd_bench)


def cmd_bench(args: argparse.Namespace) -> int:
    """Run the benchmark runner in the source checkout; returns its exit status."""
    if not (ROOT / "tests" / "bench" / "__main__.py").is_file():
        raise StudioError(f"{ROOT}: no tests/bench here; benchmarks run from a source checkout")
    env = {**os.environ, **({"GAITSTUDIO_BENCH_QUICK": "1"} if args.quick else {})}
    return subprocess.call([sys.executable, "-m", "tests.bench", *args.names], cwd=ROOT, env=env)
