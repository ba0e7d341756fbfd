"""Reads a URDF robot (links, joints, inertials, visual and collision geometry) into the
importer's source bodies, in the root link's frame at zero joint angles."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import trimesh

from engine.robot.importer.source import (
    FREE,
    HINGE,
    SLIDE,
    ImportModelError,
    SourceBody,
    SourceJoint,
    SourceModel,
    placed,
    pose,
    primitive_mesh,
)

_KINDS = {"revolute": HINGE, "continuous": HINGE, "prismatic": SLIDE, "floating": FREE}
MAX_BYTES = 50_000_000  # a URDF larger than this is not a robot description


def read_urdf(path: Path) -> SourceModel:
    """The source bodies of the URDF at ``path`` at zero joint angles."""
    if not path.is_file():
        raise ImportModelError(f"{path}: file not found")
    if path.stat().st_size > MAX_BYTES:
        raise ImportModelError(f"{path}: larger than {MAX_BYTES} bytes")
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as e:
        raise ImportModelError(f"{path}: not well-formed XML: {e}") from e
    if root.tag != "robot":
        raise ImportModelError(f"{path}: the root element is <{root.tag}>, not <robot>")
    links = {ln.get("name", ""): ln for ln in root.findall("link")}
    joints = root.findall("joint")
    child_of: dict[str, ET.Element] = {}
    children: dict[str, list[ET.Element]] = {}
    for j in joints:
        parent, child = _attr(j, "parent", "link", path), _attr(j, "child", "link", path)
        for link in (parent, child):
            if link not in links:
                raise ImportModelError(f"{path}: joint {j.get('name')!r}: unknown link {link!r}")
        if child in child_of:
            raise ImportModelError(f"{path}: link {child!r} has two parent joints")
        child_of[child] = j
        children.setdefault(parent, []).append(j)
    roots = [n for n in links if n not in child_of]
    if len(roots) != 1:
        raise ImportModelError(f"{path}: {len(roots)} root links ({roots}): one tree expected")
    base, floating, fixed_to = roots[0], True, ""
    if base == "world":  # a robot attached to the world: only a floating joint frees it
        kids = children.get("world", [])
        if len(kids) != 1:
            raise ImportModelError(f"{path}: the link 'world' holds {len(kids)} links, not 1 robot")
        j = kids[0]
        floating = j.get("type") == "floating"
        fixed_to = "" if floating else f"the world (joint {j.get('name')!r}, {j.get('type')})"
        base = _attr(j, "child", "link", path)
    bodies: list[SourceBody] = []
    mimic = {j.get("name", ""): j.find("mimic") is not None for j in joints}
    _walk(path, links, children, base, -1, np.eye(4), None, bodies, mimic)
    return SourceModel(path, "urdf", tuple(bodies), floating, False, fixed_to)


def _walk(path, links, children, name, parent, T, joint, bodies, mimic) -> None:
    link = links[name]
    inertial = link.find("inertial")
    visual = [_shape(path, el, T) for el in link.findall("visual")]
    collision = [_shape(path, el, T) for el in link.findall("collision")]
    is_frame = joint is not None and joint.kind == "fixed" and inertial is None
    if is_frame and not visual and not collision and not children.get(name):
        bodies[parent].sites[name] = T[:3, 3].copy()  # a bare frame link: a site of its parent
        return
    mass, com, inertia = 0.0, T[:3, 3].copy(), np.zeros((3, 3))
    if inertial is not None:
        To = T @ _origin(inertial, path)
        mass = _float(inertial.find("mass"), "value", path, name)
        el = inertial.find("inertia")
        if el is None:
            raise ImportModelError(f"{path}: link {name!r}: <inertial> has no <inertia>")
        ii = {k: _float(el, k, path, name) for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")}
        I = np.array(
            [
                [ii["ixx"], ii["ixy"], ii["ixz"]],
                [ii["ixy"], ii["iyy"], ii["iyz"]],
                [ii["ixz"], ii["iyz"], ii["izz"]],
            ]
        )
        R = To[:3, :3]
        com, inertia = To[:3, 3].copy(), R @ I @ R.T
    js = () if joint is None or joint.kind == "fixed" else (joint,)
    bodies.append(
        SourceBody(name, parent, T, js, mass, com, inertia, tuple(collision), tuple(visual), {})
    )
    me = len(bodies) - 1
    for j in children.get(name, []):
        Tc = T @ _origin(j, path)
        kind = j.get("type", "")
        jname = j.get("name", "")
        if kind not in (*_KINDS, "fixed"):
            raise ImportModelError(
                f"{path}: joint {jname!r} is {kind!r}: the servo model drives revolute joints only"
            )
        axis_el = j.find("axis")
        axis = np.array([1.0, 0.0, 0.0]) if axis_el is None else _vec(axis_el, "xyz", path, jname)
        if kind != "fixed" and np.linalg.norm(axis) < 1e-9:
            raise ImportModelError(f"{path}: joint {jname!r}: zero axis")
        axis_w = Tc[:3, :3] @ (axis / max(np.linalg.norm(axis), 1e-300))
        lim = j.find("limit")
        rng = None
        if kind in {"revolute", "prismatic"}:
            if lim is None:
                raise ImportModelError(f"{path}: joint {jname!r}: a {kind} joint needs <limit>")
            rng = (_float(lim, "lower", path, jname, 0.0), _float(lim, "upper", path, jname, 0.0))
        servo = {}
        if lim is not None and lim.get("effort"):
            servo["stall_torque"] = _float(lim, "effort", path, jname)
        dyn = j.find("dynamics")
        if dyn is not None:
            servo["damping"] = _float(dyn, "damping", path, jname, 0.0)
            servo["frictionloss"] = _float(dyn, "friction", path, jname, 0.0)
        sj = SourceJoint(
            name=jname,
            kind=_KINDS.get(kind, "fixed"),
            axis=axis_w,
            anchor=Tc[:3, 3].copy(),
            range=rng,
            servo=servo,
            coupled="a <mimic> ties it to another joint" if mimic.get(jname) else "",
        )
        _walk(path, links, children, _attr(j, "child", "link", path), me, Tc, sj, bodies, mimic)


def _attr(el: ET.Element, tag: str, attr: str, path: Path) -> str:
    sub = el.find(tag)
    if sub is None or not sub.get(attr):
        raise ImportModelError(f"{path}: joint {el.get('name')!r}: <{tag} {attr}=…> missing")
    return str(sub.get(attr))


def _float(el, key: str, path: Path, where: str, default: float | None = None) -> float:
    raw = None if el is None else el.get(key)
    if raw is None:
        if default is None:
            raise ImportModelError(f"{path}: {where!r}: {key} missing")
        return default
    try:
        v = float(raw)
    except ValueError:
        raise ImportModelError(f"{path}: {where!r}: {key}={raw!r} is not a number") from None
    if not math.isfinite(v):
        raise ImportModelError(f"{path}: {where!r}: {key}={raw!r} is not finite")
    return v


def _vec(el: ET.Element, key: str, path: Path, where: str, default: str = "0 0 0") -> np.ndarray:
    raw = (el.get(key) or default).split()
    try:
        v = np.array([float(x) for x in raw])
    except ValueError:
        raise ImportModelError(f"{path}: {where!r}: {key}={el.get(key)!r}: not numbers") from None
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise ImportModelError(f"{path}: {where!r}: {key}={el.get(key)!r}: 3 numbers expected")
    return v


def _origin(el: ET.Element, path: Path) -> np.ndarray:
    o = el.find("origin")
    if o is None:
        return np.eye(4)
    where = el.get("name") or el.tag
    r, p, y = _vec(o, "rpy", path, where)
    cr, sr, cp, sp, cy, sy = (
        math.cos(r),
        math.sin(r),
        math.cos(p),
        math.sin(p),
        math.cos(y),
        math.sin(y),
    )
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    return pose(Rz @ Ry @ Rx, _vec(o, "xyz", path, where))


def _shape(path: Path, el: ET.Element, T_link: np.ndarray) -> trimesh.Trimesh:
    """A <visual> or <collision> as a mesh in the common frame."""
    g = el.find("geometry")
    shape = None if g is None or len(g) == 0 else g[0]
    where = f"<{el.tag}> of a link"
    if shape is None:
        raise ImportModelError(f"{path}: {where}: <geometry> is empty")
    if shape.tag == "box":
        mesh = primitive_mesh("box", _vec(shape, "size", path, where) / 2)
    elif shape.tag == "sphere":
        mesh = primitive_mesh("sphere", np.array([_float(shape, "radius", path, where)]))
    elif shape.tag in ("cylinder", "capsule"):
        r, h = _float(shape, "radius", path, where), _float(shape, "length", path, where)
        mesh = primitive_mesh(shape.tag, np.array([r, h / 2]))
    elif shape.tag == "mesh":
        mesh = _mesh_file(path, shape.get("filename", ""))
        mesh.apply_scale(_vec(shape, "scale", path, where, "1 1 1"))
    else:
        raise ImportModelError(f"{path}: {where}: unknown geometry <{shape.tag}>")
    return placed(mesh, T_link @ _origin(el, path))


def _mesh_file(path: Path, name: str) -> trimesh.Trimesh:
    """Load a mesh file a URDF names (relative to it, or package://PKG/… beside or above it)."""
    rel = name
    candidates = []
    if name.startswith("package://"):
        pkg, _, rel = name[len("package://") :].partition("/")
        candidates += [p / pkg / rel for p in (path.parent, *path.parents[:3])]
        candidates += [p / rel for p in (path.parent, *path.parents[:3])]
    elif name.startswith("file://"):
        candidates.append(Path(name[len("file://") :]))
    else:
        candidates.append(path.parent / name)
    for c in candidates:
        if c.is_file():
            try:
                mesh = trimesh.load(c, force="mesh")
            except Exception as e:  # trimesh raises many kinds for unreadable files
                raise ImportModelError(f"{path}: mesh {name!r} ({c}) cannot be read: {e}") from e
            if not isinstance(mesh, trimesh.Trimesh) or len(mesh.vertices) == 0:
                raise ImportModelError(f"{path}: mesh {name!r} ({c}) holds no triangles")
            return mesh
    raise ImportModelError(
        f"{path}: mesh {name!r} not found (looked at {[str(c) for c in candidates]})"
    )
