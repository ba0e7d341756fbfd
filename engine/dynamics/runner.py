"""The batched rollout loop: many simulations, block by block, on MuJoCo's GIL-free batch.

One ``run`` call advances every simulation of a chunk through the same block boundaries with
``mujoco.batch.Batch.rollout`` (all cores, GIL released), records segment poses only at the
sample steps, checks falls after each block and drops fallen simulations from later blocks.
A simulation may start late, from a saved state row at a block boundary (prefix reuse); its
samples before that are left unset for the caller to fill from the nominal.
"""

from __future__ import annotations

import logging
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import mujoco
import mujoco.batch
import numpy as np

from engine.dynamics.falls import check_samples
from engine.dynamics.model import DynamicModel
from engine.errors import SimulationError

log = logging.getLogger(__name__)

UNSTABLE = -1  # reason code: MuJoCo's warning counters rose (divergence), treated as a fall


@dataclass(eq=False)
class ChunkResult:
    """Raw outputs of one chunk of B simulations on N samples (mutable while being filled).

    Attributes:
        positions, quaternions: (B, N, J+1, 3) [m], (B, N, J+1, 4); unset before a late start.
        contact: sole contact flags (B, N, S).
        fall_sample: index of the sample where each fell (B,), −1 if it did not.
        reason: fall reason code (B,) (``falls.check_samples``; −1 unstable).
        steps: physics steps simulated (B,).
        saved: per simulation asked to save, {boundary step: state row (nstate,)}.
    """

    positions: np.ndarray
    quaternions: np.ndarray
    contact: np.ndarray
    fall_sample: np.ndarray
    reason: np.ndarray
    steps: np.ndarray
    saved: dict[int, dict[int, np.ndarray]] = field(default_factory=dict)


def run(
    model: DynamicModel,
    rows: np.ndarray,
    start: np.ndarray,
    ctrl: np.ndarray,
    sample_steps: np.ndarray,
    trunk_height0: np.ndarray,
    boundaries: np.ndarray,
    save: np.ndarray | None = None,
) -> ChunkResult:
    """Simulate B ≤ settings.chunk simulations.

    Args:
        rows: state rows (B, nstate) at each simulation's start step.
        start: start step of each simulation (B,), a member of ``boundaries`` or 0.
        ctrl: servo targets (B, M, nu) [rad] for steps 0…M−1, M = sample_steps[-1] + 1.
        sample_steps: physics step of each sample (N,), increasing.
        trunk_height0: initial trunk height of each simulation (B,) [m] (fall criterion).
        boundaries: extra block boundary steps (where states may be saved).
        save: which simulations keep their state rows at every boundary (B,) bool.
    """
    B, N = rows.shape[0], sample_steps.shape[0]
    nb = len(model.robot.segment_names)
    out = ChunkResult(
        positions=np.empty((B, N, nb, 3)),  # every sample is written (or held, or the nominal's)
        quaternions=np.empty((B, N, nb, 4)),
        contact=np.zeros((B, N, len(model.geometry.sole_names)), bool),
        fall_sample=np.full(B, -1),
        reason=np.zeros(B, int),
        steps=np.zeros(B, np.int64),
    )
    save = np.zeros(B, bool) if save is None else np.asarray(save, bool)
    out.saved = {int(i): {} for i in np.flatnonzero(save)}
    with model.lock:
        batch = model.batch(model.settings.chunk if B <= model.settings.chunk else B)
        batch.state[:B] = rows
        _edges_loop(model, batch, out, start, ctrl, sample_steps, trunk_height0, boundaries)
    if model.settings.stop_on_fall:
        _hold_after_fall(out)
    return out


def _edges(model: DynamicModel, start, sample_steps, boundaries) -> np.ndarray:
    """Block edges: regular every block_steps, plus the given boundaries and starts."""
    end = int(sample_steps[-1]) + 1
    regular = np.arange(0, end, model.settings.block_steps)
    edges = np.unique(np.concatenate([regular, boundaries, start, [end]]).astype(np.int64))
    return edges[(edges >= int(np.min(start))) & (edges <= end)]


