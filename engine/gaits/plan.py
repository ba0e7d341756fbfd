"""Quasi-static gaits from a list of foot placements, each keyframe solved with placo IK.

A gait is a sequence of **swings**: one foot moves from where it stands to a target pose on the
floor (position and yaw) while the other foot supports. Each swing is four phases, all with the
swing's support foot unyielding:

====  =========================================================================
 1    shift the weight onto the support foot (both feet down)
 2    lift the moving foot by ``lift``
 3    carry it, still ``lift`` above the floor, over its target (position and yaw)
 4    land it on its target
====  =========================================================================

A **home** item ends a group of swings: one phase back to the home angles exactly (both feet
down, the support of the swing before). The feet must then stand as in the home pose relative to
each other (the gait functions of :mod:`engine.gaits.walk` plan them so).

Keyframes are solved one after the other with :class:`engine.ik.PoseSolver`: the support foot
hard, the moving foot pulled to its target, the centre of mass over the support sole, the trunk
upright (its yaw kept), arms and head in their home angles. A keyframe the IK cannot reach, or a
one-foot keyframe whose centre of mass is not over the support sole, is refused with its number.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np

from engine.errors import MotionError
from engine.gaits.step import IK_ITERATIONS, sole_margin
from engine.ik import PoseSolver
from engine.kinematics.placement import initial_trunk_pose
from engine.motion import LINEAR, Motion
from engine.robot import Robot

log = logging.getLogger(__name__)

FEET = ("left_foot", "right_foot")
SWING_PHASES = ("shift weight onto the {s}", "lift the {m}", "carry the {m}", "land the {m}")
HOME_PHASE = "home pose"
# Interval lengths τ [s] of a swing's four phases and of a home phase (a 1.2 kg robot: slow
# weight shifts, brisk swings; those of the forward step, engine/gaits/step.py).
DEFAULT_SWING_TAU = (0.7, 0.4, 0.5, 0.4)
DEFAULT_HOME_TAU = 0.6
MAX_TAU_S = 5.0


@dataclass(frozen=True)
class Swing:
    """One foot moved to a floor pose: ``foot`` (``left_foot``/``right_foot``) to ``target``
    (4, 4), its world pose [m] in the frame of the gait's start (soles' midpoint at the origin)."""

    foot: str
    target: np.ndarray


@dataclass(frozen=True)
class Home:
    """Back to the home angles (both feet down); the feet must be placed as at home."""


def other_foot(foot: str) -> str:
    """The other foot segment: left_foot ↔ right_foot."""
    return "right_foot" if foot == "left_foot" else "left_foot"


def home_feet(robot: Robot, first_support: str) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """(T_world_trunk (4, 4), foot name → T_world_foot (4, 4)) [m] of the home pose at rest."""
    q_home = np.array(robot.joints.home)
    T0 = initial_trunk_pose(robot, q_home, first_support)
    Ts = robot.segment_poses(q_home, T0)
    return T0, {f: Ts[robot.segment_index(f)] for f in FEET}


def check_durations(phase_time: float | None) -> tuple[tuple[float, ...], float]:
    """(swing phase τ (4,), home phase τ) [s]: the defaults, or ``phase_time`` for every phase."""
    if phase_time is None:
        return DEFAULT_SWING_TAU, DEFAULT_HOME_TAU
    if not _finite(phase_time) or not 0 < phase_time <= MAX_TAU_S:
        raise MotionError(
            f"phase time must be a number in (0, {MAX_TAU_S:g}] s, got {phase_time!r}"
        )
    return (float(phase_time),) * 4, float(phase_time)


def check_lift(lift: float) -> float:
    """The swing-foot clearance [m], a finite number in (0, 0.05]."""
    if not _finite(lift) or not 0 < lift <= 0.05:
        raise MotionError(f"foot lift must be a number in (0, 0.05] m, got {lift!r}")
    return float(lift)


def solve_gait(
    robot: Robot,
    items: list[Swing | Home],
    *,
    lift: float,
    phase_time: float | None,
    what: str,
    name: str,
    meta: dict,
) -> Motion:
    """The motion of ``items`` from the home pose, keyframes solved with IK.

    Args:
        robot: the robot variant.
        items: swings and home returns, in order; the first must be a swing.
        lift: swing-foot clearance [m].
        phase_time: every phase's τ [s]; None: DEFAULT_SWING_TAU and DEFAULT_HOME_TAU.
        what: the gait, for error messages ("walk of 4 steps of 3 cm").
        name: the motion's name; meta: its generator description (kept in the file).

    Returns:
        theta (K+1, J) [rad] starting at the home angles, tau (K,) [s], support (K,).

    Raises:
        MotionError: a keyframe the IK cannot reach or that would topple (says which).
    """
    if not items or not isinstance(items[0], Swing):
        raise MotionError(f"{what}: a gait starts with a swing")
    swing_tau, home_tau = check_durations(phase_time)
    q_home = np.array(robot.joints.home)
    T, _ = home_feet(robot, other_foot(items[0].foot))
    q, feet = q_home, _feet(robot, q_home, T)
    solver = PoseSolver(robot, tolerance=(1e-5, 1e-4))
    theta, tau, support, phases = [q_home], [], [], []
    last_support = other_foot(items[0].foot)
    for item in items:
        if isinstance(item, Home):
            theta.append(q_home)
            tau.append(home_tau)
            support.append(last_support)
            phases.append(HOME_PHASE)
            q, T = q_home, _trunk_from_foot(robot, q_home, feet[last_support], last_support)
            feet = _feet(robot, q, T)
            continue
        moving, sup = item.foot, other_foot(item.foot)
        up = np.array([0.0, 0.0, lift])
        start = feet[moving]
        targets = [start, _raised(start, up), _raised(item.target, up), item.target]
        labels = [
            p.format(s=sup.replace("_", " "), m=moving.replace("_", " ")) for p in SWING_PHASES
        ]
        for i, (target, label) in enumerate(zip(targets, labels, strict=True)):
            k = len(theta)
            res = solver.solve(q, T, sup, {moving: target}, iterations=IK_ITERATIONS)
            if not res.reached:
                raise MotionError(
                    f"{what}: the IK cannot reach keyframe {k} ({label}): {res.message}; "
                    "try a smaller length, angle or lift"
                )
            if i in (1, 2):  # one foot in the air: the centre of mass must be over the support
                _check_balance(robot, res, sup, k, label, what)
            q, T = res.q, res.T_world_trunk
            theta.append(q)
            phases.append(label)
        tau.extend(swing_tau)
        support.extend([sup] * 4)
        feet = _feet(robot, q, T)
        last_support = sup
    return Motion(
        robot=robot.name,
        joints=robot.joints.names,
        theta=np.array(theta),
        tau=np.array(tau),
        support=tuple(support),
        order=LINEAR,
        name=name,
        meta={**meta, "lift_m": float(lift), "phases": phases},
    )


def _feet(robot: Robot, q: np.ndarray, T_world_trunk: np.ndarray) -> dict[str, np.ndarray]:
    Ts = robot.segment_poses(q, T_world_trunk)
    return {f: Ts[robot.segment_index(f)] for f in FEET}


def _trunk_from_foot(robot: Robot, q: np.ndarray, T_world_foot: np.ndarray, foot: str):
    """T_world_trunk (4, 4) [m] that puts ``foot`` at T_world_foot in pose q."""
    T_trunk_foot = robot.segment_poses(q)[robot.segment_index(foot)]
    return T_world_foot @ np.linalg.inv(T_trunk_foot)


def _raised(T: np.ndarray, up: np.ndarray) -> np.ndarray:
    out = np.array(T, dtype=float)
    out[:3, 3] += up
    return out


def _check_balance(robot: Robot, res, support: str, k: int, label: str, what: str) -> None:
    """Refuse a one-foot keyframe whose centre of mass is not over the support sole."""
    T_world_foot = robot.segment_poses(res.q, res.T_world_trunk)[robot.segment_index(support)]
    margin = sole_margin(robot, T_world_foot, support, res.com)
    log.debug("keyframe %d: centre of mass %.1f mm inside the %s sole", k, margin * 1e3, support)
    if margin <= 0:
        raise MotionError(
            f"{what}: keyframe {k} ({label}) would topple: "
            f"the centre of mass is {-margin * 1e3:.1f} mm outside the {support} sole"
        )


def _finite(x) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)
