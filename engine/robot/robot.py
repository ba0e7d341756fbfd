"""The loaded robot: joint table, MuJoCo model, Pinocchio model, segments and forward kinematics."""

from __future__ import annotations

import dataclasses
import hashlib
import logging
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin

from engine.errors import ModelError
from engine.robot.description import RobotDescription
from engine.robot.mjcf import ROOT_JOINT, build_mjcf, mesh_assets
from engine.robot.options import Override
from engine.robot.overlay import Overlay, is_overlay, load_overlay, parse_overlay
from engine.robot.overrides import apply_overrides, identity_hash, overrides_from_sets
from engine.robot.perturb import Perturbation, perturbed_robot
from engine.robot.registry import ModelEntry, find_model
from engine.robot.table import load_description

PLAY_SUFFIX = "_play"  # the gear-play hinge beside a servo joint (engine.robot.mjcf_options)

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class JointTable:
    """The servo joints in model order: names (J,), limits and home (J,) [rad], channel map."""

    names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    home: np.ndarray
    channels: tuple[int, ...]
    signs: tuple[int, ...]
    offsets_deg: tuple[float, ...]

    def index(self, name: str) -> int:
        """The position of joint ``name`` in the model order."""
        try:
            return self.names.index(name)
        except ValueError:
            raise ModelError(f"unknown joint {name!r}; joints: {list(self.names)}") from None


