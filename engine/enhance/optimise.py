"""The iteration loop shared by both methods: stopping rules, the trace, events, cancellation."""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from engine.enhance.enhance_settings import EnhanceSettings
from engine.enhance.evaluator import Budget, Evaluator, Point, Stop, run_batch
from engine.enhance.gradient import central_gradient, fd_gradient
from engine.enhance.lm import LevenbergMarquardt
from engine.enhance.nlcg import ConjugateGradient
from engine.enhance.result import IterLog, Status
from engine.enhance.space import DecisionSpace
from engine.enhance.state import OptimiserState
from engine.errors import EnhanceError

log = logging.getLogger(__name__)

METHOD_CLASSES = {"lm": LevenbergMarquardt, "nlcg": ConjugateGradient}


@dataclass(frozen=True, eq=False)
class Outcome:
    """What the loop ends with: the best point, the status, the trace."""

    initial: Point
    best: Point
    status: Status
    trace: tuple[IterLog, ...]
    derivative_error: float | None = None


def optimise(
    evaluate: Evaluator,
    space: DecisionSpace,
    settings: EnhanceSettings,
    *,
    iter_callback: Callable[[IterLog], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
    budget: Budget | None = None,
    resume: OptimiserState | None = None,
) -> Outcome:
    """Minimise χ over the space from z = 0 with settings.method; χ never increases.

    Every IterLog carries the optimiser's state after its iteration; ``resume`` (such a state)
    continues that run exactly where it was: the same iterates and the same χ as if it had
    never stopped (the initial motion is not simulated again).
    """
    budget = budget or Budget(settings.time_limit, should_stop)
    method = METHOD_CLASSES[settings.method](evaluate, space, settings)
    motion_of = space.motion  # the decision motion (export-aware: its export is simulated)
    trace: list[IterLog] = []

    def emit(it: int, p: Point, gn: float, step: float, chi0: float, stop: Status | None) -> None:
        state = OptimiserState(
            settings.method, it, p.z.copy(), p.chi, p.residuals, chi0, method.state(), stop
        )
        entry = IterLog(
            it, p.chi, gn, step, evaluate.simulations, budget.elapsed(), motion_of(p.z), p.fell,
            state, evaluate.simulated_steps,
        )  # fmt: skip
        trace.append(entry)
        log.debug("iteration %d: chi %.6g, |grad| %.3g, %d simulations", it, p.chi, gn,
                 entry.simulations)  # fmt: skip
        if iter_callback is not None:
            iter_callback(entry)

    if resume is None:
        try:
            initial = run_batch(evaluate, budget, np.zeros((1, space.n)))[0]
        except Stop as stop:
            dummy = Point(np.zeros(space.n), float("nan"), False)
            return Outcome(dummy, dummy, stop.status, ())
        emit(
            0,
            initial,
            float("nan"),
            0.0,
            initial.chi,
            Status.INITIAL_FALL if initial.fell else None,
        )
        if initial.fell:
            return Outcome(initial, initial, Status.INITIAL_FALL, tuple(trace))
        best, first, stopped = initial, 1, None
    else:
        best = _resumed_point(resume, space, settings)
        method.restore(resume.method_state)
        initial = Point(np.zeros(space.n), resume.chi_initial, False)
        first, stopped = resume.iteration + 1, resume.stop
        if stopped is not None:  # the run had decided to stop right after its last iteration
            return Outcome(initial, best, stopped, ())
    chi0 = float(initial.chi)
    status, check = Status.MAX_ITER, None
    try:
        if settings.check_derivatives and resume is None:
            check = derivative_error(evaluate, space, initial, budget)
        for it in range(first, settings.max_iter + 1):
            step = method.step(best, budget)
            if step.point is None:
                status = step.status
                break
            improvement = (best.chi - step.point.chi) / max(best.chi, 1e-300)
            best = step.point
            small = improvement < settings.ftol
            stopped = Status.NO_IMPROVEMENT if small and step.settled else None
            emit(it, best, step.grad_norm, step.step, chi0, stopped)
            if stopped is not None:
                status = stopped
                break
    except Stop as stop:
        status = stop.status
    return Outcome(initial, best, status, tuple(trace), check)


def _resumed_point(state: OptimiserState, space: DecisionSpace, settings: EnhanceSettings) -> Point:
    """The iterate a saved state stands at; EnhanceError if the state is not of this run."""
    if state.method != settings.method:
        raise EnhanceError(
            f"resume: the state is of method {state.method!r}, not {settings.method!r}"
        )
    if state.z.shape != (space.n,):
        raise EnhanceError(
            f"resume: the state has {state.z.size} free components, this problem {space.n}"
        )
    if settings.method == "lm":
        kind = "fd" if getattr(state.method_state, "jacobian", None) is None else "broyden"
        if kind == "broyden" and settings.jacobian != "broyden":
            raise EnhanceError(
                f"resume: the state is of jacobian 'broyden', not {settings.jacobian!r}"
            )
    if settings.method == "lm" and state.residuals is None:
        raise EnhanceError("resume: an lm state needs the residuals of its iterate")
    if state.iteration > settings.max_iter:
        raise EnhanceError(
            f"resume: the state is after iteration {state.iteration} > max_iter {settings.max_iter}"
        )
    return Point(state.z.copy(), state.chi, False, state.residuals)


def derivative_error(
    evaluate: Evaluator, space: DecisionSpace, point: Point, budget: Budget
) -> float:
    """‖g_forward − g_central‖ / ‖g_central‖ at ``point`` (the check_derivatives setting)."""
    fd = fd_gradient(evaluate, space, point, budget)
    central = central_gradient(evaluate, space, point, budget)
    ok = np.isfinite(central) & ~fd.dropped
    err = float(np.linalg.norm((fd.grad - central)[ok]) / max(np.linalg.norm(central[ok]), 1e-300))
    level = logging.WARNING if err > 0.1 else logging.INFO
    log.log(level, "derivative check: forward vs central differences differ by %.1f %%", 100 * err)
    return err
