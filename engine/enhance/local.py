"""The local backend: a batch of simulations on MuJoCo's native multi-threaded rollout.

Each motion is played from rest in keyframe 0 (soles on the floor), the board's interpolated
angles as servo targets (held over each 2 ms step), recorded on ``reference_grid``: sample i is
the state after i steps (the last, at T, after ⌈T/dt⌉). A request with a ``PrefixStart`` starts
from the nominal's saved state after s steps and simulates only the rest: MuJoCo reproduces the
full simulation from a saved full-physics state to ~1e-15.
"""

from __future__ import annotations

import logging
import os
from collections import defaultdict
from collections.abc import Sequence

import mujoco
import numpy as np
from mujoco import rollout

from engine.enhance.backend import PrefixStart, SimOutcome, SimRequest
from engine.kinematics.placement import initial_trunk_pose
from engine.kinematics.reference import kinematic_reference, reference_grid
from engine.motion import Motion, interpolate
from engine.norm import pose_error, trapezoid_weights

log = logging.getLogger(__name__)

SPEC = mujoco.mjtState.mjSTATE_FULLPHYSICS
FALL_HEIGHT = 0.6  # fall when the trunk is below this fraction of its initial height
FALL_TILT = np.deg2rad(50.0)  # or tilted more than this from upright [rad]


class LocalBackend:
    """Runs batches on this machine's cores through ``mujoco.rollout`` (GIL released)."""

    def __init__(self, threads: int | None = None) -> None:
        self.threads = threads or os.cpu_count() or 1
        self._datas: dict[int, list] = {}

    def simulate(self, robot, requests: Sequence[SimRequest], weights) -> list[SimOutcome]:
        """One outcome per request, in order; grouped by start step into rollout calls."""
        dt = float(robot.mj_model.opt.timestep)
        plans = [_plan(robot, r, dt) for r in requests]
        groups: dict[int, list[int]] = defaultdict(list)
        for i, p in enumerate(plans):
            groups[p["s"]].append(i)
        out: list[SimOutcome | None] = [None] * len(requests)
        for s, ids in sorted(groups.items()):
            states = self._rollout(robot, [plans[i] for i in ids], s)
            for i, st in zip(ids, states, strict=True):
                out[i] = _outcome(robot, requests[i], plans[i], st, weights)
        return out

    def raw_rollout(self, robot, initial: np.ndarray, ctrl: np.ndarray) -> np.ndarray:
        """Plain batched rollout (B, nstep, nstate) of states (B, nstate), ctrl (B, nstep, nu)."""
        st, _ = rollout.rollout(robot.mj_model, self._data(robot), initial, ctrl)
        return st

    def _data(self, robot) -> list:
        key = id(robot.mj_model)
        if key not in self._datas:
            self._datas[key] = [mujoco.MjData(robot.mj_model) for _ in range(self.threads)]
        return self._datas[key]

    def _rollout(self, robot, plans: list[dict], s: int) -> list[np.ndarray]:
        """States (n_i − s, nstate) after each step, per plan, all starting at step s."""
        nstep = max(p["n"] for p in plans) - s
        if nstep <= 0:
            return [np.empty((0, plans[0]["state"].shape[0])) for _ in plans]
        nu = robot.mj_model.nu
        ctrl = np.empty((len(plans), nstep, nu))
        for b, p in enumerate(plans):
            c = p["ctrl"][s:]
            ctrl[b, : len(c)] = c
            ctrl[b, len(c) :] = p["ctrl"][-1]
        initial = np.stack([p["state"] for p in plans])
        st = self.raw_rollout(robot, initial, ctrl)
        return [st[b, : p["n"] - s] for b, p in enumerate(plans)]


def _plan(robot, req: SimRequest, dt: float) -> dict:
    """Grid, controls (n, nu) in actuator order and start state of one request."""
    m = req.motion
    times = reference_grid(m, dt)
    n = len(times) - 1  # steps: sample i is the state after i steps
    targets = interpolate(m, np.arange(n) * dt)
    ctrl = np.zeros((n, robot.mj_model.nu))
    ctrl[:, robot.mj_actuator_ids] = targets
    if req.start is None:
        s, state = 0, initial_state(robot, m)
    else:
        s, state = req.start.step, np.asarray(req.start.state, dtype=float)
    return {"times": times, "n": n, "ctrl": ctrl, "s": s, "state": state, "dt": dt}


