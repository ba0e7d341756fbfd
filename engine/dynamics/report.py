"""One motion played in the dynamic model, summarised: χ, the fall, and where the feet ended."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from engine.dynamics.model import DynamicModel
from engine.dynamics.simulate import simulate
from engine.kinematics import kinematic_reference, sole_poses, yaw_of
from engine.motion import Motion
from engine.norm import chi as norm_chi


def foot_pose(T_world_sole: np.ndarray) -> tuple[float, float, float, float]:
    """[x, y, z] [m] and yaw [deg] of a sole pose (4, 4)."""
    x, y, z = (float(v) for v in T_world_sole[:3, 3])
    return (x, y, z, float(np.degrees(yaw_of(T_world_sole[:3, :3]))))


@dataclass(frozen=True)
class FootReport:
    """One foot's sole: start, final reference and final simulated pose, each (x, y, z, yaw_deg)."""

    start: tuple[float, float, float, float]
    reference: tuple[float, float, float, float]
    simulated: tuple[float, float, float, float]

    @property
    def position_error(self) -> float:
        """Distance between the final simulated and reference sole positions [m]."""
        return float(np.linalg.norm(np.subtract(self.simulated[:3], self.reference[:3])))

    @property
    def yaw_error_deg(self) -> float:
        """Final simulated minus reference yaw, wrapped to [−180, 180) [deg]."""
        d = self.simulated[3] - self.reference[3]
        return float((d + 180.0) % 360.0 - 180.0)


@dataclass(frozen=True)
class SimulationReport:
    """What ``gaitstudio simulate`` prints.

    Attributes:
        chi: χ of the motion against its own kinematic reference.
        fell: whether the robot fell; fall_time [s] or None; fall_reason ("" if not).
        duration: the motion's duration T [s].
        feet: "left"/"right" → FootReport.
    """

    chi: float
    fell: bool
    fall_time: float | None
    fall_reason: str
    duration: float
    feet: dict[str, FootReport]

    def to_dict(self) -> dict:
        """The JSON object of ``gaitstudio simulate --json``."""
        return {
            "chi": self.chi,
            "fell": self.fell,
            "fall_time": self.fall_time,
            "fall_reason": self.fall_reason,
            "duration": self.duration,
            "feet": {
                side: {
                    "start": list(f.start),
                    "reference": list(f.reference),
                    "simulated": list(f.simulated),
                }
                for side, f in self.feet.items()
            },
        }


def simulation_report(model: DynamicModel, motion: Motion) -> SimulationReport:
    """Simulate ``motion`` once and compare it with its kinematic reference."""
    times = model.sample_times(motion.duration)
    T0 = model.initial_trunk_pose(motion)
    ref = kinematic_reference(model.robot, motion, times, T0)
    rollout = simulate(model, motion, times)
    Ts_dyn = rollout.Ts_world_segment[0]
    kin = sole_poses(model.robot, ref.Ts_world_segment)
    dyn = sole_poses(model.robot, Ts_dyn)
    feet = {}
    for name in kin:
        side = name.removesuffix("_sole")
        feet[side] = FootReport(
            foot_pose(kin[name][0]), foot_pose(kin[name][-1]), foot_pose(dyn[name][-1])
        )
    fell = bool(rollout.fell[0])
    return SimulationReport(
        chi=float(norm_chi(ref.Ts_world_segment, Ts_dyn, times)),
        fell=fell,
        fall_time=float(rollout.fall_time[0]) if fell else None,
        fall_reason=rollout.fall_reason[0],
        duration=motion.duration,
        feet=feet,
    )
