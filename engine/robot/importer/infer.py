"""From source bodies to table segments: one servo joint per segment, fused rigid bodies, sides
and names (left_/right_ pairs, checked as mirror images), the two feet and their sole frames.

Table conventions (models/khr1/khr1.toml): every segment frame sits on the axis point of the joint
that moves it and is parallel to the trunk frame at zero joint angles; the trunk frame is the
floating base's origin with the source's world (MJCF) or root-link (URDF) axes. A source body's
pose in its segment's frame is then the constant ``offset`` (4, 4), so
``T_world_body(q) = T_world_segment(q) @ offset`` for every configuration q.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np

from engine.errors import ModelError
from engine.motion_edit import M_SAGITTAL, MirrorMap
from engine.robot.importer.source import HINGE, ImportModelError, SourceJoint, SourceModel, pose

SIDE_TOL_M = 1e-6  # a segment origin within this of the mid-plane (y = 0) is on it
SNAP_TOL = 1e-6  # axes mirrored to within this are made exact mirror images
AXIS_DECIMALS = 12


@dataclass
class Segment:
    """A table segment being built: its source bodies (the moved one first), the joint moving it,
    its parent segment, origin (3,) [m] at zero angles in the trunk frame, name and side."""

    bodies: list[int]
    joint: SourceJoint | None
    parent: int
    origin: np.ndarray
    name: str = ""
    joint_name: str = ""
    side: str = ""
    axis: np.ndarray = field(default_factory=lambda: np.zeros(3))

    @property
    def servo_joint(self) -> SourceJoint:
        """The joint moving this segment (every segment but the trunk has one)."""
        if self.joint is None:
            raise ImportModelError(
                f"segment {self.name or self.bodies!r} has no joint moving it (only the trunk may)"
            )
        return self.joint

    @property
    def joint_range(self) -> tuple[float, float]:
        """The moving joint's range (lo, hi) [rad] (build_segments refuses unlimited joints)."""
        j = self.servo_joint
        if j.range is None:
            raise ImportModelError(f"joint {j.name!r} has no limits: a servo needs a range")
        return j.range


@dataclass(frozen=True)
class Feet:
    """The two foot segments' indices and their sole points (3,) [m] in the foot frames."""

    left: int
    right: int
    left_sole: np.ndarray
    right_sole: np.ndarray
    notes: tuple[str, ...]


def build_segments(src: SourceModel, trunk: str | None = None) -> list[Segment]:
    """The segments of ``src`` (trunk first, depth-first), refusing what the table cannot hold:
    no floating base, joints the servo model cannot drive, a trunk other than the base."""
    if not src.floating:
        src.fail(
            f"no floating base: the root body {src.bodies[0].name!r} is fixed to "
            f"{src.fixed_to or 'the world'}; a walking robot needs a free root "
            + ("(give it <freejoint/>)" if src.kind == "mjcf" else "(remove the link 'world')")
        )
    origin0 = src.bodies[0].pose[:3, 3]
    segs = [Segment([0], None, -1, np.zeros(3))]
    seg_of = [0]
    for i, body in enumerate(src.bodies[1:], start=1):
        moving = list(body.joints)
        if not moving:
            seg_of.append(seg_of[body.parent])
            segs[seg_of[body.parent]].bodies.append(i)
            continue
        if len(moving) > 1:
            src.fail(
                f"body {body.name!r} has {len(moving)} joints {[j.name for j in moving]}: the "
                "table gives each body one servo joint (split it into bodies of one hinge each)"
            )
        j = moving[0]
        _check_drivable(src, body.name, j)
        segs.append(Segment([i], j, seg_of[body.parent], j.anchor - origin0))
        seg_of.append(len(segs) - 1)
    if len(segs) == 1:
        src.fail("no joints: nothing for a servo to move")
    if trunk is not None:
        names = [src.bodies[b].name for b in segs[0].bodies]
        if trunk not in names:
            where = [s for s in segs if trunk in [src.bodies[b].name for b in s.bodies]]
            why = "no body has that name" if not where else "it moves against the floating base"
            src.fail(
                f"--trunk {trunk!r}: {why}; the trunk is the floating base {names[0]!r} or a "
                f"body fixed to it ({names[1:]})"
            )
    return segs


