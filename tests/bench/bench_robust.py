"""Benchmark: robust enhancement (issue #14) against the nominal one, judged on fresh models.

Each case enhances one drawn motion twice with the same settings (``lm``, leg joints free, the
intervals fixed): on the nominal model, and then robustly on N models drawn with seed 1
(``EnhanceSettings(robust=N)``: the mean χ over the N models, a fall in any one a fall),
starting from the nominal result for BENCH_ROBUST_ROBUST_ITER iterations (10; from the drawn
motion the robust run stalls: README). Both
results, and the drawn motion, are then played on M *fresh* perturbed models (seed 1001, none of
the N) with ``engine.robust.robust_measure``: χ median / p90, fall rate, landing p90.

Cases:

- ``step3`` — the 3 cm forward step (left foot first, khr1-21). Goal (a): robust median χ ≤
  0.8 × the nominal enhancement's median χ on the same fresh models, and no fall.
- ``hard`` (see HARD) — a case where the nominally enhanced motion falls in ≥ 20 % of the fresh
  models. Goal (b): robust enhancement brings that to ≤ 5 %.
- Cost (c): seconds per iteration of the robust run over the nominal one, the same run.

Environment: GAITSTUDIO_BENCH_QUICK=1 (N = 4, M = 20, 2 + 1 iterations), BENCH_ROBUST_N,
BENCH_ROBUST_EVAL (M), BENCH_ROBUST_MAX_ITER (nominal), BENCH_ROBUST_ROBUST_ITER,
BENCH_ROBUST_CASES (comma separated: step3,hard), BENCH_ROBUST_THREADS. Writes bench_robust.md
and bench_robust.json to results/.
"""

from __future__ import annotations

import json
import logging
import os
import time
from pathlib import Path

from engine.enhance import EnhanceSettings, enhance
from engine.errors import StudioError
from engine.fileio import write_atomic
from engine.gaits.step import DEFAULT_DURATIONS, forward_step
from engine.robot import load_robot
from engine.robust import robust_measure

log = logging.getLogger(__name__)

TRAIN_SEED, EVAL_SEED = 1, 1001
# The hard case: the 3 cm step played 2.6 times as fast (every interval / 2.6) on the 17-servo
# khr1. Drawn it falls in 31 % of the 100 fresh models (seed 1001); its nominal enhancement stops
# after 2 iterations (no improvement) and still falls in 28 %; none of the 8 training models
# (seed 1) falls, so a robust run can start. On khr1-21 the nominal enhancement of the same step
# falls in none (at 2.65x the nominal model itself falls); with backlash 1° it falls undisturbed.
HARD = {"name": "hard: 3 cm step at 2.6x speed, khr1", "length": 0.03, "speed": 2.6,
        "robot": "khr1"}  # fmt: skip
CASES = {
    "step3": {"name": "3 cm step", "length": 0.03, "speed": 1.0, "robot": "khr1-21"},
    "hard": HARD,
}


def _env_int(name: str, default: int) -> int:
    text = os.environ.get(name, "").strip()
    return int(text) if text else default


def _config() -> dict:
    quick = os.environ.get("GAITSTUDIO_BENCH_QUICK", "") not in ("", "0")
    cases = os.environ.get("BENCH_ROBUST_CASES", "step3,hard")
    return {
        "quick": quick,
        "n": _env_int("BENCH_ROBUST_N", 4 if quick else 8),
        "eval": _env_int("BENCH_ROBUST_EVAL", 20 if quick else 100),
        "max_iter": _env_int("BENCH_ROBUST_MAX_ITER", 2 if quick else 6),
        "robust_iter": _env_int("BENCH_ROBUST_ROBUST_ITER", 1 if quick else 10),
        "threads": _env_int("BENCH_ROBUST_THREADS", 0) or None,
        "cases": [c.strip() for c in cases.split(",") if c.strip()],
    }


def _motion(robot, case: dict):
    durations = tuple(d / case["speed"] for d in DEFAULT_DURATIONS)
    return forward_step(robot, case["length"], "left", durations=durations)


