"""What the enhancer reports: the per-iteration log, the final result and its status."""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import TYPE_CHECKING

from engine.jsonsafe import finite_or_none
from engine.motion import Motion

if TYPE_CHECKING:
    from engine.enhance.state import OptimiserState


class Status(enum.Enum):
    """Why the enhancer stopped."""

    GRADIENT_SMALL = "gradient_small"
    NO_IMPROVEMENT = "no_improvement"
    NO_DESCENT = "no_descent"
    MAX_ITER = "max_iter"
    TIME_LIMIT = "time_limit"
    CANCELLED = "cancelled"
    INITIAL_FALL = "initial_fall"
    ALL_DROPPED = "all_dropped"

    @property
    def message(self) -> str:
        """A sentence for the user."""
        return MESSAGES[self]


MESSAGES = {
    Status.GRADIENT_SMALL: "converged: the gradient norm fell below gtol",
    Status.NO_IMPROVEMENT: "converged: the relative improvement of chi fell below ftol",
    Status.NO_DESCENT: "stopped: no step along the steepest descent lowered chi",
    Status.MAX_ITER: "stopped: the iteration budget (max_iter) is spent",
    Status.TIME_LIMIT: "stopped: the time budget (time_limit) is spent",
    Status.CANCELLED: "cancelled: the best motion so far is returned",
    Status.INITIAL_FALL: "not started: the robot falls in the initial motion (outside D)",
    Status.ALL_DROPPED: "stopped: every finite-difference probe made the robot fall",
}


@dataclass(frozen=True)
class IterLog:
    """One iteration of the enhancer (iteration 0 is the initial motion).

    Attributes:
        iteration: 0 for the initial motion, then 1, 2, …
        chi: χ of the best motion so far [m·s^½ for position weights of 1].
        grad_norm: ‖∇χ‖ in the scaled space at the iterate the step started from (NaN at 0).
        step: length of the accepted step in the scaled space (0 at iteration 0).
        simulations: simulations used so far (cumulative).
        wall_time: seconds since the enhancer started [s].
        motion: the best motion so far (None where it is not kept: a job's stored history).
        fell: whether that motion falls (only ever true for an initial motion outside D).
        state: the optimiser's state after this iteration, to resume the run exactly from
            here (``enhance(..., resume=state)``); None where it is not kept.
        simulated_steps: physics steps simulated so far (cumulative; 0 where not counted).
    """

    iteration: int
    chi: float
    grad_norm: float
    step: float
    simulations: int
    wall_time: float
    motion: Motion | None
    fell: bool = False
    state: OptimiserState | None = None
    simulated_steps: int = 0

    def to_dict(self) -> dict:
        """JSON-ready dict without the motion (NaN/inf become None)."""
        return {
            "iteration": self.iteration,
            "chi": finite_or_none(self.chi),
            "grad_norm": finite_or_none(self.grad_norm),
            "step": finite_or_none(self.step),
            "simulations": self.simulations,
            "wall_time": self.wall_time,
            "fell": self.fell,
        }


@dataclass(frozen=True)
class EnhanceResult:
    """The outcome of one enhancement: the best motion, why it stopped, and the trace.

    ``motion`` is the best decision motion (with ``export_aware``, the keyframes sent to the
    board); ``played`` is what was simulated for it (its export as the board plays it when
    ``export_aware``, else ``motion`` itself; None if nothing was simulated).
    """

    motion: Motion
    status: Status
    message: str
    chi_initial: float
    chi_final: float
    iterations: int
    simulations: int
    wall_time: float
    trace: tuple[IterLog, ...]
    simulated_steps: int = 0
    derivative_error: float | None = None
    played: Motion | None = None

    def to_dict(self) -> dict:
        """JSON-ready summary (trace without motions)."""
        return {
            "status": self.status.value,
            "message": self.message,
            "chi_initial": finite_or_none(self.chi_initial),
            "chi_final": finite_or_none(self.chi_final),
            "iterations": self.iterations,
            "simulations": self.simulations,
            "simulated_steps": self.simulated_steps,
            "wall_time": self.wall_time,
            "derivative_error": self.derivative_error,
            "trace": [t.to_dict() for t in self.trace],
        }
