"""`gaitstudio calibrate`: fit model options to an owner's measurements; write an overlay."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from app.commands import help_of
from app.robot_options import add_robot_options, model_sets
from engine.calibrate.bench import fit_bench, read_bench
from engine.calibrate.fit import fit_trials
from engine.calibrate.output import bench_overlay_text, overlay_text, report_html, summary
from engine.calibrate.trials import read_trials
from engine.errors import CalibrationError
from engine.fileio import write_atomic
from engine.robot.options import Override
from engine.robot.overrides import overrides_from_sets

DEFAULT_FIT = "floor.friction,servo.kp,servo.backlash_deg"
BENCH_DEFAULT = "servo.kp,servo.frictionloss,servo.backlash_deg"


def register(sub: argparse._SubParsersAction) -> None:
    """Add `calibrate` to the command line."""
    p = sub.add_parser("calibrate", help=help_of("calibrate"))
    p.add_argument("--robot", default="khr1-21", help="base robot variant (default khr1-21)")
    p.add_argument("--trials", type=Path, help="whole-robot trials CSV (docs/calibration.md)")
    p.add_argument("--bench", type=Path, help="servo bench log CSV: a servo and a pendulum")
    p.add_argument(
        "--fit",
        help=f"options to fit (default {DEFAULT_FIT} for trials, {BENCH_DEFAULT} for a bench "
        "log; with both, the bench fits the servo.* ones and the trials the rest)",
    )
    p.add_argument("-o", "--output", type=Path, required=True, help="overlay TOML to write")
    p.add_argument("--report", type=Path, help="HTML report to write")
    p.add_argument("--json", action="store_true", help="print the fit as JSON")
    p.add_argument("--max-evals", type=int, default=40, help="least-squares evaluation budget")
    p.add_argument(
        "--profile-points",
        type=int,
        default=5,
        help="cost evaluations across each fitted option's span for its honest ± (0: none)",
    )
    add_robot_options(p)  # --set: values held fixed during the fit
    p.set_defaults(func=cmd_calibrate)


def cmd_calibrate(args: argparse.Namespace) -> int:
    """Read the measurements, fit, write the overlay (and report); print the estimates."""

    if args.trials is None and args.bench is None:
        raise CalibrationError("give the measurements: --trials FILE.csv and/or --bench FILE.csv")
    if getattr(args, "robot_file", None):
        raise CalibrationError("--robot-file: calibrate fits over --robot; hold values with --set")
    if args.profile_points < 0 or args.profile_points == 1:
        raise CalibrationError(f"--profile-points must be 0 or >= 2, got {args.profile_points}")
    if args.max_evals < 1:
        raise CalibrationError(f"--max-evals must be >= 1, got {args.max_evals}")
    fixed = overrides_from_sets(model_sets(args))
    default = DEFAULT_FIT if args.trials is not None else BENCH_DEFAULT
    names = [n.strip() for n in (args.fit or default).split(",") if n.strip()]
    bench_doc = None
    if args.bench is not None:
        pool = names if args.fit or args.trials is None else BENCH_DEFAULT.split(",")
        bench = fit_bench([read_bench(args.bench)], [n for n in pool if n.count(".") == 1
                          and n.startswith("servo.")], args.robot, fixed)  # fmt: skip
        bench_doc = {
            "estimates": {
                n: {"value": v, "sigma": bench.sigma[n]} for n, v in bench.values.items()
            },
            "rms_deg": bench.rms_deg,
            "evaluations": bench.evaluations,
        }
        names = [n for n in names if n not in bench.values]
        if args.trials is None or not names:
            text = bench_overlay_text(
                args.robot, bench.values, bench.sigma, fixed, args.bench, bench.rms_deg
            )
            write_atomic(args.output, text, CalibrationError)
            return _print_bench(args, bench_doc)
        fixed = tuple(fixed) + tuple(
            Override(n, v, f"bench {args.bench.name}", bench.sigma[n], "bench fit")
            for n, v in bench.values.items()
        )
    trials = read_trials(args.trials)
    result = fit_trials(
        trials,
        names,
        args.robot,
        fixed,
        max_nfev=args.max_evals,
        profile_points=args.profile_points,
    )
    write_atomic(args.output, overlay_text(result, args.trials), CalibrationError)
    if args.report:
        write_atomic(args.report, report_html(result), CalibrationError)
    doc = {**summary(result), "overlay": str(args.output), "bench": bench_doc}
    if args.json:
        print(json.dumps(doc, indent=2, allow_nan=False))
        return 0
    out = sys.stdout
    out.write(f"{len(trials)} trials, fit RMS {result.rms_mm:.2f} mm, {result.rms_deg:.2f} deg\n")
    for n, e in doc["estimates"].items():
        sd = "" if e["sigma"] is None else f" ± {e['sigma']:.3g}"
        flag = "" if e["identifiable"] else "  (not identifiable from these trials)"
        out.write(f"  {n} = {e['value']}{sd}{flag}\n")
    for n, e in (bench_doc or {}).get("estimates", {}).items():
        out.write(f"  {n} = {e['value']:.6g} ± {e['sigma']:.3g}  (bench log)\n")
    out.write(f"wrote {args.output}" + (f" and {args.report}" if args.report else "") + "\n")
    return 0


def _print_bench(args: argparse.Namespace, doc: dict) -> int:
    """Print a bench-only fit (its overlay is written)."""
    if args.json:
        print(json.dumps({"bench": doc, "overlay": str(args.output)}, indent=2))
        return 0
    sys.stdout.write(f"bench log fit RMS {doc['rms_deg']:.3f} deg\n")
    for n, e in doc["estimates"].items():
        sys.stdout.write(f"  {n} = {e['value']:.6g} ± {e['sigma']:.3g}\n")
    sys.stdout.write(f"wrote {args.output}\n")
    return 0
