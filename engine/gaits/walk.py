"""Gaits beyond one step: a walk of N steps, a turn in place and a side step (IK-solved).

Every gait starts and ends in the home pose with both feet down and placed as at home, so it can
be played again from its end (a loop: each pass walks, turns or steps on). The swings are
planned as floor poses of the feet in the start frame (x forward, y to the left, the soles'
midpoint at the origin) and solved by :func:`engine.gaits.plan.solve_gait` (four phases per
swing: shift the weight, lift, carry, land; then one phase back to the home angles).

- **walk** (N steps of ``length``): step 1 puts the leading foot ``length`` ahead of the other,
  each next step puts the rear foot ``length`` ahead of the front one (a stride of 2·length), and a
  last swing brings the rear foot alongside: N + 1 swings, the robot ends N·length ahead.
  ``width`` is the distance between the soles' centres while walking (default: as at home).
- **turn** (``angle``, counter-clockwise seen from above positive): turn steps of at most
  MAX_TURN_STEP_DEG each; in each, the foot on the side turned to leads and both feet are placed
  rotated about the soles' midpoint, then the hips unwind back to the home angles.
- **side step** (``length`` towards ``foot``'s side): that foot steps out sideways, the other
  follows alongside.

The parameter ranges in which the drawn motions stand in the nominal model are measured by
``tests/bench/bench_gaits.py`` and listed in docs/gaits.md.
"""

from __future__ import annotations

import math

import numpy as np

from engine.errors import MotionError
from engine.gaits.plan import Home, Swing, check_lift, home_feet, other_foot, solve_gait
from engine.gaits.step import DEFAULT_LIFT
from engine.motion import Motion
from engine.robot import Robot

MAX_STEPS = 20
MAX_LENGTH_M = 0.1
MAX_WIDTH_M = 0.2
MAX_TURN_DEG = 180.0
MAX_TURN_STEP_DEG = 15.0


def walk(
    robot: Robot,
    steps: int,
    length: float,
    *,
    width: float | None = None,
    foot: str = "left",
    phase_time: float | None = None,
    lift: float = DEFAULT_LIFT,
) -> Motion:
    """A walk of ``steps`` steps of ``length`` [m] led by ``foot``, feet ``width`` [m] apart.

    Args:
        robot: the robot variant.
        steps: N ≥ 1 steps (then the rear foot is brought alongside).
        length: step length [m] in [0, MAX_LENGTH_M]: how far a landing foot is ahead of the other.
        width: distance between the soles' centres [m] while walking (default: the home pose's).
        foot: the leading foot, 'left' or 'right'.
        phase_time: every phase's τ [s]; None: the defaults (engine/gaits/plan.py).
        lift: swing-foot clearance [m].

    Raises:
        MotionError: a bad setting (naming it), or a keyframe the IK cannot reach or would topple.
    """
    if isinstance(steps, bool) or not isinstance(steps, int) or not 1 <= steps <= MAX_STEPS:
        raise MotionError(f"steps must be a whole number in 1…{MAX_STEPS}, got {steps!r}")
    length = _distance(length, "step length", 0.0, MAX_LENGTH_M)
    lead = _foot(foot)
    _, feet = home_feet(robot, other_foot(lead))
    offset = _sole_offset(robot)  # sole centres are this much further apart than the feet's
    home_width = _width(feet) + offset
    width = home_width if width is None else _distance(width, "width", 0.0, MAX_WIDTH_M)
    if width <= _sole_width(robot):
        raise MotionError(
            f"width must be more than a sole's width ({_sole_width(robot) * 100:.1f} cm) "
            f"so the feet do not overlap, got {width * 100:g} cm"
        )
    x0 = {f: feet[f][0, 3] for f in feet}
    items: list[Swing | Home] = []
    moving = lead
    for k in range(1, steps + 1):
        other = other_foot(moving)
        side = 1.0 if moving == "left_foot" else -1.0
        y = feet[other][1, 3] + side * (width - offset)
        feet[moving] = _placed(feet[moving], x0[moving] + k * length, y)
        items.append(Swing(moving, feet[moving]))
        moving = other
    other = other_foot(moving)
    side = 1.0 if moving == "left_foot" else -1.0
    y = feet[other][1, 3] + side * (home_width - offset)
    feet[moving] = _placed(feet[moving], x0[moving] + steps * length, y)
    items += [Swing(moving, feet[moving]), Home()]
    what = f"walk of {steps} step(s) of {length * 100:g} cm"
    return solve_gait(
        robot, items, lift=check_lift(lift), phase_time=phase_time, what=what,
        name=f"walk {steps} x {length * 100:g} cm, {foot} foot first",
        meta={"generator": "engine.gaits.walk.walk", "steps": steps, "length_m": float(length),
              "width_m": float(width), "foot": foot, "loop": True},
    )  # fmt: skip


