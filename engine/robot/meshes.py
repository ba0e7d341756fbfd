"""Visual meshes of the segments, built with trimesh from the description's boxes."""

from __future__ import annotations

import trimesh

from engine.robot.description import RobotDescription


def box_mesh_stl(size: tuple[float, ...], pos: tuple[float, ...]) -> bytes:
    """A binary STL of a box of extents ``size`` (3,) [m] centred at ``pos`` (3,) [m]."""
    box = trimesh.creation.box(extents=size)
    box.apply_translation(pos)
    data = box.export(file_type="stl")
    assert isinstance(data, bytes)  # STL exports as bytes
    return data


def mesh_files(desc: RobotDescription) -> dict[str, bytes]:
    """Every visual mesh of ``desc`` by file name: one per table segment, in its own frame (the
    table's ``visual`` mesh where it names one, else its box)."""
    return {
        f"{box.source}.stl": box.mesh.read_bytes() if box.mesh else box_mesh_stl(box.size, box.pos)
        for seg in desc.segments
        for box in seg.boxes
    }
