"""Inline SVG line plots for self-contained HTML pages (no scripts, no external files)."""

from __future__ import annotations

import html
import math

import numpy as np

W, H, PAD = 560, 220, 44


def svg_plot(series: list[tuple[str, np.ndarray, np.ndarray, str, bool]], title: str,
             xlabel: str, ylabel: str, log_y: bool = False) -> str:  # fmt: skip
    """An SVG line plot; ``series``: (label, x, y, colour, dashed)."""
    xs = np.concatenate([s[1] for s in series]) if series else np.zeros(1)
    ys = np.concatenate([s[2] for s in series]) if series else np.zeros(1)
    ok = np.isfinite(ys) & ((ys > 0) if log_y else True)
    ys_t = np.log10(ys[ok]) if log_y else ys[ok]
    x0, x1 = (float(xs.min()), float(xs.max())) if xs.size else (0.0, 1.0)
    y0, y1 = (float(ys_t.min()), float(ys_t.max())) if ys_t.size else (0.0, 1.0)
    x1, y1 = (x1 if x1 > x0 else x0 + 1.0), (y1 if y1 > y0 else y0 + 1e-3)

    def px(x, y):
        return PAD + (x - x0) / (x1 - x0) * (W - 2 * PAD), H - PAD + (y0 - y) / (y1 - y0) * (
            H - 2 * PAD
        )

    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}">']
    parts.append(f'<text x="{W / 2}" y="16" text-anchor="middle">{html.escape(title)}</text>')
    parts.append(
        f'<rect x="{PAD}" y="{PAD}" width="{W - 2 * PAD}" height="{H - 2 * PAD}" '
        'fill="none" stroke="#999"/>'
    )
    for y in (y0, y1):
        label = f"{10**y:.3g}" if log_y else f"{y:.3g}"
        parts.append(f'<text x="{PAD - 4}" y="{px(x0, y)[1] + 4:.1f}" text-anchor="end" '
                     f'font-size="10">{label}</text>')  # fmt: skip
    for x in (x0, x1):
        parts.append(f'<text x="{px(x, y0)[0]:.1f}" y="{H - PAD + 14}" text-anchor="middle" '
                     f'font-size="10">{x:.3g}</text>')  # fmt: skip
    parts.append(f'<text x="{W / 2}" y="{H - 6}" text-anchor="middle" font-size="11">'
                 f"{html.escape(xlabel)}</text>")  # fmt: skip
    parts.append(f'<text x="12" y="{H / 2}" font-size="11" transform="rotate(-90 12 {H / 2})" '
                 f'text-anchor="middle">{html.escape(ylabel)}</text>')  # fmt: skip
    for i, (label, x, y, color, dashed) in enumerate(series):
        y = np.asarray(y, dtype=float)
        good = np.isfinite(y) & ((y > 0) if log_y else True)
        yt = np.where(good, np.log10(np.where(good, y, 1.0)) if log_y else y, np.nan)
        pts = " ".join(
            f"{a:.1f},{b:.1f}"
            for a, b in (px(u, v) for u, v in zip(x, yt, strict=True))
            if math.isfinite(b)
        )
        dash = ' stroke-dasharray="5,3"' if dashed else ""
        parts.append(f'<polyline points="{pts}" fill="none" stroke="{color}"{dash}/>')
        parts.append(f'<text x="{W - PAD + 4}" y="{PAD + 12 * i + 10}" font-size="10" '
                     f'fill="{color}">{html.escape(label)}</text>')  # fmt: skip
    parts.append("</svg>")
    return "\n".join(parts)
