"""Draws a robot in a viser scene from the engine's segment poses."""

from __future__ import annotations

import math

import numpy as np
import trimesh
import viser

from engine.kinematics.rotations import invert_transforms
from engine.robot import Robot
from studio import LIGHTINGS

ROBOT_COLOR = (70, 90, 120)  # navy: the document's robot
SUPPORT_COLOR = (60, 170, 90)  # green: its supporting foot
FORWARD_COLOR = (250, 200, 30)  # the yellow arrow on the chest: where the robot faces (+x)
POSITION_TOL_M = 1e-6  # m: a node that moved less is not re-sent (far below a pixel)
ROTATION_TOL = 1e-6  # largest change of a rotation matrix entry (≈ rad) that is not re-sent
# "environment": viser's image-based light (its HDRI), the default look. "plain": one hemisphere
# light instead, for a browser without a GPU: WebGL in software spends ≈ 16 CPU-seconds of a
# page load (half of it) building the environment map, measured in headless Chromium.
PLAIN_SKY, PLAIN_GROUND, PLAIN_INTENSITY = (255, 255, 255), (120, 120, 130), 2.5


def check_lighting(lighting: str) -> None:
    """Raise ValueError unless ``lighting`` is one of LIGHTINGS."""
    if lighting not in LIGHTINGS:
        raise ValueError(f"lighting must be one of {LIGHTINGS}, got {lighting!r}")


def configure_lighting(server: viser.ViserServer, lighting: str) -> list:
    """Light the scene the ``lighting`` way (one of LIGHTINGS); returns the lights it added."""
    check_lighting(lighting)
    if lighting == "environment":
        return []  # viser's default environment map
    server.scene.configure_environment_map(hdri=None)
    return [
        server.scene.add_light_hemisphere(
            "/lights/plain", sky_color=PLAIN_SKY, ground_color=PLAIN_GROUND,
            intensity=PLAIN_INTENSITY,
        )
    ]  # fmt: skip


class RobotView:
    """The robot's segment meshes as viser scene nodes under ``root``; ``show`` poses them.

    The nodes nest like the robot (``root/trunk/<child>/…``), each posed in its parent's frame,
    so a new pose sends the trunk and the joints that turned, not every segment."""

    def __init__(
        self,
        server: viser.ViserServer,
        robot: Robot,
        root: str = "/robot",
        color: tuple[int, int, int] = ROBOT_COLOR,
        opacity: float | None = None,
        forward_arrow: bool = False,
    ) -> None:
        """Meshes of every segment in ``color``; ``forward_arrow``: a yellow arrow on the chest
        pointing where the robot faces (the trunk's +x)."""
        self._server = server
        self._frames = []
        self._meshes: dict[str, list] = {}
        self._color = color
        mesh_dir = robot.entry.table.parent / "meshes"
        names = robot.segment_names
        self._parents = np.array([robot.segment_index(j.parent) for j in robot.description.joints])
        paths = [f"{root}/{names[0]}"]
        for name, parent in zip(names[1:], self._parents, strict=True):
            paths.append(f"{paths[parent]}/{name}")
        for seg, path in zip(robot.description.segments, paths, strict=True):
            frame = server.scene.add_frame(path, show_axes=False)
            self._meshes[seg.name] = []
            for k, box in enumerate(seg.boxes):
                mesh = trimesh.load_mesh(mesh_dir / f"{box.source}.stl")
                mesh.apply_translation(box.offset)
                handle = server.scene.add_mesh_simple(
                    f"{path}/mesh{k}",
                    vertices=np.asarray(mesh.vertices, dtype=np.float32),
                    faces=np.asarray(mesh.faces, dtype=np.uint32),
                    color=color,
                    opacity=opacity,
                )
                self._meshes[seg.name].append(handle)
            self._frames.append(frame)
        if forward_arrow:
            self.arrow = _add_forward_arrow(server, robot, paths[0])
        self._highlighted: tuple[str, ...] = ()
        self._poses = PoseSender(self._frames)
        self._Ts_world = np.tile(np.eye(4), (len(names), 1, 1))  # as last shown (J+1, 4, 4) [m]

    def highlight(self, segments: tuple[str, ...], color: tuple[int, int, int]) -> None:
        """Colour ``segments`` (e.g. the support foot) with ``color``; the others as built."""
        if segments == self._highlighted:
            return
        for name, handles in self._meshes.items():
            for h in handles:
                h.color = color if name in segments else self._color
        self._highlighted = segments

    def show(self, Ts_world_segment: np.ndarray) -> None:
        """Pose every segment: ``Ts_world_segment`` (J+1, 4, 4) in world coordinates [m]."""
        Ts = np.asarray(Ts_world_segment, dtype=float)
        local = Ts.copy()  # the trunk in the world, every other segment in its parent's frame
        local[1:] = invert_transforms(Ts[self._parents]) @ Ts[1:]
        with self._server.atomic():
            self._poses.send(local)
        self._Ts_world = Ts.copy()

    def position(self, segment: int = 0) -> np.ndarray:
        """The drawn world position (3,) [m] of segment ``segment`` (0: the trunk), as last
        shown."""
        return self._Ts_world[segment, :3, 3].copy()


