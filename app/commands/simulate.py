"""`gaitstudio simulate`: play a motion file in the dynamic model; print χ, the fall, the feet."""

from __future__ import annotations

import argparse
import sys


def register(sub: argparse._SubParsersAction) -> None:
    """Add `simulate MOTION [--json]` to the command line."""
    p = sub.add_parser("simulate", help="simulate a motion in MuJoCo: χ, fall, final foot poses")
    p.add_argument("motion", help="motion file (JSON)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_simulate)


def cmd_simulate(args: argparse.Namespace) -> int:
    """Simulate the motion once and print the report."""
    from app.output import print_json, print_table
    from engine.dynamics import DynamicModel
    from engine.dynamics.report import simulation_report
    from engine.formats.native import load_motion
    from engine.robot import load_robot

    motion = load_motion(args.motion)
    report = simulation_report(DynamicModel(load_robot(motion.robot)), motion)
    if args.json:
        print_json(report.to_dict(), out=sys.stdout)
        return 0
    out = sys.stdout
    out.write(f"{args.motion}: {motion.name or '(unnamed)'} for {motion.robot}, ")
    out.write(f"{report.duration:.3f} s\n")
    out.write(f"chi = {report.chi:.6g}\n")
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
                "",
                "",
                f"{foot.yaw_error_deg:.2f}",
            ]
        )
    out.write("\n")
    print_table(["foot", "pose", "x [m]", "y [m]", "z [m]", "yaw [deg]"], rows, out=out)
    return 0
