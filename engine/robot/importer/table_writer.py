"""Writes the description table (TOML, the KHR-1's form) of an imported robot, and its visual
meshes (one STL per segment, in the segment's frame)."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import numpy as np
import trimesh

from engine.robot.importer.infer import Feet, Segment
from engine.robot.importer.source import SourceModel
from engine.robot.options import OPTIONS

GRAVITY = 9.81  # m/s²
MIN_MASS_KG = 1e-3  # a massless moving body gets this (MuJoCo needs mass on every moving body)
# The KHR-1's servo ratios (models/khr1/khr1.toml) scale the defaults of a model without servos.
KP_PER_STALL = 15.0  # kp / stall torque [1/rad]
DEFAULT_NO_LOAD_SPEED = 7.48  # rad/s
DEFAULT_ARMATURE = 0.0005  # kg·m²


@dataclass(frozen=True)
class ServoOverrides:
    """Servo values the user gives by flag (None: inferred or assumed)."""

    kp: float | None = None  # N·m/rad
    stall_torque: float | None = None  # N·m
    no_load_speed: float | None = None  # rad/s


def _q(v: object) -> str:
    """A TOML value: strings quoted (JSON escapes are TOML's), floats exact (repr)."""
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float | np.floating):
        x = float(v)
        return repr(0.0 if x == 0 else x)
    if isinstance(v, int | np.integer):
        return str(int(v))
    if isinstance(v, list | tuple | np.ndarray):
        return "[" + ", ".join(_q(x) for x in v) + "]"
    raise TypeError(type(v))


def _r(v) -> np.ndarray:
    """A position or pose vector rounded to 1e-12 (below any FK tolerance; drops float noise)."""
    return np.round(np.asarray(v, dtype=float), 12) + 0.0


def _param(value, unit: str, assumed: bool, source: str, span=None) -> str:
    extra = f", uncertainty = {_q(span)}" if span is not None else ""
    return (
        f"{{ value = {_q(value)}, unit = {_q(unit)}, assumed = {_q(assumed)}, "
        f"source = {_q(source)}{extra} }}"
    )


def servo_class(
    src: SourceModel, segs: list[Segment], mass: float, hip_height: float, given: ServoOverrides
) -> dict[str, tuple[float, bool, str]]:
    """The servo parameters (value, assumed, source): the source's actuators and joints where
    they give them (the median over joints), the user's flags, else scaled defaults."""
    found: dict[str, list[float]] = {}
    for s in segs[1:]:
        for k, v in s.servo_joint.servo.items():
            if v > 0 or k in ("armature", "frictionloss"):
                found.setdefault(k, []).append(v)
    where = src.path.name

    def median(key: str) -> tuple[float, str] | None:
        vs = found.get(key)
        if not vs or (key not in ("armature", "frictionloss") and max(vs) <= 0):
            return None
        spread = f", {min(vs):g}…{max(vs):g} over joints" if min(vs) != max(vs) else ""
        return float(np.median(vs)), f"median over {len(vs)} joints of {where}{spread}"

    out: dict[str, tuple[float, bool, str]] = {}
    stall = median("stall_torque")
    if given.stall_torque is not None:
        out["stall_torque"] = (given.stall_torque, False, "given by --stall-torque")
    elif stall:
        out["stall_torque"] = (stall[0], False, "actuator force range: " + stall[1])
    else:
        v = round(max(0.3, 0.5 * mass * GRAVITY * hip_height), 3)
        out["stall_torque"] = (v, True, "assumed: half the robot's weight × hip height (N·m)")
    tau = out["stall_torque"][0]
    kp = median("kp")
    if given.kp is not None:
        out["kp"] = (given.kp, False, "given by --kp")
    elif kp:
        out["kp"] = (kp[0], False, "position actuator gain: " + kp[1])
    else:
        out["kp"] = (
            KP_PER_STALL * tau,
            True,
            f"assumed: {KP_PER_STALL:g} × stall torque (the KHR-1's ratio)",
        )
    damping = median("damping")
    if given.no_load_speed is not None:
        out["no_load_speed"] = (given.no_load_speed, False, "given by --no-load-speed")
    elif damping and damping[0] > 0:
        out["no_load_speed"] = (
            tau / damping[0],
            False,
            "stall torque / joint damping: " + damping[1],
        )
    else:
        out["no_load_speed"] = (DEFAULT_NO_LOAD_SPEED, True, "assumed: the KHR-1's servo speed")
    for key, default in (("armature", DEFAULT_ARMATURE), ("frictionloss", 0.01 * tau)):
        m = median(key)
        out[key] = (m[0], False, "joint " + m[1]) if m else (default, True, "assumed (the KHR-1's)")
    for key, (value, _, source) in out.items():
        opt = OPTIONS[f"servo.{key}"]
        lo, hi = opt.bounds  # every servo option has both bounds
        if not (lo < value if opt.lo_open else lo <= value) or value > hi:
            src.fail(
                f"the servo model cannot drive these joints: servo {key} = {value:g} {opt.unit} "
                f"({source}) is outside the servo model's range {lo:g}…{hi:g} {opt.unit}"
            )
    return out


