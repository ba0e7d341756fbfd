"""Enhancer speed (issue 17): simulations, simulated steps and wall time to reach χ₀/5 per method.

On the forward steps (right foot first) of BENCH_SPEED_LENGTHS cm (default 2.5, 3, 4, 5), the
motion refined to 4 parts per interval: today's ``lm`` (full finite-difference Jacobian every
iteration) against ``jacobian="broyden"`` (engine/enhance/broyden.py) and broyden with
``linearise`` (engine/enhance/linearised.py), each to its own end; per
run the simulations, simulated steps and wall time [s] until χ ≤ χ₀/5 first holds, the final χ
and the landing (both feet: forward error [mm], yaw [°], fall). On the paper's 9-keyframe
problem (3 cm): the simulations each method needs to reach lm's final χ. Plus the many-core
estimate: the calling thread's CPU time over the wall time of one gradient, and the lane CPU
time over the caller's (the thread count at which the caller becomes the limit). Simulation
counts do not depend on machine load; wall times do (load is recorded).

Environment: BENCH_SPEED_LENGTHS (cm, comma separated; "" skips), BENCH_SPEED_BASE_ITER (lm's
iterations on the refined motion, default 15), BENCH_SPEED_FAST_ITER (default 40),
BENCH_SPEED_BASE_TO_TARGET=1 (stop lm at χ₀/5: its final χ then is not its own end),
BENCH_SPEED_PAPER=0 (skip the paper's problem), BENCH_SPEED_METHODS (comma separated labels).
"""

from __future__ import annotations

import json
import logging
import os
import time
from pathlib import Path

import numpy as np

from engine.enhance import EnhanceSettings, enhance
from engine.enhance.driver import make_weights
from engine.enhance.evaluator import Budget
from engine.enhance.gradient import fd_gradient
from engine.enhance.local_backend import LocalBackend
from engine.enhance.problem import SimulationEvaluator
from engine.gaits.step import forward_step
from engine.robot import load_robot
from tests.bench.bench_enhance import _row, _step_problem

log = logging.getLogger(__name__)

PARTS = 4


def _methods(fast_iter: int, base_iter: int) -> dict[str, dict]:
    """Label → settings changes (on EnhanceSettings(subdivide=4))."""
    return {
        "lm": {"max_iter": base_iter},
        "lm-broyden": {"max_iter": fast_iter, "jacobian": "broyden"},
        "lm-broyden-linearised": {"max_iter": fast_iter, "jacobian": "broyden", "linearise": True},
    }


def _run(robot, authored, settings, stop_below: float | None = None):
    """enhance, cancelled (status CANCELLED) once χ ≤ ``stop_below`` if that is given."""
    done = {"stop": False}

    def on_iter(e) -> None:
        if stop_below is not None and e.chi <= stop_below:
            done["stop"] = True

    return enhance(robot, authored, settings, iter_callback=on_iter,
                   should_stop=lambda: done["stop"])  # fmt: skip


def _first_below(res, target: float) -> dict:
    """Simulations and wall time [s] at the first iteration with χ ≤ target (None: never)."""
    for t in res.trace:
        if t.chi <= target:
            return {"iteration": t.iteration, "simulations": t.simulations,
                    "steps": t.simulated_steps, "wall_s": t.wall_time}  # fmt: skip
    return {"iteration": None, "simulations": None, "steps": None, "wall_s": None}


def _refined(robot, lengths, fast_iter, base_iter, base_to_target, labels) -> list[dict]:
    rows = []
    for length in lengths:
        authored = forward_step(robot, length, "right")
        base = EnhanceSettings(subdivide=PARTS)
        first = _row("authored", length, "-", authored, authored, robot, base)
        rows.append(first)
        target = first["chi"] / 5.0
        for label, change in _methods(fast_iter, base_iter).items():
            if labels and label not in labels:
                continue
            s = base.replace(**change)
            stop = target if (label == "lm" and base_to_target) else None
            t0 = os.getloadavg()[0]
            res = _run(robot, authored, s, stop)
            row = _row("enhanced", length, label, res.motion, authored, robot, s, res)
            row |= {"to_target": _first_below(res, target), "target_chi": target,
                    "load": [t0, os.getloadavg()[0]]}  # fmt: skip
            rows.append(row)
            log.info("%.1f cm %s: chi %.5g -> %.5g, %d sims, %.0f s, to chi0/5: %s", length * 100,
                     label, res.chi_initial, res.chi_final, res.simulations, res.wall_time,
                     row["to_target"])  # fmt: skip
    return rows


def _paper(robot, fast_iter) -> list[dict]:
    """The paper's 9-keyframe problem, 3 cm: lm (10 iterations) and lm-broyden; sims to lm's χ."""
    authored = forward_step(robot, 0.03, "right")
    runs = {"lm": EnhanceSettings(max_iter=10),
            "lm-broyden": EnhanceSettings(max_iter=fast_iter, jacobian="broyden")}  # fmt: skip
    rows = []
    for label, s in runs.items():
        res = _run(robot, authored, s)
        rows.append(_row("enhanced", 0.03, label + "/paper", res.motion, authored, robot, s, res))
    lm_chi = rows[0]["chi"]
    for r in rows:
        reached = next((s for c, s in zip(r["trace_chi"], r["trace_sims"], strict=True)
                        if c <= lm_chi * (1 + 1e-9)), None)  # fmt: skip
        r["sims_to_lm_final"] = reached
        r["ratio_to_lm"] = None if reached is None else reached / rows[0]["simulations"]
    return rows


