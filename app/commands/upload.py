"""`gaitstudio upload`: write a motion into a motion slot of the KHR-1's RCB-1 boards (serial)."""

from __future__ import annotations

import argparse
from pathlib import Path

from app.commands import help_of
from app.inputs import load_document_and_robot, robot_by_name, seconds
from app.robot_options import add_robot_options
from engine.formats.khr1.exchange import (
    N_SLOTS,
    board_poses_for_upload,
    document_upload_poses,
    upload_poses,
)


def register(sub: argparse._SubParsersAction) -> None:
    """Add `upload` to the command line."""
    p = sub.add_parser(
        "upload",
        help=help_of("upload"),
        description="Sends 0xF9 per pose to both boards, then 0xF7 with the pose count, waits "
        "for each acknowledgement and reads the slot back to verify.",
    )
    p.add_argument("motion", help="native motion (.json), HTH CSV (.csv) or upload stream file")
    p.add_argument("--port", required=True, help="serial port, e.g. /dev/ttyUSB0")
    p.add_argument("--slot", type=int, required=True, help=f"motion slot 0…{N_SLOTS - 1}")
    p.add_argument("--robot", default="khr1", help="robot variant for a .csv (default khr1)")
    p.add_argument("--home", help="home file (TOML) of your trimmed robot; factory if omitted")
    p.add_argument("--profile", help="timing profile: shipped name or TOML file (rcb1 default)")
    p.add_argument("--no-verify", action="store_true", help="do not read the slot back")
    p.add_argument("--timeout", type=seconds, default=0.25, help="reply timeout per frame [s]")
    add_robot_options(p, sets=False)
    p.set_defaults(func=cmd_upload)


def cmd_upload(args: argparse.Namespace) -> int:
    """Upload and report."""

    poses = _board_poses(args)
    n = upload_poses(args.port, poses, args.slot, not args.no_verify, args.timeout)
    check = "" if args.no_verify else ", read back identical"
    print(f"uploaded {poses.values.shape[0]} poses to slot {args.slot} ({n} frames{check})")
    return 0


def _board_poses(args: argparse.Namespace):
    """The board poses to send, from a native motion, an HTH CSV or an upload stream file."""

    path = Path(args.motion)
    if path.suffix.lower() == ".json":
        doc, robot = load_document_and_robot(path, args.robot_file)
        return document_upload_poses(doc, robot, args.home, args.profile)
    robot = robot_by_name(args.robot, args.robot_file)
    return board_poses_for_upload(path, args.robot, args.home, args.profile, robot=robot)
