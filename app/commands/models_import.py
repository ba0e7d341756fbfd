"""`gaitstudio models import FILE.xml|FILE.urdf --name NAME`: bring your own robot."""

from __future__ import annotations

import argparse

from app.output import print_json


def register_import(actions: argparse._SubParsersAction) -> None:
    """Add `models import` to the `models` actions."""
    p = actions.add_parser(
        "import",
        help="import a robot from its MJCF or URDF into the data directory",
        description="Write a description table (and its generated MJCF/URDF) for the robot of "
        "FILE into <data dir>/robots/NAME/; every --robot NAME then takes it.",
    )
    p.add_argument("file", metavar="FILE", help="the robot's MJCF (.xml) or URDF (.urdf)")
    p.add_argument("--name", required=True, help="the robot's name (a–z, 0–9, _ and -)")
    p.add_argument("--sole-left", metavar="BODY", help="the left foot's body (default: inferred)")
    p.add_argument("--sole-right", metavar="BODY", help="the right foot's body (default: inferred)")
    p.add_argument("--trunk", metavar="BODY", help="the trunk body (the floating base, checked)")
    p.add_argument("--kp", type=float, metavar="N·m/rad", help="servo P gain (default: inferred)")
    p.add_argument("--stall-torque", type=float, metavar="N·m", help="servo stall torque")
    p.add_argument("--no-load-speed", type=float, metavar="rad/s", help="servo no-load speed")
    p.add_argument("--force", action="store_true", help="replace an imported robot of that name")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=cmd_import)


def cmd_import(args: argparse.Namespace) -> int:
    """Import the robot; print where it went and what was assumed."""
    # here, not at the top: the importer's trimesh would cost every command 1.4 s of start-up
    from engine.robot.importer import ServoOverrides, import_robot  # noqa: PLC0415

    res = import_robot(
        args.file,
        args.name,
        sole_left=args.sole_left,
        sole_right=args.sole_right,
        trunk=args.trunk,
        servo=ServoOverrides(args.kp, args.stall_torque, args.no_load_speed),
        force=args.force,
    )
    if args.json:
        print_json(
            {"name": res.name, "table": str(res.table), "joints": list(res.joints),
             "notes": list(res.notes)}
        )  # fmt: skip
        return 0
    print(f"imported {res.name}: {len(res.joints)} joints, table {res.table}")
    for note in res.notes:
        print(f"  {note}")
    print(f"try it: gaitstudio serve --robot {res.name}")
    return 0
