"""Robot models: the description table, its generated MJCF/URDF, and the loaded robot object."""

from engine.robot.cache import cached_robot
from engine.robot.description import JointSpec, RobotDescription, SegmentSpec
from engine.robot.registry import ModelEntry, find_model, shipped_models
from engine.robot.robot import Robot, load_robot, load_robot_spec
from engine.robot.table import load_description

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
