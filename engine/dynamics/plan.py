"""The plan of a batch of simulations: what to simulate, from which saved state, what to record.

A batch flows one way (``engine.dynamics.simulate.run_plan``):

1. ``SimulationPlan.of`` fixes the motions, the sample grid, the nominal whose saved states
   variants may start from (prefix reuse, ``engine.dynamics.prefix``) and what to keep;
2. ``SimulationPlan.chunks`` prepares it chunk by chunk (``settings.chunk`` simulations, so
   memory stays bounded) into ``ChunkPlan``s: start rows, start steps, servo targets, trunk
   heights — every question to the model about the motions is asked here, once;
3. ``engine.dynamics.chunk_runner.run_chunk`` steps a chunk plan's simulations on the lanes;
4. ``engine.dynamics.collect`` completes the raw result (samples taken from the nominal) and
   turns it into a ``Rollout`` or scores.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from engine.budgets import check_simulation_budget
from engine.dynamics.dynamic_model import DynamicModel
from engine.dynamics.prefix import Nominal, plan_start, save_steps
from engine.errors import SimulationError
from engine.motion import Motion


@dataclass(frozen=True, eq=False)
class SimulationPlan:
    """B simulations to run: the motions, their sample grid, their saved start, what to record.

    Attributes:
        motions: the B motions, in result order.
        times: the sample grid (N,) [s], on the model's physics step grid (read-only copy).
        sample_steps: physics step of each sample (N,), increasing.
        prefix: a nominal on the same grid whose saved states variants start from, or None.
        save: keep each simulation's state rows at every block edge (``record_nominal``).
        keep: keep every sample's poses and contacts (else only the final and fall poses, for
            scoring as the samples come).
    """

    motions: tuple[Motion, ...]
    times: np.ndarray
    sample_steps: np.ndarray
    prefix: Nominal | None = None
    save: bool = False
    keep: bool = True

    @classmethod
    def of(
        cls,
        model: DynamicModel,
        motions: Motion | Sequence[Motion],
        times: np.ndarray | None = None,
        prefix: Nominal | None = None,
        *,
        save: bool = False,
        keep: bool = True,
    ) -> SimulationPlan:
        """The plan of ``motions`` on ``times`` (N,) [s] (default: ``model.sample_times``)."""
        ms = (motions,) if isinstance(motions, Motion) else tuple(motions)
        if not ms:
            raise SimulationError("no motions to simulate")
        if times is None:
            t = model.sample_times(max(m.duration for m in ms))
        else:
            t = np.array(times, dtype=float)
        steps = model.steps_of(t)
        if prefix is not None and not np.array_equal(prefix.sample_steps, steps):
            raise SimulationError("prefix reuse needs the nominal's sample grid")
        n_steps = int(steps[-1]) + 1
        sims = min(model.settings.chunk, len(ms))  # one chunk's arrays exist at a time
        check_simulation_budget(model.mj_model, sims, n_steps, len(steps), keep or save)
        t.setflags(write=False)
        steps.setflags(write=False)
        return cls(ms, t, steps, prefix, save, keep)

    @property
    def n_sims(self) -> int:
        """B, the number of simulations."""
        return len(self.motions)

    @property
    def n_steps(self) -> int:
        """M, the physics steps of a simulation run to its end: steps 0…M−1."""
        return int(self.sample_steps[-1]) + 1

    def chunks(self, model: DynamicModel) -> Iterator[ChunkPlan]:
        """The chunks of ``model.settings.chunk`` simulations, each prepared when asked for."""
        n = model.settings.chunk
        for lo in range(0, self.n_sims, n):
            yield _prepare(model, self, lo, self.motions[lo : lo + n])


@dataclass(frozen=True, eq=False)
class ChunkPlan:
    """One chunk of a plan, prepared for the lanes: B ≤ settings.chunk simulations.

    Attributes:
        plan: the plan it belongs to (grid, nominal, what to record).
        lo: index of its first simulation in the plan.
        rows: state rows (B, nstate) at each start step (mjSTATE_INTEGRATION; unset where copy).
        start: start step of each simulation (B,): 0 from rest, or a saved step of the nominal.
        ctrl: servo targets (B, M, nu) [rad] for physics steps 0…M−1.
        trunk_height0: initial trunk height of each simulation (B,) [m] (the fall criterion).
        copy: (B,) bool: equal to the nominal throughout, so not simulated but copied.
        boundaries: extra block edges (E,) [steps] at which the states are saved (plan.save).
    """

    plan: SimulationPlan
    lo: int
    rows: np.ndarray
    start: np.ndarray
    ctrl: np.ndarray
    trunk_height0: np.ndarray
    copy: np.ndarray
    boundaries: np.ndarray

    def __post_init__(self) -> None:
        b = self.start.shape[0]
        if not (self.rows.shape[0] == self.ctrl.shape[0] == self.trunk_height0.shape[0] == b):
            raise ValueError(f"ChunkPlan: per-simulation arrays must have {b} rows")
        for a in (self.start, self.trunk_height0, self.copy, self.boundaries):
            a.setflags(write=False)

    @property
    def n_sims(self) -> int:
        """B, the simulations of this chunk."""
        return int(self.start.shape[0])

    @property
    def simulated(self) -> np.ndarray:
        """Indices (b,) of the simulations the lanes step (those not copied from the nominal)."""
        return np.flatnonzero(~self.copy)

    @property
    def late(self) -> np.ndarray:
        """Indices of the simulations whose early samples are the nominal's (copy or late start)."""
        return np.flatnonzero(self.copy | (self.start > 0))


def _prepare(model: DynamicModel, plan: SimulationPlan, lo: int, ms: Sequence[Motion]) -> ChunkPlan:
    """The chunk plan of motions ``ms`` (plan indices lo, lo+1, …).

    The servo targets and prefix starts are made on ``model.threads`` threads (NumPy releases
    the GIL in its array loops): this runs before any simulation of the chunk can.
    """
    for m in ms:
        model.check_motion(m)
        model.cached_initial_state(m)  # made here, once per start pose: FK is not thread-safe
    B, M, nominal = len(ms), plan.n_steps, plan.prefix
    ctrl = np.empty((B, M, model.mj_model.nu))
    rows = np.empty((B, model.nstate))
    start = np.zeros(B, np.int64)
    h0 = np.empty(B)
    copy = np.zeros(B, bool)

    def one(i: int) -> None:
        m = ms[i]
        ctrl[i] = model.controls(m, M)
        if nominal is not None:
            p = plan_start(model, nominal, m, ctrl[i])
            if p.copy or p.step > 0:
                copy[i], start[i], h0[i] = p.copy, p.step, nominal.trunk_height0
                if p.row is not None:
                    rows[i] = p.row
                return
        rows[i] = model.cached_initial_state(m)  # the motion was checked above
        h0[i] = model.initial_trunk_height(m)

    workers = min(model.threads, B)
    if workers < 2:
        for i in range(B):
            one(i)
    else:
        with ThreadPoolExecutor(workers, thread_name_prefix="prepare") as pool:
            list(pool.map(one, range(B)))
    bounds = np.zeros(0, np.int64)
    if plan.save:
        bounds = np.concatenate([save_steps(model, m, M) for m in ms])
    return ChunkPlan(plan, lo, rows, start, ctrl, h0, copy, bounds)
