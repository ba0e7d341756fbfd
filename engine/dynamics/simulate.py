"""Ψ_Dyn (method.md §3): simulate motions in MuJoCo, as poses, or reduced to χ per simulation.

Entry points (all batched: one call simulates one motion or many variants on all cores):

- ``simulate(model, motions, times)`` → ``Rollout`` (poses on the grid, falls, sole contacts);
- ``simulate_norm(model, motions, reference)`` → ``Evaluation`` (χ, falls, optional residuals)
  without keeping the poses of more than one chunk;
- ``record_nominal(model, motion, times)`` → (``Rollout``, ``Nominal``) whose saved states let
  ``prefix=nominal`` start variants late (``engine.dynamics.prefix``), identically.
"""

from __future__ import annotations

import logging
from collections.abc import Iterator, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from engine.budgets import check_simulation_budget
from engine.dynamics import prefix as prefix_mod
from engine.dynamics.falls import reason_text
from engine.dynamics.model import DynamicModel
from engine.dynamics.prefix import Nominal
from engine.dynamics.rollout import Rollout
from engine.dynamics.runner import ChunkResult, empty_chunk, run
from engine.errors import SimulationError
from engine.motion import Motion

log = logging.getLogger(__name__)


@dataclass(frozen=True, eq=False)
class Evaluation:
    """χ of B simulations against one reference.

    Attributes:
        chi: χ per simulation (B,) [√s·weighted units] (a fallen robot's poses are held at the
            fall, so χ stays finite: check ``fell``).
        fell: (B,); fall_time: (B,) [s], nan if not fallen; fall_reason: (B,) text.
        residuals: (B, R) residual vectors with Σ r² = χ², or None if not asked for.
        final_Ts_world_segment: segment poses at the last sample (B, J+1, 4, 4) [m].
        steps: physics steps simulated per simulation (B,) (fewer with prefix reuse).
    """

    chi: np.ndarray
    fell: np.ndarray
    fall_time: np.ndarray
    fall_reason: tuple[str, ...]
    residuals: np.ndarray | None
    final_Ts_world_segment: np.ndarray
    steps: np.ndarray

    def __post_init__(self) -> None:
        b = self.chi.shape[0]
        if self.fell.shape != (b,) or self.fall_time.shape != (b,) or len(self.fall_reason) != b:
            raise ValueError(f"Evaluation: per-simulation arrays must be ({b},)")
        for a in (self.chi, self.fell, self.fall_time, self.final_Ts_world_segment, self.steps):
            a.setflags(write=False)
        if self.residuals is not None:
            self.residuals.setflags(write=False)


def _as_list(motions: Motion | Sequence[Motion]) -> list[Motion]:
    out = [motions] if isinstance(motions, Motion) else list(motions)
    if not out:
        raise SimulationError("no motions to simulate")
    return out


def _grid(model: DynamicModel, motions: list[Motion], times) -> np.ndarray:
    if times is None:
        return model.sample_times(max(m.duration for m in motions))
    return np.asarray(times, dtype=float)


def _prepare(model, ms, M, prefix: Nominal | None):
    """Initial rows, start steps, trunk heights, controls and copy flags of one chunk.

    The motions' servo targets and prefix plans are made on ``model.threads`` threads (NumPy
    releases the GIL in its array loops): this runs before any simulation of the chunk can.
    """
    for m in ms:
        model.check_motion(m)
        model.cached_initial_state(m)  # made here, once per start pose: FK is not thread-safe
    ctrl = np.empty((len(ms), M, model.mj_model.nu))
    rows = np.empty((len(ms), model.nstate))
    start = np.zeros(len(ms), np.int64)
    h0 = np.empty(len(ms))
    copy = np.zeros(len(ms), bool)

    def one(i: int) -> None:
        m = ms[i]
        ctrl[i] = model.controls(m, M)
        p = prefix_mod.plan(model, prefix, m, ctrl[i]) if prefix is not None else None
        if p is not None and (p.copy or p.step > 0):
            copy[i], start[i], h0[i] = p.copy, p.step, prefix.trunk_height0
            if p.row is not None:
                rows[i] = p.row
            return
        rows[i] = model.cached_initial_state(m)  # the motion was checked above
        h0[i] = model.initial_trunk_height(m)

    workers = min(model.threads, len(ms))
    if workers < 2:
        for i in range(len(ms)):
            one(i)
    else:
        with ThreadPoolExecutor(workers, thread_name_prefix="prepare") as pool:
            list(pool.map(one, range(len(ms))))
    return ctrl, rows, start, h0, copy


