"""Benchmark: the engine's batched dynamic model vs raw MuJoCo batched rollout, same model, one run.

Raw: ``mujoco.batch.Batch.rollout`` of 64 simulations of the 3 cm forward step's servo targets
in one call on all cores, recording only qpos. Engine: ``simulate_norm`` of 64 variants of the
same step (inner keyframes perturbed by ~0.3°), including initial states, controls, block calls,
fall checks, pose recording and χ for each. Ratio = engine steps/s ÷ raw steps/s (goal ≥ 0.9).
Also: the physics steps of one finite-difference gradient with prefix reuse vs without.
Each timing is the best of ``REPEATS`` interleaved runs (the machine is shared).
"""

from __future__ import annotations

import json
import logging
import os
import time
from pathlib import Path

import numpy as np
from mujoco.batch import Batch

from engine.dynamics import DynamicModel, record_nominal, simulate_norm
from engine.gaits import forward_step
from engine.kinematics import kinematic_reference
from engine.motion import Motion
from engine.robot import load_robot

log = logging.getLogger(__name__)
N_VARIANTS = 64
REPEATS = 5


def variants(motion: Motion, n: int, seed: int = 0, scale: float = 0.005) -> list[Motion]:
    """``n`` variants of ``motion``: inner keyframes perturbed by N(0, scale²) [rad]."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        theta = motion.theta.copy()
        theta[1:-1] += scale * rng.standard_normal(theta[1:-1].shape)
        out.append(Motion(motion.robot, motion.joints, theta, motion.tau, motion.support))
    return out


def gradient_probes(motion: Motion, d_theta: float = 0.01, d_tau: float = 0.01) -> list[Motion]:
    """The J·(K−1) + K probes of a forward-difference gradient (first/last keyframe fixed)."""
    probes = []
    for k in range(1, motion.n_phases):
        for j in range(motion.n_joints):
            theta = motion.theta.copy()
            theta[k, j] += d_theta
            probes.append(Motion(motion.robot, motion.joints, theta, motion.tau, motion.support))
    for k in range(motion.n_phases):
        tau = motion.tau.copy()
        tau[k] += d_tau
        probes.append(Motion(motion.robot, motion.joints, motion.theta, tau, motion.support))
    return probes


def raw_rollout(model: DynamicModel, motions: list[Motion], nstep: int) -> tuple[float, float]:
    """Wall and CPU seconds of one native batched rollout of ``motions`` over ``nstep`` steps."""
    batch = Batch(model.mj_model, len(motions), 0)
    rows = np.stack([model.initial_state(m) for m in motions])
    ctrl = np.stack([model.controls(m, nstep) for m in motions])
    batch.state[:] = rows
    t0, c0 = time.perf_counter(), time.process_time()
    batch.rollout(nstep, ctrl, record=("qpos",))
    return time.perf_counter() - t0, time.process_time() - c0


def engine_run(model, motions, ref) -> tuple[float, float, int, np.ndarray, np.ndarray]:
    """Wall and CPU seconds, physics steps, χ and falls of ``simulate_norm`` over ``motions``."""
    t0, c0 = time.perf_counter(), time.process_time()
    ev = simulate_norm(model, motions, ref)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    return wall, cpu, int(ev.steps.sum()), ev.chi, ev.fell


def main(results_dir: Path) -> None:
    """Run the benchmark; write bench_dynamics.md and bench_dynamics.json to ``results_dir``."""
    robot = load_robot("khr1-21")
    model = DynamicModel(robot)
    step = forward_step(robot, 0.03, "left")
    times = model.sample_times(step.duration)
    ref = kinematic_reference(robot, step, times, model.initial_trunk_pose(step))
    motions = variants(step, N_VARIANTS)
    nstep = int(model.steps_of(times)[-1]) + 1
    raw_t, eng_t, raw_c, eng_c = [], [], [], []
    for _ in range(REPEATS):
        wall, cpu = raw_rollout(model, motions, nstep)
        raw_t.append(wall)
        raw_c.append(cpu)
        wall, cpu, eng_steps, chi, fell = engine_run(model, motions, ref)
        eng_t.append(wall)
        eng_c.append(cpu)
    raw_sps = N_VARIANTS * nstep / min(raw_t)
    eng_sps = eng_steps / min(eng_t)
    grad = _gradient(model, step, ref)
    result = {
        "robot": robot.name,
        "motion": step.name,
        "threads": model.threads,
        "cpus": os.cpu_count(),
        "timestep_s": model.timestep,
        "steps_per_simulation": nstep,
        "variants": N_VARIANTS,
        "raw_steps_per_s": raw_sps,
        "engine_steps_per_s": eng_sps,
        "ratio": eng_sps / raw_sps,
        "ratio_median_of_pairs": float(
            np.median(np.array(raw_t) * eng_steps / N_VARIANTS / nstep / np.array(eng_t))
        ),
        "ratio_cpu": min(raw_c) * eng_steps / (N_VARIANTS * nstep) / min(eng_c),
        "ratio_goal": 0.9,
        "load_average_1min": os.getloadavg()[0],
        "engine_fell": int(np.sum(fell)),
        "engine_chi_median": float(np.median(chi)),
        **grad,
    }
    _write(results_dir, result)


def _gradient(model, step, ref) -> dict:
    """Steps and time of one gradient's probes with and without prefix reuse."""
    probes = gradient_probes(step)
    t0 = time.perf_counter()
    _, nominal = record_nominal(model, step, ref.times)
    full_t0 = time.perf_counter()
    full = simulate_norm(model, probes, ref)
    full_t = time.perf_counter() - full_t0
    pre_t0 = time.perf_counter()
    pre = simulate_norm(model, probes, ref, prefix=nominal)
    pre_t = time.perf_counter() - pre_t0 + (full_t0 - t0)  # the nominal counts for the prefix run
    n_nom = int(nominal.sample_steps[-1]) + 1
    return {
        "gradient_simulations": len(probes) + 1,
        "gradient_steps_full": int(full.steps.sum()) + n_nom,
        "gradient_steps_prefix": int(pre.steps.sum()) + n_nom,
        "gradient_steps_ratio": (int(pre.steps.sum()) + n_nom) / (int(full.steps.sum()) + n_nom),
        "gradient_seconds_full": full_t + (full_t0 - t0),
        "gradient_seconds_prefix": pre_t,
        "gradient_prefix_max_chi_difference": float(np.max(np.abs(pre.chi - full.chi))),
    }


