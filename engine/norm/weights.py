"""The weights W of the norm χ: 6 per segment (3 position, 3 orientation), method.md §4."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from engine.robot import Robot

DEFAULT_POSITION = 1.0  # weight of each position component [1/m]
DEFAULT_ORIENTATION = 0.1  # weight of each rotation-vector component [1/rad]

SEGMENT_GROUPS = {
    "trunk": ("trunk",),
    "head": ("head",),
    "feet": ("left_foot", "right_foot"),
    "legs": ("_hip", "_thigh", "_shank", "_ankle", "_foot", "_hip_yaw_link"),
    "arms": ("_shoulder", "_upper_arm", "_forearm", "_elbow_yaw_link"),
}


def segment_group(segment_names: list[str] | tuple[str, ...], group: str) -> list[str]:
    """The segments of a named group (``trunk``, ``head``, ``feet``, ``legs``, ``arms``)."""
    if group not in SEGMENT_GROUPS:
        raise ValueError(f"unknown segment group {group!r}; groups: {sorted(SEGMENT_GROUPS)}")
    keys = SEGMENT_GROUPS[group]
    exact = group in ("trunk", "head", "feet")
    if exact:
        return [s for s in segment_names if s in keys]
    return [s for s in segment_names if any(s.endswith(k) for k in keys)]


@dataclass(frozen=True)
class Weights:
    """Weights W (J+1, 6) per segment: columns 0–2 position [1/m], 3–5 orientation [1/rad].

    Attributes:
        segments: segment names (J+1,) in robot.segment_names order.
        w: the weights (J+1, 6), finite and ≥ 0.
    """

    segments: tuple[str, ...]
    w: np.ndarray

    def __post_init__(self) -> None:
        w = np.array(self.w, dtype=float)
        segments = tuple(self.segments)
        if w.shape != (len(segments), 6):
            raise ValueError(f"weights must be ({len(segments)}, 6), got {w.shape}")
        if not np.all(np.isfinite(w)) or np.any(w < 0):
            raise ValueError(f"weights must be finite and >= 0, got {w.tolist()}")
        w.setflags(write=False)
        object.__setattr__(self, "w", w)
        object.__setattr__(self, "segments", segments)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Weights):
            return NotImplemented
        return self.segments == other.segments and np.array_equal(self.w, other.w)

    __hash__ = None  # type: ignore[assignment]  # an array inside: not hashable

    @classmethod
    def uniform(
        cls,
        segments: list[str] | tuple[str, ...],
        position: float = DEFAULT_POSITION,
        orientation: float = DEFAULT_ORIENTATION,
    ) -> Weights:
        """The same weights on every segment (default 1 for position, 0.1 for orientation)."""
        row = [position] * 3 + [orientation] * 3
        return cls(tuple(segments), np.tile(row, (len(segments), 1)))

    @classmethod
    def default(cls, robot: Robot) -> Weights:
        """The paper's weights for ``robot``: 1 per position, 0.1 per orientation component."""
        return cls.uniform(robot.segment_names)

    def with_segments(
        self, names: list[str] | tuple[str, ...], position: float, orientation: float
    ) -> Weights:
        """New weights with ``names``' rows set to ``position``/``orientation`` (others kept)."""
        unknown = [n for n in names if n not in self.segments]
        if unknown:
            raise ValueError(f"unknown segments {unknown}; segments: {list(self.segments)}")
        w = self.w.copy()
        rows = [self.segments.index(n) for n in names]
        w[rows, :3], w[rows, 3:] = position, orientation
        return Weights(self.segments, w)

    def only(self, names: list[str] | tuple[str, ...]) -> Weights:
        """New weights keeping only ``names``' rows; every other segment weighs 0."""
        unknown = [n for n in names if n not in self.segments]
        if unknown:
            raise ValueError(f"unknown segments {unknown}; segments: {list(self.segments)}")
        return self.with_segments([s for s in self.segments if s not in names], 0.0, 0.0)

    def group(self, group: str, position: float, orientation: float) -> Weights:
        """New weights with a named segment group's rows set (see ``segment_group``)."""
        return self.with_segments(segment_group(self.segments, group), position, orientation)
