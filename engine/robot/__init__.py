"""Robot models: the description table, its generated MJCF/URDF, and the loaded robot object."""

from engine.robot.description import JointSpec, RobotDescription, SegmentSpec, load_description
from engine.robot.registry import ModelEntry, find_model, shipped_models
from engine.robot.robot import Robot, load_robot

__all__ = [
    "JointSpec",
    "ModelEntry",
    "Robot",
    "RobotDescription",
    "SegmentSpec",
    "find_model",
    "load_description",
    "load_robot",
    "shipped_models",
]
