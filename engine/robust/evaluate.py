"""A robustness check: one motion played on N perturbed models, batched, reduced to spreads.

``robust_measure(robot, drawn, played, n, seed)`` draws N models (``engine.robust.ranges``),
simulates ``played`` on each through the engine's batched rollouts (``engine.dynamics``; the
models run side by side, one MuJoCo thread each, GIL released) on the measure's grid of the
drawn motion, and scores each exactly as ``engine.measure.measure_motion`` does: χ against Γ_Kin
of the drawn motion, the fall, and each sole's final pose against the drawn landing. A fallen
model's χ is its held rollout's own score (finite); ``fall_rate`` counts the models that fell.
"""

from __future__ import annotations

import logging
import math
import os
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from engine.dynamics import DynamicModel, Rollout, poses_from_pq, simulate
from engine.dynamics.scoring import score
from engine.kinematics import sole_poses, yaw_of
from engine.measure import MeasureSettings, MeasureSpec, drawn_reference, measure_model
from engine.measure.grid import measure_sim_settings, norm_weights
from engine.motion import Motion
from engine.norm.pq import PQReference
from engine.robot.perturb import Perturbation, perturbed_robot
from engine.robust.ranges import RobustRanges, check_count, draw

if TYPE_CHECKING:
    from engine.robot import Robot

log = logging.getLogger(__name__)

P90_SCALE = math.sqrt(-2.0 * math.log(0.1))  # a 2-D normal's 90 % ellipse, in σ (2.146)


@dataclass(frozen=True, eq=False)
class FootSpread:
    """One sole's landing over N models.

    Attributes:
        reference: the drawn landing (x, y) [m] (final sole position of Γ_Kin).
        landings: the simulated final sole positions (N, 2) [m], one per model.
        pos_mm: |simulated − drawn| final position per model (N,) [mm] (3-D distance).
        yaw_deg: |simulated − drawn| final yaw per model (N,) [deg].
        ellipse: the p90 ellipse of ``landings``: centre (x, y) [m], semi-axes (a, b) [m],
            angle of a from x [deg] (the covariance ellipse scaled to hold 90 % of a normal).
    """

    reference: tuple[float, float]
    landings: np.ndarray
    pos_mm: np.ndarray
    yaw_deg: np.ndarray
    ellipse: tuple[tuple[float, float], tuple[float, float], float]

    def __post_init__(self) -> None:
        for a in (self.landings, self.pos_mm, self.yaw_deg):
            a.setflags(write=False)

    def to_dict(self) -> dict:
        """pos_mm_median/p90, yaw_deg_median/p90, the drawn landing, points and p90 ellipse."""
        (cx, cy), (a, b), angle = self.ellipse
        return {
            "pos_mm_median": float(np.median(self.pos_mm)),
            "pos_mm_p90": float(np.percentile(self.pos_mm, 90)),
            "yaw_deg_median": float(np.median(self.yaw_deg)),
            "yaw_deg_p90": float(np.percentile(self.yaw_deg, 90)),
            "reference": list(self.reference),
            "landings": self.landings.tolist(),
            "ellipse": {"centre": [cx, cy], "axes": [a, b], "angle_deg": angle},
        }


@dataclass(frozen=True, eq=False)
class RobustReport:
    """A motion on N perturbed models (see the module docstring).

    Attributes:
        seed: the draw's seed; perturbations: the N models' perturbations.
        chi: χ per model (N,) [√s·weighted units]; fell: (N,) bool.
        feet: "left"/"right" → FootSpread.
    """

    seed: int
    perturbations: tuple[Perturbation, ...]
    chi: np.ndarray
    fell: np.ndarray
    feet: dict[str, FootSpread]

    def __post_init__(self) -> None:
        for a in (self.chi, self.fell):
            a.setflags(write=False)

    @property
    def n(self) -> int:
        """N, the number of models."""
        return int(self.chi.shape[0])

    @property
    def fall_rate(self) -> float:
        """Fraction of the models in which the robot fell [1]."""
        return float(np.mean(self.fell))

    @property
    def worst(self) -> int:
        """Index of the worst model: a fall first (the earliest drawn), else the highest χ."""
        if self.fell.any():
            return int(np.flatnonzero(self.fell)[0])
        return int(np.argmax(self.chi))

    def to_dict(self) -> dict:
        """The ``robust`` object of ``simulate --robust N --json``."""
        w = self.worst
        return {
            "n": self.n,
            "seed": self.seed,
            "fall_rate": self.fall_rate,
            "falls": int(self.fell.sum()),
            "chi_median": float(np.median(self.chi)),
            "chi_p90": float(np.percentile(self.chi, 90)),
            "chi": self.chi.tolist(),
            "fell": self.fell.tolist(),
            "feet": {side: f.to_dict() for side, f in self.feet.items()},
            "worst": {
                "index": w,
                "chi": float(self.chi[w]),
                "fell": bool(self.fell[w]),
                "parameters": self.perturbations[w].summary(),
            },
        }

    def summary(self) -> str:
        """One line: fall rate, χ median / p90, each foot's landing error p90."""
        d = self.to_dict()
        feet = "; ".join(
            f"{side} foot p90 {f['pos_mm_p90']:.2f} mm, {f['yaw_deg_p90']:.2f}°"
            for side, f in d["feet"].items()
        )
        return (
            f"{self.n} models: fall rate {100 * self.fall_rate:.0f} %, χ median "
            f"{d['chi_median']:.4g}, p90 {d['chi_p90']:.4g}; {feet}"
        )