def _check_drivable(src: SourceModel, body: str, j: SourceJoint) -> None:
    """Refuse a joint one position servo cannot drive, naming it and why."""
    if j.kind != HINGE:
        src.fail(
            f"joint {j.name!r} (body {body!r}) is a {j.kind} joint: the servo model drives "
            "revolute (hinge) joints only"
        )
    if j.range is None:
        src.fail(
            f"joint {j.name!r} (body {body!r}) has no limits (unlimited/continuous): a servo "
            "turns through a finite range; give the joint a range"
        )
    if not j.range[0] < j.range[1]:
        src.fail(f"joint {j.name!r}: its range {list(j.range)} rad does not move")
    if j.coupled:
        src.fail(f"joint {j.name!r}: {j.coupled}; the servo model drives every joint on its own")
    if src.has_actuators and not j.actuated:
        src.fail(
            f"joint {j.name!r} (body {body!r}) has no actuator: the servo model drives every "
            "joint (a passive joint cannot be keyframed)"
        )


def offsets(src: SourceModel, segs: list[Segment]) -> dict[int, tuple[int, np.ndarray]]:
    """Each source body's segment and constant pose (4, 4) [m] in that segment's frame."""
    origin0 = src.bodies[0].pose[:3, 3]
    out = {}
    for k, s in enumerate(segs):
        T_seg = pose(np.eye(3), origin0 + s.origin)
        for b in s.bodies:
            out[b] = (k, np.linalg.inv(T_seg) @ src.bodies[b].pose)
    return out


# --- sides, names, mirror map --------------------------------------------------------------------

_SIDE_PATTERNS = (
    re.compile(r"^(?P<s>left|right)[_\-. ]*(?P<b>.*)$", re.I),
    re.compile(r"^(?P<s>[lr])[_\-. ]+(?P<b>.*)$", re.I),
    re.compile(r"^(?P<s>[LR])(?P<b>[A-Z].*)$"),
    re.compile(r"^(?P<s>Left|Right)(?P<b>[A-Z].*)$"),
    re.compile(r"^(?P<b>.*?)[_\-. ]+(?P<s>left|right|[lr])$", re.I),
)


def split_side(name: str) -> tuple[str, str]:
    """('left' | 'right' | '', snake_case base) of a source name: l_knee, LKnee, knee_L → knee."""
    side, base = "", name
    for p in _SIDE_PATTERNS:
        m = p.match(name)
        if m and m.group("b"):
            side = "left" if m.group("s").lower().startswith("l") else "right"
            base = m.group("b")
            break
    base = re.sub(r"(?<=[a-z0-9])(?=[A-Z])", "_", base).lower()
    base = re.sub(r"[^a-z0-9]+", "_", base).strip("_") or "part"
    return side, ("j" + base if base[0].isdigit() else base)


def name_segments(src: SourceModel, segs: list[Segment], feet: tuple[int, int]) -> list[str]:
    """Give every segment and joint its table name (sides from the geometry, left_/right_
    pairs matched by name, else by mirrored position) and check the mirror map; returns notes."""
    notes: list[str] = []
    for s in segs[1:]:
        parent_side = segs[s.parent].side
        y = s.origin[1]
        s.side = parent_side or ("left" if y > SIDE_TOL_M else "right" if y < -SIDE_TOL_M else "")
        s.axis = np.round(s.servo_joint.axis, AXIS_DECIMALS) + 0.0
        s.axis = s.axis / np.linalg.norm(s.axis)
        named, s.joint_name = split_side(s.servo_joint.name)
        _, s.name = split_side(src.bodies[s.bodies[0]].name)
        if named and s.side and named != s.side:
            notes.append(
                f"joint {s.servo_joint.name!r}: named for the {named} side, but it lies on the "
                f"{s.side} (y {'>' if s.side == 'left' else '<'} 0); named by its place"
            )
    _pair(src, segs)
    segs[0].name = "trunk"
    segs[feet[0]].name, segs[feet[1]].name = "foot", "foot"
    for s in segs[1:]:
        if s.side:
            s.name, s.joint_name = f"{s.side}_{s.name}", f"{s.side}_{s.joint_name}"
    _uniquify(segs)
    _check_mirror(src, segs)
    return notes


