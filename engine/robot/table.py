"""Parses a robot description table (TOML) into validated specs; errors name file and field."""

from __future__ import annotations

import math
import tomllib
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from engine.budgets import DEFAULT_LIMITS, RobotLimits
from engine.errors import ModelError
from engine.robot.description import (
    SCHEMA_VERSION,
    Box,
    FrameSpec,
    JointSpec,
    Param,
    RobotDescription,
    SegmentSpec,
    ServoSpec,
    SimulationSpec,
    _shift,
)
from engine.robot.table_options import parse_contact, parse_servo_options

N_CHANNELS = 24  # two RCB-1 boards of 12 channels (khr1.md §1.1)
SERVO_PARAMS = ("no_load_speed", "stall_torque", "kp", "armature", "frictionloss", "range_deg")
REQUIRED_SERVO = SERVO_PARAMS[:-1]


def list_variants(path: Path) -> tuple[list[str], str]:
    """The variant names a description file declares, and its default variant."""
    table = _read_toml(path)
    robot = _get(table, "robot", dict, path)
    variants = _get(robot, "variants", list, path, "robot.variants")
    default = _get(robot, "default_variant", str, path, "robot.default_variant")
    return [str(v) for v in variants], default


def load_description(path: str | Path, variant: str | None = None) -> RobotDescription:
    """Parse, validate and resolve one variant of the description table at ``path``."""
    path = Path(path)
    table = _read_toml(path)
    ctx = _Ctx(path)
    schema = ctx.get(table, "schema", int, "schema")
    if schema > SCHEMA_VERSION:
        ctx.fail(
            "schema", f"version {schema} is newer than this gaitstudio reads ({SCHEMA_VERSION})"
        )
    robot = ctx.get(table, "robot", dict, "robot")
    variants = [str(v) for v in ctx.get(robot, "variants", list, "robot.variants")]
    variant = variant or str(ctx.get(robot, "default_variant", str, "robot.default_variant"))
    if variant not in variants:
        ctx.fail("robot.variants", f"unknown variant {variant!r}; variants: {variants}")
    servo = _parse_servo(ctx, table)
    sim = _parse_simulation(ctx, table)
    floor, foot = parse_contact(ctx, table)
    segments = {s.name: s for s in _parse_segments(ctx, table)}
    frames = _parse_frames(ctx, table, segments)
    joints = _parse_joints(ctx, table, segments, servo, variants)
    kept = [j for j, vs in joints if variant in vs]
    dropped = [j for j, vs in joints if variant not in vs]
    for j in reversed(dropped):  # children first, so every parent still exists when fused
        kept, frames = _fuse(segments, j, kept, frames)
    order = ["trunk"] + [j.child for j in kept]
    _check_tree(ctx, order, kept, segments)
    return RobotDescription(
        name=variant,
        robot=ctx.get(robot, "name", str, "robot.name"),
        source=path,
        segments=tuple(segments[n] for n in order),
        joints=tuple(kept),
        frames=tuple(frames),
        servo=servo,
        simulation=sim,
        limits=_parse_limits(ctx, table),
        floor=floor,
        foot=foot,
    )


# --- parsing ----------------------------------------------------------------------------------