def perturbed_models(
    robot: Robot, n: int, seed: int, ranges: RobustRanges | None = None
) -> list[Robot]:
    """The N perturbed robots of the draw (``engine.robust.ranges.draw``)."""
    return [perturbed_robot(robot, p) for p in draw(robot, n, seed, ranges)]


def simulate_on_models(
    robots: Sequence[Robot],
    motion: Motion,
    times: np.ndarray,
    threads: int | None = None,
    spec: MeasureSpec = MeasureSettings(),  # noqa: B008 - frozen, immutable default
) -> list[Rollout]:
    """Simulate ``motion`` on each robot's model on ``times`` (N,) [s], side by side (one
    MuJoCo thread per model, ``threads`` models at a time; None: every usable core)."""
    models = [DynamicModel(r, measure_sim_settings(spec, 1)) for r in robots]
    for m in models:  # the start states (forward kinematics) are made here, one at a time
        m.cached_initial_state(motion)
        _ = m.geometry, m.robot.mj_body_ids, m.robot.mj_ctrl_joint
    workers = max(1, min(threads or _cores(), len(models)))
    if workers == 1:
        return [simulate(m, motion, times) for m in models]
    with ThreadPoolExecutor(workers, thread_name_prefix="robust") as pool:
        return list(pool.map(lambda m: simulate(m, motion, times), models))


def _cores() -> int:
    """The cores this process may use."""
    usable = os.sched_getaffinity(0) if hasattr(os, "sched_getaffinity") else None
    return len(usable) if usable else (os.cpu_count() or 1)


def robust_measure(
    robot: Robot,
    drawn: Motion,
    played: Motion | None = None,
    n: int = 20,
    seed: int = 0,
    settings: MeasureSpec = MeasureSettings(),  # noqa: B008 - frozen, immutable default
    ranges: RobustRanges | None = None,
    threads: int | None = None,
) -> RobustReport:
    """Play ``played`` (default ``drawn``) on N models drawn with ``seed``; measure each."""
    n = check_count(n)
    played = drawn if played is None else played
    nominal = measure_model(robot, settings)
    nominal.check_motion(drawn)
    nominal.check_motion(played)
    ref = drawn_reference(nominal, drawn, settings)
    pq = PQReference.of(ref, norm_weights(robot, settings))
    perturbations = draw(robot, n, seed, ranges)
    robots = [perturbed_robot(robot, p) for p in perturbations]
    rollouts = simulate_on_models(robots, played, ref.times, threads, settings)
    chi = np.array([float(score(pq, r.positions, r.quaternions)[0]) for r in rollouts])
    fell = np.array([bool(r.fell[0]) for r in rollouts])
    kin = sole_poses(robot, np.asarray(ref.Ts_world_segment)[-1])
    finals = [sole_poses(robot, poses_from_pq(r.positions[0, -1], r.quaternions[0, -1]))
              for r in rollouts]  # fmt: skip
    feet = {name.removesuffix("_sole"): _spread(T_ref, [f[name] for f in finals])
            for name, T_ref in kin.items()}  # fmt: skip
    report = RobustReport(int(seed), tuple(perturbations), chi, fell, feet)
    log.info("robust: %s", report.summary())
    return report


def _spread(T_ref: np.ndarray, T_sims: list[np.ndarray]) -> FootSpread:
    """The landing spread of one sole: drawn pose T_ref (4, 4), simulated ones (N × (4, 4))."""
    P = np.array([T[:3, 3] for T in T_sims])
    pos_mm = 1000.0 * np.linalg.norm(P - T_ref[:3, 3], axis=1)
    yaw_ref = np.degrees(yaw_of(T_ref[:3, :3]))
    yaw = np.array([np.degrees(yaw_of(T[:3, :3])) for T in T_sims]) - yaw_ref
    yaw = np.abs((yaw + 180.0) % 360.0 - 180.0)
    xy = P[:, :2]
    return FootSpread((float(T_ref[0, 3]), float(T_ref[1, 3])), xy, pos_mm, yaw, p90_ellipse(xy))


def p90_ellipse(xy: np.ndarray) -> tuple[tuple[float, float], tuple[float, float], float]:
    """Centre, semi-axes [m] and angle [deg] of the 90 % ellipse of points (N, 2) [m]."""
    c = xy.mean(axis=0)
    if len(xy) < 2:
        return (float(c[0]), float(c[1])), (0.0, 0.0), 0.0
    w, v = np.linalg.eigh(np.cov(xy.T))
    a, b = (P90_SCALE * math.sqrt(max(float(x), 0.0)) for x in w[::-1])
    angle = math.degrees(math.atan2(v[1, 1], v[0, 1]))
    return (float(c[0]), float(c[1])), (a, b), angle
