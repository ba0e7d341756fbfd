"""The motion: keyframes Θ, intervals τ, support segments u, and the board's interpolation.

A motion of K phases has K+1 keyframes. Keyframe 0 is the start pose; phase k (1…K) runs from
keyframe k−1 to keyframe k over ``tau[k-1]`` seconds with segment ``support[k-1]`` unyielding.

.. math::
    t_k = \\sum_{i \\le k} \\tau_i, \\qquad
    \\theta(t) = \\Theta_{k-1} + \\frac{t - t_{k-1}}{\\tau_k} (\\Theta_k - \\Theta_{k-1})
    \\quad (t_{k-1} \\le t \\le t_k,\\ n = 1)
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from engine.budgets import limits_of, motion_budget_problems
from engine.errors import MotionError

if TYPE_CHECKING:
    from engine.robot import Robot

LINEAR, CUBIC = 1, 3


@dataclass(frozen=True)
class Motion:
    """A keyframe motion of one robot.

    Attributes:
        robot: robot variant name, e.g. ``khr1-21``.
        joints: joint names (J,) in the order of theta's columns.
        theta: keyframe servo angles (K+1, J) [rad]; row 0 is the start pose.
        tau: interval lengths (K,) [s]; tau[k-1] ends at keyframe k.
        support: unyielding segment name per phase (K,).
        order: interpolation order n, 1 (linear, the board's) or 3 (cubic).
    """

    robot: str
    joints: tuple[str, ...]
    theta: np.ndarray
    tau: np.ndarray
    support: tuple[str, ...]
    order: int = LINEAR
    name: str = ""
    meta: dict = field(default_factory=dict, compare=False)

    def __post_init__(self) -> None:
        theta = np.array(self.theta, dtype=float)
        tau = np.array(self.tau, dtype=float).reshape(-1)
        if theta.ndim != 2 or theta.shape[1] != len(self.joints):
            raise MotionError(f"theta must be (K+1, {len(self.joints)}), got {theta.shape}")
        if theta.shape[0] != tau.shape[0] + 1 or len(self.support) != tau.shape[0]:
            raise MotionError(
                f"{theta.shape[0]} keyframes need {theta.shape[0] - 1} intervals and supports, "
                f"got tau {tau.shape[0]} and support {len(self.support)}"
            )
        if self.order not in (LINEAR, CUBIC):
            raise MotionError(f"interpolation order must be 1 or 3, got {self.order}")
        theta.setflags(write=False)
        tau.setflags(write=False)
        object.__setattr__(self, "theta", theta)
        object.__setattr__(self, "tau", tau)
        object.__setattr__(self, "joints", tuple(self.joints))
        object.__setattr__(self, "support", tuple(self.support))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Motion):
            return NotImplemented
        return (
            (self.robot, self.joints, self.support, self.order, self.name)
            == (other.robot, other.joints, other.support, other.order, other.name)
            and np.array_equal(self.theta, other.theta)
            and np.array_equal(self.tau, other.tau)
        )

    __hash__ = None  # type: ignore[assignment]  # arrays inside: not hashable

    @property
    def n_phases(self) -> int:
        """K, the number of phases (intervals)."""
        return int(self.tau.shape[0])

    @property
    def n_joints(self) -> int:
        """J, the number of servo joints."""
        return len(self.joints)

    @property
    def times(self) -> np.ndarray:
        """Keyframe times t_0 = 0 … t_K (K+1,) [s]."""
        return np.concatenate([[0.0], np.cumsum(self.tau)])

    @property
    def duration(self) -> float:
        """Total duration T = t_K [s]."""
        return float(np.sum(self.tau))


def phase_of(motion: Motion, times: np.ndarray) -> np.ndarray:
    """Phase index k−1 (0…K−1) containing each time (N,) [s]; times past T map to the last."""
    t = np.asarray(times, dtype=float)
    return np.clip(np.searchsorted(motion.times, t, side="right") - 1, 0, motion.n_phases - 1)


def interpolate(motion: Motion, times: np.ndarray) -> np.ndarray:
    """Servo angles (N, J) [rad] the board commands at ``times`` (N,) [s] (held after T).

    Order 1 is linear within each phase; order 3 is the cubic with zero speed at both keyframes,
    3s² − 2s³, so every keyframe is hit exactly in both cases.
    """
    t = np.asarray(times, dtype=float)
    k = phase_of(motion, t)
    t0 = motion.times[k]
    s = np.clip((t - t0) / motion.tau[k], 0.0, 1.0)
    s[t >= motion.times[k + 1]] = 1.0  # exact at t_k despite rounding in the cumulative sum
    if motion.order == CUBIC:
        s = s * s * (3.0 - 2.0 * s)
    a, b = motion.theta[k], motion.theta[k + 1]
    s = s[:, None]
    return np.where(s < 1.0, a + s * (b - a), b)  # exact at both keyframes and where a = b


LIMIT_TOLERANCE = 1e-9  # [rad] slack on joint limits, for degree ↔ radian round trips


def validate_motion(motion: Motion, robot: Robot) -> None:
    """Raise MotionError naming keyframe, joint and value if ``motion`` cannot run on ``robot``.

    Checks: robot variant, joint count/names/order, finite angles inside the joint limits
    (robot.joints.lower/upper [rad], ±1e-9 rad), finite τ > 0 [s], known support segments, a
    name that is text (UTF-8 encodable: no lone surrogates), and
    the robot's physical bounds (engine/budgets.py: τ ≤ tau_max_s, T ≤ duration_max_s, at most
    keyframes_max keyframes). Every problem found is listed, in keyframe order.
    """
    if motion.robot != robot.name:
        raise MotionError(f"motion is for robot {motion.robot!r}, not {robot.name!r}")
    _check_joints(motion, robot)
    found = _angle_problems(motion, robot) + _phase_problems(motion, robot)
    found += motion_budget_problems(motion, limits_of(robot))
    found += _text_problems(motion)
    problems = [text for _, text in sorted(found, key=lambda p: p[0])]
    if problems:
        more = f" (and {len(problems) - 10} more)" if len(problems) > 10 else ""
        raise MotionError("; ".join(problems[:10]) + more)


def _check_joints(motion: Motion, robot: Robot) -> None:
    """Joint names must be robot.joints.names, in that order."""
    expected, got = tuple(robot.joints.names), tuple(motion.joints)
    if got == expected:
        return
    if len(got) != len(expected):
        raise MotionError(
            f"motion has {len(got)} joints, robot {robot.name} has {len(expected)}: "
            f"missing {[j for j in expected if j not in got]}, "
            f"unknown {[j for j in got if j not in expected]}"
        )
    unknown = [j for j in got if j not in expected]
    if unknown:
        raise MotionError(
            f"unknown joint {unknown[0]!r} for robot {robot.name}; joints: {list(expected)}"
        )
    i = next(i for i, (a, b) in enumerate(zip(got, expected, strict=True)) if a != b)
    raise MotionError(
        f"joint order differs from robot {robot.name}'s at column {i}: "
        f"{got[i]!r} where {expected[i]!r} belongs"
    )


def _angle_problems(motion: Motion, robot: Robot) -> list[tuple[int, str]]:
    """(keyframe, message) per non-finite or out-of-limit keyframe angle."""
    out = []
    lower, upper = robot.joints.lower, robot.joints.upper
    theta, names = motion.theta, motion.joints
    for k, j in zip(*np.nonzero(~np.isfinite(theta)), strict=True):
        out.append((int(k), f"keyframe {k}, joint {names[j]}: angle {theta[k, j]} is not finite"))
    bad = (theta < lower - LIMIT_TOLERANCE) | (theta > upper + LIMIT_TOLERANCE)
    for k, j in zip(*np.nonzero(bad), strict=True):
        deg, lo, hi = np.degrees([theta[k, j], lower[j], upper[j]])
        text = (
            f"keyframe {k}, joint {names[j]}: angle {deg:.4g}° ({theta[k, j]:.6g} rad) "
            f"outside its limits [{lo:.4g}°, {hi:.4g}°]"
        )
        out.append((int(k), text))
    return out


def _phase_problems(motion: Motion, robot: Robot) -> list[tuple[int, str]]:
    """(keyframe, message) per bad interval τ or unknown support (keyframe k ends phase k)."""
    out = []
    segments = robot.segment_names
    for k in range(1, motion.n_phases + 1):
        tau, support = motion.tau[k - 1], motion.support[k - 1]
        if not (np.isfinite(tau) and tau > 0):
            out.append((k, f"keyframe {k}: tau {tau} s must be finite and > 0"))
        if support not in segments:
            text = f"keyframe {k}: unknown support segment {support!r}; segments: {segments}"
            out.append((k, text))
    return out


def _text_problems(motion: Motion) -> list[tuple[int, str]]:
    """(0, message) if the name is not a string UTF-8 can write (a lone surrogate, say)."""
    if not isinstance(motion.name, str):
        return [(0, f"name must be a string, got {type(motion.name).__name__}")]
    try:
        motion.name.encode("utf-8")
    except UnicodeEncodeError as e:
        return [(0, f"name: character {e.start} ({ascii(motion.name[e.start])}) is not text")]
    return []
