"""The long fuzz run: tests/hardening/test_fuzz.py with ``FUZZ_SCALE``× the examples of `make test`.

Runs the properties in a fresh pytest process (random, not the fixed examples of `make test`), so
its peak resident memory is the whole process's: the must-show is below 1 GB. Reports per run
the examples' scale, the outcome, the wall time and the peak RSS.
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
FUZZ_SCALE = int(os.environ.get("GAITSTUDIO_FUZZ_BENCH_SCALE", "20"))
MEMORY_LIMIT_MB = 1024


def main(results_dir: Path) -> None:
    """Run the fuzz suite long; write results/bench_fuzz.{md,json}."""
    env = {**os.environ, "PYTHONPATH": str(ROOT), "GAITSTUDIO_FUZZ_EXAMPLES": str(FUZZ_SCALE)}
    cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
           "tests/hardening/test_fuzz.py"]  # fmt: skip
    t0 = time.perf_counter()
    out = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    peak_mb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    summary = (out.stdout.strip().splitlines() or ["(no output)"])[-1]
    res = {
        "scale": FUZZ_SCALE,
        "returncode": out.returncode,
        "summary": summary,
        "wall_s": round(wall, 1),
        "peak_rss_mb": round(peak_mb, 1),
        "memory_ok": peak_mb < MEMORY_LIMIT_MB,
    }
    text = (
        "| scale | result | wall [s] | peak RSS [MB] | below 1 GB |\n"
        "| --- | --- | --- | --- | --- |\n"
        f"| {FUZZ_SCALE}× | {summary} | {res['wall_s']} | {res['peak_rss_mb']} | "
        f"{'yes' if res['memory_ok'] else 'NO'} |"
    )
    print(text)
    if out.returncode != 0:
        print(out.stdout[-4000:], out.stderr[-2000:], sep="\n")
    (results_dir / "bench_fuzz.md").write_text(__doc__ + "\n" + text + "\n")
    (results_dir / "bench_fuzz.json").write_text(json.dumps(res, indent=2) + "\n")
