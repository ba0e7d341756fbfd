"""One perturbed robot model: friction, each body's mass, servo gain and torque, floor tilt.

A ``Perturbation`` is a set of factors on the nominal MuJoCo model (docs/robot-model.md
"Robustness ranges"); ``perturbed_robot(robot, p)`` returns a copy of the robot whose MuJoCo
model has them applied, in memory, MuJoCo-native (so it runs in the batched rollouts):

- **friction**: every geom's sliding friction × ``friction`` (MuJoCo takes the larger of the two
  geoms in contact, so the sole–floor coefficient is scaled by exactly that factor);
- **mass**: body b's mass and inertia × ``mass[b]`` (uniform density change: the CoM stays);
- **kp**: every servo's P gain × ``kp`` (the position actuator and its dead band);
- **stall**: every servo's stall torque (the force clamp) × ``stall``, and its back-EMF damping
  b = τ_s/ω₀ with it (the no-load speed stays);
- **tilt**: the floor tilted by ``tilt_deg`` about the horizontal axis at ``tilt_dir_deg`` from x,
  modelled as gravity rotated the other way (the floor stays z = 0, so every pose, fall check
  and landing is measured in the floor's frame).

Factors of exactly 1 and a tilt of 0 leave the model's values bit for bit as they are.
"""

from __future__ import annotations

import copy
import dataclasses
import hashlib
import json
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from engine.errors import ModelError
from engine.robot.mjcf_options import servo_law

if TYPE_CHECKING:
    from engine.robot.robot import Robot


@dataclass(frozen=True)
class Perturbation:
    """Factors [1] on the nominal model and a floor tilt [deg] (see the module docstring).

    Attributes:
        friction: sliding-friction factor.
        kp: servo P-gain factor (all servos).
        stall: servo stall-torque factor (all servos; damping follows).
        tilt_deg: floor tilt [deg], ≥ 0.
        tilt_dir_deg: direction of the downhill slope, from the world x axis [deg].
        mass: per MuJoCo body 1…nbody−1 (the world excluded), mass and inertia factor.
    """

    friction: float = 1.0
    kp: float = 1.0
    stall: float = 1.0
    tilt_deg: float = 0.0
    tilt_dir_deg: float = 0.0
    mass: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "mass", tuple(float(m) for m in self.mass))
        for name in ("friction", "kp", "stall"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ModelError(f"perturbation: {name} factor must be > 0, got {v!r}")
        if not (math.isfinite(self.tilt_deg) and 0.0 <= self.tilt_deg < 45.0):
            raise ModelError(f"perturbation: tilt_deg must be in [0, 45), got {self.tilt_deg!r}")
        if any(not (math.isfinite(m) and m > 0) for m in self.mass):
            raise ModelError("perturbation: every mass factor must be > 0")

    @property
    def is_identity(self) -> bool:
        """Whether it changes nothing (all factors 1, no tilt)."""
        ones = self.friction == self.kp == self.stall == 1.0 and all(m == 1.0 for m in self.mass)
        return ones and self.tilt_deg == 0.0

    def to_dict(self) -> dict:
        """JSON-ready dict (from_dict's inverse)."""
        return {**dataclasses.asdict(self), "mass": list(self.mass)}

    @classmethod
    def from_dict(cls, data: dict) -> Perturbation:
        """A perturbation from ``to_dict``'s dict (ModelError on unknown keys)."""
        known = {f.name for f in dataclasses.fields(cls)}
        if not isinstance(data, dict) or set(data) - known:
            raise ModelError(f"perturbation: expected keys {sorted(known)}, got {data!r}")
        nominal = cls()
        return cls(
            friction=float(data.get("friction", nominal.friction)),
            kp=float(data.get("kp", nominal.kp)),
            stall=float(data.get("stall", nominal.stall)),
            tilt_deg=float(data.get("tilt_deg", nominal.tilt_deg)),
            tilt_dir_deg=float(data.get("tilt_dir_deg", nominal.tilt_dir_deg)),
            mass=tuple(data.get("mass", nominal.mass)),
        )

    def digest(self) -> str:
        """12 hex digits identifying this perturbation (part of the perturbed model's id)."""
        text = json.dumps(self.to_dict(), sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:12]

    def summary(self) -> dict:
        """The factors for people: friction, kp, stall, tilt, and the mass factors' range."""
        m = self.mass or (1.0,)
        return {
            "friction": self.friction,
            "kp": self.kp,
            "stall": self.stall,
            "tilt_deg": self.tilt_deg,
            "tilt_dir_deg": self.tilt_dir_deg,
            "mass_min": min(m),
            "mass_max": max(m),
        }


def gravity(p: Perturbation, g0: np.ndarray) -> np.ndarray:
    """Gravity (3,) [m/s²] in the floor's frame for a floor tilted by ``p`` (world gravity g0)."""
    if p.tilt_deg == 0.0:
        return np.array(g0, dtype=float)
    phi = math.radians(p.tilt_dir_deg)
    axis = np.array([-math.sin(phi), math.cos(phi), 0.0])  # downhill along (cos φ, sin φ)
    th = math.radians(p.tilt_deg)
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    R = np.eye(3) + math.sin(th) * K + (1 - math.cos(th)) * (K @ K)  # floor → world
    return R.T @ np.asarray(g0, dtype=float)  # world gravity in the floor frame: downhill


def perturb_model(robot: Robot, p: Perturbation) -> mujoco.MjModel:
    """A copy of ``robot.mj_model`` with ``p`` applied (ModelError if p does not fit it)."""
    m = copy.deepcopy(robot.mj_model)
    if p.mass and len(p.mass) != m.nbody - 1:
        raise ModelError(f"perturbation: {len(p.mass)} mass factors for {m.nbody - 1} bodies")
    if p.friction != 1.0:
        m.geom_friction[:, 0] *= p.friction
    if any(f != 1.0 for f in p.mass):
        f = np.asarray(p.mass)
        m.body_mass[1:] *= f
        m.body_inertia[1:] *= f[:, None]
        mujoco.mj_setConst(m, mujoco.MjData(m))
    if p.kp != 1.0 or p.stall != 1.0:
        _servos(robot, m, p.kp, p.stall)
    if p.tilt_deg != 0.0:
        m.opt.gravity[:] = gravity(p, m.opt.gravity)
    return m


def _servos(robot: Robot, m: mujoco.MjModel, k: float, s: float) -> None:
    """Scale every servo's gain by k and its stall torque (and damping) by s, in place."""
    desc = robot.description
    for j in desc.joints:
        law = servo_law(desc, j.name)
        a = m.actuator(j.name).id
        m.actuator_gainprm[a, 0] *= k
        m.actuator_biasprm[a, 1] *= k
        tau = s * law.stall + k * law.kp * law.deadband
        m.actuator_forcerange[a] = (-tau, tau)
        m.dof_damping[m.jnt_dofadr[m.joint(j.name).id]] *= s
        if law.deadband > 0:
            d = m.actuator(f"{j.name}_deadband").id
            m.actuator_gainprm[d, 0] *= k
            m.actuator_biasprm[d, 1] *= k
            m.actuator_forcerange[d] *= k


def perturbed_robot(robot: Robot, p: Perturbation) -> Robot:
    """``robot`` with its MuJoCo model perturbed by ``p`` (kinematics and tables unchanged)."""
    if robot.perturbation is not None:
        raise ModelError("perturbed_robot: the robot is already perturbed")
    return dataclasses.replace(robot, mj_model=perturb_model(robot, p), perturbation=p)
