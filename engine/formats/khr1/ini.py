"""A strict INI reader for HeartToHeart files that keeps line numbers for error messages."""

from __future__ import annotations

from dataclasses import dataclass, field

from engine.errors import FormatError
from engine.formats.khr1.fileio import board_int


@dataclass
class Section:
    """One ``[name]`` section: its line number and ``key → (value, line)``."""

    name: str
    line: int
    entries: dict[str, tuple[str, int]] = field(default_factory=dict)

    def get(self, key: str, default: str | None = None) -> str | None:
        """The raw value of ``key``, or ``default``."""
        return self.entries[key][0] if key in self.entries else default

    def line_of(self, key: str) -> int:
        """Line number of ``key`` (the section's if absent)."""
        return self.entries[key][1] if key in self.entries else self.line


@dataclass
class IniFile:
    """Parsed sections by name, with typed accessors that raise FormatError naming the line."""

    source: str
    sections: dict[str, Section]

    def section(self, name: str) -> Section:
        """Section ``name``; a missing one raises FormatError."""
        if name not in self.sections:
            raise FormatError(f"{self.source}: section [{name}] is missing")
        return self.sections[name]

    def _raw(self, sec: Section, key: str) -> str:
        value = sec.get(key)
        if value is None:
            raise FormatError(f"{self.source}: line {sec.line}: [{sec.name}] has no {key}=")
        return value

    def integer(self, sec: Section, key: str, lo: int | None = None, hi: int | None = None) -> int:
        """Integer value of ``key`` in ``lo…hi``."""
        raw = self._raw(sec, key)
        v = _to_int(raw, f"{self.source}: line {sec.line_of(key)}: [{sec.name}] {key}")
        _check_range(v, lo, hi, f"{self.source}: line {sec.line_of(key)}: [{sec.name}] {key}")
        return v

    def integers(self, sec: Section, key: str, n: int, lo: int, hi: int) -> list[int]:
        """Exactly ``n`` comma-separated integers in ``lo…hi``."""
        raw = self._raw(sec, key)
        where = f"{self.source}: line {sec.line_of(key)}: [{sec.name}] {key}"
        parts = raw.split(",")
        if len(parts) != n:
            raise FormatError(f"{where}: {len(parts)} values, expected {n}")
        out = []
        for i, p in enumerate(parts):
            v = _to_int(p, f"{where} field {i + 1}")
            _check_range(v, lo, hi, f"{where} field {i + 1}")
            out.append(v)
        return out


def parse_ini(text: str, source: str) -> IniFile:
    """Sections of ``text``; a key outside a section, a line without ``=``, or a duplicate
    section or key raises FormatError with its line number."""
    sections: dict[str, Section] = {}
    current: Section | None = None
    for n, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith(";"):
            continue
        if line.startswith("["):
            if not line.endswith("]") or len(line) < 3:
                raise FormatError(f"{source}: line {n}: malformed section header {line[:40]!r}")
            name = line[1:-1].strip()
            if name in sections:
                raise FormatError(f"{source}: line {n}: section [{name}] appears twice")
            current = sections[name] = Section(name, n)
            continue
        if "=" not in line:
            raise FormatError(f"{source}: line {n}: expected key=value, got {line[:40]!r}")
        if current is None:
            raise FormatError(f"{source}: line {n}: key=value before any [section]")
        key, value = line.split("=", 1)
        key = key.strip()
        if key in current.entries:
            raise FormatError(f"{source}: line {n}: [{current.name}] {key} appears twice")
        current.entries[key] = (value.strip(), n)
    if not sections:
        raise FormatError(f"{source}: no [sections]: not an INI (.RCB) file")
    return IniFile(source, sections)


def _to_int(raw: str, where: str) -> int:
    v = board_int(raw)
    if v is None:
        raise FormatError(f"{where}: {raw.strip()[:20]!r} is not an integer")
    return v


def _check_range(v: int, lo: int | None, hi: int | None, where: str) -> None:
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        raise FormatError(f"{where}: {v} is outside {lo}…{hi}")