def _chunks(
    model: DynamicModel,
    motions: list[Motion],
    times: np.ndarray,
    prefix: Nominal | None = None,
    save: bool = False,
    sink_factory=None,
    keep: bool = True,
) -> Iterator[tuple[int, ChunkResult, object]]:
    """Simulate ``motions`` chunk by chunk; yield (first index, filled chunk result, sink).

    ``keep``: keep every sample's poses (else only the final and fall poses: see ChunkResult).
    ``sink_factory(b)`` makes each chunk's block sink (see ``runner.run``); after the chunk, the
    sink's ``finish(result, start (b,), copy (b,), sample_steps (N,), held)`` is called, once the
    samples taken from the nominal and those held after falls are in the result.
    """
    steps = model.steps_of(times)
    if prefix is not None and not np.array_equal(prefix.sample_steps, steps):
        raise SimulationError("prefix reuse needs the nominal's sample grid")
    M = int(steps[-1]) + 1
    n = model.settings.chunk
    check_simulation_budget(model.mj_model, min(n, len(motions)), M, len(steps), keep or save)
    for lo in range(0, len(motions), n):
        ms = motions[lo : lo + n]
        ctrl, rows, start, h0, copy = _prepare(model, ms, M, prefix)
        bounds = np.zeros(0, np.int64)  # the saved states' extra block edges
        if save:
            bounds = np.concatenate([prefix_mod.save_steps(model, m, M) for m in ms])
        sink = None if sink_factory is None else sink_factory(len(ms))
        sel = np.flatnonzero(~copy)
        if sel.size == len(ms):
            flags = np.full(len(ms), save)
            full = run(model, rows, start, ctrl, steps, h0, bounds, flags, sink, keep)
        else:
            nb, ns = len(model.robot.segment_names), len(model.geometry.sole_names)
            full = empty_chunk(len(ms), len(steps), nb, ns, keep)
        if 0 < sel.size < len(ms):
            part_sink = None if sink is None else _Remapped(sink, sel)
            flags = np.full(sel.size, save)
            part = run(
                model, rows[sel], start[sel], ctrl[sel], steps, h0[sel], bounds, flags, part_sink,
                keep,
            )  # fmt: skip
            _scatter(full, part, sel)
        if prefix is not None:
            _fill_from_nominal(full, prefix, steps, start, copy)
        if sink is not None:
            sink.finish(full, start, copy, steps, held=model.settings.stop_on_fall)
        yield lo, full, sink


class _Remapped:
    """A sink for a run over the chunk's simulations ``sel``: indices mapped back to the chunk."""

    def __init__(self, sink, sel: np.ndarray) -> None:
        self.sink, self.sel = sink, sel

    def __call__(self, act, idx, positions, quaternions) -> None:
        self.sink(self.sel[act], idx, positions, quaternions)


_PER_SIM = ("positions", "quaternions", "contact", "fall_sample", "reason", "steps")


def _scatter(full: ChunkResult, part: ChunkResult, sel: np.ndarray) -> None:
    for name in _PER_SIM:
        if getattr(full, name) is not None:
            getattr(full, name)[sel] = getattr(part, name)
    for mine, theirs in ((full.final, part.final), (full.at_fall, part.at_fall)):
        mine[0][sel], mine[1][sel] = theirs
    full.saved = {int(sel[i]): rows for i, rows in part.saved.items()}


def _fill_from_nominal(full: ChunkResult, nom: Nominal, steps, start, copy) -> None:
    """Samples before a late start (or all of them, for a copy) are the nominal's."""
    for i in np.flatnonzero(copy | (start > 0)):
        before = steps < start[i] if not copy[i] else np.ones(steps.shape, bool)
        if full.positions is not None:
            full.positions[i, before] = nom.positions[before]
            full.quaternions[i, before] = nom.quaternions[before]
            full.contact[i, before] = nom.contact[before]
        if copy[i]:
            full.final[0][i], full.final[1][i] = nom.positions[-1], nom.quaternions[-1]
        fell_before = nom.fall_sample >= 0 and steps[nom.fall_sample] < start[i]
        if copy[i] or fell_before:
            full.fall_sample[i], full.reason[i] = nom.fall_sample, nom.reason
            f = max(nom.fall_sample, 0)
            full.at_fall[0][i], full.at_fall[1][i] = nom.positions[f], nom.quaternions[f]


def _fall_fields(model: DynamicModel, times: np.ndarray, res: ChunkResult):
    fell = res.fall_sample >= 0
    fall_time = np.where(fell, times[np.maximum(res.fall_sample, 0)], np.nan)
    reasons = tuple(
        reason_text(model.geometry, int(c)) if f else ""
        for c, f in zip(res.reason, fell, strict=True)
    )
    return fell, fall_time, reasons


def _to_rollout(model: DynamicModel, times: np.ndarray, res: ChunkResult) -> Rollout:
    fell, fall_time, reasons = _fall_fields(model, times, res)
    g = model.geometry
    return Rollout(
        times.copy(),
        res.positions,
        res.quaternions,
        fell,
        fall_time,
        reasons,
        res.contact,
        g.sole_names,
        g.segment_names,
        res.steps,
    )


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
    ms = _as_list(motions)
    t = _grid(model, ms, times)
    parts = [res for _, res, _ in _chunks(model, ms, t, prefix)]
    res = parts[0] if len(parts) == 1 else _concat(parts)
    return _to_rollout(model, t, res)


def _concat(parts: list[ChunkResult]) -> ChunkResult:
    per_sim = [np.concatenate([getattr(p, n) for p in parts]) for n in _PER_SIM]
    pairs = [
        tuple(np.concatenate([getattr(p, n)[k] for p in parts]) for k in (0, 1))
        for n in ("final", "at_fall")
    ]
    return ChunkResult(*per_sim, *pairs)


def record_nominal(
    model: DynamicModel, motion: Motion, times: np.ndarray | None = None
) -> tuple[Rollout, Nominal]:
    """Simulate ``motion`` once, keeping its states for prefix reuse: (rollout, nominal)."""
    t = _grid(model, [motion], times)
    ((_, res, _),) = list(_chunks(model, [motion], t, save=True))
    saved = res.saved[0]
    keys = np.array(sorted(saved), np.int64)
    nominal = Nominal(
        motion=motion,
        times=t.copy(),
        sample_steps=model.steps_of(t),
        ctrl=model.controls(motion, int(model.steps_of(t)[-1]) + 1),
        saved_steps=keys,
        saved_rows=np.stack([saved[int(k)] for k in keys]),
        positions=res.positions[0].copy(),
        quaternions=res.quaternions[0].copy(),
        contact=res.contact[0].copy(),
        fall_sample=int(res.fall_sample[0]),
        reason=int(res.reason[0]),
        trunk_height0=model.initial_trunk_height(motion),
    )
    return _to_rollout(model, t, res), nominal
