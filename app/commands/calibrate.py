"""`gaitstudio calibrate`: fit model options to an owner's measurements; write an overlay."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from app.robot_options import add_robot_options, model_sets
from engine.errors import CalibrationError

DEFAULT_FIT = "floor.friction,servo.kp,servo.backlash_deg"


def register(sub: argparse._SubParsersAction) -> None:
    """Add `calibrate` to the command line."""
    p = sub.add_parser("calibrate", help="fit the robot model to measured trials: an overlay")
    p.add_argument("--robot", default="khr1-21", help="base robot variant (default khr1-21)")
    p.add_argument("--trials", type=Path, help="whole-robot trials CSV (docs/calibration.md)")
    p.add_argument("--bench", type=Path, help="servo bench log CSV (not implemented yet)")
    p.add_argument("--fit", default=DEFAULT_FIT, help=f"options to fit (default {DEFAULT_FIT})")
    p.add_argument("-o", "--output", type=Path, required=True, help="overlay TOML to write")
    p.add_argument("--report", type=Path, help="HTML report to write")
    p.add_argument("--json", action="store_true", help="print the fit as JSON")
    p.add_argument("--max-evals", type=int, default=40, help="least-squares evaluation budget")
    add_robot_options(p)  # --set: values held fixed during the fit
    p.set_defaults(func=cmd_calibrate)


def cmd_calibrate(args: argparse.Namespace) -> int:
    """Read the measurements, fit, write the overlay (and report); print the estimates."""
    from engine.calibrate.fit import fit_trials
    from engine.calibrate.output import overlay_text, report_html, summary
    from engine.calibrate.trials import read_trials
    from engine.fileio import write_atomic
    from engine.robot.overrides import overrides_from_sets

    if args.bench is not None:
        raise CalibrationError(
            f"--bench {args.bench}: servo bench-log calibration is not implemented yet; "
            "use --trials (docs/calibration.md)"
        )
    if args.trials is None:
        raise CalibrationError("give the measurements: --trials FILE.csv")
    if getattr(args, "robot_file", None):
        raise CalibrationError("--robot-file: calibrate fits over --robot; hold values with --set")
    if args.max_evals < 1:
        raise CalibrationError(f"--max-evals must be >= 1, got {args.max_evals}")
    trials = read_trials(args.trials)
    names = [n.strip() for n in args.fit.split(",") if n.strip()]
    fixed = overrides_from_sets(model_sets(args))
    result = fit_trials(trials, names, args.robot, fixed, max_nfev=args.max_evals)
    write_atomic(args.output, overlay_text(result, args.trials), CalibrationError)
    if args.report:
        write_atomic(args.report, report_html(result), CalibrationError)
    doc = {**summary(result), "overlay": str(args.output)}
    if args.json:
        print(json.dumps(doc, indent=2, allow_nan=False))
        return 0
    out = sys.stdout
    out.write(f"{len(trials)} trials, fit RMS {result.rms_mm:.2f} mm, {result.rms_deg:.2f} deg\n")
    for n, e in doc["estimates"].items():
        sd = "" if e["sigma"] is None else f" ± {e['sigma']:.3g}"
        flag = "" if e["identifiable"] else "  (not identifiable from these trials)"
        out.write(f"  {n} = {e['value']}{sd}{flag}\n")
    out.write(f"wrote {args.output}" + (f" and {args.report}" if args.report else "") + "\n")
    return 0
