"""`gaitstudio serve`: the browser studio."""

from __future__ import annotations

import argparse
import logging
import signal
import sys

from app.commands import help_of
from app.inputs import int_in
from app.robot_options import add_robot_options, robot_from_args
from engine.budgets import THREADS_MAX
from engine.errors import ModelError
from engine.jobs.local_workers import start_local_workers
from engine.robot.registry import shipped_names
from studio import LIGHTINGS


def register(sub: argparse._SubParsersAction) -> None:
    """Add `serve` to the command line."""
    p = sub.add_parser("serve", help=help_of("serve"))
    p.add_argument("--host", default="127.0.0.1", help="bind address (default loopback only)")
    p.add_argument("--port", type=int_in(0, 65535), default=8080, help="port (0 picks a free one)")
    p.add_argument("--robot", default="khr1-21", help="robot variant")
    p.add_argument(
        "--demo", action="store_true", help="open the demo motion (the 3 cm forward step)"
    )
    p.add_argument("motion", nargs="?", help="motion file to open")
    p.add_argument(
        "--token", help="the token the page and its websocket must carry (default: a random one)"
    )
    p.add_argument("--no-token", action="store_true", help="no token (only with a loopback --host)")
    p.add_argument(
        "--allow-origin", action="append", default=[], metavar="ORIGIN",
        help="also accept websockets from this origin (scheme://host:port; repeatable)",
    )  # fmt: skip
    p.add_argument(
        "--board-port", metavar="PORT", type=_port,
        help="serial port of the robot's RCB-1 boards for the Library's *Upload set to board*, "
        "e.g. /dev/ttyUSB0 (a page can never choose one; without it uploads are off)",
    )  # fmt: skip
    p.add_argument(
        "--lighting", choices=LIGHTINGS, default="environment",
        help="the 3D view's light: 'environment' (image-based, the default) or 'plain' (a "
        "hemisphere light: the page loads with half the CPU where the browser has no GPU)",
    )  # fmt: skip
    # jobs hook: local enhancer workers live as long as the studio (engine/jobs/local_workers.py)
    p.add_argument(
        "--workers",
        type=int_in(0, THREADS_MAX),
        default=1,
        help="local job workers to start (0: none)",
    )
    add_robot_options(p)
    p.set_defaults(func=cmd_serve)


def _port(text: str) -> str:
    """A serial port's name or path as given (not empty, no control characters)."""
    if not text.strip() or any(ord(c) < 32 for c in text) or len(text) > 4096:
        raise argparse.ArgumentTypeError(f"not a serial port: {text[:40]!r}")
    return text


def cmd_serve(args: argparse.Namespace) -> int:
    """Serve the studio until interrupted."""
    if args.robot not in shipped_names():
        raise ModelError(f"unknown robot {args.robot!r}; known robots: {shipped_names()}")
    logging.getLogger("studio.app").setLevel(logging.INFO)  # its URL line shows without -v
    # lazy: the studio (viser) loads for `serve` only, not for every command and `--help`
    from studio.app import serve_forever  # noqa: PLC0415
    from studio.security import Access  # noqa: PLC0415

    # checked before anything starts: a bad --token/--no-token/--allow-origin is exit 2
    access = Access.make(args.host, args.token, args.no_token, args.allow_origin)

    robot = robot_from_args(args, None, default=args.robot)  # bad --set / overlay: exit 2 now
    # jobs hook: local workers start with the studio and are stopped (SIGTERM too) with it
    workers = start_local_workers(args.data_dir, args.workers) if args.workers > 0 else None
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))
    try:
        serve_forever(
            host=args.host,
            port=args.port,
            robot=robot,
            data_dir=args.data_dir,
            motion_path=args.motion,
            demo=args.demo,
            access=access,
            board_port=args.board_port,
            lighting=args.lighting,
        )
    finally:
        if workers is not None:
            workers.stop()
    return 0
