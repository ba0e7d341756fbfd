"""`gaitstudio import`: read a KHR-1 board file (HTH CSV, HTH3 .RCB, RCB-1 stream) into a motion."""

from __future__ import annotations

import argparse

from app.commands import help_of
from app.inputs import check_writable, robot_by_name
from app.robot_options import add_robot_options
from engine.formats.khr1.exchange import FORMATS, import_motion
from engine.formats.native import save_motion


def register(sub: argparse._SubParsersAction) -> None:
    """Add `import` to the command line."""
    p = sub.add_parser(
        "import",
        help=help_of("import"),
        description="Speed codes become intervals by the board's timing profile; the support foot "
        "of each phase is the lower sole at its end keyframe (the files do not store it).",
    )
    p.add_argument("file", help="board file")
    p.add_argument("--robot", default="khr1", help="robot variant (khr1 or khr1-21)")
    p.add_argument("-o", "--output", required=True, help="native motion file to write (.json)")
    p.add_argument("--format", "-f", choices=FORMATS, help="file format (default: detected)")
    p.add_argument("--home", help="home file (TOML) the file was made with; factory if omitted")
    p.add_argument("--profile", help="timing profile: shipped name or TOML file (board default)")
    add_robot_options(p, sets=False)
    p.set_defaults(func=cmd_import)


def cmd_import(args: argparse.Namespace) -> int:
    """Import one board file and save it as a native motion (atomically)."""

    check_writable(args.output, "-o")
    robot = robot_by_name(args.robot, args.robot_file)
    motion = import_motion(args.file, robot, args.format, args.home, args.profile)
    save_motion(motion, args.output, robot)
    print(
        f"imported {motion.n_phases + 1} poses, {motion.duration:.3f} s "
        f"({motion.meta.get('profile')} profile) -> {args.output}"
    )
    return 0