def _pair(src: SourceModel, segs: list[Segment]) -> None:
    """Match left and right joints: equal bases first, then mirrored anchors; right bases follow."""
    height = max(1e-3, float(np.ptp([b.pose[2, 3] for b in src.bodies])))
    left = [s for s in segs[1:] if s.side == "left"]
    right = [s for s in segs[1:] if s.side == "right"]
    for side in (left, right):  # equal bases on one side: number them in tree order
        seen: dict[str, int] = {}
        for s in side:
            seen[s.joint_name] = seen.get(s.joint_name, 0) + 1
            if seen[s.joint_name] > 1:
                s.joint_name += f"_{seen[s.joint_name]}"
    free = {s.joint_name: s for s in right}
    for s in left:
        mate = free.pop(s.joint_name, None)
        if mate is None or np.linalg.norm(M_SAGITTAL @ s.origin - mate.origin) > 1e-3 * height:
            if mate is not None:
                free[mate.joint_name] = mate
            near = [
                r for r in free.values()
                if np.linalg.norm(M_SAGITTAL @ s.origin - r.origin) <= 1e-3 * height
            ]  # fmt: skip
            if len(near) != 1:
                src.fail(
                    f"joint {s.servo_joint.name!r} (left) has no mirror partner on the right (by "
                    "name l_/r_, left/right, or by a mirrored position): the mirror map needs one"
                )
            mate = free.pop(near[0].joint_name)
        mate.joint_name = s.joint_name
        mate.name = s.name
        _snap(s, mate)
    if free:
        r = next(iter(free.values()))
        src.fail(f"joint {r.servo_joint.name!r} (right) has no mirror partner on the left")


def _snap(left: Segment, right: Segment) -> None:
    """Make a pair's axes exact mirror images where they are within SNAP_TOL of one."""
    for sign in (-1.0, 1.0):
        want = sign * (M_SAGITTAL @ left.axis)
        if np.linalg.norm(right.axis - want) < SNAP_TOL:
            right.axis = want + 0.0


def _uniquify(segs: list[Segment]) -> None:
    """No two segments, no two joints and no segment and joint share a name (placo's frames)."""
    joints = {s.joint_name for s in segs[1:]}
    used: set[str] = set()
    for s in segs:
        name = s.name
        if name in joints and name not in ("trunk", "left_foot", "right_foot"):
            name += "_link"
        base, k = name, 2
        while name in used or (name in joints and s is not segs[0]):
            name, k = f"{base}_{k}", k + 1
        used.add(name)
        s.name = name
    if len(joints) != len(segs) - 1:
        raise ModelError("importer: joint names collide after naming (a bug)")


def _check_mirror(src: SourceModel, segs: list[Segment]) -> None:
    """The mirror map of the named joints must build (every axis mirrors its partner's)."""
    for s in segs[1:]:
        if not s.side:  # a mid-plane joint mirrors onto itself: snap a near-exact axis
            for sign in (-1.0, 1.0):
                want = sign * (M_SAGITTAL @ s.axis)
                if np.linalg.norm(s.axis - want) < SNAP_TOL:
                    s.axis = (s.axis + want) / 2 / np.linalg.norm((s.axis + want) / 2)
    try:
        MirrorMap.from_axes([s.joint_name for s in segs[1:]], np.array([s.axis for s in segs[1:]]))
    except ModelError as e:
        src.fail(f"mirror map: {e}")


def mirror_pairs(segs: list[Segment]) -> list[tuple[str, str, int]]:
    """(left or mid-plane joint, its partner, sign) of every pair of the mirror map."""
    names = [s.joint_name for s in segs[1:]]
    mm = MirrorMap.from_axes(names, np.array([s.axis for s in segs[1:]]))
    return [
        (n, names[mm.partner[j]], int(mm.sign[j]))
        for j, n in enumerate(names)
        if mm.side[j] != "right"
    ]


# --- feet and soles ------------------------------------------------------------------------------


