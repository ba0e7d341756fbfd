"""A job's report as one self-contained HTML page: χ per iteration (log axis), the feet's
reference and simulated trajectories before and after enhancement, the settings and the outcome.

Plots are inline SVG (no scripts, no external files). Used by the studio's *Download report* and
by `gaitstudio jobs report ID -o report.html`.
"""

from __future__ import annotations

import html
import json
import math

import numpy as np

from engine.errors import JobError

W, H, PAD = 560, 220, 44
FEET = ("left_foot", "right_foot")
COLORS = {"left_foot": "#1f6fd0", "right_foot": "#d07a1f"}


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


def feet_plots(robot, model, motion, when: str) -> str:
    """Two SVGs (forward x and height z [m] vs t [s]) of the feet, reference vs simulated."""
    from studio.preview import simulate_motion

    r = simulate_motion(robot, model, motion)
    out = []
    for axis, name in ((0, "x (forward) [m]"), (2, "z (height) [m]")):
        series = []
        for foot in FEET:
            i = robot.segment_index(foot)
            for kind, Ts, dashed in (("ref", r.Ts_ref, False), ("sim", r.Ts_dyn, True)):
                series.append((f"{foot} {kind}", r.times, Ts[:, i, axis, 3], COLORS[foot], dashed))
        out.append(svg_plot(series, f"{when}: feet {name}", "t [s]", name))
    fell = f"fell at {r.fall_time:.2f} s ({r.fall_reason})" if r.fell else "stood to the end"
    return f"<p>{html.escape(when)}: {html.escape(fell)}</p>" + "\n".join(out)


def _g(x: float | None) -> str:
    """A number for the table ('-' where the store has none, e.g. ‖∇χ‖ at iteration 0)."""
    return "-" if x is None else f"{x:.4g}"


def job_report_html(store, job_id: int) -> str:
    """The report of job ``job_id`` in ``store`` as an HTML document (str)."""
    from engine.dynamics import DynamicModel
    from engine.robot import cached_robot

    job = store.get(job_id)
    history = [h.to_dict() for h in store.history(job_id)]
    robot = cached_robot(job.robot)
    model = DynamicModel(robot)
    it = np.array([h["iteration"] for h in history], dtype=float)
    chi = np.array([np.nan if h["chi"] is None else h["chi"] for h in history], dtype=float)
    grad = np.array([h["grad_norm"] or np.nan for h in history], dtype=float)
    chi_plot = svg_plot(
        [("χ", it, chi, "#1f6fd0", False), ("‖∇χ‖", it, grad, "#d07a1f", True)],
        "χ per iteration", "iteration", "χ (log)", log_y=True,
    )  # fmt: skip
    before = feet_plots(robot, model, job.motion, "before (as authored)")
    best = job.best_motion
    after = feet_plots(robot, model, best, "after (enhanced)") if best is not None else ""
    rows = "\n".join(
        f"<tr><td>{h['iteration']}</td><td>{h['attempt']}</td><td>{h['chi']}</td>"
        f"<td>{_g(h['grad_norm'])}</td><td>{h['simulations']}</td><td>{h['wall_time']:.2f}</td></tr>"
        for h in history
    )
    esc = html.escape
    return f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>gaitstudio job {job.id}</title>
<style>body{{font-family:sans-serif;max-width:1200px;margin:1em auto}}
table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:2px 6px}}</style></head>
<body><h1>Job {job.id}: {esc(job.name)}</h1>
<p>robot {esc(job.robot)} · state <b>{esc(str(job.state))}</b> · attempts {job.attempts}
· best χ {job.best_chi}{(" · " + esc(job.error)) if job.error else ""}</p>
<h2>χ per iteration</h2>{chi_plot}
<table id="history"><tr><th>iteration</th><th>attempt</th><th>χ</th><th>‖∇χ‖</th>
<th>simulations</th><th>wall time [s]</th></tr>{rows}</table>
<h2>Feet: reference (solid) vs simulated (dashed)</h2>{before}{after}
<h2>Settings</h2><pre id="settings">{esc(json.dumps(job.settings, indent=2))}</pre>
<h2>Result</h2><pre id="result">{esc(json.dumps(job.result, indent=2))}</pre>
</body></html>
"""


def write_job_report(store, job_id: int, path) -> None:
    """Write the report of job ``job_id`` to ``path`` atomically (JobError if no such job)."""
    import os
    import tempfile
    from pathlib import Path

    text = job_report_html(store, job_id)
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent or ".", prefix=f".{path.name}.")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, path)
    except OSError as e:
        Path(tmp).unlink(missing_ok=True)
        raise JobError(f"cannot write the report to {path}: {e}") from e
