"""`gaitstudio models import`: any keyframed humanoid from its MJCF or URDF.

The importer reads the source (mjcf_reader, urdf_reader), builds the table's segments, sides,
mirror pairs, feet and servo class (infer, table_writer), writes a description table in the
KHR-1's form with its generated MJCF/URDF beside it into ``<data dir>/robots/NAME/``, and loads the
result once (MuJoCo and Pinocchio) before it replaces anything. What it cannot infer it asks for
by flag or writes with ``assumed = true``.
"""

from __future__ import annotations

import hashlib
import logging
import os
import re
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from engine.errors import ModelError
from engine.fileio import write_atomic_files
from engine.robot.generate import generated_files
from engine.robot.importer.infer import (
    boxes,
    build_segments,
    find_feet,
    mirror_pairs,
    name_segments,
    offsets,
)
from engine.robot.importer.mjcf_reader import read_mjcf
from engine.robot.importer.source import ImportModelError, SourceModel
from engine.robot.importer.table_writer import (
    ServoOverrides,
    servo_class,
    table_text,
    visual_meshes,
)
from engine.robot.importer.urdf_reader import read_urdf
from engine.robot.registry import imported_dir, shipped_models
from engine.robot.robot import load_robot

log = logging.getLogger(__name__)

NAME_RE = re.compile(r"^[a-z][a-z0-9_-]{0,39}$")

__all__ = ["ImportModelError", "ImportResult", "ServoOverrides", "import_robot", "read_source"]


@dataclass(frozen=True)
class ImportResult:
    """What an import wrote: the robot's name, its table, and what was assumed or noted."""

    name: str
    table: Path
    joints: tuple[str, ...]
    notes: tuple[str, ...]


def read_source(path: str | Path) -> SourceModel:
    """The source model of an MJCF (.xml) or URDF (.urdf) file."""
    path = Path(path)
    if not path.is_file():
        raise ImportModelError(f"{path}: file not found")
    suffix = path.suffix.lower()
    if suffix == ".xml":
        return read_mjcf(path)
    if suffix == ".urdf":
        return read_urdf(path)
    raise ImportModelError(f"{path}: expected an MJCF (.xml) or a URDF (.urdf)")


def import_robot(
    source: str | Path,
    name: str,
    *,
    sole_left: str | None = None,
    sole_right: str | None = None,
    trunk: str | None = None,
    servo: ServoOverrides | None = None,
    directory: str | Path | None = None,
    force: bool = False,
) -> ImportResult:
    """Import the robot of ``source`` as ``name`` into ``<data dir>/robots/NAME/``.

    Refuses (ImportModelError naming the file and what is missing): broken files, no floating
    base, not two feet, joints the servo model cannot drive, an existing robot (unless
    ``force``), a shipped robot's name.
    """
    if not NAME_RE.match(name):
        raise ImportModelError(
            f"--name {name!r}: use 1–40 of a–z, 0–9, _ and -, starting with a letter"
        )
    if name in {e.name for e in shipped_models()}:
        raise ImportModelError(f"--name {name!r} is a shipped robot; choose another name")
    src = read_source(source)
    segs = build_segments(src, trunk)
    fitted = boxes(src, segs)
    feet = find_feet(src, segs, fitted, sole_left, sole_right)
    notes = list(feet.notes) + name_segments(src, segs, (feet.left, feet.right))
    mass = sum(b.mass for b in src.bodies)
    hip = float(-min(s.origin[2] + lo[2] for s, (lo, _, _) in zip(segs, fitted, strict=True)))
    servo_values = servo_class(src, segs, mass, hip, servo or ServoOverrides())
    notes += [f"servo {k}: {v:g} ({s})" for k, (v, a, s) in servo_values.items() if a]
    visuals = visual_meshes(src, segs)
    sha = hashlib.sha256(Path(source).read_bytes()).hexdigest()
    text = table_text(
        src, name, segs, fitted, feet, servo_values, offsets(src, segs),
        {n: f"visual/{n}.stl" for n in visuals}, notes, sha, mirror_pairs(segs),
    )  # fmt: skip
    root = imported_dir(directory)
    final = root / name
    if final.exists() and not force:
        raise ImportModelError(f"{final}: robot {name!r} exists already (--force replaces it)")
    root.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=f".{name}.importing-", dir=root))
    try:
        (stage / "visual").mkdir()
        (stage / "meshes").mkdir()
        table = stage / f"{name}.toml"
        write_atomic_files(
            {table: text} | {stage / "visual" / f"{n}.stl": d for n, d in visuals.items()},
            ImportModelError,
        )
        write_atomic_files(generated_files(table), ImportModelError)
        joints = _check_loads(table, src)
        _replace_dir(stage, final)
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise
    log.info("imported %s from %s into %s", name, source, final)
    return ImportResult(name, final / f"{name}.toml", joints, tuple(notes))


def _check_loads(table: Path, src: SourceModel) -> tuple[str, ...]:
    """Load the new table's generated models once (MuJoCo, Pinocchio): refuse what fails."""
    try:
        robot = load_robot(table)
    except ModelError as e:
        raise ImportModelError(f"{src.path}: the imported model does not load: {e}") from e
    if not np.isfinite(robot.mj_model.body_mass).all():
        raise ImportModelError(f"{src.path}: the imported model has non-finite masses")
    return tuple(robot.joints.names)


def _replace_dir(stage: Path, final: Path) -> None:
    """Put ``stage`` at ``final``; an old ``final`` is removed only once the new one is there."""
    old = None
    if final.exists():
        old = final.with_name(f".{final.name}.old-{os.getpid()}")
        final.rename(old)
    stage.rename(final)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
