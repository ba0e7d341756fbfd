"""Lanes: the simulations of one run split over threads that step their blocks independently.

Each lane is a contiguous range of a chunk's simulations with its own single-threaded MuJoCo
batch, stepped by its own thread block after block, GIL released. There is no barrier between
lanes: a lane's thread hands every block's records to the calling thread (a queue) and goes
straight on with its next block, so all cores keep simulating while the caller records, checks
falls and scores. A lane keeps two record buffers and runs at most two blocks ahead of the
caller: block j steps the simulations still standing after the caller processed block j − 2,
so a fall found in block j − 1 stops its simulation from block j + 1 on — the same for every
thread count and timing, hence deterministic. Ranges are cut so each lane has about the same
number of physics steps to do.
"""

from __future__ import annotations

import queue
import threading
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import mujoco
import mujoco.batch
import numpy as np

from engine.dynamics.dynamic_model import DynamicModel
from engine.errors import SimulationError


@dataclass(eq=False)
class Lane:
    """One thread's share of a run: simulations ``lo…hi−1`` and their block edges."""

    slot: int
    lo: int
    hi: int
    edges: np.ndarray  # (E,) block edges [physics steps]
    free: threading.Semaphore = field(default_factory=lambda: threading.Semaphore(2))
    alive_after: dict[int, np.ndarray] = field(default_factory=dict)  # block → (hi−lo,) bool

    @property
    def n_blocks(self) -> int:
        """Number of blocks this lane steps."""
        return max(len(self.edges) - 1, 0)


@dataclass(frozen=True)
class Block:
    """One lane's block [a, b) as handed to the caller: which simulations ran, their records."""

    lane: Lane
    index: int
    a: int
    b: int
    sims: np.ndarray  # (b,) chunk indices that were stepped
    records: dict | None  # {"xpos": (b, b−a, nbody, 3), "xquat": (…, 4)} or None
    unstable: np.ndarray | None  # (b,) MuJoCo's warning counters rose during the block


def split(work: np.ndarray, lanes: int) -> list[tuple[int, int]]:
    """Contiguous ranges [lo, hi) over simulations with ``work`` (B,) steps each, balanced."""
    B = len(work)
    lanes = max(1, min(lanes, B))
    cum = np.concatenate([[0], np.cumsum(np.asarray(work, dtype=float))])
    cuts = [0]
    for k in range(1, lanes):
        c = int(np.searchsorted(cum, cum[-1] * k / lanes))
        cuts.append(min(max(c, cuts[-1] + 1), B - (lanes - k)))
    cuts.append(B)
    return list(zip(cuts[:-1], cuts[1:], strict=True))


@dataclass(eq=False)
class LaneTask:
    """What the lanes step: B simulations' start rows, start steps, controls, kept states.

    Attributes:
        rows: state rows (B, nstate) at each start step.
        start: start steps (B,).
        ctrl: servo targets (B, M, nu) [rad] for steps 0…M−1.
        saved: simulation → {step: state row (nstate,)}, filled at every block edge for the
            simulations it has keys for.
        alive: (B,) still standing, as the caller's ``process`` has found so far.
    """

    rows: np.ndarray
    start: np.ndarray
    ctrl: np.ndarray
    saved: dict[int, dict[int, np.ndarray]]
    alive: np.ndarray


def drive(
    model: DynamicModel, task: LaneTask, lanes: list[Lane], process: Callable[[Block], None]
) -> None:
    """Step every lane on its own thread; call ``process(block)`` here for each block, in order."""
    q: queue.Queue = queue.Queue()
    stop = threading.Event()
    with ThreadPoolExecutor(len(lanes), thread_name_prefix="lane") as pool:
        for lane in lanes:
            pool.submit(_lane_loop, model, task, lane, q, stop)
        try:
            for _ in range(sum(lane.n_blocks for lane in lanes)):
                item = q.get()
                if isinstance(item, BaseException):
                    raise item
                process(item)
                lane = item.lane
                lane.alive_after[item.index] = task.alive[lane.lo : lane.hi].copy()
                lane.free.release()
        finally:
            stop.set()
            for lane in lanes:
                for _ in range(lane.n_blocks + 2):
                    lane.free.release()


def _lane_loop(
    model: DynamicModel, task: LaneTask, lane: Lane, q: queue.Queue, stop: threading.Event
) -> None:
    """The lane's thread: step its blocks, hand each one's records to the caller's queue."""
    try:
        n = lane.hi - lane.lo
        batch = model.lane_batch(lane.slot, n)
        batch.state[:n] = task.rows[lane.lo : lane.hi]
        start = task.start[lane.lo : lane.hi]
        for j, (a, b) in enumerate(zip(lane.edges[:-1], lane.edges[1:], strict=True)):
            lane.free.acquire()
            if stop.is_set():
                return
            alive = lane.alive_after.pop(j - 2) if j >= 2 else True
            local = np.flatnonzero((start <= a) & alive)
            q.put(_step(model, task, lane, batch, j, int(a), int(b), local))
    except BaseException as e:  # handed to the caller, which raises it
        q.put(e)


def _step(
    model: DynamicModel,
    task: LaneTask,
    lane: Lane,
    batch: mujoco.batch.Batch,
    j: int,
    a: int,
    b: int,
    local: np.ndarray,
) -> Block:
    """Step the lane's simulations ``local`` (lane-relative) through block [a, b)."""
    sims = local + lane.lo
    if not local.size:
        return Block(lane, j, a, b, sims, None, None)
    warn0 = batch.warning[local, :, 0].copy()
    contiguous = sims[-1] - sims[0] + 1 == sims.size
    u = task.ctrl[sims[0] : sims[-1] + 1, a:b] if contiguous else task.ctrl[sims, a:b]
    out = model.record_buffers(2 * lane.slot + j % 2, sims.size, b - a)
    try:
        rec = batch.rollout(b - a, u, record=("xpos", "xquat"), ids=local.astype(np.int32), out=out)
    except mujoco.batch.SimulationError as e:  # mju_error inside MuJoCo, not a fall
        raise SimulationError(f"MuJoCo failed between steps {a} and {b}: {e}") from e
    unstable = np.any(batch.warning[local, :, 0] > warn0, axis=1)
    for i, sim in zip(local, sims, strict=True):
        if int(sim) in task.saved:
            task.saved[int(sim)][b] = batch.state[i].copy()
    return Block(lane, j, a, b, sims, rec, unstable)