def run_case(robot, key: str, cfg: dict) -> dict:
    """Nominal and robust enhancement of one case, both judged on the fresh models."""
    case = CASES[key]
    drawn = _motion(robot, case)
    legs = tuple(n for n in robot.joints.names if any(p in n for p in ("hip", "knee", "ankle")))
    settings = EnhanceSettings(
        method="lm", max_iter=cfg["max_iter"], free_joints=legs, free_intervals=(),
        threads=cfg["threads"],
    )  # fmt: skip
    runs = {}
    for label, s in (
        ("nominal", settings),
        (
            "robust",
            settings.replace(robust=cfg["n"], robust_seed=TRAIN_SEED, max_iter=cfg["robust_iter"]),
        ),  # fmt: skip
    ):
        # the robust run starts where the nominal one ended (as `enhance --robust N` of a file
        # with a program does): from the drawn motion it stalls near the fall of some model
        start = runs["nominal"]["result"].motion if label == "robust" else None
        t0 = time.perf_counter()
        res = enhance(robot, drawn, s, start=start)
        wall = time.perf_counter() - t0
        runs[label] = {
            "result": res,
            "wall_s": wall,
            "iterations": res.iterations,
            "simulations": res.simulations,
            "s_per_iteration": wall / max(res.iterations, 1),
            "objective_initial": res.chi_initial,
            "objective_final": res.chi_final,
            "status": res.status.value,
        }
        log.info("%s %s: %s, %.4g -> %.4g in %.0f s", key, label, res.status.value,
                 res.chi_initial, res.chi_final, wall)  # fmt: skip
    judged = {}
    for label, motion in (
        ("drawn", drawn),
        ("nominal", runs["nominal"]["result"].motion),
        ("robust", runs["robust"]["result"].motion),
    ):
        rep = robust_measure(robot, drawn, motion, cfg["eval"], EVAL_SEED, threads=cfg["threads"])
        d = rep.to_dict()
        judged[label] = {
            "chi_median": d["chi_median"],
            "chi_p90": d["chi_p90"],
            "fall_rate": d["fall_rate"],
            "falls": d["falls"],
            "left_pos_mm_p90": d["feet"]["left"]["pos_mm_p90"],
            "right_pos_mm_p90": d["feet"]["right"]["pos_mm_p90"],
        }
    for r in runs.values():
        del r["result"]
    ratio = judged["robust"]["chi_median"] / judged["nominal"]["chi_median"]
    cost = runs["robust"]["s_per_iteration"] / runs["nominal"]["s_per_iteration"]
    sims = (runs["robust"]["simulations"] / max(runs["robust"]["iterations"], 1)) / (
        runs["nominal"]["simulations"] / max(runs["nominal"]["iterations"], 1)
    )
    out = {"case": case["name"], "runs": runs, "judged": judged, "median_chi_ratio": ratio,
           "cost_ratio_per_iteration": cost, "simulations_ratio_per_iteration": sims}  # fmt: skip
    if key == "step3":
        out["goal_a"] = ratio <= 0.8 and judged["robust"]["falls"] == 0
    if key == "hard":
        out["hard_case_valid"] = judged["nominal"]["fall_rate"] >= 0.2
        out["goal_b"] = out["hard_case_valid"] and judged["robust"]["fall_rate"] <= 0.05
    return out


def markdown(cfg: dict, rows: list[dict]) -> str:
    """The results as Markdown."""
    lines = [
        "# Robust enhancement vs nominal" + (" (quick)" if cfg["quick"] else ""),
        "",
        f"lm, {cfg['max_iter']} nominal iterations, then {cfg['robust_iter']} robust ones from the "
        "nominal result; leg joints free, intervals fixed; robust on N = "
        f"{cfg['n']} models (seed {TRAIN_SEED}); judged on {cfg['eval']} fresh models (seed "
        f"{EVAL_SEED}).",
        "",
        "| case | motion | χ median | χ p90 | fall rate | left p90 mm | right p90 mm |",
        "| --- | --- | ---: | ---: | ---: | ---: | ---: |",
    ]
    for row in rows:
        for label, j in row["judged"].items():
            lines.append(
                f"| {row['case']} | {label} | {j['chi_median']:.4g} | {j['chi_p90']:.4g} | "
                f"{100 * j['fall_rate']:.0f} % | {j['left_pos_mm_p90']:.2f} | "
                f"{j['right_pos_mm_p90']:.2f} |"
            )
    lines += ["", "| case | robust/nominal median χ | wall s per iteration (robust/nominal) | "
              "simulations per iteration (robust/nominal) | goal |",
              "| --- | ---: | ---: | ---: | --- |"]  # fmt: skip
    for row in rows:
        goal = row.get("goal_a", row.get("goal_b"))
        name = "a" if "goal_a" in row else "b"
        lines.append(
            f"| {row['case']} | {row['median_chi_ratio']:.3f} | "
            f"{row['cost_ratio_per_iteration']:.2f}× | "
            f"{row['simulations_ratio_per_iteration']:.2f}× | "
            f"({name}) {'met' if goal else 'missed'} |"
        )
    return "\n".join(lines) + "\n"


def main(results_dir: Path) -> None:
    """Run the cases; write bench_robust.md and bench_robust.json."""
    cfg = _config()
    rows = [run_case(load_robot(CASES[key]["robot"]), key, cfg) for key in cfg["cases"]]
    text = markdown(cfg, rows)
    results_dir.mkdir(parents=True, exist_ok=True)
    doc = {**cfg, "rows": rows}
    write_atomic(results_dir / "bench_robust.json", json.dumps(doc, indent=2) + "\n", StudioError)
    write_atomic(results_dir / "bench_robust.md", text, StudioError)
    print(text, flush=True)
