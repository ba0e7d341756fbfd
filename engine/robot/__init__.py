"""Robot models: the description table, its generated MJCF/URDF, and the loaded robot object.

The names below are imported on first use (PEP 562), so that importing a light submodule
(``engine.robot.registry``, ``.options``, ``.table``) does not load MuJoCo and Pinocchio: a
command's ``--help`` or ``gaitstudio jobs list`` starts without them.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from engine.robot.cache import cached_robot
    from engine.robot.description import JointSpec, RobotDescription, SegmentSpec
    from engine.robot.registry import ModelEntry, find_model, shipped_models
    from engine.robot.robot import Robot, load_robot, load_robot_spec
    from engine.robot.table import load_description

_HOME = {
    "cached_robot": "cache",
    "JointSpec": "description",
    "RobotDescription": "description",
    "SegmentSpec": "description",
    "ModelEntry": "registry",
    "find_model": "registry",
    "shipped_models": "registry",
    "Robot": "robot",
    "load_robot": "robot",
    "load_robot_spec": "robot",
    "load_description": "table",
}

__all__ = [
    "JointSpec",
    "ModelEntry",
    "Robot",
    "RobotDescription",
    "SegmentSpec",
    "cached_robot",
    "find_model",
    "load_description",
    "load_robot",
    "load_robot_spec",
    "shipped_models",
]


def __getattr__(name: str) -> Any:
    """The public name ``name``, imported from its submodule on first use."""
    home = _HOME.get(name)
    if home is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"engine.robot.{home}"), name)
    globals()[name] = value
    return value
