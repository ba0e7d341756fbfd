"""Channel mapping: the model's joints onto the 24 RCB-1 channels, with sign, offset and home.

A joint angle q relates to its servo position (khr1.md §1.2, models/khr1/khr1.toml) by

.. math::
    s = h_c + \\sigma (q - q_{home}), \\qquad h_c = o + \\sigma q_{home} + t_c

where o is the table's ``offset_deg``, σ its ``sign``, q_home its ``home_deg``, h_c the home
servo position of channel c and t_c the channel's trim: 0 for the factory home, the difference
between a user's trimmed home and the factory home otherwise, within the board's −20…+19°.

A home file (TOML) gives a robot's own home, as measured on it (0xFA "get home"), either as
``home_servo_deg = [24 whole degrees]`` (channels 1…24, any value on unused channels) or as
``trim_deg = [24 whole degrees]`` relative to the factory home; if both are given they must agree.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, cast

import numpy as np

from engine.errors import FormatError

if TYPE_CHECKING:
    from engine.formats.khr1.aliases import RobotLike
    from engine.robot import RobotDescription


N_CHANNELS = 24  # two RCB-1 boards (khr1.md §1.1)
CHANNELS_PER_BOARD = 12
TRIM_MIN_DEG, TRIM_MAX_DEG = -20, 19  # RCB-1 trim range (khr1.md §4)
SERVO_MIN_DEG, SERVO_MAX_DEG = 0, 180  # RCB-1 positions, whole degrees (khr1.md §2)


@dataclass(frozen=True)
class ChannelMap:
    """Joint ↔ channel table of one robot variant with one home.

    Attributes:
        robot: variant name, e.g. ``khr1``.
        joints: joint names (J,) in model order.
        channels: 1-based RCB channel of each joint (J,).
        signs: servo direction of each joint (J,), ±1.
        home_deg: model angle of the home pose per joint (J,) [deg].
        home_servo_deg: home servo position per channel (24,) [deg]; NaN on unused channels.
        trim_deg: per-channel trim (24,) [deg] of this home against the factory home.
        limits_deg: the model's joint range (J, 2) [deg], lower and upper.
    """

    robot: str
    joints: tuple[str, ...]
    channels: tuple[int, ...]
    signs: tuple[int, ...]
    home_deg: tuple[float, ...]
    home_servo_deg: tuple[float, ...]
    trim_deg: tuple[int, ...]
    limits_deg: tuple[tuple[float, float], ...] = ()

    def __post_init__(self) -> None:
        n = len(self.joints)
        if not (len(self.channels) == len(self.signs) == len(self.home_deg) == n):
            raise FormatError(
                "channel map: joints, channels, signs and home must have one entry each"
            )
        if len(self.home_servo_deg) != N_CHANNELS or len(self.trim_deg) != N_CHANNELS:
            raise FormatError(f"channel map: home and trim need {N_CHANNELS} channels")

    @property
    def n_joints(self) -> int:
        """J, the number of mapped joints."""
        return len(self.joints)

    @property
    def used(self) -> np.ndarray:
        """Mask (24,) of the channels that drive a joint."""
        m = np.zeros(N_CHANNELS, dtype=bool)
        m[np.array(self.channels) - 1] = True
        return m

    @property
    def columns(self) -> np.ndarray:
        """0-based channel index of each joint (J,)."""
        return np.array(self.channels, dtype=int) - 1

    def joint_of_channel(self, channel: int) -> str | None:
        """The joint on 1-based ``channel``, or None where the channel is unused."""
        return self.joints[self.channels.index(channel)] if channel in self.channels else None

    def to_servo(self, theta: np.ndarray) -> np.ndarray:
        """Servo positions (N, 24) [deg], NaN on unused channels, of joint angles (N, J) [rad]."""
        theta = np.atleast_2d(np.asarray(theta, dtype=float))
        if theta.shape[1] != self.n_joints:
            raise FormatError(
                f"expected {self.n_joints} joint angles per pose, got {theta.shape[1]}"
            )
        out = np.full((theta.shape[0], N_CHANNELS), np.nan)
        cols = self.columns
        sign = np.array(self.signs, dtype=float)
        out[:, cols] = np.array(self.home_servo_deg)[cols] + sign * (
            np.degrees(theta) - np.array(self.home_deg)
        )
        return out

    def from_servo(self, servo: np.ndarray) -> np.ndarray:
        """Joint angles (N, J) [rad] of servo positions (N, 24) [deg] (unused channels ignored)."""
        servo = np.atleast_2d(np.asarray(servo, dtype=float))
        if servo.shape[1] != N_CHANNELS:
            raise FormatError(
                f"expected {N_CHANNELS} channel values per pose, got {servo.shape[1]}"
            )
        cols = self.columns
        sign = np.array(self.signs, dtype=float)
        rel = servo[:, cols] - np.array(self.home_servo_deg)[cols]
        return np.radians(np.array(self.home_deg) + sign * rel)

    def with_home(self, home_servo_deg: np.ndarray, source: str = "home") -> ChannelMap:
        """This map with a user's home (24,) [whole deg]; trims are checked against −20…+19°."""
        home = np.asarray(home_servo_deg, dtype=float).reshape(-1)
        if home.shape[0] != N_CHANNELS:
            raise FormatError(
                f"{source}: home needs {N_CHANNELS} channel values, got {home.shape[0]}"
            )
        factory = np.array(self.home_servo_deg) - np.array(self.trim_deg)
        trims = [0] * N_CHANNELS
        new_home = list(self.home_servo_deg)
        for c in np.flatnonzero(self.used):
            v, where = float(home[c]), f"{source}: channel {c + 1} ({self.joint_of_channel(c + 1)})"
            if not math.isfinite(v) or v != round(v):
                raise FormatError(f"{where}: home {v:g} is not a whole degree")
            t = int(v - factory[c])
            if not TRIM_MIN_DEG <= t <= TRIM_MAX_DEG:
                raise FormatError(
                    f"{where}: home {v:g}° is {t:+d}° from the factory home {factory[c]:g}°, "
                    f"outside the board's trim range {TRIM_MIN_DEG}…{TRIM_MAX_DEG:+d}°"
                )
            if not SERVO_MIN_DEG <= v <= SERVO_MAX_DEG:
                raise FormatError(
                    f"{where}: home {v:g}° is outside {SERVO_MIN_DEG}…{SERVO_MAX_DEG}°"
                )
            trims[c], new_home[c] = t, float(v)
        return replace(self, home_servo_deg=tuple(new_home), trim_deg=tuple(trims))


