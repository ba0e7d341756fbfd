"""A job's report as one self-contained HTML page: χ per iteration (log axis), the measure of the
drawn and the enhanced motion (χ against the drawn motion, each foot's final position and yaw
error, the fall — ``engine.measure``, as the CLI and the studio show it), the landing spread of
each foot on perturbed models (``engine.robust``, as ``simulate --robust``), the feet's
reference and simulated trajectories, the settings and the outcome.

Plots are inline SVG (no scripts, no external files). Used by the studio's *Download report* and
by `gaitstudio jobs report ID -o report.html`. The measure table carries every number in full
precision in a ``data-value`` attribute beside the rounded text.
"""

from __future__ import annotations

import html
import json
from typing import TYPE_CHECKING

import numpy as np

from engine.enhance import EnhanceSettings
from engine.enhance.program import measure_document, playing
from engine.errors import JobError
from engine.fileio import write_atomic
from engine.measure import Measurement, measure_model, measure_motion
from engine.reporting.landing import landing_svg
from engine.reporting.svg import svg_plot
from engine.robot import cached_robot
from engine.robust import robust_measure

if TYPE_CHECKING:
    from os import PathLike

    from engine.jobs import JobStore
    from engine.robot import Robot

FEET = ("left_foot", "right_foot")
COLORS = {"left_foot": "#1f6fd0", "right_foot": "#d07a1f"}
REPORT_MODELS, REPORT_SEED = 16, 1001  # the landing figure's fresh models (not a job's seed 0)


def feet_plots(robot: Robot, m: Measurement, when: str) -> str:
    """Two SVGs (forward x and height z [m] vs t [s]) of the feet, reference vs simulated."""
    out = []
    for axis, name in ((0, "x (forward) [m]"), (2, "z (height) [m]")):
        series = []
        for foot in FEET:
            i = robot.segment_index(foot)
            for kind, Ts, dashed in (("ref", m.Ts_ref, False), ("sim", m.Ts_dyn, True)):
                series.append((f"{foot} {kind}", m.times, Ts[:, i, axis, 3], COLORS[foot], dashed))
        out.append(svg_plot(series, f"{when}: feet {name}", "t [s]", name))
    fell = f"fell at {m.fall_time:.2f} s ({m.fall_reason})" if m.fell else "stood to the end"
    return f"<p>{html.escape(when)}: {html.escape(fell)}</p>" + "\n".join(out)


def _cell(key: str, value: float, text: str) -> str:
    """A table cell with the full-precision value in data-value (repr round-trips a float)."""
    return f'<td data-key="{key}" data-value="{value!r}">{html.escape(text)}</td>'


def measure_table(rows: list[tuple[str, str, Measurement]]) -> str:
    """The measure of each (id, label, Measurement) as an HTML table (id "measure")."""
    sides = list(rows[0][2].feet) if rows else []
    head = "".join(
        f"<th>{side} foot [mm]</th><th>{side} dx [mm]</th><th>{side} yaw [deg]</th>"
        for side in sides
    )
    body = []
    for key, label, m in rows:
        cells = [f"<td>{html.escape(label)}</td>", _cell("chi", m.chi, f"{m.chi:.6g}")]
        for side in sides:
            f = m.feet[side]
            cells.append(
                _cell(f"{side}.position_m", f.position_error, f"{1000 * f.position_error:.2f}")
            )
            cells.append(_cell(f"{side}.dx", f.dx, f"{1000 * f.dx:+.2f}"))
            cells.append(_cell(f"{side}.yaw_deg", f.yaw_error_deg, f"{f.yaw_error_deg:+.2f}"))
        fall = f"fell at {m.fall_time:.2f} s" if m.fell else "stood"
        cells.append(f'<td data-key="fell" data-value="{str(m.fell).lower()}">{fall}</td>')
        body.append(f'<tr data-motion="{key}">' + "".join(cells) + "</tr>")
    return (
        f'<table id="measure"><tr><th>motion</th><th>χ</th>{head}<th>fall</th></tr>'
        + "\n".join(body)
        + "</table>"
    )


def _g(x: float | None) -> str:
    """A number for the table ('-' where the store has none, e.g. ‖∇χ‖ at iteration 0)."""
    return "-" if x is None else f"{x:.4g}"


def landing_section(robot: Robot, job, settings: EnhanceSettings) -> str:
    """The landing-spread figure of what the job's document plays (its program, else the drawn
    motion) on REPORT_MODELS fresh models (seed REPORT_SEED; at least the job's ``robust`` N)."""
    doc = job.document(robot) if job.best_motion is not None else None
    drawn = job.motion
    motion, spec, what = drawn, settings, "as drawn"
    if doc is not None:
        play = playing(robot, doc)
        motion, spec, what = play.motion, play.settings, f"{play.simulated} as it plays"
    n = max(REPORT_MODELS, settings.robust)
    report = robust_measure(robot, drawn, motion, n, REPORT_SEED, spec)
    return landing_svg(report, f"the {what}")


def job_report_html(store: JobStore, job_id: int) -> str:
    """The report of job ``job_id`` in ``store`` as an HTML document (str)."""
    job = store.get(job_id)
    history = [h.to_dict() for h in store.history(job_id)]
    robot = cached_robot(job.robot)
    settings = EnhanceSettings.from_dict(job.settings)
    model = measure_model(robot, settings)  # the job's grid and weights: its χ
    it = np.array([h["iteration"] for h in history], dtype=float)
    chi = np.array([np.nan if h["chi"] is None else h["chi"] for h in history], dtype=float)
    grad = np.array([h["grad_norm"] or np.nan for h in history], dtype=float)
    chi_plot = svg_plot(
        [("χ", it, chi, "#1f6fd0", False), ("‖∇χ‖", it, grad, "#d07a1f", True)],
        "χ per iteration", "iteration", "χ (log)", log_y=True,
    )  # fmt: skip
    measured = [("drawn", "as drawn", measure_motion(model, job.motion, settings=settings))]
    best = job.best_motion
    if best is not None:  # the program as it plays (as the board plays it if export-aware)
        after = measure_document(robot, job.document(robot))
        measured.append(("enhanced", "enhanced (against the drawn motion)", after))
    landing = landing_section(robot, job, settings)
    before = feet_plots(robot, measured[0][2], "before (as authored)")
    after_plots = feet_plots(robot, measured[1][2], "after (enhanced)") if best is not None else ""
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
<h2>Measure (χ against the drawn motion, feet at the end)</h2>{measure_table(measured)}
<h2>Landing spread on perturbed models</h2>{landing}
<h2>χ per iteration</h2>{chi_plot}
<table id="history"><tr><th>iteration</th><th>attempt</th><th>χ</th><th>‖∇χ‖</th>
<th>simulations</th><th>wall time [s]</th></tr>{rows}</table>
<h2>Feet: reference (solid) vs simulated (dashed)</h2>{before}{after_plots}
<h2>Settings</h2><pre id="settings">{esc(json.dumps(job.settings, indent=2))}</pre>
<h2>Result</h2><pre id="result">{esc(json.dumps(job.result, indent=2))}</pre>
</body></html>
"""


def write_job_report(store: JobStore, job_id: int, path: str | PathLike) -> None:
    """Write the report of job ``job_id`` to ``path`` atomically (JobError if no such job)."""
    write_atomic(path, job_report_html(store, job_id), JobError)
