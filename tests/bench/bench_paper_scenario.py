"""Benchmark: the paper's scenario (issue #13 item 4) as a calibration experiment.

The paper (seed §5, method.md §7): drawn forward steps led by the right foot, 2.5 / 3 / 4 / 5 cm,
made its Dymola model "step askew and turn about 7–11 degrees right". Taken as measurements:
one trial per step, both soles' yaw −7 … −11° (counter-clockwise positive, so right is
negative; assigned linearly in the step length, 2.5 cm → −7°, 5 cm → −11°), both soles ending
the step length ahead (x = length, y = 0; the paper gives no positions, so they are weighted
with a 10 mm accuracy against 0.5° for the yaw), no fall.

Stage 1 screens candidate models within the physical ranges (each: all four steps in one
batched call): the contact models, gear play, dead band, floor friction and servo gain.
Stage 2 (full mode only) calibrates from the best screened candidate with ``fit_trials`` (the
engine of ``gaitstudio calibrate --trials``) over the continuous options of FIT, within the
table's uncertainty spans. The verdict: reproduced when every step turns right by 6–12° and none
falls; "turns right" when none falls, every step turns right and the mean turn is 7–11°.
Quick (``GAITSTUDIO_BENCH_QUICK=1``): the QUICK candidates, no stage 2.
Writes bench_paper_scenario.md / .json, paper_trials.csv and (full) paper-dymola.values.txt
to results/.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import numpy as np

from engine.calibrate.fit import fit_trials
from engine.calibrate.trials import Trial, predict, write_trials
from engine.dynamics import DynamicModel
from engine.errors import StudioError
from engine.fileio import write_atomic
from engine.formats.native import save_motion
from engine.gaits import forward_step
from engine.robot import load_robot
from engine.robot.options import Override
from engine.robot.overrides import overrides_from_sets

LENGTHS_M = (0.025, 0.03, 0.04, 0.05)
TURNS_DEG = tuple(-(7.0 + 4.0 * (length - 0.025) / 0.025) for length in LENGTHS_M)
CANDIDATES: tuple[tuple[str, ...], ...] = (
    (),
    ("foot.contact=point",),
    ("foot.contact=point", "servo.backlash_deg=0.2"),
    ("foot.contact=point", "servo.backlash_deg=0.5"),
    ("foot.contact=point", "servo.deadband_deg=0.25"),
    ("foot.contact=point", "servo.deadband_deg=0.5"),
    ("foot.contact=point", "floor.friction=0.3"),
    ("foot.contact=point", "floor.friction=0.5"),
    ("foot.contact=point", "servo.kp=10"),
    ("foot.contact=point", "servo.kp=22"),
    ("foot.contact=point", "foot.condim=4"),
    ("foot.contact=point", "foot.condim=4", "floor.torsional_friction=0.01"),
    ("foot.contact=point", "foot.condim=4", "floor.impratio=10"),
    ("foot.contact=point", "foot.condim=4", "floor.impratio=5"),
    ("foot.contact=point", "foot.condim=4", "floor.impratio=10", "floor.friction=0.5"),
    ("foot.contact=point", "foot.condim=4", "floor.impratio=10", "floor.friction=1.2"),
    ("foot.contact=point", "foot.condim=4", "floor.impratio=10", "servo.kp=10"),
    ("foot.contact=point", "foot.condim=4", "floor.impratio=10", "servo.kp=22"),
    ("foot.contact=point", "foot.condim=4", "floor.impratio=10", "servo.deadband_deg=0.25"),
    ("foot.contact=corners",),
    ("foot.contact=corners", "servo.backlash_deg=1.0"),
    ("foot.contact=corners", "servo.backlash_deg=2.0"),
    ("foot.contact=corners", "floor.friction=0.5", "servo.backlash_deg=1.0"),
    ("servo.backlash_deg=2.0",),
    ("servo.backlash_deg=2.0", "floor.friction=0.5"),
    ("servo.deadband_deg=2.0",),
    ("servo.kp=12", "servo.backlash_deg=1.0"),
    ("servo.kp=18", "servo.backlash_deg=2.0"),
)
QUICK = (
    (),
    ("foot.contact=point",),
    ("foot.contact=point", "servo.backlash_deg=0.5"),
    ("foot.contact=point", "foot.condim=4", "floor.impratio=10"),
    ("servo.backlash_deg=2.0",),
)
FIT = ("floor.impratio", "floor.friction")  # the gear play makes one-point soles fall
SIGMA_MM, SIGMA_DEG = 10.0, 0.5


def reproduced(yaw_deg: np.ndarray, fell: np.ndarray) -> bool:
    """Whether every step turned right by 6–12° (both soles) and none fell."""
    return bool(not fell.any() and np.all((yaw_deg <= -6.0) & (yaw_deg >= -12.0)))


def turns_right(yaw_deg: np.ndarray, fell: np.ndarray) -> bool:
    """The weaker reading: no fall, every step turns right (both soles), mean turn 7–11°."""
    return bool(not fell.any() and np.all(yaw_deg < 0.0) and 7.0 <= -yaw_deg.mean() <= 11.0)


def main(results_dir: Path) -> None:
    """Screen the candidates (and calibrate in full mode); write the outcome."""
    quick = os.environ.get("GAITSTUDIO_BENCH_QUICK", "") not in ("", "0")
    results_dir.mkdir(parents=True, exist_ok=True)
    base = load_robot("khr1-21")
    motions = [forward_step(base, length, "right") for length in LENGTHS_M]
    names = [f"paper_step{round(length * 1000)}right.json" for length in LENGTHS_M]
    for m, n in zip(motions, names, strict=True):
        save_motion(m, results_dir / n, base)
    rows = [
        (n, "paper", (1000 * length, 0.0, turn, 1000 * length, 0.0, turn), False)
        for n, length, turn in zip(names, LENGTHS_M, TURNS_DEG, strict=True)
    ]
    csv_path = results_dir / "paper_trials.csv"
    write_atomic(csv_path, write_trials(csv_path, rows), StudioError)
    want = np.array(TURNS_DEG)
    screened = []
    for sets in QUICK if quick else CANDIDATES:
        t0 = time.perf_counter()
        robot = load_robot("khr1-21", overrides=overrides_from_sets(list(sets)))
        out, fell = predict(DynamicModel(robot), motions)
        yaw = out[:, [2, 5]]
        err = np.where(fell[:, None], np.nan, yaw - want[:, None])
        screened.append({
            "sets": list(sets), "left_yaw_deg": yaw[:, 0].tolist(),
            "right_yaw_deg": yaw[:, 1].tolist(), "fell": fell.tolist(),
            "rms_yaw_error_deg": float(np.sqrt(np.nanmean(err**2))) if not fell.all() else None,
            "reproduced": reproduced(yaw, fell), "wall_s": time.perf_counter() - t0,
        })  # fmt: skip
    ok = [s for s in screened if s["rms_yaw_error_deg"] is not None]
    best = min(ok, key=lambda s: (sum(s["fell"]), s["rms_yaw_error_deg"])) if ok else None
    doc: dict = {"quick": quick, "turns_deg": list(TURNS_DEG), "lengths_m": list(LENGTHS_M),
                 "screened": screened, "best": best, "fit": None}  # fmt: skip
    if best is not None and not quick:
        held = [o for o in overrides_from_sets(best["sets"]) if o.name not in FIT]
        trials = [Trial(results_dir / n, "paper", r[2], False, k + 2)
                  for k, (n, r) in enumerate(zip(names, rows, strict=True))]  # fmt: skip
        r = fit_trials(trials, list(FIT), fixed=held, sigma_mm=SIGMA_MM, sigma_deg=SIGMA_DEG,
                       max_nfev=6)  # fmt: skip
        fitted = load_robot("khr1-21", overrides=tuple(held) + tuple(
            Override(k, v, "fit") for k, v in r.values.items()))  # fmt: skip
        out, fell = predict(DynamicModel(fitted), motions)
        doc["fit"] = {"held": best["sets"], "values": r.values, "sigma": r.sigma,
                      "rms_deg": r.rms_deg, "right_yaw_deg": out[:, 5].tolist(),
                      "left_yaw_deg": out[:, 2].tolist(), "fell": fell.tolist(),
                      "reproduced": reproduced(out[:, [2, 5]], fell),
                      "turns_right": turns_right(out[:, [2, 5]], fell)}  # fmt: skip
        overlay = (
            "\n".join(
                [
                    'base = "khr1-21"',
                    'description = "paper-dymola (bench_paper_scenario)"',
                    f'source = "bench_paper_scenario: {", ".join(best["sets"])}; fit {FIT}"',
                    "",
                    *(f"# {o.name} = {o.value!r} (held)" for o in held),
                    *(f"# {k} = {v:.4g} ± {r.sigma[k]:.2g} (fit)" for k, v in r.values.items()),
                ]
            )
            + "\n"
        )  # the values as comments: models/khr1/overlays/paper-dymola.toml is made so
        write_atomic(results_dir / "paper-dymola.values.txt", overlay, StudioError)
    doc["reproduced"] = any(s["reproduced"] for s in screened) or bool(
        doc["fit"] and doc["fit"]["reproduced"]
    )
    text = _markdown(doc)
    write_atomic(
        results_dir / "bench_paper_scenario.json", json.dumps(doc, indent=2) + "\n", StudioError
    )
    write_atomic(results_dir / "bench_paper_scenario.md", text, StudioError)
    print(text, flush=True)


def _markdown(doc: dict) -> str:
    steps = " / ".join(f"{round(1000 * x)}" for x in doc["lengths_m"])
    lines = [
        "# The paper's scenario: right-foot steps of " + steps + " mm"
        + (" (quick)" if doc["quick"] else ""),
        "",
        "Measured (the paper): turns " + " / ".join(f"{t:+.1f}" for t in doc["turns_deg"]) + "°",
        "",
        "| values set over the table | right sole yaw ° | left sole yaw ° | fell | RMS err ° |",
        "| --- | --- | --- | --- | ---: |",
    ]  # fmt: skip
    for s in doc["screened"]:
        rms = "–" if s["rms_yaw_error_deg"] is None else f"{s['rms_yaw_error_deg']:.2f}"
        lines.append(
            f"| {', '.join(s['sets']) or '(the table)'} | "
            + " / ".join(f"{v:+.1f}" for v in s["right_yaw_deg"]) + " | "
            + " / ".join(f"{v:+.1f}" for v in s["left_yaw_deg"]) + " | "
            + "".join("y" if f else "n" for f in s["fell"]) + f" | {rms} |"
        )  # fmt: skip
    if doc["fit"]:
        f = doc["fit"]
        lines += ["", f"Calibrated from {', '.join(f['held']) or 'the table'}: "
                  + ", ".join(f"{k} = {v:.4g}" for k, v in f["values"].items())
                  + "; right sole yaw " + " / ".join(f"{v:+.1f}" for v in f["right_yaw_deg"])
                  + f"°; falls {sum(f['fell'])}"]  # fmt: skip
    verdict = "REPRODUCED" if doc["reproduced"] else "NOT reproduced"
    lines += ["", f"Outcome: {verdict} within the physical ranges (every step 6–12° right)."]
    if doc["fit"] and doc["fit"]["turns_right"]:
        lines += [
            "The calibrated model turns every step right, by the paper's 7–11° on average "
            "(not per step, nor in the paper's order): models/khr1/overlays/paper-dymola."
        ]
    return "\n".join(lines) + "\n"