def channel_map(robot: RobotLike, home: str | Path | None = None) -> ChannelMap:
    """The channel map of ``robot`` (a Robot or RobotDescription), with an optional home file."""
    desc = cast("RobotDescription", getattr(robot, "description", robot))
    joints = desc.joints
    if not desc.has_channel_map:
        raise FormatError(
            f"{desc.name}: the robot has no channel map ({desc.source} gives its joints no "
            "`channel`): board formats need one; add `channel = 1…24` to every joint there "
            "(`enhance` and `jobs submit` run without one with --no-export-aware)"
        )
    home_servo = [math.nan] * N_CHANNELS
    for j in joints:
        home_servo[j.channel - 1] = float(j.home_servo_deg)
    cmap = ChannelMap(
        robot=desc.name,
        joints=tuple(j.name for j in joints),
        channels=tuple(j.channel for j in joints),
        signs=tuple(int(j.sign) for j in joints),
        home_deg=tuple(float(j.home_deg) for j in joints),
        home_servo_deg=tuple(home_servo),
        trim_deg=(0,) * N_CHANNELS,
        limits_deg=tuple((float(j.limits_deg[0]), float(j.limits_deg[1])) for j in joints),
    )
    return cmap if home is None else load_home(home, cmap)


def load_home(path: str | Path, cmap: ChannelMap) -> ChannelMap:
    """``cmap`` with the home of the TOML home file at ``path`` (see the module docstring)."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise FormatError(f"{path}: home file not found") from None
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as e:
        raise FormatError(f"{path}: not a readable TOML home file: {e}") from None
    unknown = set(data) - {"home_servo_deg", "trim_deg", "robot", "note"}
    if unknown or not ({"home_servo_deg", "trim_deg"} & set(data)):
        raise FormatError(
            f"{path}: a home file has 'home_servo_deg' and/or 'trim_deg' (24 values each)"
            + (f"; unknown keys {sorted(unknown)}" if unknown else "")
        )
    factory = np.array(cmap.home_servo_deg) - np.array(cmap.trim_deg)
    homes = []
    if "home_servo_deg" in data:
        homes.append(_vector(data["home_servo_deg"], path, "home_servo_deg"))
    if "trim_deg" in data:
        trim = _vector(data["trim_deg"], path, "trim_deg")
        homes.append(np.where(cmap.used, factory + trim, np.nan))
    if len(homes) == 2:
        bad = np.flatnonzero(cmap.used & (homes[0] != homes[1]))
        if bad.size:
            c = int(bad[0])
            raise FormatError(
                f"{path}: channel {c + 1}: home_servo_deg {homes[0][c]:g} disagrees with factory "
                f"home {factory[c]:g} + trim_deg"
            )
    return cmap.with_home(homes[0], source=str(path))


def _vector(value, path: Path, key: str) -> np.ndarray:
    if not isinstance(value, list) or len(value) != N_CHANNELS:
        raise FormatError(f"{path}: {key} must be a list of {N_CHANNELS} numbers (channels 1…24)")
    for i, v in enumerate(value):
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise FormatError(f"{path}: {key}[{i}] (channel {i + 1}): not a number: {v!r}")
    return np.array(value, dtype=float)
