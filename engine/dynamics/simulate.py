"""Ψ_Dyn (method.md §3): simulate motions in MuJoCo, as poses, or reduced to χ per simulation.

Entry points (all batched: one call simulates one motion or many variants on all cores):

- ``simulate(model, motions, times)`` → ``Rollout`` (poses on the grid, falls, sole contacts);
- ``simulate_norm(model, motions, reference)`` (``engine.dynamics.scoring``) → ``Evaluation``
  (χ, falls, optional residuals) without keeping the poses of more than one chunk;
- ``record_nominal(model, motion, times)`` → (``Rollout``, ``Nominal``) whose saved states let
  ``prefix=nominal`` start variants late (``engine.dynamics.prefix``), identically.

Each builds a ``SimulationPlan`` and runs it one way with ``run_plan``: prepare a chunk → run
it on the lanes → complete it from the nominal → hand it to the caller's reduction.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterator, Sequence
from typing import TypeVar

import numpy as np

from engine.dynamics.chunk_runner import run_chunk
from engine.dynamics.collect import ChunkResult, ChunkSink, complete, to_rollout
from engine.dynamics.dynamic_model import DynamicModel
from engine.dynamics.plan import ChunkPlan, SimulationPlan
from engine.dynamics.prefix import Nominal
from engine.dynamics.rollout import Rollout
from engine.motion import Motion

log = logging.getLogger(__name__)

S = TypeVar("S", bound=ChunkSink)


def run_plan(
    model: DynamicModel, plan: SimulationPlan, sink_for: Callable[[ChunkPlan], S] | None = None
) -> Iterator[tuple[ChunkPlan, ChunkResult, S | None]]:
    """Run ``plan`` chunk by chunk; yield each (chunk plan, completed result, its sink).

    ``sink_for(chunk)`` makes the chunk's sink (``collect.ChunkSink``): it sees every block's
    samples as they come, then ``finish`` once the nominal's samples are in the result.
    """
    for chunk in plan.chunks(model):
        sink = None if sink_for is None else sink_for(chunk)
        result = run_chunk(model, chunk, sink)
        complete(result, chunk)
        if sink is not None:
            sink.finish(result, chunk, held=model.settings.stop_on_fall)
        yield chunk, result, sink


def simulate(
    model: DynamicModel,
    motions: Motion | Sequence[Motion],
    times: np.ndarray | None = None,
    prefix: Nominal | None = None,
) -> Rollout:
    """Simulate B motions on the grid ``times`` (N,) [s] (default ``model.sample_times``).

    ``prefix``: a nominal (``record_nominal``) on the same grid; each motion then starts from
    the nominal's latest saved state before its servo targets first differ (exact).
    """
    plan = SimulationPlan.of(model, motions, times, prefix)
    parts = [result for _, result, _ in run_plan(model, plan)]
    result = parts[0] if len(parts) == 1 else ChunkResult.concat(parts)
    return to_rollout(model.geometry, plan.times, result)


def record_nominal(
    model: DynamicModel, motion: Motion, times: np.ndarray | None = None
) -> tuple[Rollout, Nominal]:
    """Simulate ``motion`` once, keeping its states for prefix reuse: (rollout, nominal)."""
    plan = SimulationPlan.of(model, motion, times, save=True)
    ((chunk, result, _),) = list(run_plan(model, plan))
    assert result.positions is not None and result.quaternions is not None
    assert result.contact is not None
    saved = result.saved[0]
    keys = np.array(sorted(saved), np.int64)
    nominal = Nominal(
        motion=motion,
        times=plan.times.copy(),
        sample_steps=plan.sample_steps.copy(),
        ctrl=chunk.ctrl[0].copy(),
        saved_steps=keys,
        saved_rows=np.stack([saved[int(k)] for k in keys]),
        positions=result.positions[0].copy(),
        quaternions=result.quaternions[0].copy(),
        contact=result.contact[0].copy(),
        fall_sample=int(result.fall_sample[0]),
        reason=int(result.reason[0]),
        trunk_height0=float(chunk.trunk_height0[0]),
    )
    return to_rollout(model.geometry, plan.times, result), nominal
