"""What the board really plays: a motion quantised exactly as a KHR-1 writer stores it.

Every writer goes through :func:`board_poses`, so the file and the quantised motion agree by
construction. Angles become board values — whole degrees 0…180 on the RCB-1, RCB-3 units

.. math::
    v = 16384 + \\operatorname{round}\\big((s - 90)\\, u_c / 90\\big)

(u_c the channel's units per 90°) — and every interval τ_k becomes the nearest playable code of
the board's timing profile, whose duration depends on the pose's largest channel move
(:mod:`engine.formats.khr1.timing`). The board interpolates linearly (order 1).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from engine.errors import FormatError
from engine.formats.khr1.channels import (
    N_CHANNELS,
    SERVO_MAX_DEG,
    SERVO_MIN_DEG,
    ChannelMap,
    channel_map,
)
from engine.formats.khr1.playback import Playback, plan, pose_limit
from engine.formats.khr1.timing import TimingProfile, load_profile
from engine.motion import LINEAR, Motion

if TYPE_CHECKING:
    from engine.formats.khr1.aliases import HomeLike, ProfileLike, RobotLike


FORMAT_BOARD = {"hth-csv": "rcb1", "rcb1-upload": "rcb1", "rcb3": "rcb3"}
RCB1_UNUSED = 225  # HTH CSV / upload value of a channel without a servo (khr1.md §3)
RCB3_CENTRE = 16384  # RCB-3 value of servo 90° (khr1.md §3b)
RCB3_UNUSED = 32768  # RCB-3 value of a channel without a servo


@dataclass(frozen=True)
class BoardPoses:
    """A motion as the board stores it: one row per pose.

    Attributes:
        board: ``rcb1`` or ``rcb3``.
        values: board values (K+1, 24) — whole degrees (RCB-1) or units (RCB-3), the unused
            marker on channels without a servo.
        codes: speed code per pose (K+1,); codes[0] is the profile's start code.
    """

    board: str
    values: np.ndarray
    codes: tuple[int, ...]

    def __post_init__(self) -> None:
        v = np.array(self.values, dtype=np.int64)
        if v.ndim != 2 or v.shape[1] != N_CHANNELS or v.shape[0] != len(self.codes):
            raise FormatError(f"board poses must be (N, {N_CHANNELS}) with N codes, got {v.shape}")
        v.setflags(write=False)
        object.__setattr__(self, "values", v)
        object.__setattr__(self, "codes", tuple(int(c) for c in self.codes))


@dataclass(frozen=True)
class QuantiseReport:
    """The errors quantisation introduced (played − asked).

    Attributes:
        fmt: export format; profile: timing profile name.
        angle_error: (K+1, J) [rad] at the keyframes; tau_error: (K,) [s] played − designed
        interval; move_deg: largest move per phase (K,) [deg].
        poses: the board poses written (P+1 ≥ K+1: sub-poses of slow keyframes included).
        playback: the keyframes' designed and played times, sub-poses and timing quanta.
    """

    fmt: str
    profile: str
    joints: tuple[str, ...]
    angle_error: np.ndarray
    tau_error: np.ndarray
    tau_played: np.ndarray
    move_deg: np.ndarray
    poses: BoardPoses = field(repr=False)
    playback: Playback | None = field(default=None, repr=False)

    @property
    def max_angle_error_deg(self) -> float:
        """Largest |angle error| over all keyframes and joints [deg]."""
        return float(np.degrees(np.max(np.abs(self.angle_error)))) if self.angle_error.size else 0.0

    @property
    def max_tau_error_s(self) -> float:
        """Largest |interval error| [s]."""
        return float(np.max(np.abs(self.tau_error))) if self.tau_error.size else 0.0

    @property
    def duration_designed_s(self) -> float:
        """The motion's designed duration [s]."""
        return float(np.sum(self.tau_played - self.tau_error))

    @property
    def duration_played_s(self) -> float:
        """The duration the board plays [s]."""
        return float(np.sum(self.tau_played))

    def not_close(self) -> list[int]:
        """Keyframes (1…K) the board plays further than one timing quantum from their time."""
        if self.playback is None:
            return []
        return [k + 1 for k in np.flatnonzero(~self.playback.close)]

    def summary(self) -> dict:
        """JSON-ready report: per-keyframe code, sub-poses, τ and time played, errors [s, deg]."""
        pb = self.playback
        return {
            "format": self.fmt,
            "profile": self.profile,
            "max_angle_error_deg": self.max_angle_error_deg,
            "max_tau_error_s": self.max_tau_error_s,
            "duration_designed_s": self.duration_designed_s,
            "duration_played_s": self.duration_played_s,
            "poses": int(self.poses.values.shape[0]),
            "keyframes_not_close": self.not_close(),
            "keyframes": [
                {
                    "keyframe": k + 1,
                    "code": self.poses.codes[pb.key_pose[k + 1] if pb else k + 1],
                    "poses": int(pb.parts[k]) if pb else 1,
                    "tau_played_s": float(self.tau_played[k]),
                    "tau_error_s": float(self.tau_error[k]),
                    "time_error_s": float(pb.time_error[k]) if pb else None,
                    "quantum_s": float(pb.quantum[k]) if pb else None,
                    "largest_move_deg": float(self.move_deg[k]),
                    "max_angle_error_deg": float(np.degrees(np.abs(self.angle_error[k + 1]).max())),
                }
                for k in range(self.tau_error.shape[0])
            ],
        }


