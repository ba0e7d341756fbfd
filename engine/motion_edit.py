"""Pure edits of a Motion: each returns a new Motion and leaves its argument untouched.

Indices follow engine/motion.py: keyframes k = 0…K (rows of ``theta``), phases i = 0…K−1 (entries
of ``tau`` and ``support``; phase i runs from keyframe i to keyframe i+1).

Mirroring reflects a pose through the sagittal (x–z) plane, M = diag(1, −1, 1). A rotation by q
about axis a reflects to a rotation by q about −M·a (an axis is a pseudo-vector), so for a joint
pair (left_X, right_X)

.. math::
    q_R = s\\, q_L,\\quad s = +1 \\text{ if } a_R = -M a_L, \\quad s = -1 \\text{ if } a_R = M a_L,

and a joint on the mid-plane (no partner) maps to itself with the same rule (a = −M·a → +1).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np

from engine.errors import ModelError, MotionError
from engine.motion import Motion, interpolate

if TYPE_CHECKING:  # engine.robot loads pinocchio: only the type is needed here
    from engine.robot import Robot

M_SAGITTAL = np.diag([1.0, -1.0, 1.0])
MirrorDirection = Literal["left_to_right", "right_to_left", "swap"]
DEFAULT_TAU = 0.5  # s, the interval given to a keyframe appended to a motion without phases
_AXIS_TOL = 1e-9


@dataclass(frozen=True)
class MirrorMap:
    """Left↔right joint correspondence: ``partner[j]`` (J,) indices and ``sign[j]`` (J,) ±1.

    ``side[j]`` is "left", "right" or "" (a mid-plane joint, its own partner).
    """

    joints: tuple[str, ...]
    partner: np.ndarray
    sign: np.ndarray
    side: tuple[str, ...]

    @classmethod
    def from_axes(cls, joints: tuple[str, ...] | list[str], axes: np.ndarray) -> MirrorMap:
        """Build the map from joint names (J,) and their axes (J, 3) in parent frames (unit)."""
        joints = tuple(joints)
        axes = np.asarray(axes, dtype=float)
        if axes.shape != (len(joints), 3):
            raise ModelError(f"axes must be ({len(joints)}, 3), got {axes.shape}")
        index = {n: j for j, n in enumerate(joints)}
        partner = np.arange(len(joints))
        sign = np.ones(len(joints))
        side = []
        for j, name in enumerate(joints):
            other, s = _partner_name(name)
            side.append(s)
            if other is not None:
                if other not in index:
                    raise ModelError(f"joint {name!r} has no mirror partner {other!r}")
                partner[j] = index[other]
            sign[j] = _mirror_sign(name, axes[j], axes[partner[j]])
        partner.setflags(write=False)
        sign.setflags(write=False)
        return cls(joints, partner, sign, tuple(side))

    @classmethod
    def from_robot(cls, robot: Robot) -> MirrorMap:
        """The map of an engine Robot (its description's joint axes)."""
        js = robot.description.joints
        return cls.from_axes([j.name for j in js], np.array([j.axis for j in js], dtype=float))

    def mirror_pose(self, q: np.ndarray, direction: MirrorDirection = "swap") -> np.ndarray:
        """Mirror one pose q (J,) [rad]; "left_to_right" copies the left side onto the right.

        "swap" exchanges the sides and reflects mid-plane joints too; the one-sided directions keep
        the source side and the mid-plane joints as they are.
        """
        q = _pose(q, len(self.joints))
        mirrored = self.sign * q[self.partner]
        if direction == "swap":
            return mirrored
        target = {"left_to_right": "right", "right_to_left": "left"}.get(direction)
        if target is None:
            raise MotionError(
                f"mirror direction must be left_to_right, right_to_left or swap, got {direction!r}"
            )
        mask = np.array([s == target for s in self.side])
        return np.where(mask, mirrored, q)

    def mirror_segment(self, name: str) -> str:
        """The segment (or joint) name on the other side: left_foot → right_foot, trunk → trunk."""
        other, _ = _partner_name(name)
        return name if other is None else other


def _partner_name(name: str) -> tuple[str | None, str]:
    for a, b in (("left_", "right_"), ("right_", "left_")):
        if name.startswith(a):
            return b + name[len(a) :], a[:-1]
    return None, ""


def _mirror_sign(name: str, axis_self: np.ndarray, axis_partner: np.ndarray) -> float:
    """+1 if the partner's axis is −M·a, −1 if it is M·a; anything else is a model error."""
    reflected = M_SAGITTAL @ axis_self
    if np.allclose(axis_partner, -reflected, atol=_AXIS_TOL):
        return 1.0
    if np.allclose(axis_partner, reflected, atol=_AXIS_TOL):
        return -1.0
    raise ModelError(
        f"joint {name!r}: axis {axis_self.tolist()} and its partner's {axis_partner.tolist()} "
        "are not mirror images through the x–z plane"
    )


# --- keyframe list edits -------------------------------------------------------------------------


def insert_after(motion: Motion, k: int, tau: float | None = None) -> Motion:
    """Insert a keyframe after keyframe k.

    Inside the motion (k < K) the new keyframe is the interpolated pose halfway through phase k,
    and that phase is split into two halves, so the motion's timing and path are unchanged. After
    the last keyframe a copy of it is appended with interval ``tau`` [s] (default: the last one).
    """
    check_key(motion, k)
    theta, taus, sup = _parts(motion)
    if k < motion.n_phases:
        half = taus[k] / 2.0
        mid = interpolate(motion, np.array([motion.times[k] + half]))[0]
        theta.insert(k + 1, mid)
        taus[k : k + 1] = [half, half]
        sup.insert(k, sup[k])
        return _rebuild(motion, theta, taus, sup)
    return duplicate(motion, k, tau)


def duplicate(motion: Motion, k: int, tau: float | None = None) -> Motion:
    """Insert a copy of keyframe k right after it, held for a new interval ``tau`` [s].

    The default interval is the one leaving k (or the one reaching k for the last keyframe); the new
    phase keeps the support of that neighbouring phase. Later keyframes shift later by ``tau``.
    """
    check_key(motion, k)
    theta, taus, sup = _parts(motion)
    near = min(k, motion.n_phases - 1)
    if tau is None:
        tau = taus[near] if taus else DEFAULT_TAU
    tau = _check_tau(tau)
    if not sup:
        raise MotionError("cannot duplicate in a motion without phases: its support is unknown")
    theta.insert(k + 1, theta[k].copy())
    taus.insert(k, tau)
    sup.insert(k, sup[near])
    return _rebuild(motion, theta, taus, sup)


def delete(motion: Motion, k: int) -> Motion:
    """Delete keyframe k; an inner keyframe's two phases merge (τ summed, earlier support kept)."""
    check_key(motion, k)
    if motion.n_phases < 2:
        raise MotionError(f"cannot delete keyframe {k}: a motion needs at least two keyframes")
    theta, taus, sup = _parts(motion)
    del theta[k]
    if k == 0:
        del taus[0], sup[0]
    elif k == motion.n_phases:
        del taus[k - 1], sup[k - 1]
    else:
        taus[k - 1 : k + 1] = [taus[k - 1] + taus[k]]
        del sup[k]
    return _rebuild(motion, theta, taus, sup)


def move(motion: Motion, k: int, to: int) -> Motion:
    """Move keyframe k to position ``to``; intervals and supports stay with their phase slots."""
    check_key(motion, k)
    check_key(motion, to)
    theta, taus, sup = _parts(motion)
    row = theta.pop(k)
    theta.insert(to, row)
    return _rebuild(motion, theta, taus, sup)


# --- pose edits ----------------------------------------------------------------------------------


def set_pose(motion: Motion, k: int, q: np.ndarray, limits: tuple | None = None) -> Motion:
    """Replace keyframe k's angles with q (J,) [rad]; ``limits`` (lower, upper) (J,) are checked."""
    check_key(motion, k)
    q = _pose(q, motion.n_joints)
    if limits is not None:
        _check_limits(motion, q, *limits, where=f"keyframe {k}")
    theta = np.array(motion.theta)
    theta[k] = q
    return dataclasses.replace(motion, theta=theta)


def set_angles(
    motion: Motion, k: int, angles: dict[str, float], limits: tuple | None = None
) -> Motion:
    """Set some joints of keyframe k: ``angles`` maps joint name → angle [rad]."""
    check_key(motion, k)
    q = np.array(motion.theta[k])
    for name, value in angles.items():
        if name not in motion.joints:
            raise MotionError(f"unknown joint {name!r}; joints: {list(motion.joints)}")
        q[motion.joints.index(name)] = value
    return set_pose(motion, k, q, limits)


def mirror(motion: Motion, k: int, mirror_map: MirrorMap, direction: MirrorDirection) -> Motion:
    """Mirror keyframe k's pose (see ``MirrorMap.mirror_pose``)."""
    check_key(motion, k)
    _check_map(motion, mirror_map)
    return set_pose(motion, k, mirror_map.mirror_pose(motion.theta[k], direction))


def mirror_motion(motion: Motion, mirror_map: MirrorMap) -> Motion:
    """The whole motion reflected left↔right: every keyframe swapped, supports renamed."""
    _check_map(motion, mirror_map)
    theta = np.array([mirror_map.mirror_pose(q, "swap") for q in motion.theta])
    sup = tuple(mirror_map.mirror_segment(s) for s in motion.support)
    return dataclasses.replace(motion, theta=theta, support=sup)


def reverse_motion(motion: Motion) -> Motion:
    """The whole motion played backwards: keyframes, intervals τ and supports in reverse order.

    Phase i of the result runs between the keyframes of phase K−1−i and keeps its τ and support.
    """
    theta = np.array(motion.theta[::-1])
    return _rebuild(motion, list(theta), list(motion.tau[::-1]), list(motion.support[::-1]))


def reset_to_home(motion: Motion, k: int, home: np.ndarray) -> Motion:
    """Set keyframe k to the robot's home pose ``home`` (J,) [rad]."""
    return set_pose(motion, k, home)


# --- phase edits ---------------------------------------------------------------------------------


def set_tau(motion: Motion, i: int, tau: float) -> Motion:
    """Set the interval of phase i (0…K−1) to ``tau`` [s] (finite, > 0)."""
    _check_phase(motion, i)
    taus = np.array(motion.tau)
    taus[i] = _check_tau(tau)
    return dataclasses.replace(motion, tau=taus)


def set_support(motion: Motion, i: int, segment: str, segments: list[str] | None = None) -> Motion:
    """Set the support segment of phase i; ``segments`` (if given) lists the valid names."""
    _check_phase(motion, i)
    if segments is not None and segment not in segments:
        raise MotionError(f"unknown support segment {segment!r}; segments: {segments}")
    sup = list(motion.support)
    sup[i] = segment
    return dataclasses.replace(motion, support=tuple(sup))


# --- helpers -------------------------------------------------------------------------------------


def _parts(motion: Motion) -> tuple[list[np.ndarray], list[float], list[str]]:
    return [np.array(r) for r in motion.theta], [float(t) for t in motion.tau], list(motion.support)


def _rebuild(motion: Motion, theta: list, taus: list, sup: list) -> Motion:
    return dataclasses.replace(
        motion, theta=np.array(theta), tau=np.array(taus, dtype=float), support=tuple(sup)
    )


def check_key(motion: Motion, k: int) -> None:
    """Raise MotionError unless k is a keyframe index of ``motion`` (0…K)."""
    if not 0 <= k <= motion.n_phases:
        raise MotionError(f"keyframe {k} out of range 0…{motion.n_phases}")


def _check_phase(motion: Motion, i: int) -> None:
    if not 0 <= i < motion.n_phases:
        raise MotionError(f"phase {i} out of range 0…{motion.n_phases - 1}")


def _check_tau(tau: float) -> float:
    tau = float(tau)
    if not np.isfinite(tau) or tau <= 0.0:
        raise MotionError(f"interval τ must be a finite time > 0 s, got {tau}")
    return tau


def _check_map(motion: Motion, mirror_map: MirrorMap) -> None:
    if mirror_map.joints != motion.joints:
        raise MotionError("the mirror map's joints differ from the motion's")


def _pose(q: np.ndarray, n: int) -> np.ndarray:
    q = np.asarray(q, dtype=float)
    if q.shape != (n,):
        raise MotionError(f"a pose must have {n} angles, got shape {q.shape}")
    if not np.all(np.isfinite(q)):
        raise MotionError(f"a pose must be finite, got {q.tolist()}")
    return q


def _check_limits(motion: Motion, q, lower, upper, where: str) -> None:
    bad = np.flatnonzero((q < np.asarray(lower) - 1e-9) | (q > np.asarray(upper) + 1e-9))
    if bad.size:
        j = int(bad[0])
        raise MotionError(
            f"{where}: {motion.joints[j]} = {np.degrees(q[j]):.2f}° outside its limits "
            f"[{np.degrees(lower[j]):.1f}°, {np.degrees(upper[j]):.1f}°]"
        )
