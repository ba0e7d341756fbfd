"""Budgets: every bound on what one call may ask of the machine, checked before any allocation.

Two kinds of bound (docs/security.md, "Budgets", lists them all):

- the robot's physical bounds, in its description table (``[limits]`` of
  ``models/khr1/khr1.toml``): the longest interval τ a board can play, the longest motion and
  the most keyframes; :func:`check_motion_budget` applies them (``engine.motion.validate_motion``
  calls it, so every motion loaded, saved, submitted or simulated is held to them);
- the per-call caps below (samples, simulation memory, threads, settings' ranges), the same on
  every path (CLI, jobs, studio, API): the enhancer's settings are checked by
  :func:`check_enhance_settings` (``EnhanceSettings.validate``, i.e. at submit time), a settings
  set against its motion by :func:`check_enhance_budget`, and every batch of simulations by
  :func:`check_simulation_budget` (``engine.dynamics``) from its sizes, before its arrays exist.

Every refusal names the field, its value and the allowed range, or the estimated and allowed
sizes; all raise a subclass of StudioError (so the CLI exits 2 with the message).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from engine.errors import EnhanceError, MotionError, SimulationError

if TYPE_CHECKING:
    from engine.motion import Motion

# --- per-call caps (not properties of a robot) -------------------------------------------------

SAMPLES_MAX = 100_000  # samples per simulated motion (a 120 s motion at 2 ms is 60,000)
STEPS_MAX = 1_000_000  # physics steps per simulation (2,000 s at the KHR-1's 2 ms)
SIM_MEMORY_MAX_BYTES = 1 << 30  # 1 GiB: the arrays of one batch of simulations, estimated
THREADS_MAX = 256  # simulation threads (lanes) of one model; each lane owns MuJoCo buffers
CHUNK_MAX = 4096  # simulations per batched run (SimSettings.chunk)
# The enhancer's settings: (low, high) inclusive ranges of the numbers that size a run.
SETTLE_TIME_MAX_S = 10.0  # the robot comes to rest well within a second after its last keyframe
SAMPLE_DT_RANGE_S = (1e-4, 1.0)  # the grid χ is scored on; also a multiple of the model's step
MAX_ITER_MAX = 10_000
TIME_LIMIT_MAX_S = 7 * 24 * 3600.0  # a week
LINE_SEARCH_POINTS_MAX = 64
SUBDIVIDE_MAX = 16


@dataclass(frozen=True)
class RobotLimits:
    """A robot's physical bounds on motions (its description table's ``[limits]``).

    Attributes:
        tau_max_s: the longest interval τ [s] the robot's boards can play.
        duration_max_s: the longest motion T [s].
        keyframes_max: the most keyframes K+1 of one motion.
        source: where the numbers come from (shown in refusals).
    """

    tau_max_s: float = 10.0
    duration_max_s: float = 120.0
    keyframes_max: int = 1000
    source: str = "gaitstudio's defaults (engine/budgets.py)"


DEFAULT_LIMITS = RobotLimits()


def limits_of(robot: Any) -> RobotLimits:
    """The physical bounds of ``robot`` (a Robot, or anything with ``.description.limits``)."""
    desc = getattr(robot, "description", None)
    return getattr(desc, "limits", None) or DEFAULT_LIMITS


def check_keyframe_count(n_keyframes: int, limits: RobotLimits, where: str = "motion") -> None:
    """Refuse more than ``limits.keyframes_max`` keyframes (before they are parsed)."""
    if n_keyframes > limits.keyframes_max:
        raise MotionError(
            f"{where}: {n_keyframes} keyframes, more than the {limits.keyframes_max} a motion may "
            f"have (limits.keyframes_max, {limits.source})"
        )


def motion_budget_problems(motion: Motion, limits: RobotLimits) -> list[tuple[int, str]]:
    """(keyframe, message) per interval longer than tau_max_s; the count and duration bounds."""
    out: list[tuple[int, str]] = []
    if motion.n_phases + 1 > limits.keyframes_max:
        out.append(
            (
                0,
                f"{motion.n_phases + 1} keyframes, more than the {limits.keyframes_max} a motion "
                f"may have (limits.keyframes_max, {limits.source})",
            )
        )
    for k, tau in enumerate(motion.tau, start=1):
        if math.isfinite(tau) and tau > limits.tau_max_s:
            out.append(
                (
                    k,
                    f"keyframe {k}: tau {tau:.6g} s is longer than the robot's boards can play: "
                    f"at most {limits.tau_max_s:g} s (limits.tau_max_s, {limits.source})",
                )
            )
    total = float(sum(float(t) for t in motion.tau))
    if math.isfinite(total) and total > limits.duration_max_s:
        out.append(
            (
                motion.n_phases,
                f"duration {total:.6g} s is longer than a motion may be: at most "
                f"{limits.duration_max_s:g} s (limits.duration_max_s, {limits.source})",
            )
        )
    return out


def check_motion_budget(motion: Motion, robot: Any) -> None:
    """Raise MotionError if ``motion`` exceeds ``robot``'s physical bounds (τ, T, keyframes)."""
    problems = motion_budget_problems(motion, limits_of(robot))
    if problems:
        raise MotionError("; ".join(text for _, text in problems))


# --- the enhancer's settings -------------------------------------------------------------------


def _in_range(name: str, value: Any, low: float, high: float, unit: str = "") -> None:
    """Refuse a non-number or a number outside [low, high], naming the setting and the range."""
    ok = isinstance(value, numbers.Real) and not isinstance(value, bool)
    if not ok or not is_finite(value) or not low <= float(value) <= high:
        u = f" {unit}" if unit else ""
        raise EnhanceError(f"{name} must be in [{low:g}, {high:g}]{u}, got {shown(value)}")