class _Ctx:
    """Error context: every failure names the file and the field."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def fail(self, field: str, msg: str) -> None:
        raise ModelError(f"{self.path}: {field}: {msg}")

    def get(self, table: dict, key: str, kind: type, field: str, default: Any = ...) -> Any:
        if key not in table:
            if default is not ...:
                return default
            self.fail(field, "missing")
        value = table[key]
        if kind is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if not isinstance(value, kind) or (kind is int and isinstance(value, bool)):
            self.fail(field, f"expected {kind.__name__}, got {value!r}")
        if kind is float and not math.isfinite(value):
            self.fail(field, f"not a finite number: {value!r}")
        return value

    def vec(self, table: dict, key: str, n: int, field: str, default: Any = ...) -> tuple:
        value = self.get(table, key, list, field, default)
        if value is default:
            return value
        if len(value) != n or not all(
            isinstance(v, int | float) and not isinstance(v, bool) for v in value
        ):
            self.fail(field, f"expected {n} numbers, got {value!r}")
        if not all(math.isfinite(v) for v in value):
            self.fail(field, f"not finite: {value!r}")
        return tuple(float(v) for v in value)


def _read_toml(path: Path) -> dict:
    if not path.is_file():
        raise ModelError(f"{path}: description file not found")
    try:
        with path.open("rb") as f:
            return tomllib.load(f)
    except tomllib.TOMLDecodeError as e:
        raise ModelError(f"{path}: malformed table: {e}") from e


def _get(table: dict, key: str, kind: type, path: Path, field: str | None = None) -> Any:
    return _Ctx(path).get(table, key, kind, field or key)


def _parse_servo(ctx: _Ctx, table: dict) -> ServoSpec:
    servos = ctx.get(table, "servos", dict, "servos")
    if len(servos) != 1:
        ctx.fail("servos", f"expected exactly one servo table, got {list(servos)}")
    ((name, body),) = servos.items()
    for key in REQUIRED_SERVO:
        p = ctx.get(body, key, dict, f"servos.{name}.{key}")
        value = ctx.get(p, "value", float, f"servos.{name}.{key}.value")
        if value < 0 or (key in ("no_load_speed", "stall_torque", "kp") and value == 0):
            ctx.fail(f"servos.{name}.{key}.value", f"must be positive, got {value}")
    params = parse_servo_options(ctx, body, name, REQUIRED_SERVO)
    field = f"servos.{name}.range_deg"
    p = ctx.get(body, "range_deg", dict, field)
    params["range_deg"] = Param(
        value=ctx.vec(p, "value", 2, field + ".value"),
        unit=ctx.get(p, "unit", str, field + ".unit"),
        assumed=ctx.get(p, "assumed", bool, field + ".assumed"),
        source=ctx.get(p, "source", str, field + ".source"),
    )
    desc = ctx.get(body, "description", str, f"servos.{name}.description")
    return ServoSpec(name, desc, params, stretch_ref=float(params["stretch"].value))


def _parse_simulation(ctx: _Ctx, table: dict) -> SimulationSpec:
    s = ctx.get(table, "simulation", dict, "simulation")
    dt = ctx.get(s, "timestep", float, "simulation.timestep")
    if not 0 < dt <= 0.01:
        ctx.fail("simulation.timestep", f"must be in (0, 0.01] s, got {dt}")
    return SimulationSpec(
        timestep=dt,
        integrator=ctx.get(s, "integrator", str, "simulation.integrator"),
        cone=ctx.get(s, "cone", str, "simulation.cone"),
        solref=ctx.vec(s, "solref", 2, "simulation.solref"),
    )


def _parse_limits(ctx: _Ctx, table: dict) -> RobotLimits:
    """The ``[limits]`` table (engine/budgets.py); gaitstudio's defaults where it is absent."""
    if "limits" not in table:
        return DEFAULT_LIMITS
    lim = ctx.get(table, "limits", dict, "limits")
    unknown = sorted(set(lim) - {"tau_max_s", "duration_max_s", "keyframes_max", "source"})
    if unknown:
        ctx.fail("limits", f"unknown key(s) {unknown}")
    tau = ctx.get(lim, "tau_max_s", float, "limits.tau_max_s", DEFAULT_LIMITS.tau_max_s)
    dur = ctx.get(
        lim, "duration_max_s", float, "limits.duration_max_s", DEFAULT_LIMITS.duration_max_s
    )
    keys = ctx.get(lim, "keyframes_max", int, "limits.keyframes_max", DEFAULT_LIMITS.keyframes_max)
    for field, value, high in (
        ("tau_max_s", tau, 3600.0),
        ("duration_max_s", dur, 3600.0),
        ("keyframes_max", keys, 100_000),
    ):
        if not 0 < value <= high:
            ctx.fail(f"limits.{field}", f"must be in (0, {high:g}], got {value!r}")
    if keys < 2:
        ctx.fail("limits.keyframes_max", f"a motion has at least 2 keyframes, got {keys}")
    source = ctx.get(lim, "source", str, "limits.source", f"{ctx.path} [limits]")
    return RobotLimits(tau, dur, keys, source)


def _box_inertia(mass: float, size: tuple[float, ...]) -> np.ndarray:
    a, b, c = size
    return np.diag([b * b + c * c, a * a + c * c, a * a + b * b]) * mass / 12.0


