"""Benchmark: `calibrate` sim to sim (issue #13). A hidden model makes the measurements; fit.

Hidden: floor friction 0.5, 1° of gear play, kp × 0.7, box soles (see HIDDEN). Measurements:
a servo bench log of the hidden servo (a 0.1 kg, 0.1 m pendulum, steps of 10–40°, ±0.2°
read-back noise) and trials of three drawn steps (3 cm left, 3 cm right, 4 cm left), two trials
each with ±1 mm / ±0.5° noise. As ``gaitstudio calibrate --bench LOG --trials CSV`` does, the
bench log fits the servo options (servo.kp, servo.backlash_deg: the trials hardly pin kp down,
see docs/calibration.md) and the trials the rest with those held: full mode foot.contact and
floor.friction, quick (``GAITSTUDIO_BENCH_QUICK=1``) floor.friction with the soles held.
Reports each estimate against the hidden value (within 20 %, or within its reported ±: the
profile interval's, engine/calibrate/fit.py) and the held-out 2.5 cm right step's predicted
landing against the hidden model's (2 mm, 1°). ``GAITSTUDIO_BENCH_TRIALS_ONLY=1``: no bench
log, the trials fit the servo options too (quick: servo.kp and servo.backlash_deg, the rest
held). Writes bench_calibrate[_trials_only].md and .json to results/.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path
from tempfile import TemporaryDirectory

import numpy as np

from engine.calibrate.bench import BenchFit, BenchLog, fit_bench, replay
from engine.calibrate.fit import fit_trials
from engine.calibrate.trials import predict, read_trials, write_trials
from engine.dynamics import DynamicModel
from engine.errors import StudioError
from engine.fileio import write_atomic
from engine.formats.native import save_motion
from engine.gaits import forward_step
from engine.robot import load_robot
from engine.robot.options import Override
from engine.robot.overrides import overrides_from_sets

# One contact point per sole with 1° of play makes every drawn step fall (measured), so the
# hidden soles are the table's box; the fit still tries every contact model in full mode.
HIDDEN = {"floor.friction": 0.5, "servo.backlash_deg": 1.0, "servo.kp": 10.5,
          "foot.contact": "box"}  # fmt: skip
STEPS = [(0.03, "left"), (0.03, "right"), (0.04, "left"), (0.025, "right")]
BENCH_FIT = ["servo.kp", "servo.backlash_deg"]


def bench_log(hidden, d: Path) -> BenchLog:
    """The hidden servo's bench log: commanded steps [deg] and the replayed angle ±0.2° noise."""
    t = np.arange(0.0, 4.0, 0.01)
    cmd = np.select([t < 1, t < 2, t < 3], [0.0, 40.0, -30.0], 10.0)
    angle = replay(hidden.description, BenchLog(d, 0.1, 0.1, t, cmd, np.zeros_like(t)))
    angle = angle + 0.2 * np.random.default_rng(5).standard_normal(t.size)
    return BenchLog(d / "bench.csv", 0.1, 0.1, t, cmd, angle)


