"""Visual meshes of the segments: binary STL boxes written from the description's boxes."""

from __future__ import annotations

import numpy as np

from engine.robot.description import RobotDescription

# A unit box's corners, index = 4·(x > 0) + 2·(y > 0) + (z > 0), its 12 outward triangles and their
# normals in trimesh's `creation.box` order: the committed meshes stay byte for byte what they were
# (trimesh, with what it imports, cost ≈ 1 s of every robot load).
_CORNERS = np.array([[(i >> 2) & 1, (i >> 1) & 1, i & 1] for i in range(8)], float) - 0.5
_FACES = np.array(
    [[1, 3, 0], [4, 1, 0], [0, 3, 2], [2, 4, 0], [1, 7, 3], [5, 1, 4],
     [5, 7, 1], [3, 7, 2], [6, 4, 2], [2, 7, 6], [6, 5, 4], [7, 5, 6]]
)  # fmt: skip
_NORMALS = np.array(
    [[-1, 0, 0], [0, -1, 0], [-1, 0, 0], [0, 0, -1], [0, 0, 1], [0, -1, 0],
     [0, 0, 1], [0, 1, 0], [0, 0, -1], [0, 1, 0], [1, 0, 0], [1, 0, 0]], "<f4"
)  # fmt: skip
_STL_FACE = np.dtype([("normal", "<f4", 3), ("vertices", "<f4", (3, 3)), ("attr", "<u2")])


def box_mesh_stl(size: tuple[float, ...], pos: tuple[float, ...]) -> bytes:
    """A binary STL of a box of extents ``size`` (3,) [m] centred at ``pos`` (3,) [m]."""
    vertices = _CORNERS * np.asarray(size, float) + np.asarray(pos, float)
    tri = vertices[_FACES]  # (12, 3, 3) [m]
    faces = np.zeros(len(_FACES), _STL_FACE)
    faces["normal"], faces["vertices"] = _NORMALS, tri
    return bytes(80) + np.uint32(len(faces)).tobytes() + faces.tobytes()


def mesh_files(desc: RobotDescription) -> dict[str, bytes]:
    """Every visual mesh of ``desc`` by file name: one per table segment, in its own frame (the
    table's ``visual`` mesh where it names one, else its box)."""
    return {
        f"{box.source}.stl": box.mesh.read_bytes() if box.mesh else box_mesh_stl(box.size, box.pos)
        for seg in desc.segments
        for box in seg.boxes
    }
