"""The KHR-1 models: one table, two generated models (MuJoCo, Pinocchio) that agree exactly."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
import trimesh  # the importer's dependency, no longer the loader's

from app.commands.models import model_summary
from engine.robot import load_robot, shipped_models
from engine.robot.generate import generated_files
from engine.robot.meshes import box_mesh_stl
from engine.robot.registry import MODELS_DIR

VARIANTS = {"khr1": 17, "khr1-21": 21}
# khr1.md §1.2: RCB-1 factory home, board 0 then board 1 ('-' = unused channel).
FACTORY_HOME = "5,0,90,-,-,90,175,180,90,-,-,-,88,115,115,90,92,-,92,65,65,90,88,-".split(",")


@pytest.fixture(scope="module", params=sorted(VARIANTS))
def robot(request):
    return load_robot(request.param)


def _random_qpos(robot, rng):
    q = rng.uniform(robot.joints.lower, robot.joints.upper)
    quat = rng.normal(size=4)
    quat /= np.linalg.norm(quat)
    return np.concatenate([rng.uniform(-1, 1, 3), quat, q])


def test_shipped_variants_are_listed():
    assert [e.name for e in shipped_models()] == sorted(VARIANTS)


def test_pinocchio_mujoco_and_engine_fk_agree_on_200_random_configurations(robot):
    rng = np.random.default_rng(0)
    worst = 0.0
    for _ in range(200):
        qpos = _random_qpos(robot, rng)
        T_mj = robot.fk_mujoco(qpos)
        T_pin = robot.fk_pinocchio(qpos)
        T0 = T_mj[0]
        T_np = robot.segment_poses(qpos[7:], T0)
        for T in (T_pin, T_np):
            worst = max(worst, np.abs(T[:, :3, 3] - T_mj[:, :3, 3]).max())
            # rotation angle of R_mjᵀ R: arccos((tr − 1)/2), accurate near 0 via the skew part
            R = np.einsum("nji,njk->nik", T_mj[:, :3, :3], T[:, :3, :3])
            skew = np.stack([R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0]], axis=1)
            worst = max(worst, np.abs(skew).max() / 2)
    assert worst < 1e-9


def test_masses_and_inertias_agree_between_models(robot):
    mj, pm = robot.mj_model, robot.pin_model
    assert mj.body_mass.sum() == pytest.approx(sum(i.mass for i in pm.inertias), abs=1e-12)
    for name, body in zip(robot.segment_names, robot.mj_body_ids, strict=True):
        frame = pm.frames[pm.getFrameId(name)]
        inertia = pm.inertias[frame.parentJoint]
        assert mj.body_mass[body] == pytest.approx(inertia.mass, abs=1e-12), name
        assert np.allclose(mj.body_ipos[body], inertia.lever, atol=1e-12), name
        R = np.zeros(9)

        mujoco.mju_quat2Mat(R, mj.body_iquat[body])
        R = R.reshape(3, 3)
        I_mj = R @ np.diag(mj.body_inertia[body]) @ R.T
        assert np.allclose(I_mj, inertia.inertia, atol=1e-12), name


def test_total_mass_height_and_joint_count(robot):

    s = model_summary(robot.name)
    assert s["total_mass_kg"] == pytest.approx(1.2, rel=0.02)
    assert s["height_m"] == pytest.approx(0.34, abs=0.01)
    assert robot.n_joints == VARIANTS[robot.name]
    assert len(robot.segment_names) == robot.n_joints + 1
    assert robot.segment_names[0] == "trunk"


def test_every_joint_has_limits_a_unique_channel_and_a_home(robot):
    j = robot.joints
    assert np.all(np.isfinite(j.lower)) and np.all(j.lower < j.upper)
    assert np.all((j.lower <= j.home) & (j.home <= j.upper))
    assert all(1 <= c <= 24 for c in j.channels)
    assert len(set(j.channels)) == len(j.channels)
    # MuJoCo enforces the same limits as the table, on the joint and on the servo's target.
    mj = robot.mj_model
    for i, name in enumerate(j.names):
        assert mj.jnt_limited[mj.joint(name).id]
        assert np.allclose(mj.jnt_range[mj.joint(name).id], (j.lower[i], j.upper[i]))
        assert np.allclose(mj.actuator_ctrlrange[mj.actuator(name).id], (j.lower[i], j.upper[i]))


def test_home_pose_maps_to_the_factory_home_servo_values():
    robot = load_robot("khr1")
    for spec in robot.description.joints:
        assert FACTORY_HOME[spec.channel - 1] != "-", spec.name
        assert spec.home_servo_deg == pytest.approx(float(FACTORY_HOME[spec.channel - 1]))


def test_extra_joints_of_the_21_servo_variant_use_the_decided_channels():
    extra = set(load_robot("khr1-21").joints.names) - set(load_robot("khr1").joints.names)
    channels = {
        n: load_robot("khr1-21").joints.channels[load_robot("khr1-21").joints.index(n)]
        for n in extra
    }
    assert channels == {
        "left_hip_yaw": 18,
        "right_hip_yaw": 24,
        "left_elbow_yaw": 4,
        "right_elbow_yaw": 10,
    }


def test_feet_have_flat_soles_and_the_placo_frames_exist(robot):
    assert {"trunk", "left_foot", "right_foot"} <= set(robot.segment_names)
    placo_robot = robot.placo_robot()
    for frame in ("trunk", "left_foot", "right_foot", "left_sole", "right_sole"):
        placo_robot.get_T_world_frame(frame)

    data = mujoco.MjData(robot.mj_model)
    data.qpos[:] = robot.home_qpos()
    mujoco.mj_kinematics(robot.mj_model, data)
    for sole in ("left_sole", "right_sole"):
        assert data.site(sole).xpos[2] == pytest.approx(0.0, abs=1e-9)
        assert np.allclose(data.site(sole).xmat.reshape(3, 3), np.eye(3), atol=1e-9)


def test_box_meshes_are_trimesh_boxes_byte_for_byte():
    rng = np.random.default_rng(7)
    for _ in range(50):
        size, pos = tuple(rng.uniform(1e-3, 0.3, 3)), tuple(rng.uniform(-0.2, 0.2, 3))
        box = trimesh.creation.box(extents=size)
        box.apply_translation(pos)
        assert box_mesh_stl(size, pos) == box.export(file_type="stl"), (size, pos)


def test_regenerating_the_models_changes_no_byte():
    for table in sorted(MODELS_DIR.glob("*/*.toml")):
        for path, data in generated_files(table).items():
            assert path.is_file(), f"{path} is not committed"
            assert path.read_bytes() == data, f"{path} differs from a fresh generation"
