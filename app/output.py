"""Terminal output helpers for the commands: tables and JSON."""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence
from typing import Any, TextIO


def print_table(
    headers: Sequence[str], rows: Sequence[Sequence[Any]], out: TextIO | None = None
) -> None:
    """Print ``rows`` as an aligned text table under ``headers`` (to stdout by default)."""
    out = out or sys.stdout
    cells = [[str(h) for h in headers]] + [[_cell(v) for v in row] for row in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(headers))]
    for k, row in enumerate(cells):
        out.write(
            "  ".join(
                c.rjust(w) if _numeric(c) else c.ljust(w) for c, w in zip(row, widths, strict=True)
            )
        )
        out.write("\n")
        if k == 0:
            out.write("  ".join("-" * w for w in widths) + "\n")


def print_json(obj: Any, out: TextIO | None = None) -> None:
    """Print ``obj`` as indented JSON (to stdout by default)."""
    out = out or sys.stdout
    json.dump(obj, out, indent=2, ensure_ascii=False)
    out.write("\n")


def print_settings(settings: dict[str, Any], out: TextIO | None = None, indent: str = "  ") -> None:
    """Print a settings dict one ``name  value`` line each, names aligned (values as JSON)."""
    out = out or sys.stdout
    out.write(f"{indent}settings:\n")
    if not settings:
        out.write(f"{indent}  (none)\n")
        return
    width = max(len(str(k)) for k in settings)
    for key in sorted(settings):
        value = json.dumps(settings[key], ensure_ascii=False)
        out.write(f"{indent}  {str(key).ljust(width)}  {value}\n")


def _cell(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def _numeric(c: str) -> bool:
    try:
        float(c)
    except ValueError:
        return False
    return True