@dataclass(frozen=True, eq=False)
class Robot:
    """One robot variant, loaded: everything the engine needs, read-only after construction."""

    description: RobotDescription
    entry: ModelEntry
    mj_model: mujoco.MjModel = field(repr=False)
    pin_model: pin.Model = field(repr=False)
    overlay: Overlay | None = None
    sets: tuple[Override, ...] = ()  # the --set values (after the overlay's)
    perturbation: Perturbation | None = None  # a robustness draw over the model (perturb.py)

    @property
    def name(self) -> str:
        """The variant name, e.g. ``khr1-21`` (motions name it; overrides keep it)."""
        return self.description.name

    def identity_hash(self) -> str:
        """SHA-256 (hex) of this model's identity: base variant, overlay content, --set values."""
        sha = self.overlay.sha256 if self.overlay else ""
        return identity_hash(self.name, self.sets, sha)

    @property
    def model_id(self) -> str:
        """``khr1-21`` for the table's model, ``khr1-21+<12 hex>`` with an overlay or --set."""
        base = self.name
        if self.overlay is not None or self.sets:
            base = f"{self.name}+{self.identity_hash()[:12]}"
        return base if self.perturbation is None else f"{base}~{self.perturbation.digest()}"

    @property
    def model_label(self) -> str:
        """What is simulated, for people: base, overlay file and --set values."""
        parts = [self.name]
        if self.overlay is not None:
            parts.append(f"overlay {self.overlay.path.name}")
        parts += [f"{o.name}={o.value}" for o in self.sets]
        return " + ".join(parts)

    def robot_spec(self) -> dict:
        """JSON-ready spec that rebuilds this exact model elsewhere (a job's worker)."""
        return {
            "base": self.name,
            "overlay": self.overlay.text if self.overlay else None,
            "overlay_name": str(self.overlay.path) if self.overlay else None,
            "set": [f"{o.name}={o.value}" for o in self.sets],
            "model_id": self.model_id,
        } | ({} if self.perturbation is None else {"perturbation": self.perturbation.to_dict()})

    @cached_property
    def mj_ctrl_joint(self) -> np.ndarray:
        """For each MuJoCo actuator (nu,), the servo joint whose target it takes."""
        m = self.mj_model
        names = self.joints.names
        return _ro(np.array([names.index(m.joint(int(m.actuator_trnid[a, 0])).name)
                             for a in range(m.nu)], dtype=np.int64))  # fmt: skip

    @cached_property
    def model_hash(self) -> str:
        """``sha256:…`` of what makes this robot model itself: the one place that says so.

        Covers the variant name, the resolved description (joints, limits, channel map, masses,
        servo model; not the table's file path) and every numeric array of the MuJoCo model
        (so an in-memory change, e.g. calibrated gains, changes it), but no file names or paths.
        A board program records it; a different hash makes the program stale.
        """

        h = hashlib.sha256(self.name.encode())
        h.update(repr(dataclasses.replace(self.description, source=Path())).encode())
        m = self.mj_model
        for key in sorted(dir(m)):
            if key.startswith(("_", "name")) or key == "paths" or key.endswith("pathadr"):
                continue
            value = getattr(m, key, None)
            if isinstance(value, np.ndarray):
                h.update(key.encode())
                h.update(np.ascontiguousarray(value).tobytes())
        return "sha256:" + h.hexdigest()

    @cached_property
    def joints(self) -> JointTable:
        """The joint table in model order."""
        js = self.description.joints
        arr = np.array
        return JointTable(
            names=tuple(j.name for j in js),
            lower=_ro(arr([j.lower for j in js])),
            upper=_ro(arr([j.upper for j in js])),
            home=_ro(arr([j.home for j in js])),
            channels=tuple(j.channel for j in js),
            signs=tuple(j.sign for j in js),
            offsets_deg=tuple(j.offset_deg for j in js),
        )

    @property
    def n_joints(self) -> int:
        """J, the number of servo joints."""
        return len(self.description.joints)

    @property
    def segment_names(self) -> list[str]:
        """The J+1 segment names, fixed order: trunk first, segment j+1 is joint j's child."""
        return self.description.segment_names

    def segment_index(self, name: str) -> int:
        """The position of segment ``name`` in the fixed order."""
        index = self._segment_indices
        if not isinstance(name, str) or name not in index:
            raise ModelError(f"unknown segment {name!r}; segments: {self.segment_names}")
        return index[name]

    @cached_property
    def _segment_indices(self) -> dict[str, int]:
        """Segment name → its position in the fixed order."""
        return {name: i for i, name in enumerate(self.segment_names)}

    @cached_property
    def mj_body_ids(self) -> np.ndarray:
        """MuJoCo body id of each segment (J+1,)."""
        return _ro(np.array([self.mj_model.body(n).id for n in self.segment_names]))

    @cached_property
    def mj_qpos_adr(self) -> np.ndarray:
        """MuJoCo qpos address of each servo joint (J,)."""
        return _ro(np.array([self.mj_model.joint(n).qposadr[0] for n in self.joints.names]))

    @cached_property
    def mj_actuator_ids(self) -> np.ndarray:
        """MuJoCo actuator id of each servo joint (J,)."""
        return _ro(np.array([self.mj_model.actuator(n).id for n in self.joints.names]))

    @cached_property
    def sole_frames(self) -> dict[str, tuple[str, np.ndarray]]:
        """Sole frames: name → (segment, position (3,) [m] in that segment's frame)."""
        return {f.name: (f.segment, np.array(f.pos)) for f in self.description.frames}

    def home_qpos(self) -> np.ndarray:
        """MuJoCo qpos (nq,) of the home pose on the floor: [x y z qw qx qy qz, q] (7+J; a model
        with gear play has a zero after each servo angle: use ``mj_qpos_adr``)."""
        key = self.mj_model.key("home")
        return key.qpos.copy()

    # --- forward kinematics ------------------------------------------------------------------

    @cached_property
    def _fk_constants(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[int]]:
        """Per joint: the axis' cross matrix K (J, 3, 3), K² (J, 3, 3), the joint's position in
        its parent (J, 3) [m] and the parent segment's index (segments in ``segment_names``)."""
        index = self._segment_indices
        K = np.array(
            [_cross_matrix(np.array(j.axis, dtype=float)) for j in self.description.joints]
        )
        pos = np.array([j.pos for j in self.description.joints], dtype=float).reshape(-1, 3)
        parent = [index[j.parent] for j in self.description.joints]
        return K, K @ K, pos, parent

    def segment_poses(self, q: np.ndarray, T_world_trunk: np.ndarray | None = None) -> np.ndarray:
        """World poses of all segments, vectorised over samples.

        Args:
            q: joint angles (N, J) [rad] (or (J,)).
            T_world_trunk: trunk poses (N, 4, 4) (or (4, 4)); identity if None.

        Returns:
            Ts_world_segment (N, J+1, 4, 4) (or (J+1, 4, 4) for a single sample).
        """
        q = np.asarray(q, dtype=float)
        single = q.ndim == 1
        q = np.atleast_2d(q)
        n, nj = q.shape
        if nj != self.n_joints:
            raise ValueError(f"q has {nj} joints, the robot {self.name} has {self.n_joints}")
        T0 = np.eye(4) if T_world_trunk is None else np.asarray(T_world_trunk, dtype=float)
        K, KK, pos, parent = self._fk_constants
        s, c = np.sin(q)[..., None, None], np.cos(q)[..., None, None]
        local = np.zeros((n, nj, 4, 4))
        local[..., :3, :3] = np.eye(3) + s * K + (1.0 - c) * KK  # Rodrigues, every joint at once
        local[..., :3, 3] = pos
        local[..., 3, 3] = 1.0
        out = np.empty((n, nj + 1, 4, 4))
        out[:, 0] = T0
        for j in range(nj):
            np.matmul(out[:, parent[j]], local[:, j], out=out[:, j + 1])
        return out[0] if single else out

    def fk_mujoco(self, qpos: np.ndarray) -> np.ndarray:
        """World poses (J+1, 4, 4) of the segments from MuJoCo for one qpos (7+J,)."""
        data = mujoco.MjData(self.mj_model)
        data.qpos[:] = qpos
        mujoco.mj_kinematics(self.mj_model, data)
        T = np.tile(np.eye(4), (self.n_joints + 1, 1, 1))
        T[:, :3, 3] = data.xpos[self.mj_body_ids]
        T[:, :3, :3] = data.xmat[self.mj_body_ids].reshape(-1, 3, 3)
        return T

    def fk_pinocchio(self, qpos: np.ndarray) -> np.ndarray:
        """World poses (J+1, 4, 4) of the segments from Pinocchio for one MuJoCo-ordered qpos."""
        data = self.pin_model.createData()
        pin.framesForwardKinematics(self.pin_model, data, self.mujoco_to_pinocchio(qpos))
        return np.array([data.oMf[i].homogeneous for i in self._pin_frame_ids])

    def mujoco_to_pinocchio(self, qpos: np.ndarray) -> np.ndarray:
        """Convert a MuJoCo qpos [x y z qw qx qy qz, q] to Pinocchio's [x y z qx qy qz qw, q]."""
        q = np.empty(self.pin_model.nq)
        q[:3] = qpos[:3]
        q[3:7] = (qpos[4], qpos[5], qpos[6], qpos[3])
        for j, name in enumerate(self.joints.names):
            q[self.pin_model.joints[self.pin_model.getJointId(name)].idx_q] = qpos[7 + j]
        return q

    @cached_property
    def _pin_frame_ids(self) -> list[int]:
        return [self.pin_model.getFrameId(n, pin.BODY) for n in self.segment_names]

    def placo_robot(self):  # -> placo.HumanoidRobot (placo imported lazily: it is slow to load)
        """A fresh placo HumanoidRobot of this variant (not thread-safe: one per user)."""
        import placo  # noqa: PLC0415 - slow to import; only IK users pay for it

        return placo.HumanoidRobot(str(self.entry.urdf))


