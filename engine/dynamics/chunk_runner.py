"""The batched rollout loop: a chunk plan's simulations, block by block, on GIL-free batches.

``run_chunk`` advances the simulations of a ``ChunkPlan`` that are not copied from the nominal
block by block with ``mujoco.batch.Batch.rollout`` on several lanes per core
(``engine.dynamics.lanes``: no barrier between cores), records segment poses only at the
sample steps, checks falls after each block and drops fallen simulations from later blocks
(from the next block but one). A simulation may start late, from a saved state row at a block
boundary (prefix reuse); its samples before that are left unset for
``engine.dynamics.collect.complete`` to fill from the nominal.
"""

from __future__ import annotations

import logging

import numpy as np

from engine.dynamics.collect import ChunkResult, ChunkSink
from engine.dynamics.dynamic_model import DynamicModel
from engine.dynamics.falls import check_samples
from engine.dynamics.lanes import Block, Lane, LaneTask, drive, split
from engine.dynamics.plan import ChunkPlan

log = logging.getLogger(__name__)

UNSTABLE = -1  # reason code: MuJoCo's warning counters rose (divergence), treated as a fall
# More lanes than cores: the steps are balanced, their cost is not (contacts, the caller's own
# work on a shared core), so with one lane per core one core idles while the last lane ends.
LANES_PER_THREAD = 2


def run_chunk(model: DynamicModel, chunk: ChunkPlan, sink: ChunkSink | None = None) -> ChunkResult:
    """Simulate the chunk's simulations that are not copies; their results, chunk-indexed.

    ``sink(sims, samples, positions, quaternions)`` (chunk indices, see ``ChunkSink``) is called
    for every block's new samples, on this thread while MuJoCo runs the next block; samples
    held after a fall are not passed. Copied simulations and samples before a late start are
    left for ``collect.complete``.
    """
    plan = chunk.plan
    B, N = chunk.n_sims, plan.sample_steps.shape[0]
    nb, ns = len(model.robot.segment_names), len(model.geometry.sole_names)
    out = ChunkResult.empty(B, N, nb, ns, plan.keep)
    sims = chunk.simulated  # (b,) chunk index of each simulation the lanes step
    if not sims.size:
        return out
    whole = sims.size == B
    task = LaneTask(
        rows=chunk.rows if whole else chunk.rows[sims],
        start=chunk.start if whole else chunk.start[sims],
        ctrl=chunk.ctrl if whole else chunk.ctrl[sims],
        saved={},
        alive=np.ones(sims.size, bool),
    )
    if plan.save:
        task.saved.update({i: {int(task.start[i]): task.rows[i].copy()} for i in range(sims.size)})
    ranges = split(plan.n_steps - task.start, LANES_PER_THREAD * model.threads)
    lanes = [
        Lane(k, lo, hi, _edges(model, task.start[lo:hi], plan.sample_steps, chunk.boundaries))
        for k, (lo, hi) in enumerate(ranges)
    ]
    pending = np.zeros(B, bool)  # MuJoCo's warnings rose, not yet reported at a sample

    def process(block: Block) -> None:
        act = block.sims if whole else sims[block.sims]
        out.steps[act] += block.b - block.a
        pending[act] |= block.unstable if block.unstable is not None else False
        if block.records is not None:
            _process(model, chunk, out, pending, block, act, sink)
            if model.settings.stop_on_fall:
                task.alive[block.sims[out.fall_sample[act] >= 0]] = False

    with model.lock:
        drive(model, task, lanes, process)
    out.saved = {int(sims[i]): rows for i, rows in task.saved.items()}
    if model.settings.stop_on_fall:
        _drop_saves_after_falls(out, plan.sample_steps)
        _hold_after_fall(out)
    return out


def _edges(
    model: DynamicModel, start: np.ndarray, sample_steps: np.ndarray, boundaries: np.ndarray
) -> np.ndarray:
    """Block edges: regular every block_steps, plus the given boundaries and starts."""
    end = int(sample_steps[-1]) + 1
    regular = np.arange(0, end, model.settings.block_steps)
    edges = np.unique(np.concatenate([regular, boundaries, start, [end]]).astype(np.int64))
    return edges[(edges >= int(np.min(start))) & (edges <= end)]