def turn(
    robot: Robot,
    angle_deg: float,
    *,
    phase_time: float | None = None,
    lift: float = DEFAULT_LIFT,
) -> Motion:
    """A turn in place by ``angle_deg`` [degrees], counter-clockwise (to the left) positive.

    Turn steps of at most MAX_TURN_STEP_DEG each; the robot needs hip yaw joints (khr1-21).

    Raises:
        MotionError: an angle outside ±MAX_TURN_DEG, or a keyframe the IK cannot reach.
    """
    if not _finite(angle_deg) or abs(angle_deg) > MAX_TURN_DEG:
        raise MotionError(
            f"turn angle must be a number in [-{MAX_TURN_DEG:g}, {MAX_TURN_DEG:g}] degrees, "
            f"got {angle_deg!r}"
        )
    if angle_deg == 0:
        raise MotionError("turn angle must not be 0 degrees")
    lead = "left_foot" if angle_deg > 0 else "right_foot"
    if not any("hip_yaw" in j for j in robot.joints.names):
        raise MotionError(f"robot {robot.name} has no hip yaw joints and cannot turn in place")
    n = math.ceil(abs(angle_deg) / MAX_TURN_STEP_DEG - 1e-9)
    _, feet = home_feet(robot, other_foot(lead))
    pivot = (feet["left_foot"][:3, 3] + feet["right_foot"][:3, 3]) / 2
    items: list[Swing | Home] = []
    for j in range(1, n + 1):
        R = _rotation_about(pivot, math.radians(angle_deg * j / n))
        items += [Swing(lead, R @ feet[lead]), Swing(other_foot(lead), R @ feet[other_foot(lead)])]
        items.append(Home())
    return solve_gait(
        robot, items, lift=check_lift(lift), phase_time=phase_time,
        what=f"turn of {angle_deg:g}°", name=f"turn {angle_deg:g} deg",
        meta={"generator": "engine.gaits.walk.turn", "angle_deg": float(angle_deg),
              "turn_steps": n, "loop": True},
    )  # fmt: skip


def side_step(
    robot: Robot,
    length: float,
    *,
    foot: str = "left",
    phase_time: float | None = None,
    lift: float = DEFAULT_LIFT,
) -> Motion:
    """A side step of ``length`` [m] towards ``foot``'s side: that foot out, the other alongside.

    Raises:
        MotionError: a bad setting (naming it), or a keyframe the IK cannot reach or would topple.
    """
    length = _distance(length, "side step length", 0.0, MAX_LENGTH_M)
    lead = _foot(foot)
    _, feet = home_feet(robot, other_foot(lead))
    dy = length if lead == "left_foot" else -length
    items: list[Swing | Home] = []
    for f in (lead, other_foot(lead)):
        T = np.array(feet[f])
        T[1, 3] += dy
        items.append(Swing(f, T))
    items.append(Home())
    return solve_gait(
        robot, items, lift=check_lift(lift), phase_time=phase_time,
        what=f"side step of {length * 100:g} cm to the {foot}",
        name=f"side step {length * 100:g} cm to the {foot}",
        meta={"generator": "engine.gaits.walk.side_step", "length_m": float(length),
              "foot": foot, "loop": True},
    )  # fmt: skip


def _placed(T: np.ndarray, x: float, y: float) -> np.ndarray:
    out = np.array(T, dtype=float)
    out[0, 3], out[1, 3] = x, y
    return out


def _rotation_about(pivot: np.ndarray, angle_rad: float) -> np.ndarray:
    """A (4, 4) rotation by ``angle_rad`` about the vertical through ``pivot`` (3,) [m]."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    R = np.eye(4)
    R[:2, :2] = [[c, -s], [s, c]]
    R[:3, 3] = pivot - R[:3, :3] @ pivot
    return R


def _width(feet: dict[str, np.ndarray]) -> float:
    return float(abs(feet["left_foot"][1, 3] - feet["right_foot"][1, 3]))


def _sole_offset(robot: Robot) -> float:
    """How much further apart [m] the soles' centres are than the foot segments' origins."""
    d = robot.description
    return float(
        d.segment("left_foot").boxes[0].centre[1] - d.segment("right_foot").boxes[0].centre[1]
    )


def _sole_width(robot: Robot) -> float:
    return float(robot.description.segment("left_foot").boxes[0].size[1])


def _foot(foot: str) -> str:
    if foot not in ("left", "right"):
        raise MotionError(f"the leading foot must be 'left' or 'right', got {foot!r}")
    return f"{foot}_foot"


def _distance(x, what: str, lo: float, hi: float) -> float:
    if not _finite(x) or not lo <= x <= hi:
        raise MotionError(f"{what} must be a distance in [{lo:g}, {hi:g}] m, got {x!r}")
    return float(x)


def _finite(x) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)
