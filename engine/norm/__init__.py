"""The norm χ between the reference Γ_Kin and the simulated curves Γ_Dyn (method.md §4)."""

from engine.norm.chi import NormReport, chi, norm_report, pose_error, residuals, trapezoid_weights
from engine.norm.weights import SEGMENT_GROUPS, Weights, segment_group

__all__ = [
    "SEGMENT_GROUPS",
    "NormReport",
    "Weights",
    "chi",
    "norm_report",
    "pose_error",
    "residuals",
    "segment_group",
    "trapezoid_weights",
]
