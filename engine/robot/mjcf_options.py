"""The MJCF pieces of the model options: each servo's law, gear play, dead band, punch, soles.

Everything here is MuJoCo-native (no callback, no plugin), so it runs inside the batched,
GIL-free rollouts unchanged:

- **servo law** per joint: ``clamp(kp·e, ±τ_s) − b·θ̇`` with e = target − θ_motor; ``kp`` scales
  with the ICS stretch, τ_s and the no-load speed with the ICS speed (speed/127 of the drive
  voltage; b = τ_s/ω_0 does not change with it).
- **backlash** w: a second hinge on the same axis in the same body (the output), free within
  ±w/2, with stiff end stops; the servo's actuator, damping, armature and gear friction stay on
  the motor-side hinge, so the output swings freely in the play.
- **dead band** d: exact torque law ``kp·dz(e, d)`` as two affine actuators with force clamps,
  ``clamp(kp·e, ±(τ_s + kp·d)) − clamp(kp·e, ±kp·d)``: zero inside ±d, kp·(|e| − d) outside,
  τ_s at most.
- **punch** P: ``clamp(K·e, ±(P + K·d)) − clamp(K·e, ±K·d)`` with K = P / PUNCH_RAMP: a torque
  of P (reached within PUNCH_RAMP past the dead band) added outside the dead band.
- **soles**: ``box`` (today's box geom, MuJoCo's box–plane gives up to 4 contacts), ``corners``
  (4 small spheres at the sole corners, one contact each), ``point`` (the sole as a convex mesh
  against a box floor with multi-point convex collision off: one GJK/EPA contact per sole, as
  in the paper's SOLID/GJK model). The box stays as the fall detector's geometry (colliding
  with nothing).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from engine.robot.description import Box, JointSpec, RobotDescription

PUNCH_RAMP = math.radians(0.1)  # error past the dead band at which the punch is fully on [rad]
PLAY_SOLREF = (0.004, 1.0)  # end stops of the play hinge: time constant [s] (2 steps), damping
PLAY_SOLIMP = (0.99, 0.999, 0.001)  # stiff: under 0.01° of stop penetration at servo loads
CORNER_RADIUS = 0.002  # [m] the corner contact spheres
NO_FLOOR_CONTYPE = 2  # a robot box that collides with nothing (kept for fall detection)
FLOOR_BOX_HALF = (50.0, 50.0, 0.05)  # [m] the box floor of the point-contact model


@dataclass(frozen=True)
class ServoLaw:
    """One joint's servo in MuJoCo terms (SI units: N·m/rad, N·m, N·m·s/rad, kg·m², rad)."""

    kp: float
    stall: float
    damping: float
    armature: float
    frictionloss: float
    backlash: float
    deadband: float
    punch: float


def servo_law(desc: RobotDescription, joint: str) -> ServoLaw:
    """The effective servo of ``joint``: table values, per-joint values and ICS settings."""
    v = lambda key: float(desc.servo_value(joint, key))  # noqa: E731
    kp, stall, speed0 = v("kp"), v("stall_torque"), v("no_load_speed")
    stretch, speed = v("stretch"), v("speed")
    if stretch != desc.servo.stretch_ref:
        kp = kp * stretch / desc.servo.stretch_ref
    damping = stall / speed0
    if speed != 127.0:
        stall = stall * speed / 127.0
    return ServoLaw(
        kp=kp,
        stall=stall,
        damping=damping,
        armature=v("armature"),
        frictionloss=v("frictionloss"),
        backlash=math.radians(v("backlash_deg")),
        deadband=math.radians(v("deadband_deg")),
        punch=v("punch"),
    )


def extra_actuators(j: JointSpec, law: ServoLaw, fmt) -> list[str]:
    """The dead-band and punch actuators of joint ``j`` (all take the joint's target)."""
    ctrl = f'ctrlrange="{fmt(j.lower, j.upper)}"'
    out = []

    def affine(name: str, gain: float, limit: float) -> None:
        out.append(
            f'    <general name="{name}" joint="{j.name}" {ctrl} gainprm="{fmt(gain)}" '
            f'biastype="affine" biasprm="{fmt(0.0, -gain, 0.0)}" '
            f'forcerange="{fmt(-limit, limit)}"/>'
        )

    if law.deadband > 0:
        affine(f"{j.name}_deadband", -law.kp, law.kp * law.deadband)
    if law.punch > 0:
        k = law.punch / PUNCH_RAMP
        affine(f"{j.name}_punch", k, law.punch + k * law.deadband)
        if law.deadband > 0:
            affine(f"{j.name}_punch_band", -k, k * law.deadband)
    return out


def play_joint(j: JointSpec, law: ServoLaw, fmt) -> str | None:
    """The play hinge of joint ``j`` (None without backlash)."""
    if law.backlash <= 0:
        return None
    h = law.backlash / 2
    return (
        f'<joint name="{j.name}_play" axis="{fmt(*j.axis)}" range="{fmt(-h, h)}" damping="0" '
        f'armature="0" frictionloss="0" solreflimit="{fmt(*PLAY_SOLREF)}" '
        f'solimplimit="{fmt(*PLAY_SOLIMP)}"/>'
    )


def sole_geoms(seg: str, box: Box, mode: str, fmt) -> list[str]:
    """The contact geoms of the sole box ``box`` of foot ``seg`` for contact ``mode``."""
    cx, cy, cz = box.centre
    hx, hy, hz = (s / 2 for s in box.size)
    common = 'contype="1" conaffinity="0" mass="0"'
    if mode == "corners":
        r = CORNER_RADIUS
        return [
            f'<geom name="{seg}_corner{k}" type="sphere" size="{fmt(r)}" '
            f'pos="{fmt(cx + sx * (hx - r), cy + sy * (hy - r), cz - hz + r)}" {common}/>'
            for k, (sx, sy) in enumerate(((-1, -1), (1, -1), (1, 1), (-1, 1)))
        ]
    return [f'<geom name="{seg}_sole" type="mesh" mesh="{seg}_sole" {common}/>']


def sole_mesh(seg: str, box: Box, fmt) -> str:
    """The convex mesh asset of foot ``seg``'s sole box (point contact)."""
    cx, cy, cz = box.centre
    hx, hy, hz = (s / 2 for s in box.size)
    v = [
        (cx + sx * hx, cy + sy * hy, cz + sz * hz)
        for sx in (-1, 1)
        for sy in (-1, 1)
        for sz in (-1, 1)
    ]
    return f'    <mesh name="{seg}_sole" vertex="{fmt(*[c for p in v for c in p])}"/>'


def foot_segments(desc: RobotDescription) -> set[str]:
    """The segments that carry a sole frame."""
    return {f.segment for f in desc.frames if f.name.endswith("_sole")}
