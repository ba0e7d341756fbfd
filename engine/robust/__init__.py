"""Robustness: motions judged, and enhanced, on N models drawn from the model's uncertainty.

``ranges`` (what is perturbed and how much, the seeded draw), ``evaluate`` (a motion on N
models: fall rate, χ spread, landing spread), ``objective`` (the enhancer's robust evaluator:
the mean χ over N models, a fall in any model a fall).
"""

from engine.robust.evaluate import FootSpread, RobustReport, perturbed_models, robust_measure
from engine.robust.ranges import ROBUST_MAX, RobustRanges, draw, ranges_for

__all__ = [
    "ROBUST_MAX",
    "FootSpread",
    "RobustRanges",
    "RobustReport",
    "draw",
    "perturbed_models",
    "ranges_for",
    "robust_measure",
]