def boxes(src: SourceModel, segs: list[Segment]) -> list[tuple[np.ndarray, np.ndarray, bool]]:
    """Each segment's box fitted to its collision geometry (else its visual geometry): (lower
    corner (3,), upper corner (3,)) [m] in the segment frame, and whether it was fitted to
    visual geometry or to nothing (an ``assumed`` box)."""
    origin0 = src.bodies[0].pose[:3, 3]
    out = []
    for s in segs:
        meshes = [m for b in s.bodies for m in src.bodies[b].collision]
        fitted = bool(meshes)
        meshes = meshes or [m for b in s.bodies for m in src.bodies[b].visual]
        if meshes:
            pts = np.vstack([m.vertices for m in meshes]) - origin0 - s.origin
            lo, hi = pts.min(axis=0), pts.max(axis=0)
        else:
            com = np.mean([src.bodies[b].com for b in s.bodies], axis=0) - origin0 - s.origin
            lo, hi = com - 0.005, com + 0.005
        hi = np.maximum(hi, lo + 1e-4)
        out.append((lo, hi, not fitted))
    return out


def find_feet(
    src: SourceModel,
    segs: list[Segment],
    fitted: list[tuple[np.ndarray, np.ndarray, bool]],
    sole_left: str | None,
    sole_right: str | None,
) -> Feet:
    """The two foot segments: those named by --sole-left/--sole-right, else on each side the
    lowest segment with the largest flat footprint; their sole points (a site named *sole*, else
    the centre of the box's bottom face)."""
    bottoms = np.array([s.origin[2] + lo[2] for s, (lo, _, _) in zip(segs, fitted, strict=True)])
    tops = np.array([s.origin[2] + hi[2] for s, (_, hi, _) in zip(segs, fitted, strict=True)])
    tol = max(0.002, 0.01 * float(tops.max() - bottoms.min()))
    lowest = [k for k in range(1, len(segs)) if bottoms[k] <= bottoms.min() + tol]
    ys = {k: segs[k].origin[1] + (fitted[k][0][1] + fitted[k][1][1]) / 2 for k in range(len(segs))}
    notes = []

    def pick(flag: str, body: str | None, want: str) -> int:
        if body is not None:
            for k, s in enumerate(segs):
                if body in [src.bodies[b].name for b in s.bodies]:
                    if k == 0:
                        src.fail(f"{flag} {body!r} is the trunk, not a foot")
                    side = "left" if ys[k] > 0 else "right"
                    if side != want:
                        src.fail(f"{flag} {body!r} lies on the {side} side (y = {ys[k]:+.4f} m)")
                    return k
            src.fail(
                f"{flag} {body!r}: no body of that name; bodies: {[b.name for b in src.bodies]}"
            )
        mine = [k for k in lowest if (ys[k] > 0) == (want == "left") and abs(ys[k]) > SIDE_TOL_M]
        if not mine:
            found = [f"{src.bodies[segs[k].bodies[0]].name} (y {ys[k]:+.3f} m)" for k in lowest]
            src.fail(
                f"not two feet: no foot on the {want} side; the lowest bodies at zero joint "
                f"angles are {found}; name the feet with --sole-left BODY --sole-right BODY"
            )
        area = {k: np.prod(fitted[k][1][:2] - fitted[k][0][:2]) for k in mine}
        k = max(mine, key=lambda k: area[k])
        notes.append(
            f"{want} foot: {src.bodies[segs[k].bodies[0]].name!r} (assumed: the lowest body "
            f"with the largest footprint; --{'sole-' + want} BODY names another)"
        )
        return k

    left, right = pick("--sole-left", sole_left, "left"), pick("--sole-right", sole_right, "right")
    soles = []
    origin0 = src.bodies[0].pose[:3, 3]
    for k in (left, right):
        sites = {n: p for b in segs[k].bodies for n, p in src.bodies[b].sites.items()}
        named = [n for n in sites if "sole" in n.lower()]
        if len(named) == 1:
            soles.append(sites[named[0]] - origin0 - segs[k].origin)
        else:
            lo, hi, _ = fitted[k]
            soles.append(np.array([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, lo[2]]))
    return Feet(left, right, soles[0], soles[1], tuple(notes))