def shown(value: Any) -> str:
    """``repr(value)`` for a message, short even for an integer of thousands of digits."""
    if isinstance(value, int) and value.bit_length() > 200:
        return f"an integer of {value.bit_length()} bits"
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def is_finite(value: Any) -> bool:
    """math.isfinite that says False (not OverflowError) for an int too large for a float."""
    try:
        return math.isfinite(value)
    except (OverflowError, TypeError, ValueError):
        return False


def check_enhance_settings(settings: Any) -> None:
    """Refuse enhancer settings whose sizes are out of range (settle_time, sample_dt, threads…)."""
    _in_range("settle_time", settings.settle_time, 0.0, SETTLE_TIME_MAX_S, "s")
    _in_range("sample_dt", settings.sample_dt, *SAMPLE_DT_RANGE_S, "s")
    _in_range("max_iter", settings.max_iter, 0, MAX_ITER_MAX)
    if settings.time_limit is not None:
        _in_range("time_limit", settings.time_limit, 0.0, TIME_LIMIT_MAX_S, "s")
    _in_range("line_search_points", settings.line_search_points, 1, LINE_SEARCH_POINTS_MAX)
    _in_range("subdivide", settings.subdivide, 1, SUBDIVIDE_MAX)
    _in_range("seed", settings.seed, -(2**63), 2**63 - 1)  # stored as a 64-bit integer
    if settings.threads is not None:
        _in_range("threads", settings.threads, 1, THREADS_MAX)


def check_enhance_budget(motion: Motion, settings: Any, robot: Any) -> None:
    """Refuse an enhancement of ``motion`` too big for the budgets, before anything is simulated.

    Checks the refined keyframe count (``subdivide``), ``tau_max`` against the robot's bound,
    the sample grid 0…T + settle_time and the memory of one batch of gradient simulations.
    """
    limits = limits_of(robot)
    k = motion.n_phases * int(settings.subdivide) + 1
    if k > limits.keyframes_max:
        raise EnhanceError(
            f"subdivide {settings.subdivide}: {k} keyframes, more than the {limits.keyframes_max} "
            f"a motion may have (limits.keyframes_max, {limits.source})"
        )
    if settings.tau_max > limits.tau_max_s:
        raise EnhanceError(
            f"tau_max must be in (tau_min, {limits.tau_max_s:g}] s (limits.tau_max_s, "
            f"{limits.source}), got {settings.tau_max!r}"
        )
    timestep = float(robot.mj_model.opt.timestep)
    ratio = float(settings.sample_dt) / timestep
    if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
        raise EnhanceError(
            f"sample_dt must be a multiple of the model's timestep {timestep:g} s, "
            f"got {settings.sample_dt!r}"
        )
    horizon = motion.duration + float(settings.settle_time)
    steps = math.ceil(horizon / timestep) + 1
    samples = math.ceil(horizon / float(settings.sample_dt)) + 2
    n_free = (motion.n_phases * int(settings.subdivide) + 1) * motion.n_joints + motion.n_phases
    sims = min(n_free + 1, 256)  # one FD batch is n_free variants and the base, in chunks
    check_simulation_budget(
        robot.mj_model, sims, steps, samples, keep=False, residuals=n_free + 1, where="enhance"
    )


# --- simulations -------------------------------------------------------------------------------


def simulation_bytes(
    mj_model: Any, sims: int, steps: int, samples: int, keep: bool, residuals: int = 0
) -> int:
    """Estimated bytes of one batched run: servo targets, recorded poses, residuals, state rows.

    ``sims`` simulations of ``steps`` physics steps recorded on ``samples`` samples;
    ``keep``: every sample's poses are kept (else final and fall poses only); ``residuals``:
    simulations whose residual vectors (6 per segment and sample) are returned.
    """
    nu, nbody = int(mj_model.nu), int(mj_model.nbody)
    per_sim = steps * nu * 8  # servo targets (M, nu) float64
    if keep:
        per_sim += samples * nbody * (7 * 8 + 1)  # positions, quaternions, contacts
    per_sim += 4 * nbody * 7 * 8 + 64 * (int(mj_model.nq) + int(mj_model.nv) + nu) * 8
    reference = samples * nbody * 16 * 8
    return sims * per_sim + residuals * samples * nbody * 6 * 8 + reference


def check_simulation_budget(
    mj_model: Any,
    sims: int,
    steps: int,
    samples: int,
    keep: bool = True,
    residuals: int = 0,
    where: str = "simulation",
) -> None:
    """Refuse a batch whose steps, samples or estimated memory exceed the caps (SimulationError).

    Called with the sizes only, before any of the batch's arrays is allocated.
    """
    error = EnhanceError if where == "enhance" else SimulationError
    if steps > STEPS_MAX:
        raise error(
            f"{where}: {steps:,} physics steps per simulation, more than the {STEPS_MAX:,} allowed "
            f"(engine.budgets.STEPS_MAX)"
        )
    if samples > SAMPLES_MAX:
        raise error(
            f"{where}: {samples:,} samples per simulation, more than the {SAMPLES_MAX:,} allowed "
            f"(engine.budgets.SAMPLES_MAX); use a coarser sample_dt or a shorter motion"
        )
    need = simulation_bytes(mj_model, sims, steps, samples, keep, residuals)
    if need > SIM_MEMORY_MAX_BYTES:
        raise error(
            f"{where}: {sims} simulation(s) of {steps:,} steps on {samples:,} samples need about "
            f"{need / 2**20:,.0f} MiB, more than the {SIM_MEMORY_MAX_BYTES / 2**20:,.0f} MiB "
            f"one call may use (engine.budgets.SIM_MEMORY_MAX_BYTES); use a shorter motion, a "
            f"coarser sample_dt or fewer simulations per chunk"
        )