def _as_index(a: np.ndarray) -> slice | np.ndarray:
    """A slice for an evenly spaced increasing index array (cheaper indexing), else the array."""
    if a.size == 0:
        return a
    step = int(a[1] - a[0]) if a.size > 1 else 1
    if step > 0 and np.array_equal(a, np.arange(a[0], a[0] + step * a.size, step)):
        return slice(int(a[0]), int(a[0]) + step * a.size, step)
    return a


def _process(
    model: DynamicModel,
    chunk: ChunkPlan,
    out: ChunkResult,
    pending: np.ndarray,
    block: Block,
    act: np.ndarray,
    sink: ChunkSink | None,
) -> None:
    """Record block [a, b)'s samples of the chunk's simulations ``act`` and note their falls."""
    assert block.records is not None
    sample_steps = chunk.plan.sample_steps
    a, b, rec = block.a, block.b, block.records
    idx = np.flatnonzero((sample_steps >= a) & (sample_steps < b))
    if idx.size:
        bodies = _as_index(model.robot.mj_body_ids)
        off = _as_index(sample_steps[idx] - a)
        pos = rec["xpos"][:, off][:, :, bodies]
        quat = rec["xquat"][:, off][:, :, bodies]
        last = len(sample_steps) - 1
        h0 = chunk.trunk_height0[act]
        _record(model, out, act, idx, pos, quat, h0, pending[act], last)
        pending[act] = False
        if sink is not None:
            sink(act, idx, pos, quat)


def _record(
    model: DynamicModel,
    out: ChunkResult,
    act: np.ndarray,
    idx: np.ndarray,
    pos: np.ndarray,
    quat: np.ndarray,
    h0: np.ndarray,
    unstable: np.ndarray,
    last: int,
) -> None:
    """Store the samples ``idx`` of simulations ``act`` and note first falls (``last``: N − 1)."""
    check = check_samples(model.geometry, model.settings.falls, h0[:, None], pos, quat)
    if out.positions is not None and out.quaternions is not None and out.contact is not None:
        rows, cols = _as_index(act), _as_index(idx)
        if isinstance(rows, np.ndarray) or isinstance(cols, np.ndarray):
            rows, cols = act[:, None], idx[None, :]
        out.positions[rows, cols] = pos
        out.quaternions[rows, cols] = quat
        out.contact[rows, cols] = check.sole_contact
    if idx[-1] == last:
        out.final[0][act], out.final[1][act] = pos[:, -1], quat[:, -1]
    fallen = check.fallen.copy()
    fallen[unstable, 0] = True
    new = np.flatnonzero((out.fall_sample[act] < 0) & fallen.any(axis=1))
    for i in new:
        first = int(np.argmax(fallen[i]))
        out.fall_sample[act[i]] = idx[first]
        out.at_fall[0][act[i]], out.at_fall[1][act[i]] = pos[i, first], quat[i, first]
        code = int(check.reason[i, first])
        out.reason[act[i]] = code if code else UNSTABLE
        log.debug("simulation %d fell at sample %d (code %d)", act[i], idx[first], code)


def _drop_saves_after_falls(out: ChunkResult, sample_steps: np.ndarray) -> None:
    """A fallen simulation keeps only the states saved up to its fall (for prefix reuse)."""
    for sim, rows in out.saved.items():
        f = out.fall_sample[sim]
        if f >= 0:
            for step in [k for k in rows if k > sample_steps[f]]:
                del rows[step]


def _hold_after_fall(out: ChunkResult) -> None:
    """After a fall, every later sample repeats the fall sample's poses and contacts."""
    for sim in np.flatnonzero(out.fall_sample >= 0):
        out.final[0][sim], out.final[1][sim] = out.at_fall[0][sim], out.at_fall[1][sim]
        if out.positions is None or out.quaternions is None or out.contact is None:
            continue
        f = out.fall_sample[sim]
        out.positions[sim, f + 1 :] = out.positions[sim, f]
        out.quaternions[sim, f + 1 :] = out.quaternions[sim, f]
        out.contact[sim, f + 1 :] = out.contact[sim, f]