def _add_forward_arrow(server: viser.ViserServer, robot: Robot, trunk: str):
    """A cone in front of the trunk's box, pointing along the trunk's +x (forward)."""
    box = robot.description.segments[0].boxes[0]
    length, radius = 0.5 * box.size[0], 0.2 * box.size[1]
    cone = trimesh.creation.cone(radius=radius, height=length, sections=16)
    cone.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, (0.0, 1.0, 0.0)))
    cx, _, cz = box.centre  # the box in the trunk's frame
    cone.apply_translation((cx + 0.5 * box.size[0] + 0.004, 0.0, cz))
    return server.scene.add_mesh_simple(
        f"{trunk}/forward",
        vertices=np.asarray(cone.vertices, dtype=np.float32),
        faces=np.asarray(cone.faces, dtype=np.uint32),
        color=FORWARD_COLOR,
    )


class PoseSender:
    """Poses scene nodes from transforms, sending a position or an orientation message only for
    the nodes where it changed since the last send (compared in one batch, not per node)."""

    def __init__(self, handles: list) -> None:
        self._handles = list(handles)
        self._T = np.full((len(self._handles), 4, 4), np.nan)  # last sent, [m]

    def send(self, Ts: np.ndarray, skip: int | list[int] | None = None) -> None:
        """Pose node i at Ts[i] (n, 4, 4) [m]; the nodes ``skip`` (an index or a list) are left
        alone (and re-sent by a later send without them)."""
        diff = np.abs(Ts - self._T)  # NaN (never sent) compares as changed below
        moved = ~(diff[:, :3, 3].max(axis=1) <= POSITION_TOL_M)
        turned = ~(diff[:, :3, :3].max(axis=(1, 2)) <= ROTATION_TOL)
        skip = [] if skip is None else [skip] if isinstance(skip, int) else list(skip)
        moved[skip] = turned[skip] = False
        self._T[moved, :3, 3] = Ts[moved, :3, 3]
        self._T[turned, :3, :3] = Ts[turned, :3, :3]
        self._T[skip] = np.nan  # whoever moved it (a drag), the next send puts it back
        for i in np.flatnonzero(moved):
            set_node_pose(self._handles[i], "position", Ts[i, :3, 3])
        i_turned = np.flatnonzero(turned)
        if i_turned.size:
            for i, q in zip(i_turned, wxyz_of(Ts[i_turned, :3, :3]), strict=True):
                set_node_pose(self._handles[i], "wxyz", q)


def wxyz_of(Rs: np.ndarray) -> list[tuple[float, float, float, float]]:
    """Unit quaternions [w x y z], w ≥ 0, of a few rotations (n, 3, 3): scalar arithmetic, ~6×
    faster than a numpy batch for the handful a pose change turns (the engine's
    ``quaternion_wxyz`` is the vectorised one). Each from the row of 4 q qᵀ of its largest
    component, so none is ill-conditioned."""
    out = []
    for (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) in np.asarray(Rs, dtype=float).tolist():
        tr = r00 + r11 + r22
        if tr >= max(r00, r11, r22):
            q = (1.0 + tr, r21 - r12, r02 - r20, r10 - r01)
        elif r00 >= r11 and r00 >= r22:
            q = (r21 - r12, 1.0 + r00 - r11 - r22, r01 + r10, r02 + r20)
        elif r11 >= r22:
            q = (r02 - r20, r01 + r10, 1.0 - r00 + r11 - r22, r12 + r21)
        else:
            q = (r10 - r01, r02 + r20, r12 + r21, 1.0 - r00 - r11 + r22)
        n = math.copysign(math.sqrt(sum(v * v for v in q)), q[0])
        out.append((q[0] / n, q[1] / n, q[2] / n, q[3] / n))
    return out


_POSE_MESSAGES = {"position": "SetPositionMessage", "wxyz": "SetOrientationMessage"}


def set_node_pose(handle, attr: str, value: np.ndarray | tuple[float, ...]) -> None:
    """``handle.<attr> = value`` (``attr``: "position" (3,) [m] or "wxyz" (4,)) without the
    setter's per-call np.allclose (the caller compared already): the same message viser's setter
    queues (viser 1.1); the public setter otherwise."""
    impl = getattr(handle, "_impl", None)
    message = getattr(viser._messages, _POSE_MESSAGES[attr], None)
    current = getattr(impl, attr, None)
    if message is None or not isinstance(current, np.ndarray):
        setattr(handle, attr, value)
        return
    current[:] = value
    impl.api._queue_scene_message(message(impl.name, tuple(current.tolist())))
