"""``enhance(robot, motion, settings)``: the enhancer's one entry point (minimize-like API)."""

from __future__ import annotations

import logging
from collections.abc import Callable
from typing import TYPE_CHECKING

from engine.budgets import check_enhance_budget
from engine.dynamics import DynamicModel, SimSettings
from engine.enhance.backend import Backend
from engine.enhance.enhance_settings import EnhanceSettings
from engine.enhance.local_backend import LocalBackend
from engine.enhance.optimise import optimise
from engine.enhance.problem import SimulationEvaluator
from engine.enhance.refine import subdivide
from engine.enhance.result import EnhanceResult, IterLog
from engine.enhance.space import build_space
from engine.enhance.state import OptimiserState
from engine.errors import EnhanceError, MeasureError, StudioError
from engine.formats.khr1 import quantise_motion
from engine.kinematics.reference import Reference, kinematic_reference
from engine.measure import grid_times, measure_sim_settings, norm_weights
from engine.motion import Motion
from engine.norm import Weights
from engine.robust import objective as robust_objective

if TYPE_CHECKING:  # engine.robot loads pinocchio: only the type is needed here
    from engine.robot import Robot

log = logging.getLogger(__name__)


def enhance(
    robot: Robot,
    motion: Motion,
    settings: EnhanceSettings = EnhanceSettings(),  # noqa: B008 - frozen, immutable default
    *,
    iter_callback: Callable[[IterLog], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
    backend: Backend | None = None,
    start: Motion | None = None,
    resume: OptimiserState | None = None,
) -> EnhanceResult:
    """Enhance ``motion`` on ``robot``'s dynamic model; returns the best motion and the trace.

    ``iter_callback(IterLog)`` runs after every iteration (iteration 0 is the initial motion);
    ``should_stop()`` is polled before every batch of simulations (True: return the best motion
    so far, status CANCELLED); ``backend`` runs the batches (default: local MuJoCo threads).
    ``start`` (a variant of ``motion``: same joints, phases and supports) is where the search
    begins, e.g. a resumed job's best motion so far; χ is always measured against Γ_Kin of the
    authored ``motion``, so a resumed history keeps its meaning. With ``settings.subdivide`` p > 1
    the search runs on the refined motion (p·K phases; a start with K phases is refined too).
    ``resume`` (the ``state`` of an IterLog of an earlier run of the same motion and settings)
    continues that run exactly: same iterates, same χ, iterations numbered on from the state's;
    the result's trace holds only the iterations run now. A run that began at a ``start`` is
    resumed with that same ``start`` (the state's iterate is relative to it).
    """
    settings.validate()
    if tuple(motion.joints) != tuple(robot.joints.names):
        raise EnhanceError(
            f"motion joints {list(motion.joints)} differ from robot {robot.name}'s joints"
        )
    check_enhance_budget(motion, settings, robot)  # before anything is allocated
    work = subdivide(motion, settings.subdivide)
    if start is None:
        start = work
    elif start.joints == motion.joints and start.support == motion.support:
        start = subdivide(start, settings.subdivide)
    if start.joints != work.joints or start.support != work.support:
        raise EnhanceError("the start motion is not a variant of the authored motion")
    space = build_space(start, robot.joints.lower, robot.joints.upper, settings)
    if backend is None:
        backend = LocalBackend()
    sim, reference = make_reference(robot, motion, settings)
    weights = make_weights(robot, settings)
    transform = make_transform(robot, settings)
    evaluator = SimulationEvaluator(robot, space, backend, reference, weights, sim, True, transform)
    if settings.robust:  # N perturbed models, each its own evaluator (engine/robust/objective.py)
        evaluator = robust_objective.robust_evaluator(robot, evaluator, settings)
    out = optimise(
        evaluator,
        space,
        settings,
        iter_callback=iter_callback,
        should_stop=should_stop,
        resume=resume,
    )
    ran = bool(out.trace) or resume is not None
    best = space.motion(out.best.z) if ran else start
    played = evaluator.motion(out.best.z) if ran else None
    wall = out.trace[-1].wall_time if out.trace else 0.0
    if out.trace:
        iterations = out.trace[-1].iteration
    else:
        iterations = resume.iteration if resume is not None else 0
    log.info("enhance: %s, chi %.6g -> %.6g", out.status.value, out.initial.chi, out.best.chi)
    return EnhanceResult(
        motion=best,
        status=out.status,
        message=out.status.message,
        chi_initial=float(out.initial.chi),
        chi_final=float(out.best.chi),
        iterations=iterations,
        simulations=evaluator.simulations,
        wall_time=wall,
        trace=out.trace,
        simulated_steps=evaluator.simulated_steps,
        derivative_error=out.derivative_error,
        played=played,
    )


def make_reference(
    robot: Robot, motion: Motion, settings: EnhanceSettings
) -> tuple[SimSettings, Reference]:
    """(SimSettings, Γ_Kin of the authored motion on 0…T + settle_time): the measure's grid."""
    try:
        sim = measure_sim_settings(settings, settings.threads)
        times = grid_times(DynamicModel(robot, sim), motion.duration, settings)
    except StudioError as e:
        raise EnhanceError(f"sample_dt {settings.sample_dt} s: {e}") from e
    return sim, kinematic_reference(robot, motion, times)


def make_weights(robot: Robot, settings: EnhanceSettings) -> Weights:
    """The norm's weights W from settings.weights: {"position", "orientation", "groups"}."""
    try:
        return norm_weights(robot, settings)
    except MeasureError as e:
        raise EnhanceError(str(e)) from e


def make_transform(robot: Robot, settings: EnhanceSettings) -> Callable[[Motion], Motion] | None:
    """Motion → motion simulated: the export quantisation if settings.export_aware, else None."""
    if not settings.export_aware:
        return None

    fmt = settings.export_format or "hth-csv"
    profile = settings.export_profile

    def transform(m: Motion) -> Motion:
        return quantise_motion(m, robot, fmt, profile)[0]

    return transform
