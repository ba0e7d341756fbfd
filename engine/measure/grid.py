"""The measure's grid and weights, shared with the enhancer: Γ_Kin of the drawn motion sampled
every ``sample_dt`` [s] on 0…T + ``settle_time`` (held at the final pose after T), and the norm's
weights W from a JSON-able spec. The enhancer scores every candidate on exactly this grid, so a
motion measured here has the χ the enhancer reports for it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from engine.dynamics import DynamicModel, SimSettings
from engine.errors import MeasureError
from engine.kinematics.reference import Reference, kinematic_reference
from engine.motion import Motion
from engine.norm import Weights


class MeasureSpec(Protocol):
    """What the measure reads from its settings (``MeasureSettings`` or ``EnhanceSettings``)."""

    @property
    def sample_dt(self) -> float: ...  # [s]

    @property
    def settle_time(self) -> float: ...  # [s]

    @property
    def weights(self) -> dict | None: ...


@dataclass(frozen=True)
class MeasureSettings:
    """How a simulated motion is compared with its drawn reference (the enhancer's defaults).

    Attributes:
        sample_dt: spacing of the grid [s] (a multiple of the model's timestep).
        settle_time: simulated past the drawn motion's end [s], so a late fall or drift counts.
        weights: {"position": 1/m, "orientation": 1/rad, "groups": {group: [pos, ori]}};
            None: 1 and 0.1, the paper's.
    """

    sample_dt: float = 0.01
    settle_time: float = 0.2
    weights: dict | None = None

    @classmethod
    def of(cls, spec: MeasureSpec) -> MeasureSettings:
        """The measure part of any settings with sample_dt, settle_time and weights."""
        return cls(float(spec.sample_dt), float(spec.settle_time), spec.weights)


def measure_sim_settings(spec: MeasureSpec, threads: int | None = None) -> SimSettings:
    """The SimSettings the enhancer simulates with: ``spec.sample_dt``, ``threads`` (None: all)."""
    return SimSettings(sample_dt=spec.sample_dt, nthread=threads or 0)


def measure_model(
    robot,
    spec: MeasureSpec = MeasureSettings(),  # noqa: B008 - frozen, immutable default
    threads: int | None = None,
) -> DynamicModel:
    """A dynamic model of ``robot`` sampled as the measure and the enhancer sample."""
    return DynamicModel(robot, measure_sim_settings(spec, threads))


def grid_times(model: DynamicModel, duration: float, spec: MeasureSpec) -> np.ndarray:
    """The grid (N,) [s]: 0, sample_dt, …, duration + settle_time (end rounded to a step)."""
    step = model.timestep
    ratio = spec.sample_dt / step
    if not (np.isfinite(ratio) and ratio >= 1 - 1e-9 and abs(ratio - round(ratio)) <= 1e-9):
        raise MeasureError(
            f"sample_dt {spec.sample_dt} s is not a multiple of the model's timestep {step} s"
        )
    if not (np.isfinite(spec.settle_time) and spec.settle_time >= 0):
        raise MeasureError(f"settle_time must be >= 0 s, got {spec.settle_time!r}")
    end = duration + spec.settle_time
    if not (np.isfinite(end) and end > 0):
        raise MeasureError(f"the motion's duration must be > 0 s, got {duration!r}")
    n, last = round(ratio), round(end / step)
    steps = np.arange(0, last + 1, n)
    if steps[-1] != last:
        steps = np.append(steps, last)
    return steps * step


def drawn_reference(model: DynamicModel, drawn: Motion, spec: MeasureSpec) -> Reference:
    """Γ_Kin of the drawn motion on ``grid_times`` (the fixed reference of every χ)."""
    return kinematic_reference(model.robot, drawn, grid_times(model, drawn.duration, spec))


def norm_weights(robot, spec: MeasureSpec) -> Weights:
    """The norm's weights W (J+1, 6) from ``spec.weights`` (MeasureError naming a bad key)."""
    raw = dict(spec.weights or {})
    unknown = sorted(set(raw) - {"position", "orientation", "groups"})
    if unknown:
        raise MeasureError(f"unknown weights key(s) {unknown}; keys: position, orientation, groups")
    w = Weights.uniform(robot.segment_names, raw.get("position", 1.0), raw.get("orientation", 0.1))
    for group, (pos, ori) in dict(raw.get("groups", {})).items():
        try:
            w = w.group(group, float(pos), float(ori))
        except ValueError as e:
            raise MeasureError(f"weights: {e}") from e
    if not np.any(w.w > 0):
        raise MeasureError("weights are all zero: chi would be 0 for every motion")
    return w
