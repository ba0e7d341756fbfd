"""`gaitstudio enhance`: change a motion's keyframes until the simulated robot does as drawn."""

from __future__ import annotations

import argparse
import json
import signal
import sys
import time
from pathlib import Path

from app.robot_options import add_robot_options, robot_from_args
from engine.enhance.result import EnhanceResult, IterLog, Status
from engine.enhance.settings import METHODS, EnhanceSettings
from engine.errors import EnhanceError


def register(sub: argparse._SubParsersAction) -> None:
    """Add `enhance` to the command line."""
    p = sub.add_parser("enhance", help="enhance a motion against the dynamic model")
    p.add_argument("motion", help="motion file (native JSON)")
    p.add_argument("-o", "--output", required=True, help="where to write the enhanced motion")
    p.add_argument("--method", choices=METHODS, default="lm", help="lm (default) or nlcg (paper)")
    p.add_argument("--max-iter", type=int, default=EnhanceSettings.max_iter, help="iterations")
    p.add_argument("--time-limit", type=float, default=None, help="wall-clock budget [s]")
    p.add_argument("--log", help="write one JSON object per iteration to this file (JSONL)")
    p.add_argument("--settings", help="JSON file of EnhanceSettings (flags override it)")
    p.add_argument("--threads", type=int, default=None, help="simulation threads (default all)")
    p.add_argument(
        "--subdivide",
        type=int,
        default=None,
        help="split every interval into this many with interpolated keyframes first (default 1)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    add_robot_options(p)
    p.set_defaults(func=cmd_enhance)


def settings_from_args(args: argparse.Namespace) -> EnhanceSettings:
    """EnhanceSettings from a --settings file plus the flags."""
    base = EnhanceSettings()
    if args.settings:
        try:
            data = json.loads(Path(args.settings).read_text())
        except (OSError, json.JSONDecodeError) as e:
            raise EnhanceError(f"cannot read settings {args.settings}: {e}") from e
        base = EnhanceSettings.from_dict(data)
    changes = {"method": args.method, "max_iter": args.max_iter, "time_limit": args.time_limit}
    if args.threads is not None:
        changes["threads"] = args.threads
    if getattr(args, "subdivide", None) is not None:
        changes["subdivide"] = args.subdivide
    return base.replace(**changes).validate()


class Progress:
    """Prints one line per iteration and appends it to the JSONL log."""

    def __init__(self, log_path: str | None, quiet: bool) -> None:
        self.log = open(log_path, "w", encoding="utf-8") if log_path else None  # noqa: SIM115
        self.quiet = quiet
        self.t0 = time.perf_counter()

    def __call__(self, entry: IterLog) -> None:
        """Report one iteration."""
        if self.log:
            self.log.write(json.dumps(entry.to_dict()) + "\n")
            self.log.flush()
        if not self.quiet:
            rate = entry.simulations / max(entry.wall_time, 1e-9)
            gn = "-" if entry.iteration == 0 else f"{entry.grad_norm:.3g}"
            print(
                f"iter {entry.iteration:3d}  chi {entry.chi:.6g}  |grad| {gn:>9}"
                f"  sims {entry.simulations:6d}  {rate:7.1f} sims/s  {entry.wall_time:7.1f} s",
                flush=True,
            )

    def close(self) -> None:
        """Close the log."""
        if self.log:
            self.log.close()


def cmd_enhance(args: argparse.Namespace) -> int:
    """Run the enhancer; Ctrl-C stops after the current batch and saves the best motion."""
    from engine.enhance import enhance
    from engine.enhance.report import foot_errors
    from engine.formats.native import load_motion, save_motion

    settings = settings_from_args(args)
    motion = load_motion(args.motion)
    robot = robot_from_args(args, motion)
    if Path(args.output).resolve() == Path(args.motion).resolve():
        raise EnhanceError(f"-o {args.output} would overwrite the input motion; choose another")
    stop = {"flag": False}

    def on_sigint(signum, frame):
        if stop["flag"]:
            raise KeyboardInterrupt
        stop["flag"] = True
        print("\ninterrupt: stopping after the current batch (Ctrl-C again to abort)", flush=True)

    previous = signal.signal(signal.SIGINT, on_sigint)
    progress = Progress(args.log, args.quiet)
    try:
        result = enhance(
            robot, motion, settings, iter_callback=progress, should_stop=lambda: stop["flag"]
        )
    finally:
        signal.signal(signal.SIGINT, previous)
        progress.close()
    save_motion(result.motion, args.output, robot)
    before = foot_errors(robot, motion, motion, settings)
    after = foot_errors(robot, result.motion, motion, settings)
    _summary(result, before, after, args.output)
    return 130 if result.status is Status.CANCELLED else 0


def _summary(result: EnhanceResult, before: dict, after: dict, output: str) -> None:
    out = sys.stdout
    out.write(f"\n{result.status.value}: {result.message}\n")
    out.write(f"chi: {result.chi_initial:.6g} -> {result.chi_final:.6g}")
    if result.chi_final > 0:
        out.write(f"  ({result.chi_initial / result.chi_final:.2f}x lower)")
    out.write("\n")
    for foot, b in before.items():
        a = after[foot]
        out.write(
            f"{foot} final error: position {1000 * b['position_m']:.2f} mm -> "
            f"{1000 * a['position_m']:.2f} mm (x {1000 * b['dx']:+.2f} -> {1000 * a['dx']:+.2f} mm)"
            f", yaw {b['yaw_deg']:+.2f} -> {a['yaw_deg']:+.2f} deg"
            f"{'  (falls)' if a['fell'] else ''}\n"
        )
    out.write(
        f"{result.iterations} iterations, {result.simulations} simulations, "
        f"{result.wall_time:.1f} s wall time; saved {output}\n"
    )
