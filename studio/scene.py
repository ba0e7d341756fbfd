"""Draws a robot in a viser scene from the engine's segment poses."""

from __future__ import annotations

import numpy as np
import trimesh
import viser

from engine.robot import Robot


class RobotView:
    """The robot's segment meshes as viser scene nodes under ``root``; ``show`` poses them."""

    def __init__(
        self,
        server: viser.ViserServer,
        robot: Robot,
        root: str = "/robot",
        color: tuple[int, int, int] = (70, 90, 120),
        opacity: float | None = None,
    ) -> None:
        self._server = server
        self._robot = robot
        self._frames = []
        self._meshes: dict[str, list] = {}
        self._color = color
        mesh_dir = robot.entry.table.parent / "meshes"
        for seg in robot.description.segments:
            frame = server.scene.add_frame(f"{root}/{seg.name}", show_axes=False)
            self._meshes[seg.name] = []
            for k, box in enumerate(seg.boxes):
                mesh = trimesh.load_mesh(mesh_dir / f"{box.source}.stl")
                mesh.apply_translation(box.offset)
                handle = server.scene.add_mesh_simple(
                    f"{root}/{seg.name}/mesh{k}",
                    vertices=np.asarray(mesh.vertices, dtype=np.float32),
                    faces=np.asarray(mesh.faces, dtype=np.uint32),
                    color=color,
                    opacity=opacity,
                )
                self._meshes[seg.name].append(handle)
            self._frames.append(frame)
        self._highlighted: tuple[str, ...] = ()
        self._last: np.ndarray | None = None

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
        last = self._last if self._last is not None else np.full_like(Ts, np.nan)
        changed = np.flatnonzero(np.any(Ts != last, axis=(1, 2)))  # only send what moved
        if changed.size == 0:
            return
        wxyz = viser.transforms.SO3.from_matrix(Ts[changed, :3, :3]).wxyz  # (n, 4), one batch
        with self._server.atomic():
            for i, q in zip(changed, wxyz, strict=True):
                self._frames[i].position = Ts[i, :3, 3]
                self._frames[i].wxyz = q
        self._last = Ts.copy()

    def show_qpos(self, qpos: np.ndarray) -> None:
        """Pose the robot from a MuJoCo-ordered qpos (7+J,)."""
        T0 = np.eye(4)
        T0[:3, 3] = qpos[:3]
        T0[:3, :3] = _matrix(qpos[3:7])
        self.show(self._robot.segment_poses(qpos[7:], T0))


def _matrix(wxyz: np.ndarray) -> np.ndarray:
    return viser.transforms.SO3(np.asarray(wxyz, dtype=float)).as_matrix()
