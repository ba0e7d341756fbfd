"""The ranges a robustness draw uses, and the seeded draw of N perturbed models.

``RobustRanges`` holds, per perturbed quantity, the span its factor is drawn from (uniform):
friction ×U(0.7, 1.3), each body's mass ×U(0.9, 1.1), servo kp and stall torque ×U(0.8, 1.2),
floor tilt U(0, 2)° in a uniformly drawn direction (docs/robot-model.md "Robustness ranges").
A calibration overlay that gives a fitted ``uncertainty`` (±u) for ``floor.friction``,
``servo.kp`` or ``servo.stall_torque`` replaces that span by its own, 1 ± u/value.

``draw(robot, n, seed, ranges)`` gives the same N perturbations for the same seed on every
machine: model i is drawn from its own stream ``default_rng([seed, i])``, so the first models of
a larger N are the models of a smaller one (common random numbers).
"""

from __future__ import annotations

import math
import reprlib
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from engine.errors import RobustError
from engine.robot.perturb import Perturbation

if TYPE_CHECKING:
    from engine.robot import Robot

ROBUST_MAX = 512  # models per robustness check or robust enhancement (engine/budgets.py style)
OVERLAY_FACTORS = {"floor.friction": "friction", "servo.kp": "kp", "servo.stall_torque": "stall"}


def _json_arg(value: Any) -> Any:
    """A JSON value as RobustRanges takes it (a list becomes a tuple); __post_init__ checks it."""
    return tuple(value) if isinstance(value, list) else value


@dataclass(frozen=True)
class RobustRanges:
    """Factor spans [lo, hi] [1] and the largest floor tilt [deg] of a robustness draw."""

    friction: tuple[float, float] = (0.7, 1.3)
    mass: tuple[float, float] = (0.9, 1.1)
    kp: tuple[float, float] = (0.8, 1.2)
    stall: tuple[float, float] = (0.8, 1.2)
    tilt_deg: float = 2.0

    def __post_init__(self) -> None:
        for name in ("friction", "mass", "kp", "stall"):
            span = getattr(self, name)
            if not (isinstance(span, tuple | list) and len(span) == 2):
                raise RobustError(f"robust range {name}: expected [lo, hi], got {span!r}")
            try:
                if any(isinstance(v, bool) for v in span):
                    raise TypeError
                lo, hi = (float(v) for v in span)
            except (TypeError, ValueError, OverflowError):
                raise RobustError(
                    f"robust range {name}: expected two numbers, got {reprlib.repr(span)}"
                ) from None
            if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo <= hi):
                raise RobustError(f"robust range {name}: need 0 < lo <= hi, got {list(span)}")
            object.__setattr__(self, name, (lo, hi))
        t = self.tilt_deg
        if isinstance(t, bool) or not isinstance(t, int | float) or not 0 <= t < 45:
            raise RobustError(f"robust range tilt_deg: must be in [0, 45) deg, got {t!r}")
        object.__setattr__(self, "tilt_deg", float(t))

    @classmethod
    def zero(cls) -> RobustRanges:
        """No perturbation at all: every factor 1, no tilt (N copies of the nominal model)."""
        return cls((1.0, 1.0), (1.0, 1.0), (1.0, 1.0), (1.0, 1.0), 0.0)

    @classmethod
    def from_dict(cls, data: dict | None) -> RobustRanges:
        """Ranges from {"friction": [lo, hi], "mass", "kp", "stall", "tilt_deg"} (None: default)."""
        if data is None:
            return cls()
        if not isinstance(data, dict):
            raise RobustError(f"robust ranges must be an object, got {data!r}")
        known = {"friction", "mass", "kp", "stall", "tilt_deg"}
        bad = sorted(set(data) - known)
        if bad:
            raise RobustError(f"unknown robust range(s) {bad}; ranges: {sorted(known)}")
        default = cls()
        return cls(
            friction=_json_arg(data.get("friction", default.friction)),
            mass=_json_arg(data.get("mass", default.mass)),
            kp=_json_arg(data.get("kp", default.kp)),
            stall=_json_arg(data.get("stall", default.stall)),
            tilt_deg=_json_arg(data.get("tilt_deg", default.tilt_deg)),
        )

    def to_dict(self) -> dict:
        """JSON-ready dict (from_dict's inverse)."""
        return {
            "friction": list(self.friction),
            "mass": list(self.mass),
            "kp": list(self.kp),
            "stall": list(self.stall),
            "tilt_deg": self.tilt_deg,
        }


def ranges_for(robot: Robot, base: RobustRanges | None = None) -> RobustRanges:
    """``base`` (default ranges) with the overlay's fitted uncertainty where it gives one."""
    ranges = base or RobustRanges()
    if robot.overlay is None:
        return ranges
    changes = {}
    for ov in robot.overlay.values:
        key = OVERLAY_FACTORS.get(ov.name)
        if key is None or ov.uncertainty is None or float(ov.value) <= 0:
            continue
        rel = float(ov.uncertainty) / float(ov.value)
        changes[key] = (max(1.0 - rel, 1e-3), 1.0 + rel)
    return RobustRanges(**{**ranges.__dict__, **changes})


def check_count(n: int, what: str = "robust") -> int:
    """``n`` as a model count in [1, ROBUST_MAX]; RobustError naming ``what`` if not."""
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or not 1 <= n <= ROBUST_MAX:
        raise RobustError(f"{what} must be an integer in [1, {ROBUST_MAX}] models, got {n!r}")
    return int(n)


def draw(robot: Robot, n: int, seed: int, ranges: RobustRanges | None = None) -> list[Perturbation]:
    """N perturbations of ``robot``'s model from ``ranges`` (default: ``ranges_for(robot)``)."""
    n = check_count(n)
    r = ranges if ranges is not None else ranges_for(robot)
    nbody = robot.mj_model.nbody - 1
    out = []
    for i in range(n):
        rng = np.random.default_rng([int(seed) & (2**63 - 1), i])
        u = rng.random(5 + nbody)  # friction, kp, stall, tilt, direction, masses: fixed order

        def span(lo_hi: tuple[float, float], x: float) -> float:
            return float(lo_hi[0] + (lo_hi[1] - lo_hi[0]) * x)

        out.append(
            Perturbation(
                friction=span(r.friction, u[0]),
                kp=span(r.kp, u[1]),
                stall=span(r.stall, u[2]),
                tilt_deg=float(r.tilt_deg * u[3]),
                tilt_dir_deg=float(360.0 * u[4]) if r.tilt_deg > 0 else 0.0,
                mass=tuple(span(r.mass, x) for x in u[5:]),
            )
        )
    return out
