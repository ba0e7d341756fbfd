"""What the lanes return for one chunk, completed from the nominal and turned into results.

``ChunkResult`` is filled by ``engine.dynamics.chunk_runner.run_chunk``; ``complete`` then puts
in the samples a late-starting or copied simulation takes from the nominal (prefix reuse), and
``to_rollout`` / ``fall_fields`` make the public results of ``engine.dynamics.simulate``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from engine.dynamics.falls import FloorGeometry, reason_text
from engine.dynamics.plan import ChunkPlan
from engine.dynamics.rollout import Rollout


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

    @classmethod
    def empty(cls, B: int, N: int, nb: int, ns: int, keep: bool = True) -> ChunkResult:
        """A result of B simulations, N samples, nb segments and ns soles, to be filled."""
        return cls(
            positions=np.empty((B, N, nb, 3)) if keep else None,
            quaternions=np.empty((B, N, nb, 4)) if keep else None,
            contact=np.zeros((B, N, ns), bool) if keep else None,
            fall_sample=np.full(B, -1),
            reason=np.zeros(B, int),
            steps=np.zeros(B, np.int64),
            final=(np.empty((B, nb, 3)), np.empty((B, nb, 4))),
            at_fall=(np.empty((B, nb, 3)), np.empty((B, nb, 4))),
        )

    @classmethod
    def concat(cls, parts: Sequence[ChunkResult]) -> ChunkResult:
        """The results of consecutive chunks as one (the kept samples; saved states are not)."""

        def cat(arrays: Sequence[np.ndarray | None]) -> np.ndarray | None:
            kept = [a for a in arrays if a is not None]
            return np.concatenate(kept) if len(kept) == len(arrays) else None

        def pair(pairs: Sequence[tuple[np.ndarray, np.ndarray]]) -> tuple[np.ndarray, np.ndarray]:
            return np.concatenate([p[0] for p in pairs]), np.concatenate([p[1] for p in pairs])

        return cls(
            positions=cat([p.positions for p in parts]),
            quaternions=cat([p.quaternions for p in parts]),
            contact=cat([p.contact for p in parts]),
            fall_sample=np.concatenate([p.fall_sample for p in parts]),
            reason=np.concatenate([p.reason for p in parts]),
            steps=np.concatenate([p.steps for p in parts]),
            final=pair([p.final for p in parts]),
            at_fall=pair([p.at_fall for p in parts]),
        )


class ChunkSink(Protocol):
    """Sees each block's new samples as the lanes make them (e.g. to score them as they come)."""

    def __call__(
        self,
        sims: np.ndarray,
        samples: np.ndarray,
        positions: np.ndarray,
        quaternions: np.ndarray,
        /,
    ) -> None:
        """New samples (n,) of chunk simulations ``sims`` (b,): poses (b, n, J+1, 3|4) [m]."""

    def finish(self, result: ChunkResult, chunk: ChunkPlan, held: bool) -> None:
        """The chunk is complete (``complete`` ran); ``held``: poses are held after falls."""


def complete(result: ChunkResult, chunk: ChunkPlan) -> None:
    """Put in the samples taken from the nominal: before a late start, or all of them (copy)."""
    nom = chunk.plan.prefix
    if nom is None:
        return
    steps, start, copy = chunk.plan.sample_steps, chunk.start, chunk.copy
    for i in chunk.late:
        before = steps < start[i] if not copy[i] else np.ones(steps.shape, bool)
        if result.positions is not None:
            assert result.quaternions is not None and result.contact is not None
            result.positions[i, before] = nom.positions[before]
            result.quaternions[i, before] = nom.quaternions[before]
            result.contact[i, before] = nom.contact[before]
        if copy[i]:
            result.final[0][i], result.final[1][i] = nom.positions[-1], nom.quaternions[-1]
        fell_before = nom.fall_sample >= 0 and steps[nom.fall_sample] < start[i]
        if copy[i] or fell_before:
            result.fall_sample[i], result.reason[i] = nom.fall_sample, nom.reason
            f = max(nom.fall_sample, 0)
            result.at_fall[0][i], result.at_fall[1][i] = nom.positions[f], nom.quaternions[f]


def fall_fields(
    geometry: FloorGeometry, times: np.ndarray, result: ChunkResult
) -> tuple[np.ndarray, np.ndarray, tuple[str, ...]]:
    """Whether each fell (B,), when (B,) [s] (nan if not) and why (B,) ("" if not)."""
    fell = result.fall_sample >= 0
    fall_time = np.where(fell, times[np.maximum(result.fall_sample, 0)], np.nan)
    reasons = tuple(
        reason_text(geometry, int(c)) if f else "" for c, f in zip(result.reason, fell, strict=True)
    )
    return fell, fall_time, reasons


def to_rollout(geometry: FloorGeometry, times: np.ndarray, result: ChunkResult) -> Rollout:
    """The ``Rollout`` of a result whose samples were kept, on the grid ``times`` (N,) [s]."""
    if result.positions is None or result.quaternions is None or result.contact is None:
        raise ValueError("to_rollout needs the samples (a plan with keep=True)")
    fell, fall_time, reasons = fall_fields(geometry, times, result)
    return Rollout(
        times.copy(),
        result.positions,
        result.quaternions,
        fell,
        fall_time,
        reasons,
        result.contact,
        geometry.sole_names,
        geometry.segment_names,
        result.steps,
    )
