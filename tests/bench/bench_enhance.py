"""The paper's experiment: enhance forward steps of 2.5, 3, 4 and 5 cm (right foot first).

For the authored motion and for the result of each method (``lm``, ``nlcg``): χ, final step
length error and yaw error of each foot, fall, iterations, simulations and wall time. Plus, in
the same run on the 3 cm step: simulated steps/s inside one enhancer gradient versus raw batched
MuJoCo rollout on all cores (goal ≥ 0.9), and the simulated steps of one gradient with prefix
reuse versus without (goal ≤ 0.6). Environment: BENCH_ENHANCE_LENGTHS (cm, comma separated),
BENCH_ENHANCE_MAX_ITER (lm; nlcg gets 3×), BENCH_ENHANCE_TIME_LIMIT [s] per run,
BENCH_ENHANCE_SUBDIVIDE (default 4; 1 or empty: off): also lm on the motion refined to that many
parts per interval (method ``lm/subP``; docs/enhancer-goals.md).
"""

from __future__ import annotations

import json
import logging
import os
import time
from pathlib import Path

import numpy as np

log = logging.getLogger(__name__)

REPEATS = 3


def _subdivide() -> int:
    text = os.environ.get("BENCH_ENHANCE_SUBDIVIDE", "4").strip()
    return int(text) if text else 1


def _config() -> tuple[list[float], int, float | None]:
    text = os.environ.get("BENCH_ENHANCE_LENGTHS", "2.5,3,4,5")
    lengths = [float(v) / 100 for v in text.split(",") if v.strip()]  # "" runs the ratios only
    max_iter = int(os.environ.get("BENCH_ENHANCE_MAX_ITER", "10"))
    limit = os.environ.get("BENCH_ENHANCE_TIME_LIMIT")
    return lengths, max_iter, float(limit) if limit else None


def _row(label, length, method, motion, authored, robot, settings, res=None) -> dict:
    from engine.enhance.backend import SimBatch
    from engine.enhance.driver import make_reference, make_weights
    from engine.enhance.local import LocalBackend
    from engine.enhance.report import foot_errors

    feet = foot_errors(robot, motion, authored, settings)
    sim, ref = make_reference(robot, authored, settings)
    ev = LocalBackend().evaluate(
        robot, SimBatch((motion,), ref, make_weights(robot, settings), sim)
    )
    row = {
        "length_cm": length * 100,
        "motion": label,
        "method": method,
        "chi": float(ev.chi[0]),
        "fell": bool(ev.fell[0]),
        "left_dx_mm": 1000 * feet["left_sole"]["dx"],
        "left_pos_mm": 1000 * feet["left_sole"]["position_m"],
        "left_yaw_deg": feet["left_sole"]["yaw_deg"],
        "right_dx_mm": 1000 * feet["right_sole"]["dx"],
        "right_yaw_deg": feet["right_sole"]["yaw_deg"],
    }
    if res is not None:
        row |= {
            "status": res.status.value,
            "iterations": res.iterations,
            "simulations": res.simulations,
            "simulated_steps": res.simulated_steps,
            "wall_s": res.wall_time,
            "trace_chi": [t.chi for t in res.trace],
            "trace_sims": [t.simulations for t in res.trace],
        }
    return row


def _experiment(robot, lengths, max_iter, limit) -> list[dict]:
    from engine.enhance import EnhanceSettings, enhance
    from engine.gaits.step import forward_step

    rows = []
    for length in lengths:
        authored = forward_step(robot, length, "right")
        base = EnhanceSettings(time_limit=limit)
        rows.append(_row("authored", length, "-", authored, authored, robot, base))
        log.info("%.1f cm: authored chi %.5g", length * 100, rows[-1]["chi"])
        runs = [("lm", "lm", max_iter, 1), ("nlcg", "nlcg", 3 * max_iter, 1)]
        if _subdivide() > 1:
            runs.append((f"lm/sub{_subdivide()}", "lm", max_iter, _subdivide()))
        for label, method, iters, parts in runs:
            s = base.replace(method=method, max_iter=iters, subdivide=parts)
            res = enhance(robot, authored, s)
            rows.append(_row("enhanced", length, label, res.motion, authored, robot, s, res))
            log.info("%.1f cm %s: chi %.5g -> %.5g, %d sims, %.0f s", length * 100, label,
                     res.chi_initial, res.chi_final, res.simulations, res.wall_time)  # fmt: skip
    return rows


