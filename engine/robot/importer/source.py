"""What a reader gives the importer: a source robot's bodies at its zero configuration.

Every pose, point and axis is in one frame: the source's world frame (MJCF) or its root link's
frame (URDF), at the source's zero configuration (all joint angles 0; for an MJCF, ``qpos0``).
Units: metres, kilograms, radians.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import NoReturn

import numpy as np
import trimesh

from engine.errors import ModelError

HINGE, SLIDE, BALL, FREE = "hinge", "slide", "ball", "free"


class ImportModelError(ModelError):
    """A source model the importer refuses (the message names the file and what is missing)."""


@dataclass(frozen=True)
class SourceJoint:
    """One joint of a source body: kind, axis (3,) and anchor (3,) [m] in the common frame,
    range [rad] (None: unlimited), home angle [rad] and the servo values the source gives."""

    name: str
    kind: str
    axis: np.ndarray
    anchor: np.ndarray
    range: tuple[float, float] | None
    home: float = 0.0
    servo: dict[str, float] = field(default_factory=dict)  # kp, stall_torque, damping, …
    actuated: bool = False
    coupled: str = ""  # why the joint is not driven on its own (mimic, equality, tendon)


@dataclass(frozen=True)
class SourceBody:
    """One rigid body: pose (4, 4) [m], mass [kg], CoM (3,) [m], inertia (3, 3) [kg·m²] about the
    CoM in the common frame's axes, collision and visual meshes (common frame), sites (3,) [m]."""

    name: str
    parent: int  # index of the parent body; -1 for the root
    pose: np.ndarray
    joints: tuple[SourceJoint, ...]
    mass: float
    com: np.ndarray
    inertia: np.ndarray
    collision: tuple[trimesh.Trimesh, ...] = ()
    visual: tuple[trimesh.Trimesh, ...] = ()
    sites: dict[str, np.ndarray] = field(default_factory=dict)


@dataclass(frozen=True)
class SourceModel:
    """A source robot: its bodies (parents before children), whether the root floats free, and
    whether the source declares any actuators (then every joint must have one)."""

    path: Path
    kind: str  # "mjcf" or "urdf"
    bodies: tuple[SourceBody, ...]
    floating: bool
    has_actuators: bool
    fixed_to: str = ""  # what the root is fixed to, when it does not float

    def fail(self, what: str) -> NoReturn:
        """Refuse the model: ``what`` is missing or wrong (raises ImportModelError)."""
        raise ImportModelError(f"{self.path}: {what}")


def primitive_mesh(kind: str, size: np.ndarray) -> trimesh.Trimesh:
    """A triangle mesh of a primitive shape in its own frame [m]: ``size`` is MuJoCo's (half
    sizes; radius, half length) for box, sphere, capsule, cylinder and ellipsoid."""
    if kind == "box":
        return trimesh.creation.box(extents=2 * np.asarray(size[:3]))
    if kind == "sphere":
        return trimesh.creation.icosphere(subdivisions=2, radius=float(size[0]))
    if kind == "capsule":
        return trimesh.creation.capsule(
            height=2 * float(size[1]), radius=float(size[0]), count=[12, 12]
        )
    if kind == "cylinder":
        return trimesh.creation.cylinder(
            radius=float(size[0]), height=2 * float(size[1]), sections=16
        )
    if kind == "ellipsoid":
        m = trimesh.creation.icosphere(subdivisions=2, radius=1.0)
        m.apply_scale(np.asarray(size[:3], dtype=float))
        return m
    raise ValueError(kind)


def placed(mesh: trimesh.Trimesh, T: np.ndarray) -> trimesh.Trimesh:
    """A copy of ``mesh`` moved by the pose ``T`` (4, 4) [m]."""
    out = mesh.copy()
    out.apply_transform(T)
    return out


def pose(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    """The homogeneous pose (4, 4) of rotation ``R`` (3, 3) and position ``p`` (3,) [m]."""
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, p
    return T
