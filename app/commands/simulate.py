"""`gaitstudio simulate`: play a motion file in the dynamic model; print χ, the fall, the feet."""

from __future__ import annotations

import argparse
import sys

from app.robot_options import add_robot_options, robot_from_args


def register(sub: argparse._SubParsersAction) -> None:
    """Add `simulate MOTION [--json]` to the command line."""
    p = sub.add_parser("simulate", help="simulate a motion in MuJoCo: χ, fall, final foot poses")
    p.add_argument("motion", help="motion file (JSON)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    _add_export_options(p)
    add_robot_options(p)
    p.set_defaults(func=cmd_simulate)


def cmd_simulate(args: argparse.Namespace) -> int:
    """Simulate the motion once and print the report."""
    from app.output import print_json, print_table
    from engine.dynamics import DynamicModel
    from engine.dynamics.report import simulation_report
    from engine.formats.native import load_motion

    motion = load_motion(args.motion)
    robot = robot_from_args(args, motion)
    motion, exported = _as_exported(args, motion, robot)
    report = simulation_report(DynamicModel(robot), motion)
    if args.json:
        print_json({**report.to_dict(), **exported, "model_id": robot.model_id}, out=sys.stdout)
        return 0
    out = sys.stdout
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


# --- export-aware simulation (formats helper): simulate what the board file makes the board play --


def _add_export_options(p: argparse.ArgumentParser) -> None:
    """``--as-exported FORMAT`` with the board's ``--profile`` and the robot's ``--home``."""
    from engine.formats.khr1.quantise import FORMAT_BOARD

    p.add_argument(
        "--as-exported",
        choices=sorted(FORMAT_BOARD),
        help="simulate the motion quantised as this KHR-1 format stores it (whole degrees, "
        "speed codes by the timing profile)",
    )
    p.add_argument("--profile", help="timing profile for --as-exported (board default)")
    p.add_argument("--home", help="home file (TOML) for --as-exported (factory home)")


def _as_exported(args: argparse.Namespace, motion, robot):
    """(motion as the board plays it, {"as_exported": report}) or (motion, {}) unless asked."""
    if not args.as_exported:
        return motion, {}
    from engine.formats.khr1 import quantise_motion

    played, report = quantise_motion(motion, robot, args.as_exported, args.profile, args.home)
    return played, {"as_exported": report.summary()}
