"""`gaitstudio motion walk|turn|side|mirror|reverse`: the gaits beyond one step, whole-motion edits.

Part of the `motion` subcommand (app/commands/motion.py registers these actions). Every flag is
checked before the IK runs; a bad value ends with exit 2 naming the flag; the output is written
atomically (an existing file is kept on any error).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys

from app.inputs import check_writable, load_document_and_robot, robot_by_name
from app.robot_options import add_robot_options
from engine import motion_edit
from engine.errors import MotionError
from engine.formats.native import save_motion
from engine.gaits import walk as gaits
from engine.gaits.plan import MAX_TAU_S


def register_gaits(msub: argparse._SubParsersAction) -> None:
    """Add `motion walk|turn|side|mirror|reverse` to the `motion` subcommand's actions."""
    w = msub.add_parser(
        "walk",
        help="a walk of N steps (home to home, so it loops), with IK",
        description="Measured in the nominal khr1-21 (docs/gaits.md): steps of 0-4.5 cm, widths "
        "of 6.2-10 cm and phase times >= 0.4 s stand; >= 5.5 cm is refused by the IK.",
    )
    _robot(w)
    w.add_argument("--steps", type=int, required=True, help=f"steps N (1…{gaits.MAX_STEPS})")
    w.add_argument("--length", type=float, required=True, help="step length [m], e.g. 0.03")
    w.add_argument("--width", type=float, default=None, help="soles' centres apart [m]")
    _foot(w, "leading foot")
    _phase_time(w)
    _output(w, cmd_walk)

    t = msub.add_parser(
        "turn",
        help="turn in place, counter-clockwise positive, with IK",
        description="Turn steps of at most 15 degrees; needs hip yaws (khr1-21). Measured in the "
        "nominal khr1-21 (docs/gaits.md): +-10 to +-180 degrees and phase times >= 0.4 s stand.",
    )
    _robot(t)
    t.add_argument("--angle", type=float, required=True, help="turn [degrees], CCW positive")
    _phase_time(t)
    _output(t, cmd_turn)

    s = msub.add_parser(
        "side",
        help="a side step towards --foot's side, with IK",
        description="Measured in the nominal khr1-21 (docs/gaits.md): 1-5 cm and phase times "
        ">= 0.5 s stand; >= 6 cm is refused by the IK.",
    )
    _robot(s)
    s.add_argument("--length", type=float, required=True, help="side step length [m]")
    _foot(s, "foot stepping out (and the direction)")
    _phase_time(s)
    _output(s, cmd_side)

    for name, text in (
        ("mirror", "the whole motion reflected left ↔ right (supports swapped)"),
        ("reverse", "the whole motion played backwards"),
    ):
        p = msub.add_parser(name, help=text)
        p.add_argument("file", help="motion file (JSON)")
        p.add_argument("-o", "--output", required=True, help="motion file to write (JSON)")
        add_robot_options(p, sets=False)
        p.set_defaults(func=cmd_whole_motion_edit, edit=name)


def cmd_walk(args: argparse.Namespace) -> int:
    """Generate a walk and write it."""
    if not 1 <= args.steps <= gaits.MAX_STEPS:
        raise MotionError(
            f"--steps must be a whole number in 1…{gaits.MAX_STEPS}, got {args.steps}"
        )
    _range(args.length, "--length", 0.0, gaits.MAX_LENGTH_M, "m")
    if args.width is not None:
        _range(args.width, "--width", 0.0, gaits.MAX_WIDTH_M, "m")
    _phase_time_ok(args)
    robot = _prepare(args)
    m = gaits.walk(robot, args.steps, args.length, width=args.width, foot=args.foot,
                   phase_time=args.phase_time)  # fmt: skip
    return _write(m, robot, args)


def cmd_turn(args: argparse.Namespace) -> int:
    """Generate a turn in place and write it."""
    _range(args.angle, "--angle", -gaits.MAX_TURN_DEG, gaits.MAX_TURN_DEG, "degrees")
    if args.angle == 0:
        raise MotionError("--angle must not be 0 degrees")
    _phase_time_ok(args)
    robot = _prepare(args)
    return _write(gaits.turn(robot, args.angle, phase_time=args.phase_time), robot, args)


def cmd_side(args: argparse.Namespace) -> int:
    """Generate a side step and write it."""
    _range(args.length, "--length", 0.0, gaits.MAX_LENGTH_M, "m")
    _phase_time_ok(args)
    robot = _prepare(args)
    m = gaits.side_step(robot, args.length, foot=args.foot, phase_time=args.phase_time)
    return _write(m, robot, args)


def cmd_whole_motion_edit(args: argparse.Namespace) -> int:
    """Mirror or reverse a motion file's drawn motion (a board program is not carried over)."""
    check_writable(args.output, "-o")
    doc, robot = load_document_and_robot(args.file, args.robot_file)
    if args.edit == "mirror":
        m = motion_edit.mirror_motion(doc.drawn, motion_edit.MirrorMap.from_robot(robot))
    else:
        m = motion_edit.reverse_motion(doc.drawn)
    name = f"{doc.drawn.name or 'motion'} ({args.edit}ed)".replace("reverseed", "reversed")
    return _write(dataclasses.replace(m, name=name), robot, args)


def _prepare(args: argparse.Namespace):
    check_writable(args.output, "-o")
    return robot_by_name(args.robot, args.robot_file)


def _write(motion, robot, args: argparse.Namespace) -> int:
    save_motion(motion, args.output, robot)
    sys.stdout.write(
        f"wrote {args.output}: {motion.name} for {robot.name}, "
        f"{motion.n_phases} phases, {motion.duration:.2f} s\n"
    )
    return 0


def _range(value: float, flag: str, lo: float, hi: float, unit: str) -> None:
    if not math.isfinite(value) or not lo <= value <= hi:
        raise MotionError(f"{flag} must be in [{lo:g}, {hi:g}] {unit}, got {value}")


def _phase_time_ok(args: argparse.Namespace) -> None:
    t = args.phase_time
    if t is not None and (not math.isfinite(t) or not 0 < t <= MAX_TAU_S):
        raise MotionError(f"--phase-time must be in (0, {MAX_TAU_S:g}] s, got {t}")


def _robot(p: argparse.ArgumentParser) -> None:
    p.add_argument("--robot", default="khr1-21", help="robot variant (default khr1-21)")


def _foot(p: argparse.ArgumentParser, what: str) -> None:
    p.add_argument("--foot", choices=("left", "right"), default="left", help=what)


def _phase_time(p: argparse.ArgumentParser) -> None:
    text = "every phase's τ [s] (default: 0.7 0.4 0.5 0.4 per step, 0.6 home)"
    p.add_argument("--phase-time", type=float, default=None, metavar="S", help=text)


def _output(p: argparse.ArgumentParser, func) -> None:
    p.add_argument("-o", "--output", required=True, help="motion file to write (JSON)")
    add_robot_options(p, sets=False)
    p.set_defaults(func=func)
