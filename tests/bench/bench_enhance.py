"""The paper's experiment: enhance forward steps of 2.5, 3, 4 and 5 cm (right foot first).

For the authored motion and for the result of each method (``lm``, ``nlcg``): χ, final step
length error and yaw error of each foot, fall, iterations, simulations and wall time. Plus, in
the same run on the 3 cm step: simulated steps/s inside one enhancer gradient versus raw batched
MuJoCo rollout on all cores (goal ≥ 0.9), and the simulated steps of one gradient with prefix
reuse versus without (goal ≤ 0.6). Environment: BENCH_ENHANCE_LENGTHS (cm, comma separated),
BENCH_ENHANCE_MAX_ITER (lm; nlcg gets 3×), BENCH_ENHANCE_TIME_LIMIT [s] per run,
BENCH_ENHANCE_SUBDIVIDE (default 4; 1 or empty: off): also lm on the motion refined to that many
parts per interval (method ``lm/subP``, BENCH_ENHANCE_SUB_MAX_ITER iterations, default 15;
docs/enhancer-goals.md) and nlcg on it with 3× those (``nlcg/subP``; BENCH_ENHANCE_SUB_NLCG=0:
not), and the prefix-reuse ratio of that refined problem.
"""

from __future__ import annotations

import json
import logging
import os
import time
from pathlib import Path

import mujoco
import numpy as np
from mujoco import rollout

from engine.enhance import EnhanceSettings, enhance
from engine.enhance.driver import make_reference, make_weights
from engine.enhance.evaluator import Budget
from engine.enhance.gradient import fd_gradient
from engine.enhance.local_backend import LocalBackend
from engine.enhance.problem import SimulationEvaluator
from engine.enhance.refine import subdivide
from engine.enhance.space import build_space
from engine.gaits.step import forward_step
from engine.measure import measure_model, measure_motion
from engine.robot import load_robot

log = logging.getLogger(__name__)

