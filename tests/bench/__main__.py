"""Runs every benchmark module (or those named on the command line); results go to results/."""

from __future__ import annotations

import argparse
import importlib
import logging
import pkgutil
import sys
from pathlib import Path

import tests.bench as bench_pkg

RESULTS = Path(__file__).resolve().parents[2] / "results"


def main() -> int:
    """Run the benchmarks; each writes Markdown and JSON under results/ and prints its table."""
    parser = argparse.ArgumentParser(prog="make bench")
    parser.add_argument("names", nargs="*", help="benchmark module names (default: all)")
    args = parser.parse_args()
    logging.basicConfig(level=logging.INFO, format="%(name)s: %(message)s")
    names = args.names or sorted(
        m.name for m in pkgutil.iter_modules(bench_pkg.__path__) if m.name.startswith("bench_")
    )
    RESULTS.mkdir(exist_ok=True)
    for name in names:
        name = name if name.startswith("bench_") else f"bench_{name}"  # `bench sensitivity`
        module = importlib.import_module(f"tests.bench.{name}")
        print(f"\n=== {name} ===", flush=True)
        module.main(RESULTS)
    return 0


if __name__ == "__main__":
    sys.exit(main())