def main(results_dir: Path) -> None:
    """Run the sim-to-sim calibration; write the table."""
    quick = os.environ.get("GAITSTUDIO_BENCH_QUICK", "") not in ("", "0")
    trials_only = os.environ.get("GAITSTUDIO_BENCH_TRIALS_ONLY", "") not in ("", "0")
    fit = ["floor.friction"] if quick else ["floor.friction", "foot.contact"]
    fit = (BENCH_FIT if quick else fit + BENCH_FIT) if trials_only else fit
    bench_fit = [] if trials_only else BENCH_FIT
    held = [Override(k, v, "bench: held") for k, v in HIDDEN.items()
            if k not in fit and k not in bench_fit]  # fmt: skip
    base = load_robot("khr1-21")
    hidden = load_robot(
        "khr1-21", overrides=overrides_from_sets([f"{k}={v}" for k, v in HIDDEN.items()])
    )
    with TemporaryDirectory() as tmp:
        d = Path(tmp)
        motions = [forward_step(base, length, foot) for length, foot in STEPS]
        names = [f"step{round(length * 1000)}{foot}.json" for length, foot in STEPS]
        for m, n in zip(motions, names, strict=True):
            save_motion(m, d / n, base)
        truth, fell = predict(DynamicModel(hidden), motions)
        rng = np.random.default_rng(0)
        rows = [(names[k], t, truth[k] + np.array([1.0, 1.0, 0.5] * 2) * rng.standard_normal(6),
                 fell[k]) for k in range(3) for t in ("a", "b")]  # fmt: skip
        (d / "trials.csv").write_text(write_trials(d / "trials.csv", rows))
        t0 = time.perf_counter()
        servo = (
            fit_bench([bench_log(hidden, d)], bench_fit, fixed=held)
            if bench_fit
            else BenchFit({}, {}, 0.0, 0)
        )
        held += [Override(k, v, "bench fit", servo.sigma[k]) for k, v in servo.values.items()]
        r = fit_trials(read_trials(d / "trials.csv"), fit, fixed=held)
        wall = time.perf_counter() - t0
    fitted = load_robot("khr1-21", overrides=tuple(held) + tuple(
        Override(k, v, "fit") for k, v in r.values.items()))  # fmt: skip
    pred, _ = predict(DynamicModel(fitted), [motions[3]])
    err = pred[0] - truth[3]
    est = {}
    for k, v in r.values.items():
        want = HIDDEN[k]
        ok = (
            v == want
            if isinstance(want, str)
            else abs(v - want) <= max(0.2 * abs(want), r.sigma[k])
        )
        est[k] = {"hidden": want, "estimate": v, "sigma": r.sigma.get(k), "ok": bool(ok),
                  "identifiable": r.identifiable[k], "from": "trials",
                  "interval": r.interval.get(k)}  # fmt: skip
    for k, v in servo.values.items():
        ok = abs(v - HIDDEN[k]) <= max(0.2 * abs(HIDDEN[k]), servo.sigma[k])
        est[k] = {"hidden": HIDDEN[k], "estimate": v, "sigma": servo.sigma[k], "ok": bool(ok),
                  "identifiable": True, "from": "bench log", "interval": None}  # fmt: skip
    doc = {
        "quick": quick, "trials_only": trials_only, "estimates": est,
        "rms_mm": r.rms_mm, "rms_deg": r.rms_deg,
        "evaluations": r.evaluations, "bench_evaluations": servo.evaluations, "wall_s": wall,
        "held_out_error_mm": float(np.abs(err[[0, 1, 3, 4]]).max()),
        "held_out_error_deg": float(np.abs(err[[2, 5]]).max()),
    }  # fmt: skip
    lines = [
        "# calibrate, sim to sim"
        + (" (quick)" if quick else "")
        + (", trials only" if trials_only else ", bench log + trials"),
        "",
        "| option | from | hidden | estimate | ± | identifiable | within 20 % or ± |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for k, e in est.items():
        v, sd = e["estimate"], e["sigma"]
        shown = f"{v:.4g}" if isinstance(v, float) else v
        sd = f"{sd:.3g}" if isinstance(sd, float) else "–"
        lines.append(f"| {k} | {e['from']} | {e['hidden']} | {shown} | {sd} | "
                     f"{e['identifiable']} | {e['ok']} |")  # fmt: skip
    lines += ["", f"fit RMS {r.rms_mm:.2f} mm, {r.rms_deg:.2f}°; {r.evaluations} model evaluations "
              f"({servo.evaluations} rig replays), "
              f"{wall:.0f} s; held-out 2.5 cm right step: worst {doc['held_out_error_mm']:.2f} mm, "
              f"{doc['held_out_error_deg']:.2f}° (goal 2 mm, 1°)"]  # fmt: skip
    text = "\n".join(lines) + "\n"
    results_dir.mkdir(parents=True, exist_ok=True)
    stem = "bench_calibrate_trials_only" if trials_only else "bench_calibrate"
    write_atomic(results_dir / f"{stem}.json", json.dumps(doc, indent=2) + "\n", StudioError)
    write_atomic(results_dir / f"{stem}.md", text, StudioError)
    print(text, flush=True)
