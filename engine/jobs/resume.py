"""Resuming an enhancement from its best motion so far, against the *original* reference.

``enhance(robot, motion, …)`` scores every candidate against Γ_Kin of ``motion`` and starts at
``motion``. A resumed job must start at its best motion but keep scoring against the motion the
animator drew, or χ would change meaning mid-history. This is ``engine.enhance.driver.enhance``
with the decision space centred on ``start`` and the reference built from ``motion``; it uses the
enhancer's own building blocks and returns its EnhanceResult. (Replace with a ``start=`` argument
of ``enhance`` once the enhancer offers one.)
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from typing import Any

from engine.enhance import EnhanceResult, EnhanceSettings, IterLog
from engine.errors import EnhanceError
from engine.motion import Motion

log = logging.getLogger(__name__)


def enhance_from(
    robot: Any,
    motion: Motion,
    start: Motion,
    settings: EnhanceSettings,
    *,
    iter_callback: Callable[[IterLog], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
    backend: Any = None,
) -> EnhanceResult:
    """Enhance from ``start`` (a variant of ``motion``: same joints, phases, supports), scoring
    χ against ``motion``'s kinematic reference; iteration 0 is ``start``."""
    from engine.enhance.driver import make_reference, make_transform, make_weights
    from engine.enhance.optimise import optimise
    from engine.enhance.problem import SimulationEvaluator
    from engine.enhance.space import build_space

    settings.validate()
    if start.joints != motion.joints or start.support != motion.support:
        raise EnhanceError("the resume motion is not a variant of the job's motion")
    space = build_space(start, robot.joints.lower, robot.joints.upper, settings)
    if backend is None:
        from engine.enhance.local import LocalBackend

        backend = LocalBackend()
    sim, reference = make_reference(robot, motion, settings)
    weights = make_weights(robot, settings)
    transform = make_transform(robot, settings)
    evaluator = SimulationEvaluator(robot, space, backend, reference, weights, sim, True, transform)
    out = optimise(evaluator, space, settings, iter_callback=iter_callback, should_stop=should_stop)
    best = evaluator.motion(out.best.z) if out.trace else start
    log.info(
        "resumed enhance: %s, chi %.6g -> %.6g", out.status.value, out.initial.chi, out.best.chi
    )
    return EnhanceResult(
        motion=best,
        status=out.status,
        message=out.status.message,
        chi_initial=float(out.initial.chi),
        chi_final=float(out.best.chi),
        iterations=max(len(out.trace) - 1, 0),
        simulations=evaluator.simulations,
        wall_time=out.trace[-1].wall_time if out.trace else 0.0,
        trace=out.trace,
        simulated_steps=evaluator.simulated_steps,
        derivative_error=getattr(out, "derivative_error", None),
    )