def _gradient_ratios(robot) -> dict:
    """Steps/s in one gradient vs raw rollout; steps with vs without prefix reuse (3 cm step)."""
    import mujoco
    from mujoco import rollout

    from engine.enhance import EnhanceSettings
    from engine.enhance.driver import make_reference, make_weights
    from engine.enhance.evaluate import Budget
    from engine.enhance.gradient import fd_gradient
    from engine.enhance.local import LocalBackend
    from engine.enhance.problem import SimulationEvaluator
    from engine.enhance.space import build_space
    from engine.gaits.step import forward_step

    m = forward_step(robot, 0.03, "right")
    s = EnhanceSettings().validate()
    space = build_space(m, robot.joints.lower, robot.joints.upper, s)
    sim, ref = make_reference(robot, m, s)
    out = {"free_variables": space.n}
    backend = LocalBackend()
    model = backend.model(robot, sim)
    nsteps = int(model.steps_of(ref.times)[-1])
    n = space.n
    ctrl = np.stack([model.controls(m, nsteps)] * n)
    spec = mujoco.mjtState.mjSTATE_INTEGRATION
    phys = _physics(robot, np.stack([model.initial_state(m)] * n), spec)
    datas = [mujoco.MjData(robot.mj_model) for _ in range(os.cpu_count() or 1)]
    walls = {"full": [], "reuse": [], "raw": []}
    for _ in range(REPEATS):  # alternate, keep the best of each: the cores are shared
        for reuse in (False, True):
            key = "reuse" if reuse else "full"
            ev = SimulationEvaluator(robot, space, backend, ref, make_weights(robot, s), sim, reuse)
            p = ev(np.zeros((1, space.n)))[0]
            steps0, t0 = ev.simulated_steps, time.perf_counter()
            fd_gradient(ev, space, p, Budget(None))
            walls[key].append(time.perf_counter() - t0)
            out[f"gradient_steps_{key}"] = ev.simulated_steps - steps0
        t0 = time.perf_counter()
        rollout.rollout(robot.mj_model, datas, phys, ctrl)  # raw batched MuJoCo, nothing else
        walls["raw"].append(time.perf_counter() - t0)
    out |= {f"wall_s_{k}": min(v) for k, v in walls.items()}
    raw_wall = out["wall_s_raw"]
    out["raw_steps_per_s"] = n * nsteps / raw_wall
    out["gradient_steps_per_s"] = out["gradient_steps_full"] / out["wall_s_full"]
    out["ratio_steps_per_s"] = out["gradient_steps_per_s"] / out["raw_steps_per_s"]
    out["ratio_prefix_steps"] = out["gradient_steps_reuse"] / out["gradient_steps_full"]
    return out


def _physics(robot, rows: np.ndarray, spec) -> np.ndarray:
    """Full-physics state rows of mjSTATE_INTEGRATION rows (what mujoco.rollout starts from)."""
    import mujoco

    m = robot.mj_model
    d = mujoco.MjData(m)
    phys = mujoco.mjtState.mjSTATE_FULLPHYSICS
    out = np.empty((len(rows), mujoco.mj_stateSize(m, phys)))
    for i, r in enumerate(rows):
        mujoco.mj_setState(m, d, r, spec)
        mujoco.mj_getState(m, d, out[i], phys)
    return out


def _table(rows: list[dict], ratios: dict) -> str:
    head = ["step cm", "motion", "method", "chi", "left dx mm", "left yaw °", "right dx mm",
            "right yaw °", "fell", "iter", "sims", "wall s"]  # fmt: skip
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        cells = [f"{r['length_cm']:g}", r["motion"], r["method"], f"{r['chi']:.5g}",
                 f"{r['left_dx_mm']:+.2f}", f"{r['left_yaw_deg']:+.2f}", f"{r['right_dx_mm']:+.2f}",
                 f"{r['right_yaw_deg']:+.2f}", "yes" if r["fell"] else "no",
                 str(r.get("iterations", "")), str(r.get("simulations", "")),
                 f"{r['wall_s']:.1f}" if "wall_s" in r else ""]  # fmt: skip
        lines.append("| " + " | ".join(cells) + " |")
    lines.append("")
    lines.append(
        f"One gradient of the 3 cm step ({ratios['free_variables']} free variables): "
        f"{ratios['gradient_steps_per_s']:.0f} steps/s inside the gradient vs "
        f"{ratios['raw_steps_per_s']:.0f} raw batched rollout, ratio "
        f"**{ratios['ratio_steps_per_s']:.2f}** (goal ≥ 0.9); simulated steps with/without "
        f"prefix reuse {ratios['gradient_steps_reuse']}/{ratios['gradient_steps_full']} = "
        f"**{ratios['ratio_prefix_steps']:.2f}** (goal ≤ 0.6); gradient wall time "
        f"{ratios['wall_s_reuse']:.1f} s with, {ratios['wall_s_full']:.1f} s without reuse "
        f"(best of {REPEATS})."
    )
    return "\n".join(lines)


def lm_vs_nlcg(rows: list[dict]) -> list[dict]:
    """Per length: simulations lm needed to reach nlcg's final χ, over nlcg's simulations."""
    out = []
    for length in sorted({r["length_cm"] for r in rows}):
        by = {r["method"]: r for r in rows if r["length_cm"] == length and "trace_chi" in r}
        if "lm" not in by or "nlcg" not in by:
            continue
        target = by["nlcg"]["chi"]
        sims = [s for c, s in zip(by["lm"]["trace_chi"], by["lm"]["trace_sims"], strict=True)
                if c <= target]  # fmt: skip
        reached = sims[0] if sims else None
        ratio = None if reached is None else reached / by["nlcg"]["simulations"]
        out.append({"length_cm": length, "lm_sims_to_nlcg_chi": reached, "ratio": ratio})
    return out


def main(results_dir: Path) -> None:
    """Run the experiment and the ratios; write bench_enhance.md and .json to results_dir."""
    from engine.robot import load_robot

    robot = load_robot("khr1-21")
    lengths, max_iter, limit = _config()
    ratios = _gradient_ratios(robot)
    rows = _experiment(robot, lengths, max_iter, limit)
    versus = lm_vs_nlcg(rows)
    text = _table(rows, ratios) + "\n\nlm vs nlcg (simulations to reach nlcg's final χ / nlcg's):"
    for v in versus:
        ratio = "not reached" if v["ratio"] is None else f"{v['ratio']:.2f}"
        text += f"\n- {v['length_cm']:g} cm: {ratio} (goal ≤ 0.33)"
    results_dir = Path(results_dir)
    results_dir.mkdir(parents=True, exist_ok=True)
    (results_dir / "bench_enhance.md").write_text(text + "\n")
    data = {"rows": rows, "ratios": ratios, "lm_vs_nlcg": versus, "cpus": os.cpu_count()}
    (results_dir / "bench_enhance.json").write_text(json.dumps(data, indent=2))
    print(text)
