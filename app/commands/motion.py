"""`gaitstudio motion`: generate the test step and gaits; show and validate motion files."""

from __future__ import annotations

import argparse
import math
import sys

from app.commands import help_of
from app.commands.motion_gaits import register_gaits
from app.inputs import check_writable, load_motion_and_robot, robot_by_name
from app.output import print_json, print_table
from app.robot_options import add_robot_options
from engine.errors import MotionError
from engine.formats.native import motion_to_dict, save_motion
from engine.gaits.step import DEFAULT_DURATIONS, DEFAULT_LIFT, forward_step


def register(sub: argparse._SubParsersAction) -> None:
    """Add `motion step|walk|turn|side|mirror|reverse|show|validate` to the command line."""
    p = sub.add_parser("motion", help=help_of("motion"))
    msub = p.add_subparsers(dest="motion_command", metavar="ACTION")
    msub.required = True

    step = msub.add_parser("step", help="the paper's 9-keyframe forward step, computed with IK")
    step.add_argument("--robot", default="khr1-21", help="robot variant (default khr1-21)")
    step.add_argument("--length", type=float, default=0.03, help="step length [m] (default 0.03)")
    step.add_argument("--foot", choices=("left", "right"), default="left", help="leading foot")
    step.add_argument("--lift", type=float, default=None, help="swing-foot clearance [m]")
    step.add_argument(
        "--durations",
        type=float,
        nargs=8,
        metavar="TAU",
        default=None,
        help="the 8 interval lengths τ [s] (default 0.6 0.4 0.5 0.4 0.8 0.6 0.4 0.6)",
    )
    step.add_argument("-o", "--output", required=True, help="motion file to write (JSON)")
    add_robot_options(step, sets=False)
    step.set_defaults(func=cmd_step)

    register_gaits(msub)

    show = msub.add_parser("show", help="print a motion file's keyframes")
    show.add_argument("file", help="motion file (JSON)")
    show.add_argument("--json", action="store_true", help="print the motion as JSON")
    add_robot_options(show, sets=False)
    show.set_defaults(func=cmd_show)

    validate = msub.add_parser("validate", help="check a motion file; exit 0 if valid, 2 if not")
    validate.add_argument("file", help="motion file (JSON)")
    add_robot_options(validate, sets=False)
    validate.set_defaults(func=cmd_validate)


def cmd_step(args: argparse.Namespace) -> int:
    """Generate the forward step and write it."""

    if not math.isfinite(args.length) or args.length < 0:
        raise MotionError(f"--length must be a distance ≥ 0 m, got {args.length}")
    check_writable(args.output, "-o")
    robot = robot_by_name(args.robot, args.robot_file)
    motion = forward_step(
        robot,
        args.length,
        args.foot,
        durations=args.durations or DEFAULT_DURATIONS,
        lift=DEFAULT_LIFT if args.lift is None else args.lift,
    )
    save_motion(motion, args.output, robot)
    sys.stdout.write(
        f"wrote {args.output}: {motion.name} for {robot.name}, "
        f"{motion.n_phases} phases, {motion.duration:.2f} s\n"
    )
    return 0


def cmd_show(args: argparse.Namespace) -> int:
    """Print the keyframes: times, τ, support, and the angles in degrees (joints × keyframes)."""

    motion, _ = load_motion_and_robot(args.file, args.robot_file)
    if args.json:
        # out= explicitly: print_json/print_table bind sys.stdout as a default at import time
        print_json(motion_to_dict(motion), out=sys.stdout)
        return 0
    sys.stdout.write(
        f"{args.file}: {motion.name or '(unnamed)'} for {motion.robot}, {motion.n_phases} phases, "
        f"{motion.duration:.3f} s, interpolation order {motion.order}\n\n"
    )
    times = motion.times
    rows = [
        [k, f"{times[k]:.3f}", "" if k == 0 else f"{motion.tau[k - 1]:.3f}"]
        + ["start" if k == 0 else motion.support[k - 1]]
        for k in range(motion.n_phases + 1)
    ]
    print_table(["keyframe", "t [s]", "tau [s]", "support"], rows, out=sys.stdout)
    sys.stdout.write("\nangles [deg]\n")
    headers = ["joint"] + [str(k) for k in range(motion.n_phases + 1)]
    angles = [
        [name] + [f"{math.degrees(v):.2f}" for v in motion.theta[:, j]]
        for j, name in enumerate(motion.joints)
    ]
    print_table(headers, angles, out=sys.stdout)
    return 0


def cmd_validate(args: argparse.Namespace) -> int:
    """Load (and so validate) a motion file; errors name the keyframe, joint and value."""
    motion, _ = load_motion_and_robot(args.file, args.robot_file)
    sys.stdout.write(
        f"{args.file}: valid ({motion.robot}, {motion.n_phases} phases, {motion.duration:.3f} s)\n"
    )
    return 0
