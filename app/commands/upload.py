"""`gaitstudio upload`: write a motion into a motion slot of the KHR-1's RCB-1 boards (serial)."""

from __future__ import annotations

import argparse
from pathlib import Path

from app.inputs import add_robot_file_option, load_motion_and_robot, robot_by_name, seconds
from engine.formats.khr1.rcb1_protocol import N_SLOTS


def register(sub: argparse._SubParsersAction) -> None:
    """Add `upload` to the command line."""
    p = sub.add_parser(
        "upload",
        help="upload a motion into an RCB-1 motion slot over the serial cable",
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
    add_robot_file_option(p)
    p.set_defaults(func=cmd_upload)


def cmd_upload(args: argparse.Namespace) -> int:
    """Upload and report."""
    from engine.formats.khr1.rcb1_serial import upload

    poses = _board_poses(args)
    n = upload(args.port, poses, args.slot, verify=not args.no_verify, timeout_s=args.timeout)
    check = "" if args.no_verify else ", read back identical"
    print(f"uploaded {poses.values.shape[0]} poses to slot {args.slot} ({n} frames{check})")
    return 0


def _board_poses(args: argparse.Namespace):
    """The board poses to send, from a native motion, an HTH CSV or an upload stream file."""
    from engine.formats.khr1.exchange import detect_format
    from engine.formats.khr1.fileio import decode_text, read_guarded
    from engine.formats.khr1.hth_csv import parse_hth_csv
    from engine.formats.khr1.quantise import quantise_motion, resolve
    from engine.formats.khr1.rcb1_protocol import parse_upload

    path = Path(args.motion)
    if path.suffix.lower() == ".json":
        motion, robot = load_motion_and_robot(path, args.robot_file)
        return quantise_motion(motion, robot, "rcb1-upload", args.profile, args.home)[1].poses
    fmt = detect_format(path)
    if fmt == "rcb1-upload":
        return parse_upload(read_guarded(path), str(path)).poses
    if fmt == "hth-csv":
        cmap, prof = resolve(
            robot_by_name(args.robot, args.robot_file), "hth-csv", args.profile, args.home
        )
        return parse_hth_csv(decode_text(read_guarded(path), path, "ascii"), cmap, prof, str(path))
    from engine.errors import FormatError

    raise FormatError(f"{path}: an .RCB is for the RCB-3; the RCB-1 takes .json, .csv or a stream")
