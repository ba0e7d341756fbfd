"""The executor of simulation batches: a plain, serialisable batch in, one outcome per motion out.

A batch is a list of ``SimRequest`` (a motion, optionally the saved state of a nominal simulation
to start from, and whether to keep states for later prefix starts). A backend must return, for
every request, exactly what one local simulation of it returns — so a distributed backend that
splits the list into chunks and simulates them elsewhere gives identical results, bit for bit.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from engine.motion import Motion


@dataclass(frozen=True, eq=False)
class PrefixStart:
    """A nominal simulation's saved state at t_{k−1}, to start a variant changed from phase k on.

    Attributes:
        phase: k (1…K): the first phase the variant changes.
        step: the physics step s the state belongs to (time s·dt ≤ t_{k−1}).
        state: the full physics state (mjSTATE_FULLPHYSICS) after s steps.
        chi2_prefix: Σ r² of the nominal's residual samples 0…s−1 (the unchanged prefix).
    """

    phase: int
    step: int
    state: np.ndarray
    chi2_prefix: float


@dataclass(frozen=True, eq=False)
class SimRequest:
    """One simulation to run.

    Attributes:
        motion: the motion to simulate.
        start: the nominal's saved state to start from (None: from rest at t = 0).
        save_states: keep the states at t_0 … t_{K−1} so later variants can start there.
    """

    motion: Motion
    start: PrefixStart | None = None
    save_states: bool = False


@dataclass(frozen=True, eq=False)
class SimOutcome:
    """What one simulation gives the enhancer.

    Attributes:
        chi: χ of the whole motion (prefix included).
        fell: whether the robot fell; fall_time: when [s] (None if not).
        residuals: weighted residuals of samples first_sample… (the simulated part); with the
            nominal's samples 0…first_sample−1 in front, Σ r² = χ².
        steps: physics steps actually simulated (fewer with a prefix start).
        first_sample: index of the first sample in residuals (the prefix start's step, or 0).
        saved: PrefixStart per phase 1…K if save_states was asked (else empty).
    """

    chi: float
    fell: bool
    fall_time: float | None
    residuals: np.ndarray
    steps: int
    saved: tuple[PrefixStart, ...] = ()
    first_sample: int = 0


class Backend(Protocol):
    """Runs a batch of simulations of one robot with the norm's weights."""

    def simulate(self, robot, requests: Sequence[SimRequest], weights) -> list[SimOutcome]:
        """One outcome per request, in order; identical to simulating each alone, locally."""
        ...