def _parse_segments(ctx: _Ctx, table: dict) -> list[SegmentSpec]:
    out = []
    for i, s in enumerate(ctx.get(table, "segments", list, "segments")):
        name = ctx.get(s, "name", str, f"segments[{i}].name")
        f = f"segments[{i}] ({name})"
        mass = ctx.get(s, "mass", float, f + ".mass")
        if mass <= 0:
            ctx.fail(f + ".mass", f"must be positive, got {mass}")
        shape = ctx.get(s, "shape", dict, f + ".shape")
        size = ctx.vec(shape, "size", 3, f + ".shape.size")
        if min(size) <= 0:
            ctx.fail(f + ".shape.size", f"extents must be positive, got {size}")
        pos = ctx.vec(shape, "pos", 3, f + ".shape.pos")
        com = ctx.vec(s, "com", 3, f + ".com", pos)
        if any(o.name == name for o in out):
            ctx.fail(f + ".name", f"duplicate segment name {name!r}")
        inertia = _box_inertia(mass, size)
        if "inertia" in s:  # [ixx, iyy, izz, ixy, ixz, iyz] about the CoM [kg·m²]
            xx, yy, zz, xy, xz, yz = ctx.vec(s, "inertia", 6, f + ".inertia")
            inertia = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
            if np.linalg.eigvalsh(inertia).min() <= 0:
                ctx.fail(f + ".inertia", "must be positive definite")
        mesh = None
        if "visual" in s:  # a visual mesh (STL, segment frame) relative to the table
            mesh = ctx.path.parent / ctx.get(s, "visual", str, f + ".visual")
            if not mesh.is_file():
                ctx.fail(f + ".visual", f"mesh file {mesh} not found")
        box = Box(size, pos, source=name, mesh=mesh)
        out.append(SegmentSpec(name, mass, com, _tup33(inertia), (box,)))
    return out


def _parse_frames(ctx: _Ctx, table: dict, segments: dict) -> list[FrameSpec]:
    out = []
    for i, fr in enumerate(ctx.get(table, "frames", list, "frames", [])):
        name = ctx.get(fr, "name", str, f"frames[{i}].name")
        seg = ctx.get(fr, "segment", str, f"frames[{i}] ({name}).segment")
        if seg not in segments:
            ctx.fail(f"frames[{i}] ({name}).segment", f"unknown segment {seg!r}")
        out.append(FrameSpec(name, seg, ctx.vec(fr, "pos", 3, f"frames[{i}] ({name}).pos")))
    return out


def _parse_joints(
    ctx: _Ctx, table: dict, segments: dict, servo: ServoSpec, variants: list[str]
) -> list[tuple[JointSpec, list[str]]]:
    out: list[tuple[JointSpec, list[str]]] = []
    lo_servo, hi_servo = servo.value("range_deg")
    for i, j in enumerate(ctx.get(table, "joints", list, "joints")):
        name = ctx.get(j, "name", str, f"joints[{i}].name")
        f = f"joints[{i}] ({name})"
        parent = ctx.get(j, "parent", str, f + ".parent")
        child = ctx.get(j, "child", str, f + ".child")
        for key, seg in (("parent", parent), ("child", child)):
            if seg not in segments:
                ctx.fail(f"{f}.{key}", f"unknown segment {seg!r}; segments: {list(segments)}")
        if name in segments:
            ctx.fail(f + ".name", "a joint may not share a segment's name (placo frame lookups)")
        axis = np.array(ctx.vec(j, "axis", 3, f + ".axis"))
        if abs(np.linalg.norm(axis) - 1.0) > 1e-9:
            ctx.fail(f + ".axis", f"must be a unit vector, got {tuple(axis)}")
        channel = ctx.get(j, "channel", int, f + ".channel", 0)  # 0: no channel map
        if channel != 0 and not 1 <= channel <= N_CHANNELS:
            ctx.fail(f + ".channel", f"must be 1…{N_CHANNELS}, got {channel}")
        sign = ctx.get(j, "sign", int, f + ".sign")
        if sign not in (-1, 1):
            ctx.fail(f + ".sign", f"must be +1 or -1, got {sign}")
        if "limits_deg" not in j:
            ctx.fail(f + ".limits_deg", "missing: every joint needs limits")
        lo, hi = ctx.vec(j, "limits_deg", 2, f + ".limits_deg")
        if not lo < hi:
            ctx.fail(f + ".limits_deg", f"lower {lo} must be below upper {hi}")
        offset = ctx.get(j, "offset_deg", float, f + ".offset_deg")
        servo_lim = sorted((offset + sign * lo, offset + sign * hi))
        if servo_lim[0] < lo_servo - 1e-9 or servo_lim[1] > hi_servo + 1e-9:
            ctx.fail(
                f + ".limits_deg",
                f"[{lo}, {hi}]° maps to servo [{servo_lim[0]}, {servo_lim[1]}]°, "
                f"outside the servo's range [{lo_servo}, {hi_servo}]°",
            )
        home = ctx.get(j, "home_deg", float, f + ".home_deg")
        if not lo <= home <= hi:
            ctx.fail(f + ".home_deg", f"{home}° is outside the limits [{lo}, {hi}]°")
        vs = [str(v) for v in ctx.get(j, "variants", list, f + ".variants", variants)]
        for v in vs:
            if v not in variants:
                ctx.fail(f + ".variants", f"unknown variant {v!r}; variants: {variants}")
        for other, ovs in out:
            if other.name == name:
                ctx.fail(f + ".name", f"duplicate joint name {name!r}")
            if channel and other.channel == channel and set(vs) & set(ovs):
                ctx.fail(f + ".channel", f"channel {channel} is already used by {other.name}")
            if other.child == child:
                ctx.fail(f + ".child", f"segment {child!r} already has parent joint {other.name}")
        spec = JointSpec(
            name,
            parent,
            child,
            ctx.vec(j, "pos", 3, f + ".pos"),
            tuple(axis),
            channel,
            sign,
            offset,
            home,
            (lo, hi),
        )
        out.append((spec, vs))
    return out


