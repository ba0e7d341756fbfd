"""`gaitstudio serve`: the browser studio."""

from __future__ import annotations

import argparse
import signal
import sys

from app.robot_options import add_robot_options, robot_from_args


def register(sub: argparse._SubParsersAction) -> None:
    """Add `serve` to the command line."""
    p = sub.add_parser("serve", help="run the browser studio")
    p.add_argument("--host", default="127.0.0.1", help="bind address (default loopback only)")
    p.add_argument("--port", type=int, default=8080, help="port (0 picks a free one)")
    p.add_argument("--robot", default="khr1-21", help="robot variant")
    p.add_argument(
        "--demo", action="store_true", help="open the demo motion (the 3 cm forward step)"
    )
    p.add_argument("motion", nargs="?", help="motion file to open")
    # jobs hook: local enhancer workers live as long as the studio (engine/jobs/local.py)
    p.add_argument("--workers", type=int, default=1, help="local job workers to start (0: none)")
    add_robot_options(p)
    p.set_defaults(func=cmd_serve)


def cmd_serve(args: argparse.Namespace) -> int:
    """Serve the studio until interrupted."""
    from engine.jobs.local import start_local_workers
    from studio.app import serve_forever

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
        )
    finally:
        if workers is not None:
            workers.stop()
    return 0
