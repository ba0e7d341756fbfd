"""`gaitstudio export`: write a motion in a KHR-1 board format and report what quantisation did."""

from __future__ import annotations

import argparse
import sys

from app.commands import help_of
from app.inputs import check_writable, load_document_and_robot
from app.output import print_json, print_table
from app.robot_options import add_robot_options, model_sets
from engine.enhance.program import check_export
from engine.formats.khr1.exchange import FORMATS, export_motion
from engine.formats.khr1.quantise import QuantiseReport


def register(sub: argparse._SubParsersAction) -> None:
    """Add `export` to the command line."""
    p = sub.add_parser(
        "export",
        help=help_of("export"),
        description="Quantise a motion exactly as the KHR-1 board stores it (whole degrees or "
        "RCB-3 units, speed codes by the board's timing profile, keyframes too slow for one pose "
        "as sub-poses) and write it: the document's board program when fresh, else its drawn "
        "motion. Prints the timing error per keyframe; warns when the board cannot come close. "
        "Nothing is written if anything fails.",
    )
    p.add_argument("motion", help="native motion file (.json)")
    p.add_argument("--format", "-f", required=True, choices=FORMATS, help="board format")
    p.add_argument("-o", "--output", required=True, help="output file")
    p.add_argument("--home", help="home file (TOML) of your trimmed robot; factory home if omitted")
    p.add_argument("--profile", help="timing profile: shipped name or TOML file (board default)")
    p.add_argument("--slot", type=int, default=0, help="RCB-1 motion slot 0…39 (rcb1-upload)")
    p.add_argument("--split", action="store_true", help="hth-csv: split > 100 poses into files")
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    add_robot_options(p)
    p.set_defaults(func=cmd_export)


def cmd_export(args: argparse.Namespace) -> int:
    """Export one document (its fresh program, else its drawn motion); print the timing."""

    check_writable(args.output, "-o")
    doc, robot = load_document_and_robot(args.motion, args.robot_file, model_sets(args))
    check = check_export(robot, doc, args.format, args.profile, args.home, measure=args.json)
    files, report = export_motion(
        check.motion,
        robot,
        args.format,
        args.output,
        args.home,
        args.profile,
        args.slot,
        args.split,
    )
    for line in check.warnings:
        print(line, file=sys.stderr)
    if args.json:
        print_json(
            {
                **report.summary(),
                "files": [str(f) for f in files],
                "exported": check.exported,
                "stale": check.status.stale,
                "chi_designed": check.chi_designed,
                "chi_as_exported": check.chi_as_exported,
                "warnings": list(check.warnings),
            },
            out=sys.stdout,
        )
        return 0
    print(f"exported: the {check.exported} motion ({check.motion.n_phases + 1} keyframes)")
    print_report(report, check.motion.tau)
    for f in files:
        print(f"wrote {f}")
    return 0


def print_report(report: QuantiseReport, tau_asked) -> None:
    """The per-keyframe table: τ asked, poses (sub-poses), code, τ played [s], its error and the
    keyframe's played − designed time [ms], largest move and angle error [deg]."""
    s = report.summary()
    rows = [
        [
            k["keyframe"],
            f"{float(tau_asked[k['keyframe'] - 1]):.4f}",
            k["poses"],
            k["code"],
            f"{k['tau_played_s']:.4f}",
            f"{1000 * k['tau_error_s']:+.1f}",
            f"{1000 * k['time_error_s']:+.1f}",
            f"{k['largest_move_deg']:.1f}",
            f"{k['max_angle_error_deg']:.3f}",
        ]
        for k in s["keyframes"]
    ]
    heads = ["key", "tau s", "poses", "code", "played s", "error ms", "time error ms"]
    heads += ["move deg", "max angle err deg"]
    print_table(heads, rows, out=sys.stdout)
    total, played = s["duration_designed_s"], s["duration_played_s"]
    print(
        f"{report.fmt} ({report.profile} profile): worst timing error "
        f"{1000 * s['max_tau_error_s']:.1f} ms, duration {total:.3f} s -> {played:.3f} s; "
        f"worst angle error {s['max_angle_error_deg']:.3f} deg"
    )