def _check_tree(ctx: _Ctx, order: list[str], joints: list[JointSpec], segments: dict) -> None:
    children: dict[str, list[str]] = {}
    for j in joints:
        children.setdefault(j.parent, []).append(j.child)

    def preorder(seg: str) -> list[str]:
        return [seg] + [s for c in children.get(seg, []) for s in preorder(c)]

    if preorder("trunk") != order:
        ctx.fail("joints", "joints must be listed depth-first from the trunk (MuJoCo's order)")
    seen = {"trunk"}
    for j in joints:
        if j.parent not in seen:
            ctx.fail(f"joints ({j.name}).parent", f"{j.parent!r} is not attached before this joint")
        seen.add(j.child)
    missing = [n for n in segments if n not in seen]
    if missing:
        ctx.fail("segments", f"segments not attached to the tree: {missing}")
    for required in ("trunk", "left_foot", "right_foot"):
        if required not in seen:
            ctx.fail("segments", f"placo's humanoid helper needs a segment named {required!r}")


# --- variant resolution -----------------------------------------------------------------------


def _tup33(m: np.ndarray) -> tuple[tuple[float, float, float], ...]:
    return tuple((float(r[0]), float(r[1]), float(r[2])) for r in m)


def _fuse(
    segments: dict[str, SegmentSpec],
    joint: JointSpec,
    joints: list[JointSpec],
    frames: list[FrameSpec],
) -> tuple[list[JointSpec], list[FrameSpec]]:
    """Fuse ``joint``'s child into its parent (a fixed joint at q = 0): mass, CoM, inertia."""
    parent, child = segments[joint.parent], segments.pop(joint.child)
    d = np.array(joint.pos)
    m = parent.mass + child.mass
    c1, c2 = np.array(parent.com), np.array(child.com) + d
    com = (parent.mass * c1 + child.mass * c2) / m
    inertia = np.zeros((3, 3))
    for mass, c, I in ((parent.mass, c1, parent.inertia), (child.mass, c2, child.inertia)):
        r = c - com
        inertia += np.array(I) + mass * (r @ r * np.eye(3) - np.outer(r, r))
    boxes = parent.boxes + tuple(
        replace(b, offset=_shift(b.offset, joint.pos)) for b in child.boxes
    )
    segments[parent.name] = SegmentSpec(
        parent.name, m, (float(com[0]), float(com[1]), float(com[2])), _tup33(inertia), boxes
    )
    joints = [
        replace(j, parent=parent.name, pos=_shift(j.pos, joint.pos))
        if j.parent == child.name
        else j
        for j in joints
    ]
    frames = [
        replace(f, segment=parent.name, pos=_shift(f.pos, joint.pos))
        if f.segment == child.name
        else f
        for f in frames
    ]
    return joints, frames
