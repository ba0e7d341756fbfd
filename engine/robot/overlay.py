"""Calibration overlays: a TOML file naming a base robot and the values measured on one robot.

Format (docs/robot-model.md)::

    base = "khr1-21"                 # a robot variant name, or a table path beside this file
    description = "my KHR-1, blue servos"
    source = "gaitstudio calibrate, trials.csv of 2026-12-16"   # where the values came from
    [servo]
    kp = { value = 10.5, uncertainty = 0.8, source = "fit" }    # uncertainty: ± in its unit
    [servo.left_knee]
    backlash_deg = 1.2
    [floor]
    friction = 0.5
    [foot]
    contact = "point"

A value is a number/word or ``{ value, uncertainty, source }``. Every error names the file,
the line and the field.
"""

from __future__ import annotations

import hashlib
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NoReturn

from engine.errors import ModelError
from engine.robot.options import GROUPS, OPTIONS, Override

OVERLAY_KEYS = {"schema", "base", "description", "source", *GROUPS}
VALUE_KEYS = {"value", "uncertainty", "source"}


@dataclass(frozen=True)
class Overlay:
    """A parsed overlay: its file, base robot, values (as overrides) and content hash."""

    path: Path
    base: str
    description: str
    source: str
    values: tuple[Override, ...]
    sha256: str
    text: str
    base_line: int = 0  # the line of ``base`` in the file


def is_overlay(path: str | Path) -> bool:
    """Whether ``path`` is a TOML file that names a ``base`` robot (an overlay, not a table)."""
    p = Path(path)
    if p.suffix != ".toml" or not p.is_file():
        return False
    try:
        return "base" in tomllib.loads(p.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError, OSError):
        return bool(re.search(r"(?m)^\s*base\s*=", p.read_text(errors="replace")))


def load_overlay(path: str | Path) -> Overlay:
    """Read and check the overlay at ``path`` (ModelError names file, line and field)."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as e:
        raise ModelError(f"{p}: cannot read overlay: {e.strerror or e}") from e
    except UnicodeDecodeError as e:
        raise ModelError(f"{p}: overlay is not UTF-8 text: {e}") from e
    return parse_overlay(text, p)


def parse_overlay(text: str, path: Path) -> Overlay:
    """Parse overlay ``text`` read from ``path``."""
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        m = re.search(r"line (\d+)", str(e))
        raise ModelError(f"{path}:{m.group(1) if m else '?'}: malformed overlay: {e}") from e
    lines = text.splitlines()
    where = _Where(path, lines)
    for key in doc:
        if key not in OVERLAY_KEYS:
            where.fail([], key, f"unknown key; an overlay has {sorted(OVERLAY_KEYS)}")
    base = doc.get("base")
    if not isinstance(base, str) or not base:
        where.fail([], "base", f"must name the base robot (a string), got {base!r}")
    for key in ("description", "source"):
        if not isinstance(doc.get(key, ""), str):
            where.fail([], key, f"must be a string, got {doc[key]!r}")
    values: list[Override] = []
    for group in GROUPS:
        body = doc.get(group, {})
        if not isinstance(body, dict):
            where.fail([], group, f"must be a table of {group} options")
        for key, raw in body.items():
            if group == "servo" and isinstance(raw, dict) and not (set(raw) & {"value"}):
                for sub, v in raw.items():  # [servo.JOINT]
                    values.append(where.value([group, key], sub, f"servo.{key}.{sub}", v, doc))
            else:
                values.append(where.value([group], key, f"{group}.{key}", raw, doc))
    sha = hashlib.sha256(text.encode()).hexdigest()
    return Overlay(path, base, doc.get("description", ""), doc.get("source", ""),
                   tuple(values), sha, text, where.line([], "base"))  # fmt: skip


class _Where:
    """Finds the line of a field, so that every error can name it."""

    def __init__(self, path: Path, lines: list[str]) -> None:
        self.path, self.lines = path, lines

    def line(self, table: list[str], key: str) -> int:
        """1-based line of ``key`` inside table ``table`` (0 if not found)."""
        current: list[str] = []
        header = re.compile(r"^\s*\[([^\]]+)\]")
        for n, raw in enumerate(self.lines, 1):
            m = header.match(raw)
            if m:
                current = [s.strip().strip('"') for s in m.group(1).split(".")]
                if current == table + [key]:
                    return n
                continue
            k = re.match(r'^\s*"?([A-Za-z0-9_.\-]+)"?\s*=', raw)
            if k and current == table and k.group(1) == key:
                return n
        return 0

    def fail(self, table: list[str], key: str, msg: str) -> NoReturn:
        """Raise ModelError as ``file:line: field: msg``."""
        field = ".".join(table + [key])
        raise ModelError(f"{self.path}:{self.line(table, key)}: {field}: {msg}")

    def value(self, table: list[str], key: str, name: str, raw: Any, doc: dict) -> Override:
        """One overlay value as an override whose source names the file and line."""
        n = self.line(table, key)
        src = f"{self.path}:{n}: {name}"
        spread = None
        what = doc.get("source", "") or "overlay"
        if isinstance(raw, dict):
            bad = sorted(set(raw) - VALUE_KEYS)
            if bad or "value" not in raw:
                self.fail(table, key, f"expected a value or {{value, uncertainty, source}}, got "
                          f"{sorted(raw)}")  # fmt: skip
            spread = raw.get("uncertainty")
            if spread is not None and (
                isinstance(spread, bool) or not isinstance(spread, int | float) or spread < 0
            ):
                self.fail(table, key, f"uncertainty must be a number >= 0, got {spread!r}")
            what = raw.get("source", what)
            raw = raw["value"]
        key_name = name if name.count(".") == 1 else "servo." + name.rsplit(".", maxsplit=1)[-1]
        if key_name not in OPTIONS:
            self.fail(table, key, f"unknown model option {name!r}; options: {sorted(OPTIONS)}")
        try:
            OPTIONS[key_name].check(raw, src)
        except ModelError as e:
            raise ModelError(str(e)) from e
        return Override(name, raw, src, spread, what)