def _write(results_dir: Path, r: dict) -> None:
    results_dir.mkdir(parents=True, exist_ok=True)
    (results_dir / "bench_dynamics.json").write_text(json.dumps(r, indent=2) + "\n")
    md = [
        "# bench_dynamics",
        "",
        f"{r['robot']}, {r['motion']}, {r['steps_per_simulation']} steps of "
        f"{r['timestep_s'] * 1000:g} ms per simulation, {r['threads']} threads "
        f"({r['cpus']} CPUs), best of {REPEATS}.",
        "",
        "| measure | value |",
        "| --- | --- |",
        f"| raw MuJoCo batched rollout, {r['variants']} sims [steps/s] "
        f"| {r['raw_steps_per_s']:.0f} |",
        f"| engine, {r['variants']} variants incl. χ [steps/s] | {r['engine_steps_per_s']:.0f} |",
        f"| ratio engine / raw (goal ≥ 0.9), best of each | {r['ratio']:.3f} |",
        f"| ratio, median of back-to-back pairs | {r['ratio_median_of_pairs']:.3f} |",
        f"| ratio of CPU time per step (all threads), best of each | {r['ratio_cpu']:.3f} |",
        f"| machine load average (1 min) at the end | {r['load_average_1min']:.1f} |",
        f"| gradient ({r['gradient_simulations']} sims) steps, full | {r['gradient_steps_full']} |",
        f"| gradient steps with prefix reuse | {r['gradient_steps_prefix']} |",
        f"| prefix / full steps | {r['gradient_steps_ratio']:.3f} |",
        f"| gradient wall time full / prefix [s] | {r['gradient_seconds_full']:.2f} / "
        f"{r['gradient_seconds_prefix']:.2f} |",
        f"| max abs χ difference prefix vs full | {r['gradient_prefix_max_chi_difference']:.1e} |",
    ]
    text = "\n".join(md) + "\n"
    (results_dir / "bench_dynamics.md").write_text(text)
    log.info("bench_dynamics: ratio %.3f", r["ratio"])
    print(text)  # the bench runner shows each table
