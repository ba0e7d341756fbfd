"""Fall detection and sole contact from recorded segment poses (no contact data needed).

Every collision geom of the robot is a box (the generator's rule). A box touches the floor when
its lowest corner is within ``touch_height`` of z = 0; with MuJoCo's soft contacts a resting box
sinks a fraction of a millimetre, so this is the contact MuJoCo itself sees. The robot has
fallen at the first sample where the trunk is too low or too tilted, or a segment other than a
foot touches the floor.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from engine.dynamics.sim_settings import FallCriteria
from engine.errors import ModelError

if TYPE_CHECKING:  # engine.robot loads pinocchio: only the type is needed here
    from engine.robot import Robot

_CORNERS = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)


@dataclass(frozen=True, eq=False)
class FloorGeometry:
    """The robot's collision boxes per segment (padded to the same count by repetition).

    Attributes:
        centers: box centres (J+1, nb, 3) [m] in each segment's frame.
        axes: box axes as columns (J+1, nb, 3, 3) in each segment's frame.
        half: half extents (J+1, nb, 3) [m] (a segment without boxes gets a far-away one).
        aligned: every box is aligned with its segment's frame (axes = identity).
        foot: whether each segment is a foot (carries a sole frame) (J+1,).
        sole_segments: segment index of each sole frame (S,).
        sole_names: the sole frame names (S,).
        segment_names: the J+1 segment names.
    """

    centers: np.ndarray
    axes: np.ndarray
    half: np.ndarray
    aligned: bool
    foot: np.ndarray
    sole_segments: np.ndarray
    sole_names: tuple[str, ...]
    segment_names: tuple[str, ...]

    @classmethod
    def of(cls, robot: Robot) -> FloorGeometry:
        """The collision boxes of ``robot`` (a loaded engine.robot.Robot)."""
        m = robot.mj_model
        boxes = []
        for name, body in zip(robot.segment_names, robot.mj_body_ids, strict=True):
            mine = []
            for g in np.flatnonzero(m.geom_bodyid == body):
                if m.geom_contype[g] == 0 and m.geom_conaffinity[g] == 0:
                    continue
                if m.geom_type[g] != mujoco.mjtGeom.mjGEOM_BOX:
                    raise ModelError(f"collision geom {m.geom(g).name!r} of {name} is not a box")
                R = np.empty(9)
                mujoco.mju_quat2Mat(R, m.geom_quat[g])
                mine.append((m.geom_pos[g].copy(), R.reshape(3, 3), m.geom_size[g].copy()))
            boxes.append(mine or [(np.array([0.0, 0.0, 1e3]), np.eye(3), np.zeros(3))])
        nb = max(len(b) for b in boxes)
        boxes = [b + [b[0]] * (nb - len(b)) for b in boxes]
        centers = np.array([[c for c, _, _ in b] for b in boxes])
        axes = np.array([[a for _, a, _ in b] for b in boxes])
        half = np.array([[h for _, _, h in b] for b in boxes])
        soles = robot.sole_frames
        sole_names = tuple(soles)
        sole_segments = np.array([robot.segment_index(soles[s][0]) for s in sole_names], int)
        foot = np.zeros(len(robot.segment_names), bool)
        foot[sole_segments] = True
        aligned = bool(np.allclose(axes, np.eye(3), atol=0))
        return cls(
            centers,
            axes,
            half,
            aligned,
            foot,
            sole_segments,
            sole_names,
            tuple(robot.segment_names),
        )

    def corners(self) -> np.ndarray:
        """All box corners (J+1, 8·nb, 3) [m] in each segment's frame: c + A (s ⊙ h)."""
        local = _CORNERS[None, None] * self.half[:, :, None, :]  # (J+1, nb, 8, 3)
        c = self.centers[:, :, None, :] + np.einsum("jbkl,jbcl->jbck", self.axes, local)
        return c.reshape(c.shape[0], -1, 3)


def lowest_points(geometry: FloorGeometry, positions: np.ndarray, quats: np.ndarray) -> np.ndarray:
    """Height of each segment's lowest box corner (..., J+1) [m] from poses (..., J+1, 3|4).

    For a box with centre c, axes a_k and half extents h_k in a segment with rotation R and
    origin p: z_low = p_z + R[2]·c − Σ_k |R[2]·a_k| h_k.
    """
    w, x, y, z = np.moveaxis(quats, -1, 0)
    r2 = np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)
    r2b = r2[..., None, :]  # (..., J+1, 1, 3)
    along = r2b if geometry.aligned else np.einsum("...jk,jbkl->...jbl", r2, geometry.axes)
    low = np.sum(r2b * geometry.centers, axis=-1) - np.sum(np.abs(along) * geometry.half, axis=-1)
    return positions[..., 2] + low.min(axis=-1)


@dataclass(frozen=True)
class FallCheck:
    """Per-sample verdicts (..., N): fallen, the reason code, and sole contact (..., N, S).

    Reason codes: 0 none, 1 trunk low, 2 trunk tilted, 3 + j segment j touched the floor.
    """

    fallen: np.ndarray
    reason: np.ndarray
    sole_contact: np.ndarray


def check_samples(
    geometry: FloorGeometry,
    criteria: FallCriteria,
    trunk_height0: float | np.ndarray,
    positions: np.ndarray,
    quats: np.ndarray,
) -> FallCheck:
    """Fall verdicts for samples of poses (..., N, J+1, 3) [m] and (..., N, J+1, 4)."""
    low = lowest_points(geometry, positions, quats)  # (..., N, J+1)
    touching = low < criteria.touch_height
    x, y = quats[..., 0, 1], quats[..., 0, 2]
    cos_tilt = 1 - 2 * (x * x + y * y)  # trunk z axis · world z
    too_low = positions[..., 0, 2] < criteria.min_trunk_height * trunk_height0
    tilted = cos_tilt < np.cos(np.radians(criteria.max_tilt_deg))
    body_touch = touching & ~geometry.foot
    reason = np.zeros(too_low.shape, int)
    any_touch = body_touch.any(axis=-1)
    reason[any_touch] = 3 + np.argmax(body_touch, axis=-1)[any_touch]
    reason[tilted] = 2
    reason[too_low] = 1
    return FallCheck(reason > 0, reason, touching[..., geometry.sole_segments])


def reason_text(geometry: FloorGeometry, code: int) -> str:
    """Human-readable fall reason for a reason code of ``check_samples``."""
    if code == 0:
        return ""
    if code == 1:
        return "trunk low"
    if code == 2:
        return "trunk tilted"
    if code < 0:
        return "simulation unstable"
    return f"{geometry.segment_names[code - 3]} touched the floor"
