"""χ of simulated motions against a kinematic reference, scored as the samples come (method.md §4).

The residuals are ``engine.norm.pq.residuals_pq`` of the simulated positions and quaternions
(the matrix form ``engine.norm.residuals`` to rounding), χ = √Σr² per simulation. Inside
``simulate_norm`` each block's samples are scored on the calling thread while MuJoCo simulates
the next block, so scoring costs little wall time; samples taken from a prefix-reuse nominal
reuse the nominal's residuals, and a fallen simulation is scored again on its held poses.
Memory stays at one chunk's poses and residuals.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from engine.dynamics.collect import ChunkResult, fall_fields
from engine.dynamics.dynamic_model import DynamicModel
from engine.dynamics.plan import ChunkPlan, SimulationPlan
from engine.dynamics.prefix import Nominal
from engine.dynamics.rollout import Rollout, poses_from_pq
from engine.dynamics.simulate import run_plan
from engine.kinematics.reference import Reference
from engine.motion import Motion
from engine.norm.pq import PQReference, chi_of_residuals, residuals_pq
from engine.norm.weights import Weights

_SUB = 4  # simulations scored at a time (cache-sized temporaries)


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


def score(
    ref: PQReference,
    positions: np.ndarray,
    quaternions: np.ndarray,
    residuals_out: np.ndarray | None = None,
) -> np.ndarray:
    """χ (B,) of poses (B, N, J+1, 3) [m] / (B, N, J+1, 4) against ``ref`` (N samples).

    Writes the residual vectors (B, N·(J+1)·6) into ``residuals_out`` if given.
    """
    B = positions.shape[0]
    chi = np.empty(B)
    for lo in range(0, B, _SUB):
        s = slice(lo, min(lo + _SUB, B))
        r = residuals_pq(ref, positions[s], quaternions[s]).reshape(s.stop - lo, -1)
        chi[s] = chi_of_residuals(r)
        if residuals_out is not None:
            residuals_out[s] = r
    return chi


def evaluate_rollout(
    rollout: Rollout,
    reference: Reference,
    weights: Weights | np.ndarray | None = None,
    with_residuals: bool = False,
) -> tuple[np.ndarray, np.ndarray | None]:
    """χ (B,) and, if asked, residuals (B, N·(J+1)·6) of a rollout against ``reference``."""
    ref = PQReference.of(reference, weights)
    res = np.empty((rollout.n_sims, ref.n_residuals)) if with_residuals else None
    return score(ref, rollout.positions, rollout.quaternions, res), res


class _ResidualSink:
    """The residuals (B, N, J+1, 6) of one chunk, filled block by block by the runner.

    ``out``: (B, N·(J+1)·6) rows to fill in place (the caller's residual array), else its own.
    """

    def __init__(
        self,
        ref: PQReference,
        B: int,
        nominal_residuals: np.ndarray | None,
        out: np.ndarray | None = None,
    ) -> None:
        self.ref, self.nominal_residuals = ref, nominal_residuals
        shape = (B,) + ref.scale.shape
        self.r = np.empty(shape) if out is None else out.reshape(shape)

    def __call__(
        self, act: np.ndarray, idx: np.ndarray, positions: np.ndarray, quaternions: np.ndarray
    ) -> None:
        """Score samples ``idx`` (n,) of simulations ``act`` (b,) (see ``collect.ChunkSink``)."""
        if act.size and np.all(np.diff(act) == 1) and np.all(np.diff(idx) == 1):
            view = self.r[act[0] : act[-1] + 1, idx[0] : idx[-1] + 1]  # written in place
            residuals_pq(self.ref, positions, quaternions, slice(idx[0], idx[-1] + 1), view)
        else:
            self.r[act[:, None], idx[None, :]] = residuals_pq(self.ref, positions, quaternions, idx)

    def finish(self, result: ChunkResult, chunk: ChunkPlan, held: bool = True) -> None:
        """Fill what the blocks did not score: nominal samples, and (``held``) poses after falls."""
        start, copy, sample_steps = chunk.start, chunk.copy, chunk.plan.sample_steps
        nominal = self.nominal_residuals
        if nominal is not None:  # else no simulation takes samples from a nominal
            for i in np.flatnonzero(copy):
                self.r[i] = nominal
            for i in np.flatnonzero(~copy & (start > 0)):
                before = sample_steps < start[i]
                self.r[i, before] = nominal[before]
        N = len(sample_steps)
        fell = (result.fall_sample >= 0) & (result.fall_sample < N - 1) & held
        for i in np.flatnonzero(~copy & fell):
            f = int(result.fall_sample[i])
            p, q = (np.broadcast_to(a[i], (N - f - 1,) + a[i].shape) for a in result.at_fall)
            self.r[i, f + 1 :] = residuals_pq(self.ref, p, q, slice(f + 1, N))

    def chi(self) -> np.ndarray:
        """χ (B,) of the chunk."""
        return chi_of_residuals(self.r.reshape(self.r.shape[0], -1))


def simulate_norm(
    model: DynamicModel,
    motions: Motion | Sequence[Motion],
    reference: Reference,
    weights: Weights | np.ndarray | None = None,
    with_residuals: bool = False,
    prefix: Nominal | None = None,
) -> Evaluation:
    """Simulate B motions on ``reference.times`` and score each against it.

    Args:
        model: the dynamic model.
        motions: one motion or B variants.
        reference: Γ_Kin with ``times`` (N,) [s] (on the step grid) and ``Ts_world_segment``
            (N, J+1, 4, 4) [m], e.g. ``engine.kinematics.reference.kinematic_reference``.
        weights: ``engine.norm.weights.Weights`` or a (J+1, 6) array; None = default W.
        with_residuals: also return the residual vectors (B, N·(J+1)·6).
        prefix: a nominal on the same grid to start variants from (exact, see prefix.py).
    """
    times = np.asarray(reference.times, dtype=float)
    plan = SimulationPlan.of(model, motions, times, prefix, keep=False)
    ref = PQReference.of(reference, weights)
    r_nom = None if prefix is None else residuals_pq(ref, prefix.positions, prefix.quaternions)
    B = plan.n_sims
    chi = np.empty(B)
    final = np.empty((B, ref.scale.shape[1], 4, 4))
    fell, fall_time, steps = np.zeros(B, bool), np.full(B, np.nan), np.zeros(B, np.int64)
    reasons: list[str] = [""] * B
    res_all = np.empty((B, ref.n_residuals)) if with_residuals else None

    def sink(chunk: ChunkPlan) -> _ResidualSink:
        lo, hi = chunk.lo, chunk.lo + chunk.n_sims
        return _ResidualSink(ref, chunk.n_sims, r_nom, None if res_all is None else res_all[lo:hi])

    for chunk, result, scored in run_plan(model, plan, sink):
        assert scored is not None
        lo, hi = chunk.lo, chunk.lo + chunk.n_sims
        chi[lo:hi] = scored.chi()
        final[lo:hi] = poses_from_pq(*result.final)
        f, ft, why = fall_fields(model.geometry, plan.times, result)
        fell[lo:hi], fall_time[lo:hi], steps[lo:hi] = f, ft, result.steps
        reasons[lo:hi] = why
    return Evaluation(chi, fell, fall_time, tuple(reasons), res_all, final, steps)
