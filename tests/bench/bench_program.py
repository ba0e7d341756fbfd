"""Issue 12's benchmark: board programs of the paper's steps, judged as the board plays them.

For every step length (2.5, 3, 4, 5 cm), leading foot (left, right) and robot variant (khr1,
khr1-21): the drawn motion's χ simulated unquantised (the baseline), the drawn motion as exported
(hth-csv, RCB-1 profile), and the program `gaitstudio enhance` makes with **default** settings
(auto parts, export-aware), its χ as exported (the goal: ≥ 5× lower than the baseline), the
leading foot's final position and yaw error against the drawn landing (goal: 3 mm, 1°), the fall,
the played duration and the wall time. Environment: BENCH_PROGRAM_QUICK=1 runs one case (3 cm,
left, khr1-21) with BENCH_PROGRAM_MAX_ITER iterations (default 2 quick, else the default
settings' 30); BENCH_PROGRAM_LENGTHS (cm), BENCH_PROGRAM_FEET, BENCH_PROGRAM_ROBOTS select cases;
BENCH_PROGRAM_TIME_LIMIT [s] bounds each enhancement; BENCH_PROGRAM_RESUME=1 keeps the rows of
results/bench_program.json of an earlier run (the full run takes hours on 2 cores) and, with
BENCH_PROGRAM_FLOOR=1, adds the floor to those without it.

The floor whole degrees put under χ: every row also shows the program simulated unquantised
(its continuous angles at the designed timing), and BENCH_PROGRAM_FLOOR=1 also runs the best
program *without* quantisation (``export_aware`` off, same settings but the Jacobian
BENCH_PROGRAM_FLOOR_JACOBIAN, default ``broyden``: the same or a lower χ with about a fifth of
``fd``'s simulations, docs/enhancer-goals.md) and shows its χ unquantised and as exported.
"""

from __future__ import annotations

import json
import logging
import os
import time
from pathlib import Path

from engine.enhance.enhance_settings import EnhanceSettings
from engine.enhance.program import build_program, check_export
from engine.gaits import forward_step
from engine.measure import MeasureSettings, measure_model, measure_motion
from engine.program import MotionDocument
from engine.robot import load_robot

log = logging.getLogger(__name__)

GOAL_RATIO, GOAL_MM, GOAL_DEG = 5.0, 3.0, 1.0


def _cases() -> tuple[list[tuple[float, str, str]], int | None]:
    quick = os.environ.get("BENCH_PROGRAM_QUICK", "") not in ("", "0")
    if quick:
        cases = [(0.03, "left", "khr1-21")]
    else:
        lengths = os.environ.get("BENCH_PROGRAM_LENGTHS", "2.5,3,4,5").split(",")
        feet = os.environ.get("BENCH_PROGRAM_FEET", "left,right").split(",")
        robots = os.environ.get("BENCH_PROGRAM_ROBOTS", "khr1,khr1-21").split(",")
        cases = [(float(v) / 100, f, r) for r in robots for v in lengths for f in feet]
    text = os.environ.get("BENCH_PROGRAM_MAX_ITER", "2" if quick else "")
    return cases, int(text) if text else None


def _time_limit() -> float | None:
    text = os.environ.get("BENCH_PROGRAM_TIME_LIMIT", "")
    return float(text) if text else None


def run_case(length: float, foot: str, robot_name: str, max_iter: int | None) -> dict:
    """One step: baseline, drawn as exported, the default program as exported."""

    robot, drawn, spec, model = _problem(length, foot, robot_name)
    doc = MotionDocument(drawn)
    base = measure_motion(model, drawn, drawn, spec)
    drawn_export = check_export(robot, doc, "hth-csv", measure=True)
    settings = _settings(max_iter)
    t0 = time.perf_counter()
    out, res = build_program(robot, doc, settings, iter_callback=_progress)
    wall = time.perf_counter() - t0
    exp = check_export(robot, out, "hth-csv")
    played = measure_motion(model, drawn, res.played, spec)
    lead = played.feet[foot]
    unquantised = measure_motion(model, drawn, out.program.motion, spec).chi
    floor = _floor(robot, doc, settings, model, drawn, spec) if _want_floor() else {}
    ratio = base.chi / played.chi if played.chi > 0 else float("inf")
    row = {
        "robot": robot_name,
        "length_cm": 100 * length,
        "foot": foot,
        "chi_drawn": base.chi,
        "chi_drawn_as_exported": drawn_export.chi_as_exported,
        "chi_program_as_exported": played.chi,
        "ratio": ratio,
        "chi_program_unquantised": unquantised,
        **floor,
        "lead_mm": 1000 * lead.position_error,
        "lead_yaw_deg": lead.yaw_error_deg,
        "fell": played.fell,
        "parts": out.program.parts,
        "poses": int(exp.report.poses.values.shape[0]),
        "duration_played_s": exp.report.duration_played_s,
        "iterations": res.iterations,
        "simulations": res.simulations,
        "wall_s": wall,
    }
    row["goal_met"] = bool(
        ratio >= GOAL_RATIO
        and row["lead_mm"] <= GOAL_MM
        and abs(row["lead_yaw_deg"]) <= GOAL_DEG
        and not row["fell"]
    )
    log.info("bench_program: %s", row)
    return row


