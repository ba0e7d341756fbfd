"""Finds robot descriptions: by variant name among the shipped models and the imported ones
(``<data dir>/robots/NAME/NAME.toml``, written by ``gaitstudio models import``), or by file path."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from engine.errors import ModelError
from engine.paths import data_dir
from engine.robot.table import list_variants

MODELS_DIR = Path(__file__).resolve().parents[2] / "models"
ROBOTS_SUBDIR = "robots"  # imported robots: <data dir>/robots/NAME/NAME.toml


@dataclass(frozen=True)
class ModelEntry:
    """A loadable robot variant: its name, description table and generated-file stem."""

    name: str
    table: Path

    @property
    def mjcf(self) -> Path:
        """The generated MJCF beside the table."""
        return self.table.parent / f"{self.name}.xml"

    @property
    def urdf(self) -> Path:
        """The generated URDF beside the table."""
        return self.table.parent / f"{self.name}.urdf"


def shipped_models(models_dir: Path = MODELS_DIR) -> list[ModelEntry]:
    """Every variant of every description table under ``models_dir``, sorted by name."""
    out = []
    for table in sorted(models_dir.glob("*/*.toml")):
        variants, _ = list_variants(table)
        out += [ModelEntry(v, table) for v in variants]
    return sorted(out, key=lambda e: e.name)


def imported_dir(directory: str | Path | None = None) -> Path:
    """Where imported robots live: ``<data dir>/robots`` (not created here)."""
    return data_dir(directory, create=False) / ROBOTS_SUBDIR


def imported_models(directory: str | Path | None = None) -> list[ModelEntry]:
    """The imported robots (``<data dir>/robots/NAME/NAME.toml``), sorted by name; a shipped
    name never comes from the data directory."""
    root = imported_dir(directory)
    shipped = {e.name for e in shipped_models()}
    out = []
    for table in sorted(root.glob("*/*.toml")) if root.is_dir() else ():
        if table.stem == table.parent.name and table.stem not in shipped:
            out.append(ModelEntry(table.stem, table))
    return out


def shipped_names() -> list[str]:
    """The registered robot names, sorted: the shipped variants and the imported robots (every
    ``--robot NAME`` and a motion's ``robot`` resolve both)."""
    return sorted([e.name for e in shipped_models()] + [e.name for e in imported_models()])


def find_model(name_or_path: str | Path, variant: str | None = None) -> ModelEntry:
    """The entry for a shipped variant name, or for a table path (with its default variant)."""
    text = str(name_or_path)
    if text.endswith(".toml") or Path(text).suffix:
        table = Path(text)
        if not table.is_file():
            raise ModelError(f"{table}: description file not found")
        variants, default = list_variants(table)
        name = variant or default
        if name not in variants:
            raise ModelError(
                f"{table}: robot.variants: unknown variant {name!r}; variants: {variants}"
            )
        return ModelEntry(name, table)
    entries = {e.name: e for e in imported_models()} | {e.name: e for e in shipped_models()}
    if text not in entries:
        raise ModelError(f"unknown robot {text!r}; known robots: {sorted(entries)}")
    return entries[text]


def shipped_overlays(models_dir: Path = MODELS_DIR) -> dict[str, Path]:
    """The calibration overlays shipped in ``models/*/overlays/``, by name (file stem)."""
    return {p.stem: p for p in sorted(models_dir.glob("*/overlays/*.toml"))}