def initial_state(robot, motion: Motion) -> np.ndarray:
    """Full physics state (nstate,) at rest in keyframe 0 with the soles on the floor."""
    model = robot.mj_model
    data = mujoco.MjData(model)
    T = initial_trunk_pose(robot, motion.theta[0], motion.support[0])
    data.qpos[:3] = T[:3, 3]
    mujoco.mju_mat2Quat(data.qpos[3:7], T[:3, :3].ravel())
    data.qpos[robot.mj_qpos_adr] = motion.theta[0]
    out = np.empty(mujoco.mj_stateSize(model, SPEC))
    mujoco.mj_getState(model, data, out, SPEC)
    return out


def segment_poses_of_states(robot, states: np.ndarray) -> np.ndarray:
    """Ts_world_segment (N, J+1, 4, 4) [m] of full physics states (N, nstate)."""
    qpos = states[:, 1 : 1 + robot.mj_model.nq]  # FULLPHYSICS starts with time
    T = np.tile(np.eye(4), (len(qpos), 1, 1))
    T[:, :3, 3] = qpos[:, :3]
    w, x, y, z = qpos[:, 3], qpos[:, 4], qpos[:, 5], qpos[:, 6]
    T[:, :3, :3] = np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
        ],
        axis=1,
    )
    return robot.segment_poses(qpos[:, robot.mj_qpos_adr], T)


def _outcome(robot, req: SimRequest, plan: dict, st: np.ndarray, weights) -> SimOutcome:
    """Residuals, χ, fall and saved states of one simulation (samples s…n)."""
    s, times = plan["s"], plan["times"]
    states = np.vstack([plan["state"][None], st])  # samples s … n
    Ts_dyn = segment_poses_of_states(robot, states)
    ref = kinematic_reference(robot, req.motion, times[s:]).Ts_world_segment
    c = trapezoid_weights(times)[s:]
    r = np.sqrt(c)[:, None, None] * weights.w * pose_error(ref, Ts_dyn)  # (N−s, J+1, 6)
    per_sample = np.sum(r * r, axis=(1, 2))
    prefix = req.start.chi2_prefix if req.start is not None else 0.0
    chi = float(np.sqrt(prefix + np.sum(per_sample)))
    fell_at = _fall_index(Ts_dyn, states, robot, req)
    saved = _saved(req, plan, states, per_sample) if req.save_states else ()
    return SimOutcome(
        chi=chi,
        fell=fell_at is not None,
        fall_time=None if fell_at is None else float(times[s + fell_at]),
        residuals=r.reshape(-1),
        steps=plan["n"] - s,
        saved=saved,
        first_sample=s,
    )


def _fall_index(Ts_dyn: np.ndarray, states, robot, req: SimRequest) -> int | None:
    """First sample whose trunk is too low or too tilted (None if none)."""
    z0 = initial_trunk_pose(robot, req.motion.theta[0], req.motion.support[0])[2, 3]
    height = Ts_dyn[:, 0, 2, 3]
    tilt = np.arccos(np.clip(Ts_dyn[:, 0, 2, 2], -1.0, 1.0))
    bad = np.flatnonzero((height < FALL_HEIGHT * z0) | (tilt > FALL_TILT))
    return int(bad[0]) if bad.size else None


def _saved(req: SimRequest, plan: dict, states: np.ndarray, per_sample) -> tuple:
    """PrefixStart at t_{k−1} for every phase k (only for simulations started from rest)."""
    if plan["s"] != 0:
        return ()
    dt = plan["dt"]
    cum = np.concatenate([[0.0], np.cumsum(per_sample)])
    out = []
    for k, t in enumerate(req.motion.times[:-1], start=1):
        s = int(np.floor(t / dt + 1e-9))
        s = min(s, len(states) - 1)
        out.append(PrefixStart(phase=k, step=s, state=states[s].copy(), chi2_prefix=cum[s]))
    return tuple(out)
