"""What ``gaitstudio calibrate`` writes: the overlay TOML, the HTML report, the JSON summary."""

from __future__ import annotations

import html
import json
import math
import time
from pathlib import Path

import numpy as np

from engine.calibrate.fit import FitResult
from engine.calibrate.trials import OUTCOME


def bench_overlay_text(
    base: str, values: dict, sigma: dict, fixed, bench_path: Path, rms_deg: float
) -> str:
    """The overlay TOML of a bench-only fit (all-servo values with ±, --set values held)."""
    stamp = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    src = f"gaitstudio calibrate {stamp}: bench log {bench_path.name}; fit RMS {rms_deg:.3f} deg"
    tables: dict[str, list[str]] = {"servo": []}
    for name, v in values.items():
        tables["servo"].append(
            f"{name.split('.', 1)[1]} = {{ value = {v:.6g}, uncertainty = {sigma[name]:.6g}, "
            'source = "bench fit" }'
        )
    for o in fixed:
        table, key = o.name.rsplit(".", 1)
        entry = f'{{ value = {json.dumps(o.value)}, source = "fixed (--set)" }}'
        tables.setdefault(table, []).append(f"{key} = {entry}")
    lines = [f"base = {json.dumps(base)}", 'description = "calibrated"',
             f"source = {json.dumps(src)}"]  # fmt: skip
    for table in sorted(tables):
        lines += ["", f"[{table}]", *tables[table]]
    return "\n".join(lines) + "\n"


def overlay_text(r: FitResult, trials_path: Path) -> str:
    """The overlay TOML of a fit: base, source, each value with its ± and where it came from."""
    stamp = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    src = (f"gaitstudio calibrate {stamp}: {len(r.trials)} trials of "
           f"{len({t.motion for t in r.trials})} motions in {trials_path.name}; "
           f"fit RMS {r.rms_mm:.2f} mm, {r.rms_deg:.2f} deg")  # fmt: skip
    lines = [f"base = {json.dumps(r.base)}", f"description = {json.dumps('calibrated')}",
             f"source = {json.dumps(src)}"]  # fmt: skip
    tables: dict[str, list[str]] = {}
    for name, value in [(o.name, o.value) for o in r.fixed] + list(r.values.items()):
        parts = name.split(".")
        table, key = ".".join(parts[:-1]), parts[-1]
        if name in r.values and isinstance(value, float):
            sd = r.sigma.get(name, math.nan)
            note = "fit" if r.identifiable.get(name) else "fit, not identifiable from these trials"
            unc = f", uncertainty = {sd:.6g}" if math.isfinite(sd) else ""
            entry = f"{{ value = {value:.6g}{unc}, source = {json.dumps(note)} }}"
        elif name in r.values:
            entry = f'{{ value = {json.dumps(value)}, source = "fit (best choice)" }}'
        else:
            o = next(o for o in r.fixed if o.name == name)
            unc = f", uncertainty = {o.uncertainty:.6g}" if o.uncertainty is not None else ""
            what = json.dumps(o.origin or "fixed (--set)")
            shown = f"{value:.6g}" if isinstance(value, float) else json.dumps(value)
            entry = f"{{ value = {shown}{unc}, source = {what} }}"
        tables.setdefault(table, []).append(f"{key} = {entry}")
    for table in sorted(tables):
        lines += ["", f"[{table}]", *tables[table]]
    return "\n".join(lines) + "\n"


def summary(r: FitResult) -> dict:
    """JSON-ready summary: estimates, ±, identifiability, RMS, per-trial predicted vs measured."""
    return {
        "base": r.base,
        "estimates": {
            n: {
                "value": v,
                "sigma": _num(r.sigma.get(n)),
                "identifiable": r.identifiable[n],
                "span": list(r.spans[n]) if n in r.spans else None,
                "interval": list(r.interval[n]) if n in r.interval else None,
            }  # fmt: skip
            for n, v in r.values.items()
        },
        "rms_mm": r.rms_mm,
        "rms_deg": r.rms_deg,
        "cost": r.cost,
        "evaluations": r.evaluations,
        "trials": [
            {
                "motion": str(t.motion),
                "trial": t.trial,
                "line": t.line,
                "measured": dict(zip(OUTCOME, map(float, m), strict=True)),
                "predicted": dict(zip(OUTCOME, map(float, p), strict=True)),
                "fell": t.fell,
                "fell_predicted": bool(f),
            }  # fmt: skip
            for t, m, p, f in zip(r.trials, r.measured, r.predicted, r.fell_predicted, strict=True)
        ],
    }


def report_html(r: FitResult) -> str:
    """A self-contained HTML report: estimates with ±, residuals, predicted vs measured."""
    esc = html.escape
    est = "".join(
        f"<tr><td>{esc(n)}</td><td>{esc(_fmt(v))}</td><td>{esc(_fmt(r.sigma.get(n)))}</td>"
        f"<td>{esc(str(list(r.spans.get(n, ())) or ''))}</td>"
        f"<td>{esc(_fmt_interval(r.interval.get(n)))}</td>"
        f"<td>{'yes' if r.identifiable[n] else 'no'}</td></tr>"
        for n, v in r.values.items()
    )
    head = "".join(f"<th>{c} measured</th><th>predicted</th>" for c in OUTCOME)
    rows = ""
    for t, m, p in zip(r.trials, r.measured, r.predicted, strict=True):
        cells = "".join(f"<td>{a:.2f}</td><td>{b:.2f}</td>" for a, b in zip(m, p, strict=True))
        rows += f"<tr><td>{esc(t.motion.name)}</td><td>{esc(t.trial)}</td>{cells}</tr>"
    err = np.abs(r.predicted - r.measured)[~r.fell_measured]
    worst = f"{err.max():.2f}" if err.size else "-"
    return f"""<!doctype html><html><head><meta charset="utf-8"><title>calibration</title>
<style>body{{font-family:sans-serif}}td,th{{padding:2px 6px;border-bottom:1px solid #ccc}}</style>
</head><body><h1>Calibration of {esc(r.base)}</h1>
<p>{len(r.trials)} trials; fit RMS {r.rms_mm:.2f} mm (x, y), {r.rms_deg:.2f}° (yaw);
worst residual {worst}; {r.evaluations} model evaluations.</p>
<h2>Estimates</h2><table><tr><th>option</th><th>value</th><th>±</th><th>span</th>
<th>1σ profile interval</th><th>identifiable</th></tr>{est}</table>
<h2>Predicted vs measured (mm, °)</h2><table><tr><th>motion</th><th>trial</th>{head}</tr>{rows}
</table></body></html>
"""


def _fmt_interval(iv) -> str:
    return "–" if iv is None else f"[{iv[0]:.4g}, {iv[1]:.4g}]"


def _num(v):
    return None if v is None or not math.isfinite(v) else float(v)


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.4g}" if math.isfinite(v) else "–"
    return "–" if v is None else str(v)