def table_text(
    src: SourceModel,
    name: str,
    segs: list[Segment],
    fitted: list,
    feet: Feet,
    servo: dict[str, tuple[float, bool, str]],
    offsets: dict[int, tuple[int, np.ndarray]],
    visuals: dict[str, str],
    notes: list[str],
    sha256: str,
    mirror: list[tuple[str, str, int]],
) -> str:
    """The TOML description table of the imported robot."""
    spans = [math.degrees(s.joint_range[1] - s.joint_range[0]) for s in segs[1:]]
    servo_range = float(max(180.0, math.ceil(max(spans))))
    L = [
        f"# {name}: imported by `gaitstudio models import` from {src.path.name} "
        f"({src.kind.upper()}, sha256 {sha256[:16]}…).",
        "# Edit it, then `gaitstudio models generate` rewrites the MJCF/URDF beside it;",
        "# `assumed = true` marks what the source did not give (docs/robot-model.md).",
        "# Conventions as models/khr1/khr1.toml: metres, kilograms, degrees in keys ending _deg;",
        "# every segment frame is parallel to the trunk frame at zero joint angles.",
        "",
        "schema = 1",
        "",
        "[robot]",
        f"name = {_q(name)}",
        f"description = {_q(f'imported from {src.path.name}')}",
        f"variants = [{_q(name)}]",
        f"default_variant = {_q(name)}",
        "",
        "[simulation]",
        "timestep = 0.002",
        'integrator = "implicitfast"',
        'cone = "pyramidal"',
        "solref = [0.01, 1.0]",
        "",
        "[floor]",
        "friction = " + _param(1.0, "1", True, "assumed as the KHR-1's", [0.3, 1.2]),
        "torsional_friction = " + _param(0.005, "m", True, "MuJoCo's default", [0.0, 0.01]),
        "rolling_friction = " + _param(0.0001, "m", True, "MuJoCo's default", [0.0, 0.001]),
        "impratio = " + _param(1.0, "1", True, "MuJoCo's default", [1.0, 10.0]),
        "",
        "[foot]",
        "contact = " + _param("box", "", True, "the sole as one box"),
        "condim = " + _param(3, "", True, "MuJoCo's default: sliding friction only"),
        "",
        "[servos.imported]",
        f"description = {_q(f'servo class of {src.path.name}')}",
    ]
    units = {"no_load_speed": "rad/s", "stall_torque": "N·m", "kp": "N·m/rad",
             "armature": "kg·m²", "frictionloss": "N·m"}  # fmt: skip
    for key, (value, assumed, source) in servo.items():
        span = [value * 0.5, value * 1.5] if assumed and value > 0 else None
        L.append(f"{key} = " + _param(float(value), units[key], assumed, source, span))
    L.append(
        "range_deg = "
        + _param(
            [0.0, servo_range],
            "deg",
            True,
            "assumed: spans every joint's range (offset_deg centres it)",
        )
    )
    L += [
        "stretch = " + _param(60.0, "ICS", True, "the table's reference stretch"),
        "speed = " + _param(127.0, "ICS", True, "full drive voltage"),
        "",
    ]
    for k, s in enumerate(segs):
        lo, hi, assumed_box = fitted[k]
        mass = sum(src.bodies[b].mass for b in s.bodies)
        L += ["[[segments]]", f"name = {_q(s.name)}"]
        if mass < MIN_MASS_KG:
            L.append(f"mass = {_q(MIN_MASS_KG)}  # assumed: the source gives it no mass")
        else:
            com, inertia = _mass_properties(src, s)
            L += [f"mass = {_q(mass)}", f"com = {_q(_r(com))}"]
            if inertia is not None:
                L.append(f"inertia = {_q(inertia)}  # ixx iyy izz ixy ixz iyz about the CoM")
        note = "  # assumed: fitted to visual geometry (the source has no collision here)"
        L.append(
            f"shape = {{ size = {_q(_r(hi - lo))}, pos = {_q(_r((lo + hi) / 2))} }}"
            + (note if assumed_box else "")
        )
        if s.name in visuals:
            L.append(f"visual = {_q(visuals[s.name])}")
        L.append("")
    for frame, k, p in (
        ("left_sole", feet.left, feet.left_sole),
        ("right_sole", feet.right, feet.right_sole),
    ):
        L += [
            "[[frames]]",
            f"name = {_q(frame)}",
            f"segment = {_q(segs[k].name)}",
            f"pos = {_q(_r(p))}",
            "",
        ]
    for s in segs[1:]:
        lo, hi = (math.degrees(v) for v in s.joint_range)
        home = min(max(math.degrees(s.servo_joint.home), lo), hi)
        L += [
            "[[joints]]",
            f"name = {_q(s.joint_name)}",
            f"parent = {_q(segs[s.parent].name)}",
            f"child = {_q(s.name)}",
            f"pos = {_q(_r(s.origin - segs[s.parent].origin))}",
            f"axis = {_q(s.axis)}",
            "sign = 1",
            f"offset_deg = {_q(servo_range / 2 - (lo + hi) / 2)}",
            f"home_deg = {_q(home)}",
            f"limits_deg = {_q([lo, hi])}",
            "",
        ]
    L += [
        "# The mirror map (left joint = right joint, sign s: q_right = s·q_left mirrored;",
        "# engine/motion_edit.py builds it from the names and axes above; the importer checked it)",
        "[mirror]",
    ]
    L += [f"{_q(a)} = {{ partner = {_q(b)}, sign = {_q(s)} }}" for a, b, s in mirror]
    L += [
        "",
        "# The importer's record: where it came from, and each source body in its segment.",
        "[import]",
    ]
    L += [f"source = {_q(str(src.path))}", f"sha256 = {_q(sha256)}", f"notes = {_q(notes)}", ""]
    L += ["[import.joints]  # table joint = source joint"]
    L += [f"{_q(s.joint_name)} = {_q(s.servo_joint.name)}" for s in segs[1:]]
    L.append("")
    for b, (k, T) in sorted(offsets.items()):
        L += [
            "[[import.bodies]]",
            f"body = {_q(src.bodies[b].name)}",
            f"segment = {_q(segs[k].name)}",
            f"offset = {_q([list(r) for r in _r(T[:3])])}  # (3, 4) pose in the segment frame [m]",
            "",
        ]
    return "\n".join(L)


