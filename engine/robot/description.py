"""The robot description: one robot's parameter table, parsed, validated, resolved per variant.

A description is the single source of truth from which the MJCF (MuJoCo) and the URDF
(Pinocchio/placo) are generated. Units: metres, kilograms, radians (``*_deg`` fields are degrees).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from engine.budgets import DEFAULT_LIMITS, RobotLimits
from engine.errors import ModelError

SCHEMA_VERSION = 1


@dataclass(frozen=True)
class Param:
    """One servo parameter with its unit and provenance."""

    value: Any
    unit: str
    assumed: bool
    source: str
    uncertainty: tuple[float, float] | None = None  # the span the real value lies in


@dataclass(frozen=True)
class ServoSpec:
    """The servo model's parameters (method.md §3)."""

    name: str
    description: str
    params: dict[str, Param]
    stretch_ref: float = 60.0  # the table's ICS stretch, at which ``kp`` is given

    def value(self, key: str) -> Any:
        """The value of parameter ``key`` in its table unit (a number, or a pair for a range)."""
        return self.params[key].value

    @property
    def damping(self) -> float:
        """Back-EMF damping b = stall_torque / no_load_speed [N·m·s/rad]."""
        return self.value("stall_torque") / self.value("no_load_speed")


_FOUR = ((1, 1), (-1, 1), (-1, -1), (1, -1))  # the corner signs of Box.bottom_corners


@dataclass(frozen=True)
class Box:
    """A box of full extents ``size`` (3,) [m] centred at ``pos`` (3,) [m] in the frame of the
    table segment ``source``, whose origin sits at ``offset`` (3,) [m] in the owning segment's frame
    (non-zero only where a variant fused ``source`` into another segment)."""

    size: tuple[float, float, float]
    pos: tuple[float, float, float]
    source: str
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    mesh: Path | None = None  # a visual mesh (STL, segment frame [m]) in place of the box's own

    @property
    def centre(self) -> tuple[float, float, float]:
        """The box centre in the owning segment's frame [m]."""
        return _shift(self.pos, self.offset)

    def bottom_corners(self) -> tuple[tuple[float, float, float], ...]:
        """The four corners of the bottom face [m] in the owning segment's frame, counter-
        clockwise seen from above: (+x, +y), (−x, +y), (−x, −y), (+x, −y) (a sole's polygon)."""
        (cx, cy, cz), (hx, hy, hz) = self.centre, (v / 2.0 for v in self.size)
        return tuple((cx + sx * hx, cy + sy * hy, cz - hz) for sx, sy in _FOUR)


@dataclass(frozen=True)
class SegmentSpec:
    """A rigid segment: mass [kg], CoM (3,) [m] and inertia (3, 3) [kg·m²] about the CoM."""

    name: str
    mass: float
    com: tuple[float, float, float]
    inertia: tuple[tuple[float, float, float], ...]
    boxes: tuple[Box, ...]

    @property
    def own_box(self) -> Box:
        """The box of this table segment itself (not one fused into it): a foot's sole box."""
        box = next((b for b in self.boxes if b.source == self.name), None)
        if box is None:
            raise ModelError(f"segment {self.name!r} has no collision box of its own")
        return box


@dataclass(frozen=True)
class JointSpec:
    """A revolute servo joint; servo_deg = offset_deg + sign · q_deg."""

    name: str
    parent: str
    child: str
    pos: tuple[float, float, float]
    axis: tuple[float, float, float]
    channel: int  # 1…24 on the board; 0: the table has no channel map (an imported robot)
    sign: int
    offset_deg: float
    home_deg: float
    limits_deg: tuple[float, float]

    @property
    def lower(self) -> float:
        """Lower limit [rad]."""
        return math.radians(self.limits_deg[0])

    @property
    def upper(self) -> float:
        """Upper limit [rad]."""
        return math.radians(self.limits_deg[1])

    @property
    def home(self) -> float:
        """Home angle [rad]."""
        return math.radians(self.home_deg)

    @property
    def home_servo_deg(self) -> float:
        """The servo position of the home pose [deg]."""
        return self.offset_deg + self.sign * self.home_deg


@dataclass(frozen=True)
class FrameSpec:
    """A named frame rigidly attached to ``segment`` at ``pos`` (3,) [m]."""

    name: str
    segment: str
    pos: tuple[float, float, float]


@dataclass(frozen=True)
class SimulationSpec:
    """MuJoCo settings: timestep [s], integrator, friction cone, contact solref [s, 1]."""

    timestep: float
    integrator: str
    cone: str
    solref: tuple[float, float]


@dataclass(frozen=True)
class RobotDescription:
    """One variant of a robot, resolved; segments in fixed order (segment j+1 = joint j's child)."""

    name: str
    robot: str
    source: Path
    segments: tuple[SegmentSpec, ...]
    joints: tuple[JointSpec, ...]
    frames: tuple[FrameSpec, ...]
    servo: ServoSpec
    simulation: SimulationSpec
    limits: RobotLimits = DEFAULT_LIMITS
    floor: dict[str, Param] = field(default_factory=dict)
    foot: dict[str, Param] = field(default_factory=dict)
    joint_servo: dict[str, dict[str, Param]] = field(default_factory=dict)  # per-joint values
    overrides: tuple[Any, ...] = ()  # the engine.robot.options.Override values applied

    def servo_param(self, joint: str, key: str) -> Param:
        """The servo parameter ``key`` of ``joint``'s servo (its own value, else the servo's)."""
        own = self.joint_servo.get(joint, {})
        return own[key] if key in own else self.servo.params[key]

    def servo_value(self, joint: str, key: str) -> Any:
        """The value of servo parameter ``key`` for ``joint`` in its table unit."""
        return self.servo_param(joint, key).value

    def option(self, name: str) -> Param:
        """The all-joint value of option ``name`` (``servo.kp``, ``floor.friction``, …)."""
        group, key = name.split(".", 1)
        table = {"servo": self.servo.params, "floor": self.floor, "foot": self.foot}[group]
        return table[key]

    @property
    def floor_friction(self) -> tuple[float, float, float]:
        """MuJoCo geom friction (sliding [1], torsional [m], rolling [m]) of the sole–floor."""
        f = self.floor
        return tuple(  # type: ignore[return-value]
            float(f[k].value) for k in ("friction", "torsional_friction", "rolling_friction")
        )

    def segment(self, name: str) -> SegmentSpec:
        """The segment called ``name``."""
        for s in self.segments:
            if s.name == name:
                return s
        raise ModelError(f"{self.name}: no segment {name!r}; segments: {self.segment_names}")

    @property
    def segment_names(self) -> list[str]:
        """Segment names in the fixed order (trunk first)."""
        return [s.name for s in self.segments]

    @property
    def joint_names(self) -> list[str]:
        """Joint names in the fixed order."""
        return [j.name for j in self.joints]

    @property
    def has_channel_map(self) -> bool:
        """Whether every joint has a board channel (board formats need it)."""
        return all(j.channel > 0 for j in self.joints)


def _shift(v: tuple[float, ...], d: tuple[float, ...]) -> tuple[float, float, float]:
    return tuple(float(a + b) for a, b in zip(v, d, strict=True))  # type: ignore[return-value]
