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
from engine.enhance.space import build_space
from engine.errors import EnhanceError
from engine.formats.native import load_motion
from engine.motion import Motion, validate_motion
from engine.robot import cached_robot

log = logging.getLogger(__name__)

ROBOT_MODEL_KEY = "robot_model"  # settings key of a job's robot model spec (Robot.robot_spec())


def load_checked_motion(path: str | Path, robot_name: str | None = None) -> Motion:
    """Read a native motion file and validate it (for ``robot_name`` if given)."""

    robot = cached_robot(robot_name) if robot_name else None  # ModelError lists known robots
    return load_motion(path, robot)


def checked_settings(values: dict[str, Any], motion: Motion, robot: Any) -> dict[str, Any]:
    """The full settings dict the job will store: defaults + ``values``, validated, and tried
    on ``motion`` (masks, weights); EnhanceError names the bad setting."""

    base = EnhanceSettings().to_dict()
    values = {k: v for k, v in values.items() if k != ROBOT_MODEL_KEY}
    unknown = sorted(set(values) - set(base))
    if unknown:
        raise EnhanceError(f"unknown enhancer setting(s) {unknown}; settings: {sorted(base)}")
    try:
        settings = EnhanceSettings.from_dict({**base, **values}).validate()
    except TypeError as e:
        raise EnhanceError(f"enhancer settings: {e}") from e
    try:
        build_space(motion, robot.joints.lower, robot.joints.upper, settings)
    except (ValueError, IndexError, KeyError) as e:
        raise EnhanceError(f"enhancer settings do not fit this motion: {e}") from e
    make_weights(robot, settings)
    check_enhance_budget(motion, settings, robot)  # sizes refused here, not in the worker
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