def resolve(
    robot: RobotLike, fmt: str, profile: ProfileLike = None, home: HomeLike = None
) -> tuple[ChannelMap, TimingProfile]:
    """The channel map and timing profile for writing ``fmt`` (profile/home: path or object)."""
    if fmt not in FORMAT_BOARD:
        raise FormatError(f"unknown KHR-1 format {fmt!r}; formats: {sorted(FORMAT_BOARD)}")
    board = FORMAT_BOARD[fmt]
    prof = profile if isinstance(profile, TimingProfile) else load_profile(profile or board)
    if prof.board != board:
        raise FormatError(
            f"format {fmt} needs an {board} profile, got {prof.name!r} ({prof.board})"
        )
    cmap = home if isinstance(home, ChannelMap) else channel_map(robot, home)
    return cmap, prof


def motion_columns(motion: Motion, cmap: ChannelMap) -> np.ndarray:
    """theta (K+1, J) [rad] of ``motion`` reordered to the channel map's joints."""
    missing = [j for j in cmap.joints if j not in motion.joints]
    extra = [j for j in motion.joints if j not in cmap.joints]
    if missing or extra:
        raise FormatError(
            f"motion of {motion.robot!r} does not fit the {cmap.robot} board map: "
            f"missing joints {missing}, joints without a channel {extra}"
        )
    return motion.theta[:, [motion.joints.index(j) for j in cmap.joints]]


def to_board_values(theta: np.ndarray, cmap: ChannelMap, prof: TimingProfile) -> np.ndarray:
    """Board values (N, 24) of joint angles (N, J) [rad]; out-of-range angles raise FormatError."""
    if not np.all(np.isfinite(theta)):
        k, j = np.argwhere(~np.isfinite(theta))[0]
        raise FormatError(f"keyframe {k}, joint {cmap.joints[j]}: angle is {theta[k, j]}")
    servo = cmap.to_servo(theta)
    whole = np.floor(servo + 0.5)
    check = whole if prof.board == "rcb1" else servo
    cols = cmap.columns
    bad = (check[:, cols] < SERVO_MIN_DEG) | (check[:, cols] > SERVO_MAX_DEG)
    if bad.any():
        k, j = np.argwhere(bad)[0]
        raise FormatError(
            f"keyframe {k}, joint {cmap.joints[j]} (channel {cols[j] + 1}): servo position "
            f"{servo[k, cols[j]]:.2f}° is outside the board's {SERVO_MIN_DEG}…{SERVO_MAX_DEG}°"
        )
    if prof.board == "rcb1":
        out = np.where(cmap.used, whole, RCB1_UNUSED)
    else:
        scale = np.array(prof.units_per_90deg)
        units = RCB3_CENTRE + np.floor((servo - 90.0) * scale / 90.0 + 0.5)
        out = np.where(cmap.used, units, RCB3_UNUSED)
    return _inside_limits(out.astype(np.int64), cmap, prof)


def exact_board_values(theta: np.ndarray, cmap: ChannelMap, prof: TimingProfile) -> np.ndarray:
    """Unrounded board values (N, 24) [units] of joint angles (N, J) [rad] (NaN where unused)."""
    servo = cmap.to_servo(theta)
    if prof.board == "rcb1":
        return servo
    return RCB3_CENTRE + (servo - 90.0) * np.array(prof.units_per_90deg) / 90.0


def _inside_limits(values: np.ndarray, cmap: ChannelMap, prof: TimingProfile) -> np.ndarray:
    """Board values (N, 24) moved one unit inward where rounding crossed a joint limit.

    A joint at its limit must stay playable by the model; the value one unit inside is the
    nearest the board can store that keeps it there (error ≤ one unit instead of half).
    """
    if not cmap.limits_deg:
        return values
    lim = np.array(cmap.limits_deg)
    sign = np.array(cmap.signs)
    q = np.degrees(cmap.from_servo(servo_of_values(values, cmap, prof)))
    step = sign * ((q < lim[:, 0] - 1e-9).astype(int) - (q > lim[:, 1] + 1e-9).astype(int))
    out = values.copy()
    out[:, cmap.columns] += step
    return out