def _groups(n: int) -> list[np.ndarray]:
    """Two halves (one is processed while the other simulates), or one group if n < 4."""
    idx = np.arange(n)
    return [idx] if n < 4 else [idx[: n // 2], idx[n // 2 :]]


def _as_index(a: np.ndarray) -> slice | np.ndarray:
    """A slice for an evenly spaced increasing index array (cheaper indexing), else the array."""
    if a.size == 0:
        return a
    step = int(a[1] - a[0]) if a.size > 1 else 1
    if step > 0 and np.array_equal(a, np.arange(a[0], a[0] + step * a.size, step)):
        return slice(int(a[0]), int(a[0]) + step * a.size, step)
    return a


def _edges_loop(model, batch, out, start, ctrl, sample_steps, trunk_height0, boundaries) -> None:
    """Advance all simulations block by block, recording samples and checking falls.

    The simulations are split into two groups that alternate: while MuJoCo's threads run one
    group's block (GIL released, in a helper thread), this thread records and checks the other
    group's previous block. Results do not depend on the grouping.
    """
    edges = _edges(model, start, sample_steps, boundaries)
    st = _LoopState(np.ones(len(start), bool), np.zeros(len(start), bool))
    for sim, rows in out.saved.items():
        rows[int(start[sim])] = batch.state[sim].copy()
    groups = _groups(len(start))
    items = [(a, b, g) for a, b in zip(edges[:-1], edges[1:], strict=True) for g in groups]
    pending = None
    with ThreadPoolExecutor(max_workers=1, thread_name_prefix="rollout") as pool:
        for a, b, g in items:
            if pending is not None and pending[4] is g:  # one group: no overlap possible
                _process(model, out, st, sample_steps, trunk_height0, *pending[:4])
                pending = None
            act = g[(start[g] <= a) & st.alive[g]]
            fut = None
            if act.size:
                warn0 = batch.warning[act, :, 0].copy()
                u = ctrl[:, a:b] if act.size == ctrl.shape[0] else ctrl[act, a:b]
                fut = pool.submit(_rollout, batch, int(b - a), u, act, a, b)
            if pending is not None:
                _process(model, out, st, sample_steps, trunk_height0, *pending[:4])
                pending = None
            if fut is not None:
                rec = fut.result()
                out.steps[act] += b - a
                st.unstable[act] |= np.any(batch.warning[act, :, 0] > warn0, axis=1)
                for sim in act:
                    if int(sim) in out.saved:  # dropped again if it turns out to have fallen
                        out.saved[int(sim)][int(b)] = batch.state[sim].copy()
                pending = (a, b, act, rec, g)
        if pending is not None:
            _process(model, out, st, sample_steps, trunk_height0, *pending[:4])


@dataclass
class _LoopState:
    alive: np.ndarray  # (B,) still simulated
    unstable: np.ndarray  # (B,) MuJoCo's warnings rose, not yet reported at a sample


def _rollout(batch, nstep: int, u: np.ndarray, act: np.ndarray, a: int, b: int) -> dict:
    try:
        return batch.rollout(nstep, u, record=("xpos", "xquat"), ids=act.astype(np.int32))
    except mujoco.batch.SimulationError as e:  # mju_error inside MuJoCo, not a fall
        raise SimulationError(f"MuJoCo failed between steps {a} and {b}: {e}") from e


def _process(model, out, st, sample_steps, trunk_height0, a, b, act, rec) -> None:
    """Record block [a, b)'s samples of simulations ``act``, check falls, update liveness."""
    idx = np.flatnonzero((sample_steps >= a) & (sample_steps < b))
    if idx.size:
        bodies = _as_index(model.robot.mj_body_ids)
        off = _as_index(sample_steps[idx] - a)
        pos = rec["xpos"][:, off][:, :, bodies]
        quat = rec["xquat"][:, off][:, :, bodies]
        _record(model, out, act, idx, pos, quat, trunk_height0[act], st.unstable[act])
        st.unstable[act] = False
    fell = act[out.fall_sample[act] >= 0]
    if model.settings.stop_on_fall:
        st.alive[fell] = False
        for sim in fell:
            out.saved.get(int(sim), {}).pop(int(b), None)


def _record(model, out, act, idx, pos, quat, h0, unstable) -> None:
    """Store the samples ``idx`` of simulations ``act`` and note first falls."""
    rows, cols = _as_index(act), _as_index(idx)
    if isinstance(rows, np.ndarray) or isinstance(cols, np.ndarray):
        rows, cols = act[:, None], idx[None, :]
    out.positions[rows, cols] = pos
    out.quaternions[rows, cols] = quat
    check = check_samples(model.geometry, model.settings.falls, h0[:, None], pos, quat)
    out.contact[rows, cols] = check.sole_contact
    fallen = check.fallen.copy()
    fallen[unstable, 0] = True
    new = np.flatnonzero((out.fall_sample[act] < 0) & fallen.any(axis=1))
    for i in new:
        first = int(np.argmax(fallen[i]))
        out.fall_sample[act[i]] = idx[first]
        code = int(check.reason[i, first])
        out.reason[act[i]] = code if code else UNSTABLE
        log.debug("simulation %d fell at sample %d (code %d)", act[i], idx[first], code)


def _hold_after_fall(out: ChunkResult) -> None:
    """After a fall, every later sample repeats the fall sample's poses and contacts."""
    for sim in np.flatnonzero(out.fall_sample >= 0):
        f = out.fall_sample[sim]
        out.positions[sim, f + 1 :] = out.positions[sim, f]
        out.quaternions[sim, f + 1 :] = out.quaternions[sim, f]
        out.contact[sim, f + 1 :] = out.contact[sim, f]
