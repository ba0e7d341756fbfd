"""What a PoseSolver returns, and the weights of its soft tasks."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class IKWeights:
    """Soft task weights (dimensionless; errors are in metres and radians)."""

    target_position: float = 1.0
    target_orientation: float = 1.0
    com: float = 0.1
    trunk: float = 0.01
    posture: float = 1e-5


@dataclass(frozen=True)
class IKResult:
    """The outcome of one solve.

    Attributes:
        q: joint angles (J,) [rad] in ``robot.joints`` order, within the joint limits.
        T_world_trunk: trunk pose (4, 4) in the world [m].
        reached: every target met within the solver's tolerances.
        errors: name → (position error [m], rotation error [rad]) for each target and the support.
        message: empty when reached; otherwise what stopped short and by how much.
        com: centre of mass (3,) [m] in the world.
    """

    q: np.ndarray
    T_world_trunk: np.ndarray
    reached: bool
    errors: dict[str, tuple[float, float]]
    message: str
    com: np.ndarray

    def __post_init__(self) -> None:
        for name, shape in (("T_world_trunk", (4, 4)), ("com", (3,))):
            a = np.array(getattr(self, name), dtype=float)
            if a.shape != shape:
                raise ValueError(f"IKResult.{name} must be {shape}, got {a.shape}")
            a.setflags(write=False)
            object.__setattr__(self, name, a)
        q = np.array(self.q, dtype=float).reshape(-1)
        q.setflags(write=False)
        object.__setattr__(self, "q", q)
