"""The evaluator protocol the optimisers are written against, its points, and the budget."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from engine.enhance.result import Status


@dataclass(frozen=True, eq=False)
class Point:
    """One evaluated decision vector.

    Attributes:
        z: scaled decision vector (n,).
        chi: χ there (+inf if the robot fell).
        fell: whether the robot fell (x outside D).
        residuals: (m,) residual vector with Σ r² = χ² (None if the evaluator has none).
        context: evaluator-private data (e.g. saved simulation states for prefix reuse).
    """

    z: np.ndarray
    chi: float
    fell: bool
    residuals: np.ndarray | None = None
    context: object = None


class Evaluator(Protocol):
    """Maps a batch of scaled decision vectors to points; counts its simulations."""

    @property
    def simulations(self) -> int:
        """Simulations run so far (read-only: a plain attribute or a property satisfies it)."""
        ...

    @property
    def simulated_steps(self) -> int:
        """Physics steps simulated so far (read-only, like ``simulations``)."""
        ...

    def __call__(
        self, zs: np.ndarray, base: Point | None = None, probes: bool = False
    ) -> list[Point]:
        """Evaluate zs (B, n).

        ``probes``: the rows are finite-difference probes around ``base`` (an evaluated point
        whose context, e.g. saved states, may be reused); otherwise they are candidates that may
        become the next iterate (keep what a later gradient needs).
        """
        ...


class Stop(Exception):  # noqa: N818 - control flow, not an error
    """Raised between batches when the enhancer must stop (cancel, time)."""

    def __init__(self, status: Status) -> None:
        super().__init__(status.message)
        self.status = status


class Budget:
    """Wall-clock budget and cancellation, checked before every batch of simulations."""

    def __init__(
        self, time_limit: float | None, should_stop: Callable[[], bool] | None = None
    ) -> None:
        self.t0 = time.perf_counter()
        self.time_limit = time_limit
        self.should_stop = should_stop

    def elapsed(self) -> float:
        """Seconds since the start [s]."""
        return time.perf_counter() - self.t0

    def check(self) -> None:
        """Raise Stop if cancelled or out of time."""
        if self.should_stop is not None and self.should_stop():
            raise Stop(Status.CANCELLED)
        if self.time_limit is not None and self.elapsed() > self.time_limit:
            raise Stop(Status.TIME_LIMIT)


def run_batch(
    evaluate: Evaluator,
    budget: Budget,
    zs: np.ndarray,
    base: Point | None = None,
    probes: bool = False,
) -> list[Point]:
    """Check the budget, then evaluate zs (B, n)."""
    budget.check()
    return evaluate(np.atleast_2d(np.asarray(zs, dtype=float)), base, probes)
