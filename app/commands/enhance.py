"""`gaitstudio enhance`: change a motion's keyframes until the simulated robot does as drawn."""

from __future__ import annotations

import argparse
import json
import signal
import sys
import time
from pathlib import Path

from app.commands import help_of
from app.inputs import check_writable, load_document_and_robot
from app.output import print_json
from app.robot_options import add_program_options, add_robot_options, export_aware_of, model_sets
from engine.budgets import check_enhance_budget
from engine.enhance.enhance_settings import METHODS, EnhanceSettings
from engine.enhance.local_backend import LocalBackend
from engine.enhance.program import build_program
from engine.enhance.result import EnhanceResult, IterLog, Status
from engine.errors import EnhanceError
from engine.formats import strict_json
from engine.formats.document import save_document
from engine.jsonsafe import finite_or_none
from engine.measure import Measurement, measure_motion, measure_sim_settings


def register(sub: argparse._SubParsersAction) -> None:
    """Add `enhance` to the command line."""
    p = sub.add_parser(
        "enhance",
        help=help_of("enhance"),
        description="Keeps the drawn keyframes and writes, beside them, a board program: denser "
        "keyframes for this robot model and board, optimised (by default) as the board plays "
        "them, with chi always against the drawn motion. A program already in the file is the "
        "starting point.",
    )
    p.add_argument("motion", help="motion file (native JSON)")
    p.add_argument("-o", "--output", required=True, help="where to write drawn motion + program")
    # defaults None: a flag given overrides the --settings file, which overrides the defaults
    p.add_argument("--method", choices=METHODS, default=None, help="lm (default) or nlcg (paper)")
    p.add_argument(
        "--max-iter",
        type=int,
        default=None,
        help=f"iterations (default {EnhanceSettings.max_iter})",
    )
    p.add_argument("--time-limit", type=float, default=None, help="wall-clock budget [s]")
    p.add_argument("--log", help="write one JSON object per iteration to this file (JSONL)")
    p.add_argument("--settings", help="JSON file of EnhanceSettings (flags override it)")
    p.add_argument("--threads", type=int, default=None, help="simulation threads (default all)")
    p.add_argument(
        "--subdivide",
        type=int,
        default=None,
        help="program parts per drawn phase (default: as many as help and fit the board's "
        "pose limit, up to 4)",
    )
    add_program_options(p, "hth-csv")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.add_argument(
        "--json",
        action="store_true",
        help="print only the summary, as one JSON object (no progress lines)",
    )
    add_robot_options(p)
    p.set_defaults(func=cmd_enhance)


def settings_from_args(args: argparse.Namespace) -> EnhanceSettings:
    """EnhanceSettings: explicit flags > the --settings file > the defaults (validated)."""
    data: dict = {}
    if args.settings:
        try:
            text = Path(args.settings).read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as e:
            raise EnhanceError(f"cannot read settings {args.settings}: {e}") from e
        data = strict_json.loads(text, f"settings {args.settings}", EnhanceError)
    base = EnhanceSettings.from_dict(data) if data or args.settings else EnhanceSettings()
    changes = {
        key: getattr(args, key)
        for key in (
            "method",
            "max_iter",
            "time_limit",
            "threads",
            "subdivide",
            "robust",
            "robust_seed",
        )
        if getattr(args, key, None) is not None
    }
    return base.replace(**changes).validate()


