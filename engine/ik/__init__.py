"""Headless IK posing over placo (the studio's gizmos, the gait generators)."""

from engine.ik.result import IKResult, IKWeights
from engine.ik.solver import PoseSolver

__all__ = ["IKResult", "IKWeights", "PoseSolver"]
