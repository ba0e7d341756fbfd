"""Benchmark: the sensitivity table of issue #13, one model option at a time on the 3 cm step.

For each row (values set over the table, as ``--set`` would) the drawn 3 cm forward step (left
foot steps) is simulated once: χ, the turn of each foot (final − start yaw) and the stepping
foot's landing error. Quick mode (``GAITSTUDIO_BENCH_QUICK=1`` or ``gaitstudio bench
sensitivity --quick``): five rows. Writes bench_sensitivity.md and .json to results/.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from engine.calibrate.sensitivity import FULL_ROWS, QUICK_ROWS, markdown, sensitivity
from engine.errors import StudioError
from engine.fileio import write_atomic
from engine.gaits import forward_step


def main(results_dir: Path) -> None:
    """Run the table; write bench_sensitivity.md and bench_sensitivity.json."""
    quick = os.environ.get("GAITSTUDIO_BENCH_QUICK", "") not in ("", "0")
    rows = sensitivity(QUICK_ROWS if quick else FULL_ROWS, lambda r: forward_step(r, 0.03, "left"))
    title = "Sensitivity of the drawn 3 cm step (left foot) to the model options" + (
        " (quick)" if quick else ""
    )
    text = markdown(rows, title)
    results_dir.mkdir(parents=True, exist_ok=True)
    doc = {
        "quick": quick,
        "motion": "forward_step 0.03 m left",
        "rows": [r.to_dict() for r in rows],
    }
    write_atomic(
        results_dir / "bench_sensitivity.json", json.dumps(doc, indent=2) + "\n", StudioError
    )
    write_atomic(results_dir / "bench_sensitivity.md", text, StudioError)
    print(text, flush=True)
