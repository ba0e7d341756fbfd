"""The landing-spread figure: where each foot lands over N perturbed models, seen from above.

One inline SVG panel per foot, in millimetres relative to the drawn landing (x forward, y left):
a cross at the drawn landing, a point per model (red where that model fell) and the p90 ellipse
(``engine.robust.evaluate.p90_ellipse``). Used by the job report (engine/reporting/job_report.py).
"""

from __future__ import annotations

import html

import numpy as np

from engine.robust import RobustReport

S, PAD = 220, 26  # panel size and margin [px]
COLORS = {"left": "#1f6fd0", "right": "#d07a1f"}
FALL = "#d01f1f"


def landing_svg(report: RobustReport, title: str) -> str:
    """The figure (an HTML fragment: a caption and one SVG per foot) of ``report``."""
    d = report.to_dict()
    panels = [_panel(report, side) for side in report.feet]
    caption = (
        f"{html.escape(title)}: {d['n']} perturbed models (seed {d['seed']}), fell in "
        f"{d['falls']} ({100 * d['fall_rate']:.0f} %); χ median {d['chi_median']:.4g}, p90 "
        f"{d['chi_p90']:.4g}; "
        + "; ".join(
            f"{side} foot landing p90 {f['pos_mm_p90']:.2f} mm, yaw p90 {f['yaw_deg_p90']:.2f}°"
            for side, f in d["feet"].items()
        )
    )
    return (
        f'<div class="landing" data-fall-rate="{d["fall_rate"]!r}"><p>{caption}</p>'
        + "".join(panels)
        + "</div>"
    )


def _panel(report: RobustReport, side: str) -> str:
    """One foot's panel: points, p90 ellipse and the drawn landing, mm about the drawn one."""
    foot = report.feet[side]
    ref = np.array(foot.reference)
    pts = 1000.0 * (foot.landings - ref)  # (N, 2) [mm]
    (cx, cy), (a, b), angle = foot.ellipse
    c = 1000.0 * (np.array([cx, cy]) - ref)
    reach = max(float(np.max(np.abs(pts))) if pts.size else 0.0, 1000.0 * max(a, b) + abs(c).max())
    half = max(1.0, 1.15 * reach)  # [mm] the panel shows ±half

    def px(x: float, y: float) -> tuple[float, float]:  # forward up, left to the left
        return PAD + (half - y) / (2 * half) * (S - 2 * PAD), PAD + (half - x) / (2 * half) * (
            S - 2 * PAD
        )

    k = (S - 2 * PAD) / (2 * half)  # px per mm
    col = COLORS.get(side, "#444")
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{S}" height="{S}" data-foot="{side}">',
           f'<text x="{S / 2}" y="14" text-anchor="middle" font-size="11">{side} foot '
           f"(±{half:.1f} mm)</text>",
           f'<rect x="{PAD}" y="{PAD}" width="{S - 2 * PAD}" height="{S - 2 * PAD}" fill="none" '
           'stroke="#999"/>']  # fmt: skip
    ex, ey = px(c[0], c[1])
    rot = -angle - 90.0  # the ellipse's angle is from world x; screen x is world −y
    out.append(f'<ellipse class="p90" cx="{ex:.1f}" cy="{ey:.1f}" rx="{1000 * a * k:.1f}" '
               f'ry="{1000 * b * k:.1f}" transform="rotate({rot:.1f} {ex:.1f} {ey:.1f})" '
               f'fill="none" stroke="{col}" stroke-dasharray="4,2"/>')  # fmt: skip
    for (x, y), fell in zip(pts, report.fell, strict=True):
        u, v = px(float(x), float(y))
        out.append(f'<circle class="model" cx="{u:.1f}" cy="{v:.1f}" r="2.5" '
                   f'fill="{FALL if fell else col}"/>')  # fmt: skip
    u, v = px(0.0, 0.0)
    out.append(f'<path class="drawn" d="M{u - 6:.1f},{v:.1f}H{u + 6:.1f}M{u:.1f},{v - 6:.1f}'
               f'V{v + 6:.1f}" stroke="#000" stroke-width="1.5"/>')  # fmt: skip
    out.append(f'<text x="{S / 2}" y="{S - 8}" text-anchor="middle" font-size="10">'
               "+ drawn landing · dots: models · dashed: p90</text>")  # fmt: skip
    out.append("</svg>")
    return "\n".join(out)
