"""One measure of a simulated motion: χ against the drawn motion, its breakdown, the fall, the
feet and the per-segment errors — what the CLI, the enhancer's summary, the jobs, the studio and
the HTML report all show.

``measure_motion(model, drawn, played)`` simulates ``played`` (default: ``drawn``) once through
the batched engine on the enhancer's grid of the *drawn* motion (0…T_drawn + settle_time) and
scores it against Γ_Kin of the drawn motion exactly as the enhancer scores a candidate
(``engine.dynamics.scoring.score``), so ``chi`` is the enhancer's χ of that motion, bit for bit.
The split lets a board program (or an enhanced or exported motion) be judged against the motion
that was drawn.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from engine.dynamics import DynamicModel, poses_from_pq, simulate
from engine.dynamics.scoring import score
from engine.kinematics import sole_poses, yaw_of
from engine.measure.grid import MeasureSettings, MeasureSpec, drawn_reference, norm_weights
from engine.motion import Motion
from engine.norm import NormReport, trapezoid_weights
from engine.norm.pq import PQReference

Pose = tuple[float, float, float, float]  # x, y, z [m], yaw [deg]


def foot_pose(T_world_sole: np.ndarray) -> Pose:
    """[x, y, z] [m] and yaw [deg] of a sole pose (4, 4)."""
    x, y, z = (float(v) for v in T_world_sole[:3, 3])
    return (x, y, z, float(np.degrees(yaw_of(T_world_sole[:3, :3]))))


@dataclass(frozen=True)
class FootMeasure:
    """One sole: start, final reference and final simulated pose, each (x, y, z [m], yaw [deg]).

    "Final" is the last sample of the grid (T_drawn + settle_time), where the reference holds
    the drawn motion's last pose.
    """

    start: Pose
    reference: Pose
    simulated: Pose

    @property
    def dx(self) -> float:
        """Simulated minus reference x (world, forward) [m]: for a forward step, the step error."""
        return self.simulated[0] - self.reference[0]

    @property
    def dy(self) -> float:
        """Simulated minus reference y (world, left) [m]."""
        return self.simulated[1] - self.reference[1]

    @property
    def dz(self) -> float:
        """Simulated minus reference z (world, up) [m]."""
        return self.simulated[2] - self.reference[2]

    @property
    def position_error(self) -> float:
        """Distance between the final simulated and reference sole positions [m]."""
        return float(np.linalg.norm(np.subtract(self.simulated[:3], self.reference[:3])))

    @property
    def yaw_error_deg(self) -> float:
        """Final simulated minus reference yaw, wrapped to [−180, 180) [deg]."""
        d = self.simulated[3] - self.reference[3]
        return float((d + 180.0) % 360.0 - 180.0)

    def errors(self) -> dict[str, float]:
        """{"position_m", "yaw_deg", "dx", "dy", "dz"} [m, deg] of this sole."""
        return {
            "position_m": self.position_error,
            "yaw_deg": self.yaw_error_deg,
            "dx": self.dx,
            "dy": self.dy,
            "dz": self.dz,
        }


@dataclass(frozen=True, eq=False)
class Measurement:
    """A simulated motion measured against the drawn motion's kinematic reference.

    Attributes:
        chi: χ [√s·weighted units] of the simulation against Γ_Kin of the drawn motion, computed
            as the enhancer computes it (to the bit). The enhancer ranks a motion that falls as
            χ = ∞ (outside D); here ``chi`` stays the fallen rollout's own score.
        breakdown: χ per segment (position, orientation) and per sample (``NormReport``; its
            ``chi`` is ``chi``).
        fell: whether the robot fell; fall_time [s] (None if not); fall_reason ("" if not).
        duration: the simulated (played) motion's duration T [s].
        feet: "left"/"right" → FootMeasure (sole frames "<side>_sole").
        times: the grid (N,) [s], 0…T_drawn + settle_time.
        Ts_ref: Γ_Kin of the drawn motion (N, J+1, 4, 4) [m], robot.segment_names order.
        Ts_dyn: the simulated poses (N, J+1, 4, 4) [m], same frame (MuJoCo's world).
        segment_error: |p_dyn − p_ref| of every segment origin (N, J+1) [m].
    """

    chi: float
    breakdown: NormReport
    fell: bool
    fall_time: float | None
    fall_reason: str
    duration: float
    feet: dict[str, FootMeasure]
    times: np.ndarray
    Ts_ref: np.ndarray
    Ts_dyn: np.ndarray
    segment_error: np.ndarray

    def __post_init__(self) -> None:
        for a in (self.times, self.Ts_ref, self.Ts_dyn, self.segment_error):
            a.setflags(write=False)

    def index_at(self, t: float) -> int:
        """The grid index nearest time t [s] (the first sample at or after t)."""
        return int(np.clip(np.searchsorted(self.times, t), 0, len(self.times) - 1))

    def errors(self) -> dict[str, dict[str, float]]:
        """Side → FootMeasure.errors() ({"position_m", "yaw_deg", "dx", "dy", "dz"})."""
        return {side: f.errors() for side, f in self.feet.items()}

    def summary(self, fall: bool = True) -> str:
        """One line: χ, each foot's final position [mm] and yaw [deg] error (and the fall)."""
        feet = "; ".join(
            f"{side} foot {1000 * f.position_error:.2f} mm, {f.yaw_error_deg:+.2f}°"
            for side, f in self.feet.items()
        )
        text = f"χ {self.chi:.6g}; {feet}"
        if fall:
            text += (
                f"; fell at {self.fall_time:.2f} s ({self.fall_reason})" if self.fell else "; stood"
            )
        return text

    def to_dict(self) -> dict:
        """The JSON object of ``gaitstudio simulate --json`` (chi, fell, fall_*, duration, feet)."""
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


def measure_motion(
    model: DynamicModel,
    drawn: Motion,
    played: Motion | None = None,
    settings: MeasureSpec = MeasureSettings(),  # noqa: B008 - frozen, immutable default
) -> Measurement:
    """Simulate ``played`` (default ``drawn``) once and measure it against the drawn motion.

    ``settings``: ``MeasureSettings`` or the job's ``EnhanceSettings`` (its sample_dt,
    settle_time and weights); the grid is built on ``model``'s timestep whatever its own
    sample_dt, so any model of the robot gives the same numbers.
    """
    played = drawn if played is None else played
    robot = model.robot
    model.check_motion(drawn)  # the drawn motion is for this robot (MotionError naming it)
    ref = drawn_reference(model, drawn, settings)
    weights = norm_weights(robot, settings)
    rollout = simulate(model, played, ref.times)
    pq = PQReference.of(ref, weights)
    residuals = np.empty((1, pq.n_residuals))
    chi = float(score(pq, rollout.positions, rollout.quaternions, residuals)[0])
    breakdown = _breakdown(ref.times, chi, residuals[0].reshape(pq.scale.shape), weights)
    Ts_ref = np.asarray(ref.Ts_world_segment)
    Ts_dyn = poses_from_pq(rollout.positions[0], rollout.quaternions[0])
    kin, dyn = sole_poses(robot, Ts_ref), sole_poses(robot, Ts_dyn)
    feet = {
        name.removesuffix("_sole"): FootMeasure(
            foot_pose(kin[name][0]), foot_pose(kin[name][-1]), foot_pose(dyn[name][-1])
        )
        for name in kin
    }
    fell = bool(rollout.fell[0])
    return Measurement(
        chi=chi,
        breakdown=breakdown,
        fell=fell,
        fall_time=float(rollout.fall_time[0]) if fell else None,
        fall_reason=rollout.fall_reason[0],
        duration=float(played.duration),
        feet=feet,
        times=np.array(ref.times),
        Ts_ref=Ts_ref,
        Ts_dyn=Ts_dyn,
        segment_error=np.linalg.norm(rollout.positions[0] - Ts_ref[..., :3, 3], axis=-1),
    )


def _breakdown(times: np.ndarray, chi: float, r: np.ndarray, weights) -> NormReport:
    """NormReport from the residuals r (N, J+1, 6) = √c_i · w ⊙ ΔΓ (Σ r² = χ²)."""
    sq = r * r
    c = trapezoid_weights(times)
    per_sample = sq.sum(axis=(1, 2))
    e2 = np.divide(per_sample, c, out=np.zeros_like(per_sample), where=c > 0)
    return NormReport(
        np.array(times),
        np.asarray(chi),
        sq[..., :3].sum(axis=0),
        sq[..., 3:].sum(axis=0),
        e2,
        tuple(weights.segments),
    )