REPEATS = 5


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

    m = measure_motion(measure_model(robot, settings, settings.threads), authored, motion, settings)
    left, right = m.feet["left"], m.feet["right"]
    row = {
        "length_cm": length * 100,
        "motion": label,
        "method": method,
        "chi": m.chi,
        "fell": m.fell,
        "left_dx_mm": 1000 * left.dx,
        "left_pos_mm": 1000 * left.position_error,
        "left_yaw_deg": left.yaw_error_deg,
        "right_dx_mm": 1000 * right.dx,
        "right_yaw_deg": right.yaw_error_deg,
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

    rows = []
    for length in lengths:
        authored = forward_step(robot, length, "right")
        base = EnhanceSettings(time_limit=limit)
        rows.append(_row("authored", length, "-", authored, authored, robot, base))
        log.info("%.1f cm: authored chi %.5g", length * 100, rows[-1]["chi"])
        runs = [("lm", "lm", max_iter, 1), ("nlcg", "nlcg", 3 * max_iter, 1)]
        if _subdivide() > 1:
            p, sub_iter = _subdivide(), int(os.environ.get("BENCH_ENHANCE_SUB_MAX_ITER", "15"))
            runs.append((f"lm/sub{p}", "lm", sub_iter, p))
            if os.environ.get("BENCH_ENHANCE_SUB_NLCG", "1") != "0":
                runs.append((f"nlcg/sub{p}", "nlcg", 3 * sub_iter, p))
        for label, method, iters, parts in runs:
            s = base.replace(method=method, max_iter=iters, subdivide=parts)
            res = enhance(robot, authored, s)
            rows.append(_row("enhanced", length, label, res.motion, authored, robot, s, res))
            log.info("%.1f cm %s: chi %.5g -> %.5g, %d sims, %.0f s", length * 100, label,
                     res.chi_initial, res.chi_final, res.simulations, res.wall_time)  # fmt: skip
    return rows


def _step_problem(robot, parts: int = 1):
    """The 3 cm step, its settings, decision space (refined to ``parts``), sim settings, Γ_Kin."""

    m = forward_step(robot, 0.03, "right")
    s = EnhanceSettings(subdivide=parts).validate()
    space = build_space(subdivide(m, parts), robot.joints.lower, robot.joints.upper, s)
    sim, ref = make_reference(robot, m, s)  # scored against the authored motion, as enhance does
    return m, s, space, sim, ref


def _one_gradient(robot, problem, backend, reuse: bool) -> tuple[int, float]:
    """Simulated steps and wall time [s] of one FD gradient at the problem's start point."""

    _, s, space, sim, ref = problem
    ev = SimulationEvaluator(robot, space, backend, ref, make_weights(robot, s), sim, reuse)
    p = ev(np.zeros((1, space.n)))[0]
    steps0, t0 = ev.simulated_steps, time.perf_counter()
    fd_gradient(ev, space, p, Budget(None))
    return ev.simulated_steps - steps0, time.perf_counter() - t0


def _gradient_ratios(robot) -> dict:
    """Steps/s in one gradient vs raw rollout; steps with vs without prefix reuse (3 cm step)."""

    problem = _step_problem(robot)
    m, _, space, sim, ref = problem
    out = {"free_variables": space.n}
    backend = LocalBackend()
    model = backend.model(robot, sim)
    nsteps = int(model.steps_of(ref.times)[-1])
    n = space.n
    ctrl = np.stack([model.controls(m, nsteps)] * n)
    spec = mujoco.mjtState.mjSTATE_INTEGRATION
    phys = _physics(robot, np.stack([model.initial_state(m)] * n), spec)
    datas = [mujoco.MjData(robot.mj_model) for _ in range(os.cpu_count() or 1)]
    state, sensor = _raw_outputs(robot, n, nsteps)  # reused: no fresh memory in the timed runs
    walls = {"full": [], "reuse": [], "raw": []}
    for _ in range(REPEATS + 1):  # alternate; the first round warms up and is not counted
        for reuse in (False, True):
            key = "reuse" if reuse else "full"
            out[f"gradient_steps_{key}"], wall = _one_gradient(robot, problem, backend, reuse)
            walls[key].append(wall)
        t0 = time.perf_counter()
        rollout.rollout(robot.mj_model, datas, phys, ctrl, state=state, sensordata=sensor)
        walls["raw"].append(time.perf_counter() - t0)
    walls = {k: v[1:] for k, v in walls.items()}
    out |= {f"wall_s_{k}": min(v) for k, v in walls.items()}
    raw_wall = out["wall_s_raw"]
    out["raw_steps_per_s"] = n * nsteps / raw_wall
    out["gradient_steps_per_s"] = out["gradient_steps_full"] / out["wall_s_full"]
    out["ratio_steps_per_s"] = out["gradient_steps_per_s"] / out["raw_steps_per_s"]
    pairs = [r * out["gradient_steps_full"] / (n * nsteps * g)
             for g, r in zip(walls["full"], walls["raw"], strict=True)]  # fmt: skip
    out["ratio_steps_per_s_pairs"] = pairs
    out["ratio_steps_per_s_median_pair"] = float(np.median(pairs))
    out["ratio_prefix_steps"] = out["gradient_steps_reuse"] / out["gradient_steps_full"]
    return out


def _prefix_steps(robot, parts: int) -> dict:
    """Simulated steps of one gradient with / without prefix reuse, 3 cm step in ``parts``."""

    problem = _step_problem(robot, parts)
    steps = {reuse: _one_gradient(robot, problem, LocalBackend(), reuse)[0] for reuse in (0, 1)}
    return {"parts": parts, "free_variables": problem[2].n, "with": steps[1],
            "without": steps[0], "ratio": steps[1] / steps[0]}  # fmt: skip


def _raw_outputs(robot, n: int, nsteps: int) -> tuple[np.ndarray, np.ndarray]:
    """Output arrays for mujoco.rollout of n × nsteps, touched once so the timing is MuJoCo's."""

    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state = np.zeros((n, nsteps, mujoco.mj_stateSize(robot.mj_model, spec)))
    sensor = np.zeros((n, nsteps, robot.mj_model.nsensordata))
    return state, sensor


def _physics(robot, rows: np.ndarray, spec) -> np.ndarray:
    """Full-physics state rows of mjSTATE_INTEGRATION rows (what mujoco.rollout starts from)."""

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
        f"{ratios['raw_steps_per_s']:.0f} raw batched rollout (best of {REPEATS} each), ratio "
        f"**{ratios['ratio_steps_per_s']:.2f}** (goal ≥ 0.9; median of the {REPEATS} "
        f"back-to-back pairs {ratios['ratio_steps_per_s_median_pair']:.2f}); "
        f"simulated steps with/without "
        f"prefix reuse {ratios['gradient_steps_reuse']}/{ratios['gradient_steps_full']} = "
        f"**{ratios['ratio_prefix_steps']:.2f}** (goal ≤ 0.6); gradient wall time "
        f"{ratios['wall_s_reuse']:.1f} s with, {ratios['wall_s_full']:.1f} s without reuse "
        f"(best of {REPEATS})."
    )
    sub = ratios.get("prefix_subdivided")
    if sub:
        lines.append(
            f"The same step refined to {sub['parts']} parts per interval ({sub['free_variables']} "
            f"free variables): simulated steps with/without prefix reuse "
            f"{sub['with']}/{sub['without']} = **{sub['ratio']:.2f}** (goal ≤ 0.6)."
        )
    return "\n".join(lines)


