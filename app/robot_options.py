"""The robot-model options every simulating command takes: ``--set NAME=VALUE``, ``--robot-file``.

``add_robot_options(parser)`` adds them (``--set`` and ``--robot-file`` only where the command
has none yet: ``jobs submit`` already has a ``--set`` for enhancer settings, whose model names
are told apart by their group, ``servo.``/``floor.``/``foot.``); ``robot_from_args(args, motion)``
loads the robot the motion names with the overlay and the values over it.
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path
from typing import Any

from engine.errors import ModelError
from engine.robot.options import is_model_option
from engine.robot.overlay import is_overlay
from engine.robot.overrides import overrides_from_sets
from engine.robot.registry import shipped_names, shipped_overlays
from engine.robot.table import list_variants

log = logging.getLogger(__name__)

SET_HELP = (
    "a robot-model value over the table, e.g. servo.kp=10, servo.left_knee.backlash_deg=1, "
    "floor.friction=0.5, foot.contact=point (docs/robot-model.md); repeatable"
)


def add_robot_options(parser: argparse.ArgumentParser, sets: bool = True) -> None:
    """Add ``--set NAME=VALUE`` (repeatable; unless ``sets`` is False) and ``--robot-file FILE``,
    each unless already there."""
    have = parser._option_string_actions  # noqa: SLF001 (argparse has no public query)
    if sets and "--set" not in have:
        parser.add_argument(
            "--set", action="append", default=[], metavar="NAME=VALUE", help=SET_HELP
        )
    if "--robot-file" not in have:
        parser.add_argument(
            "--robot-file",
            metavar="FILE",
            help="calibration overlay (TOML naming a `base` robot) or a description table",
        )


def model_sets(args: argparse.Namespace, only_model_names: bool = False) -> list[str]:
    """The ``--set`` items that address the robot model (all of them unless told otherwise)."""
    items = list(getattr(args, "set", None) or [])
    if only_model_names:
        items = [s for s in items if is_model_option(s.partition("=")[0].strip())]
    return items


def other_sets(args: argparse.Namespace) -> list[str]:
    """The ``--set`` items that are not robot-model values (``jobs submit``'s enhancer ones)."""
    return [s for s in (getattr(args, "set", None) or []) if s not in model_sets(args, True)]


def robot_from_args(
    args: argparse.Namespace,
    motion: Any = None,
    default: str | None = None,
    only_model_names: bool = False,
):
    """The robot for ``motion`` (or ``default``) with ``--robot-file`` and ``--set`` applied."""
    name = motion.robot if motion is not None else default
    robot_file = getattr(args, "robot_file", None)
    robot = robot_for(name, robot_file, model_sets(args, only_model_names))
    if motion is not None and robot.name != motion.robot:
        raise ModelError(
            f"{robot_file}: the model is robot {robot.name!r}, the motion is for {motion.robot!r}"
        )
    return robot


def robot_for(name: str | None, robot_file: str | None = None, sets: list[str] | None = None):
    """Robot ``name`` (a registered one, or the variant of ``robot_file``: a calibration overlay,
    a shipped overlay's name, or a description table) with the ``--set`` values ``sets`` applied."""
    from engine.robot import load_robot  # noqa: PLC0415 - MuJoCo, Pinocchio: only when needed

    overrides = overrides_from_sets(list(sets or []))
    if robot_file:
        path = Path(robot_file)
        named = shipped_overlays()
        if not path.is_file() and str(robot_file) in named:
            path = named[str(robot_file)]  # a shipped overlay by name, e.g. paper-dymola
        if not path.is_file():
            raise ModelError(
                f"{path}: robot description file not found (shipped overlays by name: "
                f"{sorted(named)})"
            )
        if is_overlay(path):
            return load_robot(path, overrides=overrides)
        return load_robot(path, variant=_variant_of(path, name), overrides=overrides)
    name = name or "khr1-21"
    known = shipped_names()
    if name not in known:
        raise ModelError(
            f"unknown robot {name!r}; known robots: {known} (a robot described in a file is "
            "given with --robot-file FILE)"
        )
    return load_robot(name, overrides=overrides)


def _variant_of(table: Path, name: Any) -> str | None:
    """``name`` if ``table`` declares that variant, else None (its default variant)."""

    variants, _ = list_variants(table)
    return name if isinstance(name, str) and name in variants else None


def export_aware_of(args: argparse.Namespace, robot: Any) -> bool:
    """Whether the program is made export-aware: yes unless ``--no-export-aware`` or the robot has
    no board channel map (an imported robot: no board format can play it; said on stderr)."""
    if getattr(args, "no_export_aware", False):
        return False
    if not robot.description.has_channel_map:
        log.warning(
            "%s has no board channel map: the program is made for its keyframes as they are "
            "(not export-aware)",
            robot.name,
        )
        return False
    return True


def add_program_options(parser: argparse.ArgumentParser, format_default: str | None) -> None:
    """The board-program flags of ``enhance`` and ``jobs submit``: ``--format``, ``--profile``,
    ``--no-export-aware``, ``--robust N``, ``--robust-seed S`` (``format_default``: the --format
    default; None leaves it to later)."""
    parser.add_argument(
        "--format",
        dest="board_format",
        default=format_default,
        choices=("hth-csv", "rcb1-upload", "rcb3"),
        help="the board format the program is for (default hth-csv)",
    )
    parser.add_argument("--profile", help="board timing profile: shipped name or TOML file")
    parser.add_argument(
        "--no-export-aware",
        action="store_true",
        help="simulate the program's keyframes as they are, not as the board plays them "
        "(the default for a robot without a board channel map)",
    )
    parser.add_argument(
        "--robust",
        type=int,
        default=None,
        metavar="N",
        help="robust enhancement: minimise the mean chi over N perturbed models drawn once "
        "(docs/robot-model.md 'Robustness ranges'); a fall in any model is a fall; costs N x",
    )
    parser.add_argument(
        "--robust-seed", type=int, default=None, metavar="S", help="seed of the --robust draw"
    )