def _earlier_rows(path: Path) -> dict[tuple[str, float, str], dict]:
    """With BENCH_PROGRAM_RESUME=1, the rows of an earlier run by (robot, cm, foot), else none."""
    if os.environ.get("BENCH_PROGRAM_RESUME", "") in ("", "0") or not path.is_file():
        return {}
    rows = json.loads(path.read_text())
    return {(r["robot"], round(r["length_cm"], 6), r["foot"]): r for r in rows}


def _floor_of_case(length: float, foot: str, robot_name: str, max_iter: int | None) -> dict:
    """The floor columns of one case (for a resumed row that has none)."""
    robot, drawn, spec, model = _problem(length, foot, robot_name)
    return _floor(robot, MotionDocument(drawn), _settings(max_iter), model, drawn, spec)


def _problem(length: float, foot: str, robot_name: str):
    """One case's robot, drawn step, measure settings and measuring model."""
    robot = load_robot(robot_name)
    spec = MeasureSettings()
    return robot, forward_step(robot, length, foot), spec, measure_model(robot, spec)


def _settings(max_iter: int | None) -> EnhanceSettings:
    settings = EnhanceSettings() if max_iter is None else EnhanceSettings(max_iter=max_iter)
    return settings.replace(time_limit=_time_limit())


def _want_floor() -> bool:
    return os.environ.get("BENCH_PROGRAM_FLOOR", "") not in ("", "0")


def _floor(robot, doc, settings, model, drawn, spec) -> dict:
    """The best program without quantisation: its χ unquantised and as exported."""
    jacobian = os.environ.get("BENCH_PROGRAM_FLOOR_JACOBIAN", "broyden")
    free = settings.replace(jacobian=jacobian)
    out, res = build_program(robot, doc, free, export_aware=False, iter_callback=_progress)
    exp = check_export(robot, out, "hth-csv", measure=True)
    return {
        "chi_free_unquantised": measure_motion(model, drawn, res.motion, spec).chi,
        "chi_free_as_exported": exp.chi_as_exported,
        "free_jacobian": jacobian,
        "free_simulations": res.simulations,
    }


def _progress(entry) -> None:
    log.info("iteration %d: chi %.6g, %d simulations, %.0f s", entry.iteration, entry.chi,
             entry.simulations, entry.wall_time)  # fmt: skip


def table(rows: list[dict]) -> str:
    """The Markdown table of the rows."""
    head = "| robot | cm | foot | χ drawn | drawn as exported | program as exported | ratio | "
    head += "program unquantised | free program unquantised / as exported | "
    head += "lead mm | lead ° | fell | parts | poses | played s | iter | sims | wall s | goal |"
    lines = [head, "|" + "---|" * 19]
    for r in rows:
        lines.append(
            f"| {r['robot']} | {r['length_cm']:g} | {r['foot']} | {r['chi_drawn']:.5g} | "
            f"{r['chi_drawn_as_exported']:.5g} | {r['chi_program_as_exported']:.5g} | "
            f"{r['ratio']:.2f} | {r['chi_program_unquantised']:.5g} | {_free(r)} | "
            f"{r['lead_mm']:.2f} | {r['lead_yaw_deg']:+.2f} | "
            f"{'yes' if r['fell'] else 'no'} | {r['parts']} | {r['poses']} | "
            f"{r['duration_played_s']:.3f} | {r['iterations']} | {r['simulations']} | "
            f"{r['wall_s']:.1f} | {'met' if r['goal_met'] else 'not met'} |"
        )
    return "\n".join(lines)


def _free(r: dict) -> str:
    if "chi_free_unquantised" not in r:
        return "–"
    return f"{r['chi_free_unquantised']:.5g} / {r['chi_free_as_exported']:.5g}"


def main(results_dir: Path) -> None:
    """Run the cases; write bench_program.md and .json to results_dir."""
    cases, max_iter = _cases()
    results_dir = Path(results_dir)
    results_dir.mkdir(parents=True, exist_ok=True)
    done = _earlier_rows(results_dir / "bench_program.json")
    rows: list[dict] = []
    for length, foot, name in cases:  # the files grow case by case: a cut run keeps its rows
        row = done.get((name, round(100 * length, 6), foot))
        if row is None:
            row = run_case(length, foot, name, max_iter)
        elif _want_floor() and "chi_free_unquantised" not in row:
            row = {**row, **_floor_of_case(length, foot, name, max_iter)}
        rows.append(row)
        (results_dir / "bench_program.md").write_text(table(rows) + "\n")
        (results_dir / "bench_program.json").write_text(json.dumps(rows, indent=2))
    print(table(rows), flush=True)
