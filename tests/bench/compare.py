"""Same-run comparison of benchmarks between this tree and an older commit (e.g. a parent).

``python -m tests.bench.compare --base REV [--rounds N] NAME...`` checks REV out into a temporary
git worktree, then runs each named benchmark alternately in the base tree and in this tree
(``python -m tests.bench NAME`` with the same interpreter, each in its own process), ``--rounds``
times, so that both see the same machine load. Every numeric key of the benchmarks' JSON results
is reported as the base's and this tree's median and the median of the per-round ratios
this / base. Results: ``results/compare.md`` and ``results/compare.json``.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

log = logging.getLogger(__name__)
HERE = Path(__file__).resolve().parents[2]


def run_bench(tree: Path, name: str, timeout_s: float) -> dict:
    """Run benchmark ``name`` in ``tree`` in a fresh process; its JSON result as a dict."""
    env = {**os.environ, "PYTHONPATH": str(tree)}
    subprocess.run(
        [sys.executable, "-m", "tests.bench", name],
        cwd=tree,
        env=env,
        check=True,
        timeout=timeout_s,
        stdout=subprocess.DEVNULL,
    )
    return json.loads((tree / "results" / f"{name}.json").read_text())


def numeric(result: dict, prefix: str = "") -> dict[str, float]:
    """The numeric leaves of a JSON result, keyed by dotted path (booleans excluded)."""
    out: dict[str, float] = {}
    for key, value in result.items():
        path = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(numeric(value, f"{path}."))
        elif isinstance(value, int | float) and not isinstance(value, bool):
            out[path] = float(value)
    return out


def compare(base: Path, head: Path, names: list[str], rounds: int, timeout_s: float) -> dict:
    """Alternate base/head runs of each benchmark; per key: medians and median paired ratio."""
    table: dict[str, dict] = {}
    for name in names:
        pairs: list[tuple[dict[str, float], dict[str, float]]] = []
        for i in range(rounds):
            log.info("%s round %d/%d", name, i + 1, rounds)
            b = numeric(run_bench(base, name, timeout_s))
            h = numeric(run_bench(head, name, timeout_s))
            pairs.append((b, h))
        keys = [k for k in pairs[0][1] if all(k in b and k in h for b, h in pairs)]
        rows = {}
        for k in keys:
            bv = np.array([b[k] for b, _ in pairs])
            hv = np.array([h[k] for _, h in pairs])
            with np.errstate(divide="ignore", invalid="ignore"):
                ratio = float(np.median(hv / bv)) if np.all(bv != 0) else None
            rows[k] = {"base": float(np.median(bv)), "head": float(np.median(hv)), "ratio": ratio}
        table[name] = rows
    return table


def write(results: Path, base_rev: str, rounds: int, table: dict) -> None:
    """Write compare.json and compare.md under ``results``."""
    results.mkdir(exist_ok=True)
    doc = {"base": base_rev, "rounds": rounds, "load_average_1min": os.getloadavg()[0], **table}
    (results / "compare.json").write_text(json.dumps(doc, indent=1))
    lines = [f"# This tree vs {base_rev} ({rounds} alternating rounds, medians)", ""]
    for name, rows in table.items():
        lines += [f"## {name}", "", "| key | base | this | this / base |", "|---|---|---|---|"]
        for k, r in rows.items():
            ratio = "—" if r["ratio"] is None else f"{r['ratio']:.3f}"
            lines.append(f"| {k} | {r['base']:.6g} | {r['head']:.6g} | {ratio} |")
        lines.append("")
    (results / "compare.md").write_text("\n".join(lines))
    print("\n".join(lines))


def main() -> int:
    """Parse the command line, run the comparison, write the results."""
    parser = argparse.ArgumentParser(prog="python -m tests.bench.compare")
    parser.add_argument("names", nargs="+", help="benchmark names, e.g. bench_dynamics")
    parser.add_argument("--base", required=True, help="the commit to compare against")
    parser.add_argument("--rounds", type=int, default=3, help="alternating rounds (default 3)")
    parser.add_argument("--timeout", type=float, default=1800.0, help="seconds per run")
    args = parser.parse_args()
    if args.rounds < 1:
        parser.error("--rounds must be at least 1")
    logging.basicConfig(level=logging.INFO, format="%(name)s: %(message)s")
    names = [n if n.startswith("bench_") else f"bench_{n}" for n in args.names]
    with tempfile.TemporaryDirectory(prefix="gaitstudio-bench-base-") as tmp:
        base = Path(tmp) / "base"
        subprocess.run(
            ["git", "-C", str(HERE), "worktree", "add", "--detach", str(base), args.base],
            check=True,
            stdout=subprocess.DEVNULL,
        )
        try:
            table = compare(base, HERE, names, args.rounds, args.timeout)
        finally:
            remove = ["git", "-C", str(HERE), "worktree", "remove", "--force", str(base)]
            subprocess.run(remove, check=False)
    write(HERE / "results", args.base, args.rounds, table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
