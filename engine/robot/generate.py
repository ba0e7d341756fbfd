"""Generates the MJCF, URDF and meshes of every variant of a description table."""

from __future__ import annotations

import logging
from pathlib import Path

from engine.robot.meshes import mesh_files
from engine.robot.mjcf import build_mjcf
from engine.robot.table import list_variants, load_description
from engine.robot.urdf import build_urdf

log = logging.getLogger(__name__)


def generated_files(table: Path) -> dict[Path, bytes]:
    """Every generated file of ``table`` (path beside the table → exact content)."""
    out: dict[Path, bytes] = {}
    root = table.parent
    variants, _ = list_variants(table)
    for variant in variants:
        desc = load_description(table, variant)
        out[root / f"{variant}.xml"] = build_mjcf(desc).encode()
        out[root / f"{variant}.urdf"] = build_urdf(desc).encode()
        out |= {root / "meshes" / name: data for name, data in mesh_files(desc).items()}
    return out


def write_generated(table: Path) -> list[Path]:
    """Regenerate ``table``'s files on disk; returns the paths whose content changed."""
    changed = []
    for path, data in generated_files(table).items():
        if not path.is_file() or path.read_bytes() != data:
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_suffix(path.suffix + ".tmp")
            tmp.write_bytes(data)
            tmp.replace(path)
            changed.append(path)
            log.info("wrote %s", path)
    return changed