def load_robot(
    name_or_path: str | Path = "khr1-21",
    variant: str | None = None,
    overrides: Sequence[Override] = (),
    overlay: Overlay | str | Path | None = None,
) -> Robot:
    """Load a robot by shipped variant name (``khr1``, ``khr1-21``), description-table path or
    calibration-overlay path, with an ``overlay`` and the ``overrides`` (--set) over it."""
    if overlay is None and is_overlay(name_or_path):
        overlay = name_or_path
    if overlay is not None and not isinstance(overlay, Overlay):
        overlay = load_overlay(overlay)
    if overlay is not None:
        try:
            entry = find_model(_overlay_base(overlay, name_or_path))
        except ModelError as e:
            raise ModelError(f"{overlay.path}:{overlay.base_line}: base: {e}") from e
    else:
        entry = find_model(name_or_path, variant)
    desc = load_description(entry.table, entry.name)
    for path in (entry.mjcf, entry.urdf):
        if not path.is_file():
            raise ModelError(
                f"{path}: generated model file not found (run `gaitstudio models generate`)"
            )
    sets = tuple(overrides)
    changes = (overlay.values if overlay else ()) + sets
    if changes:
        desc = apply_overrides(desc, changes)
        try:
            mj_model = mujoco.MjModel.from_xml_string(build_mjcf(desc), mesh_assets(desc))
        except ValueError as e:
            raise ModelError(f"{entry.table} with overrides: MuJoCo could not load it: {e}") from e
    else:
        try:
            mj_model = mujoco.MjModel.from_xml_path(str(entry.mjcf))
        except ValueError as e:
            raise ModelError(f"{entry.mjcf}: MuJoCo could not load it: {e}") from e
    try:
        pin_model = pin.buildModelFromUrdf(str(entry.urdf), pin.JointModelFreeFlyer())
    except (ValueError, RuntimeError) as e:
        raise ModelError(f"{entry.urdf}: Pinocchio could not load it: {e}") from e
    _check_consistent(desc, entry, mj_model, pin_model)
    return Robot(desc, entry, mj_model, pin_model, overlay, sets)


