"""One measure of a simulated motion against the drawn motion (χ, breakdown, fall, feet, errors).

``measure_motion(model, drawn, played)`` is the one routine the CLI, the enhancer's summary, the
jobs, the studio and the HTML report use; ``grid`` holds the grid and weights the enhancer
scores on, so both agree to the bit.
"""

from engine.measure.grid import (
    MeasureSettings,
    MeasureSpec,
    drawn_reference,
    grid_times,
    measure_model,
    measure_sim_settings,
    norm_weights,
)
from engine.measure.measurement import FootMeasure, Measurement, foot_pose, measure_motion

__all__ = [
    "FootMeasure",
    "MeasureSettings",
    "MeasureSpec",
    "Measurement",
    "drawn_reference",
    "foot_pose",
    "grid_times",
    "measure_model",
    "measure_motion",
    "measure_sim_settings",
    "norm_weights",
]
