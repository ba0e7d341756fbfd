"""Project-wide style gates from DEVELOPERS.md / style.md §7 that a linter does not check."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("engine", "studio", "app", "models")
MAX_MODULE_LINES = 400


def _modules(*packages: str) -> list[Path]:
    return sorted(p for pkg in packages for p in (ROOT / pkg).rglob("*.py"))


def test_engine_never_imports_viser():
    offenders = [
        str(p.relative_to(ROOT))
        for p in _modules("engine")
        if re.search(r"^\s*(import|from)\s+viser", p.read_text(), re.M)
    ]
    assert offenders == []


def test_library_code_logs_instead_of_printing():
    offenders = [
        str(p.relative_to(ROOT))
        for p in _modules("engine", "studio")
        if re.search(r"^\s*print\(", p.read_text(), re.M)
    ]
    assert offenders == []


def test_modules_are_small_enough_to_read_in_one_sitting():
    long = {
        str(p.relative_to(ROOT)): n
        for p in _modules(*PACKAGES)
        if (n := len(p.read_text().splitlines())) > MAX_MODULE_LINES
    }
    assert long == {}