def load_robot_spec(spec: dict) -> Robot:
    """The robot a ``Robot.robot_spec()`` describes (a job's worker rebuilds its model so)."""

    if not isinstance(spec, dict) or not isinstance(spec.get("base"), str):
        raise ModelError(f"robot model spec: expected {{base, overlay, set}}, got {spec!r}")
    sets = overrides_from_sets(spec.get("set") or ())
    text = spec.get("overlay")
    if text:
        overlay = parse_overlay(text, Path(spec.get("overlay_name") or "overlay.toml"))
        robot = load_robot(spec["base"], overrides=sets, overlay=overlay)
    else:
        robot = load_robot(spec["base"], overrides=sets)
    if spec.get("perturbation") is not None:
        robot = perturbed_robot(robot, Perturbation.from_dict(spec["perturbation"]))
    want = spec.get("model_id")
    if want and robot.model_id != want:
        raise ModelError(f"robot model spec: rebuilt model {robot.model_id}, the spec says {want}")
    return robot


def _overlay_base(overlay: Overlay, asked: str | Path) -> str | Path:
    """The base robot an overlay names: a variant name, or a table path beside the overlay."""
    base = overlay.base
    return overlay.path.parent / base if base.endswith(".toml") else base


def _check_consistent(desc: RobotDescription, entry: ModelEntry, mj, pm) -> None:
    """Refuse generated files that no longer match the table (stale or hand-edited)."""
    mj_joints = [
        mj.joint(i).name
        for i in range(mj.njnt)
        if mj.joint(i).name != ROOT_JOINT and not mj.joint(i).name.endswith(PLAY_SUFFIX)
    ]
    if mj_joints != desc.joint_names:
        raise ModelError(
            f"{entry.mjcf}: joints {mj_joints} differ from {entry.table}'s {desc.joint_names}; "
            "regenerate with `gaitstudio models generate`"
        )
    pin_joints = [n for n in pm.names[1:] if n != "root_joint"]
    if sorted(pin_joints) != sorted(desc.joint_names):
        raise ModelError(
            f"{entry.urdf}: joints {pin_joints} differ from {entry.table}'s {desc.joint_names}"
        )


def _cross_matrix(axis: np.ndarray) -> np.ndarray:
    """The cross-product matrix (3, 3) of ``axis`` (3,): K @ v = axis × v."""
    return np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])


def _ro(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a
