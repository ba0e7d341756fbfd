"""The paper's test motion (method.md §7): a 9-keyframe forward step computed with placo IK.

The robot starts in its home pose ("standing at attention"), steps forward with the leading foot
by ``length`` metres, brings the trailing foot alongside, and ends in the home pose again, one
step length ahead. Phases (K = 8; support = the unyielding foot u[k]):

====  =========================================================  ==========
 k    keyframe k is reached when …                                support
====  =========================================================  ==========
 1    the weight is over the trailing foot (both feet down)      trailing
 2    the leading foot is lifted by ``lift``                      trailing
 3    … and swung forward by ``length``                          trailing
 4    … and landed                                               trailing
 5    the weight is over the leading foot (both feet down)       leading
 6    the trailing foot is lifted and brought alongside           leading
 7    … and landed                                               leading
 8    home pose (the weight back between the feet)               leading
====  =========================================================  ==========

Keyframes 1–7 are solved with :class:`engine.ik.PoseSolver`: the support foot hard, the other foot
pulled to its target (the floor, or ``lift`` above it), the centre of mass over the support
foot's sole, the trunk upright, arms and head left in their home angles. Keyframes 0 and 8 are the
home angles exactly.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence

import numpy as np

from engine.errors import MotionError
from engine.ik import IKResult, PoseSolver
from engine.kinematics.placement import initial_trunk_pose
from engine.motion import LINEAR, Motion
from engine.robot import Robot

log = logging.getLogger(__name__)

PHASES = (
    "shift weight onto the trailing foot",
    "lift the leading foot",
    "swing the leading foot forward",
    "land the leading foot",
    "shift weight onto the leading foot",
    "lift the trailing foot and bring it alongside",
    "land the trailing foot",
    "home pose",
)
# Interval lengths τ (8,) [s] for a 1.2 kg robot: slow weight shifts, brisk swings.
DEFAULT_DURATIONS = (0.6, 0.4, 0.5, 0.4, 0.8, 0.6, 0.4, 0.6)
DEFAULT_LIFT = 0.015  # m
IK_ITERATIONS = 50
FEET = ("left_foot", "right_foot")
FOOT_IN_AIR = (2, 3, 6)  # keyframes whose centre of mass must lie over the support sole


def forward_step(
    robot: Robot,
    length: float = 0.03,
    foot: str = "left",
    *,
    durations: Sequence[float] = DEFAULT_DURATIONS,
    lift: float = DEFAULT_LIFT,
    T_world_trunk: np.ndarray | None = None,
) -> Motion:
    """The 9-keyframe forward step of ``length`` [m] led by ``foot`` ('left'/'right').

    Args:
        robot: the robot variant.
        length: step length [m], ≥ 0, along the trunk's forward (x) axis.
        foot: the leading foot, 'left' or 'right'.
        durations: interval lengths τ (8,) [s], one per phase of :data:`PHASES`.
        lift: swing-foot clearance above the floor [m], > 0.
        T_world_trunk: the home pose's trunk pose (4, 4) [m]; default ``initial_trunk_pose``
            (soles on the floor, as the kinematic reference and the dynamic model start).

    Returns:
        The motion: theta (9, J) [rad] with rows 0 and 8 the home angles, tau (8,) [s], support.

    Raises:
        MotionError: an impossible setting, or a keyframe the IK cannot reach (says which).
    """
    tau = _check_settings(length, foot, durations, lift)
    lead, trail = (f"{foot}_foot", f"{_other(foot)}_foot")
    q_home = np.array(robot.joints.home)
    if T_world_trunk is None:
        T_world_trunk = initial_trunk_pose(robot, q_home, trail)
    plan = [  # (support, moving foot, forward offset [m], height [m]) for keyframes 1…7
        (trail, lead, 0.0, 0.0),
        (trail, lead, 0.0, lift),
        (trail, lead, length, lift),
        (trail, lead, length, 0.0),
        (lead, trail, 0.0, 0.0),
        (lead, trail, length, lift),
        (lead, trail, length, 0.0),
    ]
    what = f"forward step of {length * 100:g} cm ({foot} foot first)"
    thetas = _solve_keyframes(robot, plan, q_home, np.asarray(T_world_trunk, dtype=float), what)
    support = (trail,) * 4 + (lead,) * 4
    return Motion(
        robot=robot.name,
        joints=robot.joints.names,
        theta=np.array([q_home, *thetas, q_home]),
        tau=tau,
        support=support,
        order=LINEAR,
        name=f"forward step {length * 100:g} cm, {foot} foot first",
        meta={
            "generator": "engine.gaits.step.forward_step",
            "length_m": float(length),
            "foot": foot,
            "lift_m": float(lift),
            "phases": list(PHASES),
        },
    )


def _solve_keyframes(robot, plan, q_home: np.ndarray, T0: np.ndarray, what: str) -> list:
    """Keyframes 1…7 (J,) [rad] of ``plan``, each solved from the previous one."""
    Ts = robot.segment_poses(q_home, T0)
    home = {f: Ts[robot.segment_index(f)] for f in FEET}
    solver = PoseSolver(robot, tolerance=(1e-5, 1e-4))
    thetas, q, T = [], q_home, T0
    for k, (support, moving, dx, dz) in enumerate(plan, start=1):
        target = home[moving].copy()
        target[:3, 3] += home[moving][:3, 0] * dx + np.array([0.0, 0.0, dz])
        res = solver.solve(q, T, support, {moving: target}, iterations=IK_ITERATIONS)
        if not res.reached:
            raise MotionError(
                f"{what}: the IK cannot reach keyframe {k} ({PHASES[k - 1]}): {res.message}; "
                "try a shorter length or a lower lift"
            )
        if k in FOOT_IN_AIR:
            _check_balance(robot, res, support, k, what)
        thetas.append(res.q)
        q, T = res.q, res.T_world_trunk
    return thetas


def _check_settings(length, foot, durations, lift) -> np.ndarray:
    if not isinstance(length, int | float) or not math.isfinite(length) or length < 0:
        raise MotionError(f"step length must be a finite number ≥ 0 m, got {length!r}")
    if foot not in ("left", "right"):
        raise MotionError(f"the leading foot must be 'left' or 'right', got {foot!r}")
    if not isinstance(lift, int | float) or not math.isfinite(lift) or lift <= 0:
        raise MotionError(f"foot lift must be a finite number > 0 m, got {lift!r}")
    tau = np.asarray(durations, dtype=float).reshape(-1)
    if tau.shape != (len(PHASES),):
        raise MotionError(f"durations must give {len(PHASES)} interval lengths, got {tau.shape[0]}")
    bad = [i + 1 for i, t in enumerate(tau) if not (math.isfinite(t) and t > 0)]
    if bad:
        raise MotionError(f"durations must be > 0 s; phase(s) {bad} got {tau[np.array(bad) - 1]}")
    return tau


def _other(foot: str) -> str:
    return "right" if foot == "left" else "left"


def sole_margin(robot: Robot, T_world_foot: np.ndarray, foot: str, point: np.ndarray) -> float:
    """Signed distance [m] of ``point``'s xy inside ``foot``'s sole rectangle (< 0: outside)."""
    box = robot.description.segment(foot).boxes[0]
    p_foot = np.linalg.inv(T_world_foot) @ np.append(point, 1.0)
    half = np.array(box.size[:2]) / 2
    return float(np.min(half - np.abs(p_foot[:2] - np.array(box.centre[:2]))))


def _check_balance(robot: Robot, res: IKResult, support: str, k: int, what: str) -> None:
    """Refuse a single-support keyframe whose centre of mass is not over the support sole."""
    T_world_foot = robot.segment_poses(res.q, res.T_world_trunk)[robot.segment_index(support)]
    margin = sole_margin(robot, T_world_foot, support, res.com)
    log.debug("keyframe %d: centre of mass %.1f mm inside the %s sole", k, margin * 1e3, support)
    if margin <= 0:
        raise MotionError(
            f"{what}: keyframe {k} ({PHASES[k - 1]}) would topple: "
            f"the centre of mass is {-margin * 1e3:.1f} mm outside the {support} sole"
        )
