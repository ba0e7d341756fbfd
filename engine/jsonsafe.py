"""Numbers made safe for JSON and SQLite, which have no NaN or infinity."""

from __future__ import annotations

import math


def finite_or_none(x: float | None) -> float | None:
    """``x`` as a float if finite, else None (JSON ``null``, SQL ``NULL``)."""
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None