def servo_of_values(values: np.ndarray, cmap: ChannelMap, prof: TimingProfile) -> np.ndarray:
    """Servo positions (N, 24) [deg] (NaN on unused channels) of board values (N, 24)."""
    v = np.asarray(values, dtype=float)
    if prof.board == "rcb1":
        servo = v.copy()
    else:
        servo = 90.0 + (v - RCB3_CENTRE) * 90.0 / np.array(prof.units_per_90deg)
    servo[:, ~cmap.used] = np.nan
    return servo


def largest_moves(servo: np.ndarray, cmap: ChannelMap) -> np.ndarray:
    """Largest |channel move| (N−1,) [deg] between consecutive poses of servo (N, 24) [deg]."""
    s = np.asarray(servo)[:, cmap.used]
    if s.shape[0] < 2:
        return np.zeros(0)
    return np.max(np.abs(np.diff(s, axis=0)), axis=1)


def board_poses(
    motion: Motion, cmap: ChannelMap, prof: TimingProfile
) -> tuple[BoardPoses, Playback]:
    """The board poses of ``motion`` (sub-poses where a phase is too slow for one pose) and how
    they play its keyframes (:mod:`engine.formats.khr1.playback`)."""
    theta = motion_columns(motion, cmap)
    values = to_board_values(theta, cmap, prof)
    limit = pose_limit(prof.board, values.shape[0])
    servo_of = lambda v: servo_of_values(v, cmap, prof)  # noqa: E731 - one use, here
    exact = exact_board_values(theta, cmap, prof)
    pb = plan(values, cmap.used, servo_of, motion.tau, prof, limit, exact)
    return BoardPoses(prof.board, pb.values, pb.codes), pb


def motion_of_poses(
    poses: BoardPoses,
    cmap: ChannelMap,
    prof: TimingProfile,
    support: Sequence[str],
    name: str = "",
) -> Motion:
    """The motion (order 1) a board plays from ``poses``; ``support`` (K,) segment names."""
    servo = servo_of_values(poses.values, cmap, prof)
    moves = largest_moves(servo, cmap)
    tau = [prof.duration(c, float(m)) for c, m in zip(poses.codes[1:], moves, strict=True)]
    return Motion(
        robot=cmap.robot,
        joints=cmap.joints,
        theta=cmap.from_servo(servo),
        tau=np.array(tau),
        support=tuple(support),
        order=LINEAR,
        name=name,
        meta={"board": prof.board, "profile": prof.name},
    )


def quantise_motion(
    motion: Motion,
    robot: RobotLike,
    fmt: str,
    profile: TimingProfile | str | Path | None = None,
    home: ChannelMap | str | Path | None = None,
) -> tuple[Motion, QuantiseReport]:
    """``motion`` exactly as the board plays it after export to ``fmt``, and the errors.

    Args:
        motion: theta (K+1, J) [rad], tau (K,) [s].
        robot: the Robot (or RobotDescription) the motion is for.
        fmt: ``hth-csv``, ``rcb1-upload`` or ``rcb3``.
        profile: timing profile (object, shipped name or TOML path); the board's default if None.
        home: channel map or home file; the factory home if None.

    Returns:
        (played, report): played has whole-degree (RCB-1) or whole-unit (RCB-3) angles in
        ``motion.joints`` order, one phase per board pose (P ≥ K: a keyframe too slow for one
        pose is played as sub-poses), tau by the profile, order 1; report holds the angle errors
        at the keyframes (K+1, J) [rad] and the played keyframe intervals (K,) [s].
    """
    cmap, prof = resolve(robot, fmt, profile, home)
    poses, pb = board_poses(motion, cmap, prof)
    support = [s for s, n in zip(motion.support, pb.parts, strict=True) for _ in range(n)]
    played = motion_of_poses(poses, cmap, prof, support, motion.name)
    order = [cmap.joints.index(j) for j in motion.joints]
    theta = played.theta[:, order]
    played = Motion(
        robot=motion.robot,
        joints=motion.joints,
        theta=theta,
        tau=played.tau,
        support=played.support,
        order=LINEAR,
        name=motion.name,
        meta={**motion.meta, "as_exported": fmt, "profile": prof.name},
    )
    values = pb.values[list(pb.key_pose)]
    moves = largest_moves(servo_of_values(values, cmap, prof), cmap)
    tau_played = np.diff(pb.played)
    report = QuantiseReport(
        fmt=fmt,
        profile=prof.name,
        joints=motion.joints,
        angle_error=theta[list(pb.key_pose)] - motion.theta,
        tau_error=tau_played - motion.tau,
        tau_played=tau_played,
        move_deg=moves,
        poses=poses,
        playback=pb,
    )
    return played, report