def goals(rows: list[dict]) -> list[dict]:
    """Per length and method: authored χ / final χ (goal ≥ 5), left foot ≤ 3 mm, ≤ 1°, no fall."""
    out = []
    for r in rows:
        if r["motion"] != "enhanced":
            continue
        authored = next(
            a for a in rows if a["motion"] == "authored" and a["length_cm"] == r["length_cm"]
        )
        gain = authored["chi"] / r["chi"]
        met = {
            "chi_5x": gain >= 5.0,
            "left_3mm": abs(r["left_pos_mm"]) <= 3.0,
            "left_1deg": abs(r["left_yaw_deg"]) <= 1.0,
            "no_fall": not r["fell"],
        }
        out.append({"length_cm": r["length_cm"], "method": r["method"], "gain": gain} | met)
    return out


def _goal_lines(rows: list[dict]) -> list[str]:
    lines = ["", "", "Goals (authored χ / final χ ≥ 5; left foot ≤ 3 mm and ≤ 1°; no fall):"]
    for g in goals(rows):
        flags = ", ".join(f"{k} {'yes' if g[k] else 'NO'}" for k in
                          ("chi_5x", "left_3mm", "left_1deg", "no_fall"))  # fmt: skip
        lines.append(f"- {g['length_cm']:g} cm {g['method']}: ×{g['gain']:.2f}; {flags}")
    return lines


def lm_vs_nlcg(rows: list[dict]) -> list[dict]:
    """Per length and problem: simulations lm needed to reach nlcg's final χ, over nlcg's."""
    out = []
    for length in sorted({r["length_cm"] for r in rows}):
        by = {r["method"]: r for r in rows if r["length_cm"] == length and "trace_chi" in r}
        for suffix in sorted({m.partition("/")[2] for m in by}):
            lm, nlcg = (by.get(m + ("/" + suffix if suffix else "")) for m in ("lm", "nlcg"))
            if lm is None or nlcg is None:
                continue
            sims = [s for c, s in zip(lm["trace_chi"], lm["trace_sims"], strict=True)
                    if c <= nlcg["chi"]]  # fmt: skip
            reached = sims[0] if sims else None
            ratio = None if reached is None else reached / nlcg["simulations"]
            out.append({"length_cm": length, "problem": suffix or "paper",
                        "lm_sims_to_nlcg_chi": reached, "ratio": ratio})  # fmt: skip
    return out


def main(results_dir: Path) -> None:
    """Run the experiment and the ratios; write bench_enhance.md and .json to results_dir."""

    robot = load_robot("khr1-21")
    lengths, max_iter, limit = _config()
    ratios = _gradient_ratios(robot)
    if _subdivide() > 1:
        ratios["prefix_subdivided"] = _prefix_steps(robot, _subdivide())
    rows = _experiment(robot, lengths, max_iter, limit)
    versus = lm_vs_nlcg(rows)
    text = _table(rows, ratios) + "\n".join(_goal_lines(rows))
    text += "\n\nlm vs nlcg (simulations to reach nlcg's final χ / nlcg's):"
    for v in versus:
        ratio = "not reached" if v["ratio"] is None else f"{v['ratio']:.2f}"
        text += f"\n- {v['length_cm']:g} cm, {v['problem']}: {ratio} (goal ≤ 0.33)"
    results_dir = Path(results_dir)
    results_dir.mkdir(parents=True, exist_ok=True)
    (results_dir / "bench_enhance.md").write_text(text + "\n")
    data = {"rows": rows, "ratios": ratios, "lm_vs_nlcg": versus, "goals": goals(rows),
            "cpus": os.cpu_count()}  # fmt: skip
    (results_dir / "bench_enhance.json").write_text(json.dumps(data, indent=2))
    print(text)