def many_core(robot, parts: int = 1) -> dict:
    """One FD gradient of the 3 cm step: caller-thread CPU / wall, lanes' CPU / caller's CPU."""
    problem = _step_problem(robot, parts)
    _, s, space, sim, ref = problem
    ev = SimulationEvaluator(robot, space, LocalBackend(), ref, make_weights(robot, s), sim, True)
    p = ev(np.zeros((1, space.n)))[0]
    fd_gradient(ev, space, p, Budget(None))  # warm-up (nominal recorded, buffers made)
    p = ev(np.full((1, space.n), 1e-3))[0]
    wall0, caller0, proc0 = time.perf_counter(), time.thread_time(), time.process_time()
    fd_gradient(ev, space, p, Budget(None))
    wall = time.perf_counter() - wall0
    caller = time.thread_time() - caller0
    lanes = time.process_time() - proc0 - caller
    return {"parts": parts, "free_variables": space.n, "wall_s": wall, "caller_cpu_s": caller,
            "lanes_cpu_s": lanes, "caller_busy_fraction": caller / wall,
            "threads_where_caller_limits": lanes / max(caller, 1e-9),
            "cpus": os.cpu_count(), "load": os.getloadavg()[0]}  # fmt: skip


def _table(rows: list[dict]) -> str:
    head = ["step cm", "method", "χ₀/5 at sims", "χ₀/5 at steps", "χ₀/5 at wall s",
            "final χ", "sims", "steps", "wall s", "left dx mm", "left yaw °", "right dx mm",
            "right yaw °", "fell", "load"]  # fmt: skip
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        tt = r.get("to_target", {})
        cells = [f"{r['length_cm']:g}", r["method"] if r["motion"] != "authored" else "authored",
                 str(tt.get("simulations", "")), str(tt.get("steps", "")),
                 "" if tt.get("wall_s") is None else f"{tt['wall_s']:.0f}",
                 f"{r['chi']:.5g}", str(r.get("simulations", "")),
                 str(r.get("simulated_steps", "")),
                 f"{r['wall_s']:.0f}" if "wall_s" in r else "",
                 f"{r['left_dx_mm']:+.2f}", f"{r['left_yaw_deg']:+.2f}",
                 f"{r['right_dx_mm']:+.2f}", f"{r['right_yaw_deg']:+.2f}",
                 "yes" if r["fell"] else "no",
                 "" if "load" not in r else f"{r['load'][0]:.0f}–{r['load'][1]:.0f}"]  # fmt: skip
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(results_dir: Path) -> None:
    """Run the speed benchmark; write bench_speed.md and .json to results_dir."""
    robot = load_robot("khr1-21")
    text = os.environ.get("BENCH_SPEED_LENGTHS", "2.5,3,4,5")
    lengths = [float(v) / 100 for v in text.split(",") if v.strip()]
    base_iter = int(os.environ.get("BENCH_SPEED_BASE_ITER", "15"))
    fast_iter = int(os.environ.get("BENCH_SPEED_FAST_ITER", "40"))
    to_target = os.environ.get("BENCH_SPEED_BASE_TO_TARGET", "0") == "1"
    labels = [v for v in os.environ.get("BENCH_SPEED_METHODS", "").split(",") if v]
    cores = many_core(robot)
    rows = _refined(robot, lengths, fast_iter, base_iter, to_target, labels)
    paper = _paper(robot, fast_iter) if os.environ.get("BENCH_SPEED_PAPER", "1") != "0" else []
    out = _table(rows + paper)
    for r in paper:
        out += (f"\n\n{r['method']}: reaches lm's final χ {paper[0]['chi']:.5g} after "
                f"{r['sims_to_lm_final']} simulations ({r['ratio_to_lm']})")  # fmt: skip
    c = cores
    out += (
        f"\n\nOne gradient ({c['free_variables']} variables): wall {c['wall_s']:.1f} s, "
        f"caller CPU {c['caller_cpu_s']:.2f} s (busy {c['caller_busy_fraction']:.0%}), "
        f"lanes CPU {c['lanes_cpu_s']:.1f} s: the caller would limit at "
        f"≈ {c['threads_where_caller_limits']:.0f} threads (load {c['load']:.0f})."
    )
    results_dir = Path(results_dir)
    results_dir.mkdir(parents=True, exist_ok=True)
    (results_dir / "bench_speed.md").write_text(out + "\n")
    data = {"refined": rows, "paper": paper, "many_core": cores, "cpus": os.cpu_count()}
    (results_dir / "bench_speed.json").write_text(json.dumps(data, indent=2, default=str))
    print(out)
