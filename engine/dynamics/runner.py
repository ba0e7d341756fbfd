"""The batched rollout loop: many simulations, block by block, on MuJoCo's GIL-free batches.

One ``run`` call advances every simulation of a chunk block by block with
``mujoco.batch.Batch.rollout`` on one lane per core (``engine.dynamics.lanes``: no barrier
between cores), records segment poses only at the sample steps, checks falls after each block
and drops fallen simulations from later blocks (from the next block but one).
A simulation may start late, from a saved state row at a block boundary (prefix reuse); its
samples before that are left unset for the caller to fill from the nominal.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np

from engine.dynamics.falls import check_samples
from engine.dynamics.lanes import Block, Job, Lane, drive, split
from engine.dynamics.model import DynamicModel

log = logging.getLogger(__name__)

UNSTABLE = -1  # reason code: MuJoCo's warning counters rose (divergence), treated as a fall
# More lanes than cores: the steps are balanced, their cost is not (contacts, the caller's own
# work on a shared core), so with one lane per core one core idles while the last lane ends.
LANES_PER_THREAD = 2


@dataclass(eq=False)
class ChunkResult:
    """Raw outputs of one chunk of B simulations on N samples (mutable while being filled).

    Attributes:
        positions, quaternions: (B, N, J+1, 3) [m], (B, N, J+1, 4); unset before a late start;
            None when the samples are not kept (scoring only: a sink saw them).
        contact: sole contact flags (B, N, S), None when the samples are not kept.
        fall_sample: index of the sample where each fell (B,), −1 if it did not.
        reason: fall reason code (B,) (``falls.check_samples``; −1 unstable).
        steps: physics steps simulated (B,).
        final: positions (B, J+1, 3) [m] and quaternions (B, J+1, 4) at the last sample (held
            after a fall), always kept.
        at_fall: the same at each one's fall sample (unset where it did not fall).
        saved: per simulation asked to save, {boundary step: state row (nstate,)}.
    """

    positions: np.ndarray | None
    quaternions: np.ndarray | None
    contact: np.ndarray | None
    fall_sample: np.ndarray
    reason: np.ndarray
    steps: np.ndarray
    final: tuple[np.ndarray, np.ndarray]
    at_fall: tuple[np.ndarray, np.ndarray]
    saved: dict[int, dict[int, np.ndarray]] = field(default_factory=dict)


def empty_chunk(B: int, N: int, nb: int, ns: int, keep: bool = True) -> ChunkResult:
    """A ChunkResult of B simulations, N samples, nb segments and ns soles, to be filled."""
    return ChunkResult(
        positions=np.empty((B, N, nb, 3)) if keep else None,
        quaternions=np.empty((B, N, nb, 4)) if keep else None,
        contact=np.zeros((B, N, ns), bool) if keep else None,
        fall_sample=np.full(B, -1),
        reason=np.zeros(B, int),
        steps=np.zeros(B, np.int64),
        final=(np.empty((B, nb, 3)), np.empty((B, nb, 4))),
        at_fall=(np.empty((B, nb, 3)), np.empty((B, nb, 4))),
    )


def run(
    model: DynamicModel,
    rows: np.ndarray,
    start: np.ndarray,
    ctrl: np.ndarray,
    sample_steps: np.ndarray,
    trunk_height0: np.ndarray,
    boundaries: np.ndarray,
    save: np.ndarray | None = None,
    sink=None,
    keep: bool = True,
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
        sink: called as ``sink(sims (b,), samples (n,), positions (b, n, J+1, 3) [m],
            quaternions (b, n, J+1, 4))`` for every block's new samples, on this thread while
            MuJoCo runs the next block (e.g. to score them as they come); samples held after a
            fall are not passed.
        keep: keep every sample's poses and contacts (else only ``final`` and ``at_fall``).
    """
    B, N = rows.shape[0], sample_steps.shape[0]
    nb, ns = len(model.robot.segment_names), len(model.geometry.sole_names)
    out = empty_chunk(B, N, nb, ns, keep)
    save = np.zeros(B, bool) if save is None else np.asarray(save, bool)
    out.saved = {int(i): {int(start[i]): rows[i].copy()} for i in np.flatnonzero(save)}
    job = Job(rows, start, ctrl, out.saved, np.ones(B, bool))
    M = int(sample_steps[-1]) + 1
    ranges = split(M - start, LANES_PER_THREAD * model.threads)
    lanes = [
        Lane(k, lo, hi, _edges(model, start[lo:hi], sample_steps, boundaries))
        for k, (lo, hi) in enumerate(ranges)
    ]
    pending = np.zeros(B, bool)  # MuJoCo's warnings rose, not yet reported at a sample

    def process(block: Block) -> None:
        out.steps[block.sims] += block.b - block.a
        pending[block.sims] |= block.unstable if block.unstable is not None else False
        if block.records is not None:
            _process(model, out, job, pending, sample_steps, trunk_height0, block, sink)

    with model.lock:
        drive(model, job, lanes, process)
    if model.settings.stop_on_fall:
        _drop_saves_after_falls(out, sample_steps)
        _hold_after_fall(out)
    return out


def _edges(model: DynamicModel, start, sample_steps, boundaries) -> np.ndarray:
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


def _process(model, out, job, pending, sample_steps, trunk_height0, block, sink) -> None:
    """Record block [a, b)'s samples of the simulations that ran, check falls, update liveness."""
    a, b, act, rec = block.a, block.b, block.sims, block.records
    idx = np.flatnonzero((sample_steps >= a) & (sample_steps < b))
    if idx.size:
        bodies = _as_index(model.robot.mj_body_ids)
        off = _as_index(sample_steps[idx] - a)
        pos = rec["xpos"][:, off][:, :, bodies]
        quat = rec["xquat"][:, off][:, :, bodies]
        last = len(sample_steps) - 1
        _record(model, out, act, idx, pos, quat, trunk_height0[act], pending[act], last)
        pending[act] = False
        if sink is not None:
            sink(act, idx, pos, quat)
    if model.settings.stop_on_fall:
        job.alive[act[out.fall_sample[act] >= 0]] = False


def _record(model, out, act, idx, pos, quat, h0, unstable, last: int) -> None:
    """Store the samples ``idx`` of simulations ``act`` and note first falls (``last``: N − 1)."""
    check = check_samples(model.geometry, model.settings.falls, h0[:, None], pos, quat)
    if out.positions is not None:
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
        if out.positions is None:
            continue
        f = out.fall_sample[sim]
        out.positions[sim, f + 1 :] = out.positions[sim, f]
        out.quaternions[sim, f + 1 :] = out.quaternions[sim, f]
        out.contact[sim, f + 1 :] = out.contact[sim, f]