def _mass_properties(src: SourceModel, s: Segment) -> tuple[np.ndarray, list[float] | None]:
    """The segment's CoM (3,) [m] in its frame and its inertia [ixx, iyy, izz, ixy, ixz, iyz]
    [kg·m²] about it (None where it is not positive definite: the parser then uses the box's)."""
    origin = src.bodies[0].pose[:3, 3] + s.origin
    bodies = [src.bodies[b] for b in s.bodies]
    m = sum(b.mass for b in bodies)
    com = sum(b.mass * b.com for b in bodies) / m
    I = np.zeros((3, 3))
    for b in bodies:
        r = b.com - com
        I += b.inertia + b.mass * (r @ r * np.eye(3) - np.outer(r, r))
    if np.linalg.eigvalsh(I).min() <= 1e-12:
        return com - origin, None
    return com - origin, [I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]


def visual_meshes(src: SourceModel, segs: list[Segment]) -> dict[str, bytes]:
    """Each segment's visual geometry (else its collision geometry) as one binary STL in the
    segment frame [m], by segment name; segments with no geometry get none (their box is drawn)."""
    origin0 = src.bodies[0].pose[:3, 3]
    out = {}
    for s in segs:
        meshes = [m for b in s.bodies for m in src.bodies[b].visual]
        meshes = meshes or [m for b in s.bodies for m in src.bodies[b].collision]
        if meshes:
            mesh = trimesh.util.concatenate(meshes)
            mesh.apply_translation(-(origin0 + s.origin))
            # trimesh's stub marks file_obj required; it is optional (None: return the bytes)
            data = mesh.export(file_type="stl")  # pyright: ignore[reportCallIssue]
            assert isinstance(data, bytes)  # binary STL
            out[s.name] = data
    return out
