"""Benchmark: in which parameter ranges the generated gaits stand in the nominal model.

Every row generates one gait with IK (engine/gaits/walk.py) and simulates the drawn motion once
in the nominal khr1-21 model (engine.measure, the numbers of `gaitstudio simulate`): whether it
fell, χ, and each foot's final position error [mm] and yaw error [deg]. A row the IK refuses
is listed with the reason. docs/gaits.md quotes the resulting ranges. Quick mode
(``GAITSTUDIO_BENCH_QUICK=1``): one row per gait. Writes bench_gaits.md and .json to results/.

Run by hand: ``nice -n 10 python -m tests.bench gaits``.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

from engine.errors import MotionError, StudioError
from engine.fileio import write_atomic
from engine.gaits.walk import side_step, turn, walk
from engine.measure import measure_model, measure_motion
from engine.robot import load_robot

ROBOT = "khr1-21"
FULL = (
    [
        ("walk", {"steps": 2, "length": x})
        for x in (0.0, 0.01, 0.02, 0.03, 0.04, 0.045, 0.05, 0.055, 0.06)
    ]
    + [("walk", {"steps": n, "length": 0.03}) for n in (1, 4, 8)]
    + [
        ("walk", {"steps": 2, "length": 0.03, "width": w})
        for w in (0.062, 0.066, 0.08, 0.10, 0.11, 0.12)
    ]
    + [("walk", {"steps": 2, "length": 0.03, "phase_time": t}) for t in (0.2, 0.3, 0.4, 0.5, 1.0)]
    + [("turn", {"angle_deg": a}) for a in (-180, -90, -30, 10, 15, 30, 45, 90, 180)]
    + [("turn", {"angle_deg": 30, "phase_time": t}) for t in (0.3, 0.4, 0.5)]
    + [("side", {"length": x}) for x in (0.01, 0.02, 0.03, 0.04, 0.05, 0.06)]
    + [("side", {"length": 0.02, "foot": "right"})]
    + [("side", {"length": 0.02, "phase_time": t}) for t in (0.3, 0.4, 0.5)]
)
QUICK = [
    ("walk", {"steps": 4, "length": 0.03}),
    ("turn", {"angle_deg": 30}),
    ("side", {"length": 0.02}),
]
GENERATORS = {"walk": walk, "turn": turn, "side": side_step}


def run(rows) -> list[dict]:
    """One dict per row: gait, parameters, stands, fall time [s], χ, feet errors, or the refusal."""
    robot = load_robot(ROBOT)
    model = measure_model(robot)
    out = []
    for gait, params in rows:
        row = {"gait": gait, "params": params}
        kwargs = dict(params)
        t0 = time.perf_counter()
        try:
            if gait == "walk":
                motion = walk(robot, kwargs.pop("steps"), kwargs.pop("length"), **kwargs)
            elif gait == "turn":
                motion = turn(robot, kwargs.pop("angle_deg"), **kwargs)
            else:
                motion = side_step(robot, kwargs.pop("length"), **kwargs)
        except MotionError as e:
            out.append({**row, "refused": str(e)})
            continue
        m = measure_motion(model, motion)
        row.update(
            stands=not m.fell,
            fall_time=m.fall_time,
            chi=m.chi,
            duration=motion.duration,
            position_error_mm={f: v.position_error * 1e3 for f, v in m.feet.items()},
            yaw_error_deg={f: v.yaw_error_deg for f, v in m.feet.items()},
            wall_s=time.perf_counter() - t0,
        )
        out.append(row)
    return out


def markdown(rows: list[dict], title: str) -> str:
    """The table of ``rows``."""
    lines = [f"# {title}", "", "| gait | parameters | stands | χ | feet error [mm] | yaw [°] |",
             "| --- | --- | --- | --- | --- | --- |"]  # fmt: skip
    for r in rows:
        p = ", ".join(f"{k}={v}" for k, v in r["params"].items())
        if "refused" in r:
            lines.append(f"| {r['gait']} | {p} | refused: {r['refused'][:90]} | | | |")
            continue
        stands = "yes" if r["stands"] else f"no (fell at {r['fall_time']:.2f} s)"
        err = " / ".join(f"{v:.1f}" for v in r["position_error_mm"].values())
        yaw = " / ".join(f"{v:+.1f}" for v in r["yaw_error_deg"].values())
        lines.append(f"| {r['gait']} | {p} | {stands} | {r['chi']:.4f} | {err} | {yaw} |")
    return "\n".join(lines) + "\n"


def main(results_dir: Path) -> None:
    """Run the rows; write bench_gaits.md and bench_gaits.json."""
    quick = os.environ.get("GAITSTUDIO_BENCH_QUICK", "") not in ("", "0")
    rows = run(QUICK if quick else FULL)
    text = markdown(rows, f"Generated gaits in the nominal {ROBOT}" + (" (quick)" if quick else ""))
    results_dir.mkdir(parents=True, exist_ok=True)
    doc = json.dumps({"quick": quick, "robot": ROBOT, "rows": rows}, indent=2) + "\n"
    write_atomic(results_dir / "bench_gaits.json", doc, StudioError)
    write_atomic(results_dir / "bench_gaits.md", text, StudioError)
    print(text, flush=True)
