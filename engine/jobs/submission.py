"""Checking a job before it is queued: the motion, its robot and the enhancer's settings.

Everything a worker would trip over later is refused here, with the reason, so the queue only
ever holds jobs that can run: the motion must be valid for its robot (engine.motion's
validate_motion), the settings must validate, and the settings' masks must leave something free
on *this* motion (the enhancer's own decision-space and weight builders are run once).
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

from engine.budgets import check_enhance_budget
from engine.enhance import EnhanceSettings
from engine.enhance.driver import make_weights
from engine.enhance.program import DEFAULT_FORMAT, program_settings
from engine.enhance.refine import subdivide
from engine.enhance.space import build_space
from engine.errors import EnhanceError
from engine.formats.document import load_document
from engine.formats.khr1.quantise import FORMAT_BOARD
from engine.formats.native import load_motion
from engine.motion import Motion, validate_motion
from engine.program import MotionDocument, resolve_profile
from engine.robot import cached_robot

log = logging.getLogger(__name__)

ROBOT_MODEL_KEY = "robot_model"  # settings key of a job's robot model spec (Robot.robot_spec())


def load_checked_motion(path: str | Path, robot_name: str | None = None) -> Motion:
    """Read a native motion file and validate it (for ``robot_name`` if given)."""

    robot = cached_robot(robot_name) if robot_name else None  # ModelError lists known robots
    return load_motion(path, robot)


def load_checked_document(path: str | Path, robot_name: str | None = None) -> MotionDocument:
    """Read a native motion file (version 1 or 2: with its board program if it has one) and
    validate it (for ``robot_name`` if given)."""

    robot = cached_robot(robot_name) if robot_name else None  # ModelError lists known robots
    return load_document(path, robot)


def _settings(values: dict[str, Any]) -> Any:
    """EnhanceSettings of defaults + ``values`` (no robot model key), validated."""

    base = EnhanceSettings().to_dict()
    values = {k: v for k, v in values.items() if k != ROBOT_MODEL_KEY}
    unknown = sorted(set(values) - set(base))
    if unknown:
        raise EnhanceError(f"unknown enhancer setting(s) {unknown}; settings: {sorted(base)}")
    try:
        return EnhanceSettings.from_dict({**base, **values}).validate()
    except TypeError as e:
        raise EnhanceError(f"enhancer settings: {e}") from e


def checked_settings(values: dict[str, Any], motion: Motion, robot: Any) -> dict[str, Any]:
    """The full settings dict the job will store: defaults + ``values``, validated, and tried
    on ``motion`` (masks, weights; masks index the motion refined ``subdivide`` times);
    EnhanceError names the bad setting."""

    settings = _settings(values)
    check_enhance_budget(motion, settings, robot)  # sizes first: the refinement is bounded
    try:
        work = subdivide(motion, settings.subdivide)
        build_space(work, robot.joints.lower, robot.joints.upper, settings)
    except (ValueError, IndexError, KeyError) as e:
        raise EnhanceError(f"enhancer settings do not fit this motion: {e}") from e
    make_weights(robot, settings)
    return settings.to_dict()


def validated_settings(values: dict[str, Any]) -> dict[str, Any]:
    """The full settings dict (defaults + ``values``), validated; EnhanceError if impossible."""

    model = values.get(ROBOT_MODEL_KEY)  # the robot model spec travels beside the settings
    values = {k: v for k, v in values.items() if k != ROBOT_MODEL_KEY}
    base = EnhanceSettings().to_dict()
    try:
        full = EnhanceSettings.from_dict({**base, **values}).validate().to_dict()
    except TypeError as e:
        raise EnhanceError(f"enhancer settings: {e}") from e
    return full if model is None else {**full, ROBOT_MODEL_KEY: model}


def prepare(
    motion: Motion, settings: dict[str, Any], robot: Any = None
) -> tuple[Motion, dict[str, Any]]:
    """(motion, full settings dict) ready to queue; raises the reason it cannot be queued.

    ``robot``: the model to enhance on when it is not the table's (an overlay or --set values):
    its spec is stored with the settings under ``robot_model`` so the worker builds the same.
    """

    if robot is None:
        robot = cached_robot(motion.robot)  # ModelError names the known robots
    validate_motion(motion, robot)
    full = checked_settings(settings, motion, robot)
    if robot.model_id != robot.name:
        full[ROBOT_MODEL_KEY] = robot.robot_spec()
    return motion, full


PROGRAM_KEYS = ("subdivide", "export_aware", "export_format", "export_profile")


def program_job_settings(
    values: dict[str, Any],
    n_phases: int,
    *,
    board_format: str | None = None,
    profile: str | None = None,
    parts: int | None = None,
    export_aware: bool | None = None,
) -> dict[str, Any]:
    """The settings of a job that makes a board program, as ``gaitstudio enhance`` makes it.

    Precedence: the arguments (the command line's flags) > ``values`` (--settings/--set) > the
    defaults of ``enhance``: parts per phase chosen automatically (a ``subdivide`` of 1 in
    ``values`` also means automatic, as in ``enhance --settings``), export-aware, ``hth-csv``
    with the board's default profile (``engine.enhance.program.program_settings``).
    """

    given = {k: v for k, v in values.items() if k not in PROGRAM_KEYS}
    settings = _settings(given)
    if parts is None and isinstance(values.get("subdivide"), int) and values["subdivide"] > 1:
        parts = values["subdivide"]
    if export_aware is None:
        export_aware = values.get("export_aware", True)
    if not isinstance(export_aware, bool):
        raise EnhanceError(f"export_aware: expected true or false, got {export_aware!r}")
    board: str = board_format or values.get("export_format") or DEFAULT_FORMAT
    profile = profile or values.get("export_profile")

    if board not in FORMAT_BOARD:
        raise EnhanceError(f"export_format {board!r}: formats are {sorted(FORMAT_BOARD)}")
    resolve_profile(board, profile)  # an unknown board or profile is refused now
    try:
        out = program_settings(settings, n_phases, board, profile, parts, export_aware)
    except (TypeError, ValueError) as e:
        raise EnhanceError(f"enhancer settings: {e}") from e
    if ROBOT_MODEL_KEY in values:
        return {**out.to_dict(), ROBOT_MODEL_KEY: values[ROBOT_MODEL_KEY]}
    return out.to_dict()


def prepare_program(
    doc: Motion | MotionDocument, values: dict[str, Any], robot: Any = None, **board: Any
) -> tuple[MotionDocument, dict[str, Any]]:
    """(document, full settings dict) of a job making a board program of ``doc``'s drawn motion
    the way ``gaitstudio enhance`` does (:func:`program_job_settings`; ``board``: its
    board_format, profile, parts, export_aware); a program in ``doc`` is its warm start."""
    doc = doc if isinstance(doc, MotionDocument) else MotionDocument(doc)
    settings = program_job_settings(values, doc.drawn.n_phases, **board)
    motion, full = prepare(doc.drawn, settings, robot)
    return MotionDocument(motion, doc.program), full