class Progress:
    """Prints one line per iteration and appends it to the JSONL log."""

    def __init__(self, log_path: str | None, quiet: bool) -> None:
        self.log_path = log_path
        self.log = None  # opened at the first iteration: a refused run leaves an old log as it was
        self.quiet = quiet
        self.t0 = time.perf_counter()

    def __call__(self, entry: IterLog) -> None:
        """Report one iteration."""
        if self.log_path and self.log is None:
            self.log = open(self.log_path, "w", encoding="utf-8")  # noqa: SIM115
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

    settings = settings_from_args(args)
    check_writable(args.output, "-o")
    check_writable(args.log, "--log")
    doc, robot = load_document_and_robot(args.motion, args.robot_file, model_sets(args))
    motion = doc.drawn
    if Path(args.output).resolve() == Path(args.motion).resolve():
        raise EnhanceError(f"-o {args.output} would overwrite the input motion; choose another")
    check_enhance_budget(motion, settings, robot)  # refused now, not after the log is opened
    stop = {"flag": False}
    as_json = bool(getattr(args, "json", False))

    def on_sigint(signum, frame):
        if stop["flag"]:
            raise KeyboardInterrupt
        stop["flag"] = True
        print(
            "\ninterrupt: stopping after the current batch (Ctrl-C again to abort)",
            file=sys.stderr if as_json else sys.stdout,
            flush=True,
        )

    previous = signal.signal(signal.SIGINT, on_sigint)
    progress = Progress(args.log, args.quiet or as_json)
    backend = LocalBackend()  # its dynamic model also measures the summary: one model here
    parts = getattr(args, "subdivide", None) or (
        settings.subdivide if settings.subdivide > 1 else None
    )
    try:
        out_doc, result = build_program(
            robot,
            doc,
            settings,
            board_format=getattr(args, "board_format", "hth-csv"),
            profile=getattr(args, "profile", None),
            parts=parts,
            export_aware=export_aware_of(args, robot),
            iter_callback=progress,
            should_stop=lambda: stop["flag"],
            backend=backend,
        )
    finally:
        signal.signal(signal.SIGINT, previous)
        progress.close()
    save_document(out_doc, args.output, robot)
    model = backend.model(robot, measure_sim_settings(settings, settings.threads))
    before = measure_motion(model, motion, settings=settings)
    after = measure_motion(model, motion, result.played or result.motion, settings)
    if as_json:
        data = summary_dict(result, before, after, args.output)
        print_json({**data, "program": program_summary(out_doc.program)}, out=sys.stdout)
    else:
        _summary(result, before, after, args.output)
        p = out_doc.program
        how = "as the board plays it" if p.export_aware else "keyframes as they are"
        print(
            f"program: {p.parts} part(s) per drawn phase, {p.motion.n_phases + 1} keyframes for "
            f"{p.board_format} ({p.profile} profile), chi {p.chi:.6g} {how} (the drawn motion "
            f"as drawn: {before.chi:.6g}); drawn keyframes unchanged"
        )
    return 130 if result.status is Status.CANCELLED else 0


def summary_dict(result: EnhanceResult, before: Measurement, after: Measurement, output: str):
    """The JSON of ``enhance --json``: the outcome and the measure before and after.

    ``before``/``after`` are ``simulate --json``'s object plus "errors" (per foot: position_m,
    yaw_deg, dx, dy, dz [m, deg]), both against the drawn (input) motion.
    """

    return {
        "status": result.status.value,
        "message": result.message,
        "chi_initial": finite_or_none(result.chi_initial),
        "chi_final": finite_or_none(result.chi_final),
        "iterations": result.iterations,
        "simulations": result.simulations,
        "wall_time": result.wall_time,
        "output": str(output),
        "before": {**before.to_dict(), "errors": before.errors()},
        "after": {**after.to_dict(), "errors": after.errors()},
    }


def program_summary(program) -> dict:
    """The program part of ``enhance --json``: parts, keyframes, board, profile, χ."""
    return {
        "parts": program.parts,
        "keyframes": program.motion.n_phases + 1,
        "board_format": program.board_format,
        "profile": program.profile,
        "export_aware": program.export_aware,
        "chi": program.chi,
    }


def _summary(result: EnhanceResult, before: Measurement, after: Measurement, output: str) -> None:
    out = sys.stdout
    out.write(f"\n{result.status.value}: {result.message}\n")
    out.write(f"chi: {result.chi_initial:.6g} -> {result.chi_final:.6g}")
    if result.chi_final > 0:
        out.write(f"  ({result.chi_initial / result.chi_final:.2f}x lower)")
    out.write("\n")
    for side, b in before.feet.items():
        a = after.feet[side]
        out.write(
            f"{side}_sole final error: position {1000 * b.position_error:.2f} mm -> "
            f"{1000 * a.position_error:.2f} mm (x {1000 * b.dx:+.2f} -> {1000 * a.dx:+.2f} mm)"
            f", yaw {b.yaw_error_deg:+.2f} -> {a.yaw_error_deg:+.2f} deg"
            f"{'  (falls)' if after.fell else ''}\n"
        )
    out.write(
        f"{result.iterations} iterations, {result.simulations} simulations, "
        f"{result.wall_time:.1f} s wall time; saved {output}\n"
    )
