"""`gaitstudio simulate`: play a motion file in the dynamic model; print χ, the fall, the feet."""

from __future__ import annotations

import argparse
import sys

from app.commands import help_of
from app.inputs import load_document_and_robot
from app.output import print_json, print_table
from app.robot_options import add_robot_options, model_sets
from engine.enhance.program import measure_document, playing
from engine.formats.khr1.quantise import FORMAT_BOARD
from engine.measure import MeasureSettings
from engine.robust import RobustReport, robust_measure
from engine.robust.ranges import check_count


def register(sub: argparse._SubParsersAction) -> None:
    """Add `simulate MOTION [--json]` to the command line."""
    p = sub.add_parser("simulate", help=help_of("simulate"))
    p.add_argument("motion", help="motion file (JSON)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument(
        "--robust",
        type=int,
        metavar="N",
        help="also play it on N models drawn from the model's uncertainty ranges "
        "(docs/robot-model.md): fall rate, chi and landing spread",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the --robust draw (default 0)")
    _add_export_options(p)
    add_robot_options(p)
    p.set_defaults(func=cmd_simulate)


def cmd_simulate(args: argparse.Namespace) -> int:
    """Simulate the motion once and print its measure (χ against the drawn motion, fall, feet)."""

    doc, robot = load_document_and_robot(args.motion, args.robot_file, model_sets(args))
    play = playing(robot, doc, args.as_exported, args.profile, args.home)
    motion = play.motion
    report = measure_document(robot, doc, play)
    robust = None
    if args.robust is not None:
        robust = robust_measure(
            robot, doc.drawn, motion, check_count(args.robust, "--robust"), args.seed, play.settings
        )
    exported = {} if play.exported is None else {"as_exported": play.exported.summary()}
    which = {"simulated": play.simulated, "stale": play.status.stale}
    if play.status.stale:
        which["stale_reasons"] = list(play.status.reasons)
    if args.json:
        extra = {} if robust is None else {"robust": robust.to_dict()}
        print_json(
            {**report.to_dict(), **which, **exported, "model_id": robot.model_id, **extra},
            out=sys.stdout,
        )
        return 0
    out = sys.stdout
    if play.status.stale:
        out.write(
            "warning: the board program is stale ("
            + "; ".join(play.status.reasons)
            + "): simulating the drawn motion\n"
        )
    out.write(f"simulated: the {play.simulated} motion")
    if play.simulated == "program":
        p = doc.program
        out.write(f" ({p.parts} parts per phase, {p.board_format}, {p.profile} profile)")
    out.write("; chi against the drawn motion\n")
    if exported:
        s = exported["as_exported"]
        out.write(
            f"as exported to {s['format']} ({s['profile']} profile): worst angle error "
            f"{s['max_angle_error_deg']:.3f} deg, worst timing error "
            f"{1000 * s['max_tau_error_s']:.1f} ms\n"
        )
    out.write(f"{args.motion}: {motion.name or '(unnamed)'} for {motion.robot}, ")
    out.write(f"{report.duration:.3f} s\n")
    if robot.model_id != robot.name:
        out.write(f"model {robot.model_id}: {robot.model_label}\n")
    out.write(
        f"chi = {report.chi:.6g}  (the enhancer's: against the drawn motion, "
        f"0…T + {MeasureSettings().settle_time:g} s)\n"
    )
    if report.fell:
        out.write(f"fell at t = {report.fall_time:.3f} s ({report.fall_reason})\n")
    else:
        out.write("did not fall\n")
    rows = []
    for side, foot in report.feet.items():
        for what in ("start", "reference", "simulated"):
            x, y, z, yaw = getattr(foot, what)
            rows.append([side, what, f"{x:.4f}", f"{y:.4f}", f"{z:.4f}", f"{yaw:.2f}"])
        rows.append(
            [
                side,
                "error",
                f"{foot.position_error * 1000:.2f} mm",
                f"dx {foot.dx * 1000:+.2f} mm",
                f"dy {foot.dy * 1000:+.2f} mm",
                f"{foot.yaw_error_deg:.2f}",
            ]
        )
    out.write("\n")
    print_table(["foot", "pose", "x [m]", "y [m]", "z [m]", "yaw [deg]"], rows, out=out)
    if robust is not None:
        _robust_table(robust, out)
    return 0


def _robust_table(robust: RobustReport, out) -> None:
    """The robustness check for people: fall rate, χ spread, each foot's landing spread."""
    d = robust.to_dict()
    out.write(
        f"\nrobustness: {d['n']} perturbed models (seed {d['seed']}; docs/robot-model.md "
        f"'Robustness ranges'): fell in {d['falls']} ({100 * d['fall_rate']:.0f} %)\n"
        f"chi median {d['chi_median']:.6g}, p90 {d['chi_p90']:.6g}\n"
    )
    rows = [
        [side, f"{f['pos_mm_median']:.2f}", f"{f['pos_mm_p90']:.2f}",
         f"{f['yaw_deg_median']:.2f}", f"{f['yaw_deg_p90']:.2f}"]
        for side, f in d["feet"].items()
    ]  # fmt: skip
    heads = ["foot", "landing median [mm]", "p90 [mm]", "yaw median [deg]", "p90 [deg]"]
    print_table(heads, rows, out=out)
    w = d["worst"]
    params = ", ".join(f"{k} {v:.3f}" for k, v in w["parameters"].items())
    out.write(
        f"worst model #{w['index']} (chi {w['chi']:.6g}{', fell' if w['fell'] else ''}): {params}\n"
    )


# --- export-aware simulation (formats helper): simulate what the board file makes the board play --


def _add_export_options(p: argparse.ArgumentParser) -> None:
    """``--as-exported FORMAT`` with the board's ``--profile`` and the robot's ``--home``."""

    p.add_argument(
        "--as-exported",
        choices=sorted(FORMAT_BOARD),
        help="simulate exactly what this KHR-1 export plays (whole degrees, speed codes by "
        "the timing profile, sub-poses of slow keyframes)",
    )
    p.add_argument("--profile", help="timing profile for --as-exported (board default)")
    p.add_argument("--home", help="home file (TOML) for --as-exported (factory home)")
