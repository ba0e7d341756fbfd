"""Prefix reuse (method.md §6.2): variants start from the nominal simulation's saved state.

A variant whose servo targets equal the nominal's for every physics step before m* (e.g. one
changed only from keyframe k on, for which m* is the first step after t_{k−1}) follows the
nominal's trajectory exactly up to m*. It is therefore started from the nominal's full state
row (mjSTATE_INTEGRATION: physics, warmstart and inputs) saved at the latest saved step ≤ m*,
and its earlier samples are the nominal's. MuJoCo is deterministic, so the result equals full
re-simulation bit for bit. The nominal saves its state at every block boundary and just after
every keyframe time (``save_steps``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from engine.dynamics.dynamic_model import DynamicModel
from engine.motion import Motion


@dataclass(frozen=True, eq=False)
class Nominal:
    """A simulated motion with its saved states, from which variants of it can start.

    Plain arrays only, so it pickles (to a worker process or another machine).

    Attributes:
        motion: the nominal motion.
        times: its sample grid (N,) [s].
        sample_steps: physics step of each sample (N,).
        ctrl: its servo targets (M, nu) [rad] for steps 0…M−1.
        saved_steps: steps at which states were saved (C,), increasing, starting at 0.
        saved_rows: the state rows there (C, nstate) (mjSTATE_INTEGRATION).
        positions, quaternions, contact: its samples (N, J+1, 3) [m], (N, J+1, 4), (N, S).
        fall_sample: sample index of its fall, −1 if none; reason: the fall reason code.
        trunk_height0: its initial trunk height [m].
    """

    motion: Motion
    times: np.ndarray
    sample_steps: np.ndarray
    ctrl: np.ndarray
    saved_steps: np.ndarray
    saved_rows: np.ndarray
    positions: np.ndarray
    quaternions: np.ndarray
    contact: np.ndarray
    fall_sample: int
    reason: int
    trunk_height0: float

    def __post_init__(self) -> None:
        for a in (self.times, self.sample_steps, self.ctrl, self.saved_steps, self.saved_rows):
            a.setflags(write=False)


def keyframe_boundaries(model: DynamicModel, motion: Motion) -> np.ndarray:
    """Steps just after each keyframe time t_0…t_{K−1} (K,): where variants of phase k diverge."""
    t = motion.times[:-1]
    return np.floor(t / model.timestep + 1e-9).astype(np.int64) + 1


def save_steps(model: DynamicModel, motion: Motion, nsteps: int) -> np.ndarray:
    """Where a nominal saves its state: the keyframe boundaries and every settings.save_steps.

    The regular saves serve variants whose targets first differ later than a keyframe time
    (e.g. a longer hold phase: its τ moves only the later keyframes).
    """
    regular = np.arange(0, nsteps, model.settings.save_steps, dtype=np.int64)
    after = keyframe_boundaries(model, motion)
    # a keyframe time on the step grid, e.g. 1.9 s = 950 steps, may be rounded so that step 950's
    # target is already a hair into the next phase: save one step earlier as well
    return np.union1d(np.union1d(after, after - 1), regular)


@dataclass(frozen=True)
class PrefixStart:
    """Where a variant starts: ``step`` (0: from rest) from state ``row`` (nstate,), or ``copy``
    the nominal entirely."""

    step: int
    row: np.ndarray | None
    copy: bool


def plan_start(
    model: DynamicModel, nominal: Nominal, motion: Motion, ctrl: np.ndarray
) -> PrefixStart:
    """The latest saved nominal state a variant with servo targets ``ctrl`` (M, nu) can use."""
    same_start = (
        np.array_equal(motion.theta[0], nominal.motion.theta[0])
        and motion.support[0] == nominal.motion.support[0]
        and ctrl.shape == nominal.ctrl.shape
    )
    if not same_start:
        return PrefixStart(0, None, False)
    differs = np.any(ctrl != nominal.ctrl, axis=1)
    m_star = int(np.argmax(differs)) if differs.any() else ctrl.shape[0]
    fell_before = nominal.fall_sample >= 0 and m_star > nominal.sample_steps[nominal.fall_sample]
    if fell_before and model.settings.stop_on_fall:  # identical up to the fall, then held
        return PrefixStart(m_star, None, True)
    if m_star >= ctrl.shape[0]:
        return PrefixStart(m_star, None, True)
    c = int(np.searchsorted(nominal.saved_steps, m_star, side="right")) - 1
    step = int(nominal.saved_steps[c])
    if step == 0:
        return PrefixStart(0, None, False)
    return PrefixStart(step, nominal.saved_rows[c], False)
