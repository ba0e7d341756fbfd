"""`gaitstudio models import`: MJCF/URDF → description table → generated MJCF/URDF, checked
against the source models (MuJoCo and Pinocchio FK on random floating-base configurations), the
mirror map, the forward step generated, simulated and enhanced on the imported robot."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest
import trimesh

from app.cli import main
from engine.dynamics import DynamicModel, SimSettings, simulate
from engine.enhance import EnhanceSettings, enhance
from engine.errors import FormatError
from engine.formats.khr1.channels import channel_map
from engine.formats.native import save_motion
from engine.gaits.step import DEFAULT_DURATIONS, forward_step
from engine.motion_edit import M_SAGITTAL, MirrorMap
from engine.robot import load_robot
from engine.robot.importer import import_robot
from engine.robot.registry import MODELS_DIR, imported_models, shipped_names

STRIDER = MODELS_DIR / "examples" / "strider.xml"
KHR1_URDF = MODELS_DIR / "khr1" / "khr1-21.urdf"
KHR1_MJCF = MODELS_DIR / "khr1" / "khr1-21.xml"
N_RANDOM = 12


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    """A data directory holding the imported Strider (MJCF) and KHR-1 (URDF)."""
    d = tmp_path_factory.mktemp("data")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("GAITSTUDIO_DATA", str(d))
        import_robot(STRIDER, "strider")
        import_robot(KHR1_URDF, "khr1-urdf")
        import_robot(KHR1_MJCF, "khr1-mjcf")
        yield d


def _table(data: Path, name: str) -> dict:
    return tomllib.loads((data / "robots" / name / f"{name}.toml").read_text())


def _random_qpos(robot, rng) -> np.ndarray:
    """A random MuJoCo qpos (7+J,): trunk anywhere, turned anyhow; angles within the limits."""
    q = np.zeros(7 + robot.n_joints)
    q[:3] = rng.uniform(-0.5, 0.5, 3)
    quat = rng.normal(size=4)
    q[3:7] = quat / np.linalg.norm(quat)
    q[7:] = rng.uniform(robot.joints.lower, robot.joints.upper)
    return q


def _offsets(table: dict) -> list[tuple[str, str, np.ndarray]]:
    """(source body, segment, its pose (4, 4) in the segment frame) from the importer's record."""
    out = []
    for b in table["import"]["bodies"]:
        T = np.eye(4)
        T[:3] = np.array(b["offset"])
        out.append((b["body"], b["segment"], T))
    return out


def _source_root(T_trunk: np.ndarray, offs, root: str) -> np.ndarray:
    """The source's free-joint qpos (7,) for the imported trunk pose ``T_trunk`` (4, 4)."""
    (T_off,) = [T for body, _, T in offs if body == root]
    T = T_trunk @ T_off
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, T[:3, :3].flatten())
    return np.concatenate([T[:3, 3], quat])


@pytest.mark.parametrize(
    ("name", "source", "root"), [("strider", STRIDER, "torso"), ("khr1-mjcf", KHR1_MJCF, "trunk")]
)
def test_mjcf_round_trip_fk_agrees_with_the_source(data, name, source, root):
    robot = load_robot(name)
    table = _table(data, name)
    offs = _offsets(table)
    src = mujoco.MjModel.from_xml_path(str(source))
    sd = mujoco.MjData(src)
    source_of = table["import"]["joints"]
    rng = np.random.default_rng(18)
    for _ in range(N_RANDOM):
        q = _random_qpos(robot, rng)
        T_mj = robot.fk_mujoco(q)
        T_pin = robot.fk_pinocchio(q)
        np.testing.assert_allclose(T_pin, T_mj, atol=1e-9)
        sd.qpos[:7] = _source_root(T_mj[0], offs, root)
        for j, joint in enumerate(robot.joints.names):
            sd.qpos[src.joint(source_of[joint]).qposadr[0]] = q[7 + j]
        mujoco.mj_kinematics(src, sd)
        for body, seg, T_off in offs:
            T_src = np.eye(4)
            T_src[:3, :3] = sd.body(body).xmat.reshape(3, 3)
            T_src[:3, 3] = sd.body(body).xpos
            T_imp = T_mj[robot.segment_index(seg)] @ T_off
            np.testing.assert_allclose(T_imp, T_src, atol=1e-9, err_msg=body)


def _urdf_biped() -> str:
    """A URDF biped whose link frames are turned (rpy) and whose feet hang on fixed joints."""
    turn = "0 0 1.5707963267948966"
    parts = [
        '<robot name="turned"><link name="pelvis"><inertial><origin xyz="0 0 0.05" rpy="0.1 0 0"/>'
        '<mass value="1"/><inertia ixx="0.003" iyy="0.002" izz="0.001" ixy="0" ixz="0" iyz="0"/>'
        '</inertial><collision><geometry><box size="0.1 0.12 0.1"/></geometry></collision></link>'
    ]
    for s, y in (("l", 0.04), ("r", -0.04)):
        inertial = (
            '<inertial><origin xyz="0 0 -0.05" rpy="0 0.2 0.3"/><mass value="0.2"/><inertia '
            'ixx="2e-4" iyy="2e-4" izz="5e-5" ixy="0" ixz="0" iyz="0"/></inertial>'
        )
        parts.append(
            f'<link name="{s}_thigh">{inertial}<visual><origin xyz="0 0 -0.05"/><geometry>'
            f'<cylinder radius="0.02" length="0.1"/></geometry></visual></link>'
            f'<joint name="{s}_hip_pitch" type="revolute"><parent link="pelvis"/>'
            f'<child link="{s}_thigh"/><origin xyz="0 {y} -0.02" rpy="{turn}"/><axis xyz="1 0 0"/>'
            f'<limit lower="-1.5" upper="1" effort="2" velocity="5"/></joint>'
            f'<link name="{s}_shank">{inertial}</link>'
            f'<joint name="{s}_knee" type="revolute"><parent link="{s}_thigh"/>'
            f'<child link="{s}_shank"/><origin xyz="0 0 -0.1" rpy="0 0 0"/><axis xyz="1 0 0"/>'
            f'<limit lower="0" upper="2" effort="2" velocity="5"/></joint>'
            f'<link name="{s}_foot"><inertial><mass value="0.1"/><inertia ixx="1e-4" iyy="1e-4" '
            f'izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial><collision>'
            f'<origin xyz="0.01 0 -0.01"/>'
            f'<geometry><box size="0.06 0.1 0.01"/></geometry></collision></link>'
            f'<joint name="{s}_ankle_fixed" type="fixed"><parent link="{s}_shank"/>'
            f'<child link="{s}_foot"/><origin xyz="0 0 -0.1" rpy="0 0 -1.5707963267948966"/>'
            "</joint>"
        )
    return "".join(parts) + "</robot>"


def test_urdf_with_turned_frames_round_trips(tmp_path, data):
    path = tmp_path / "turned.urdf"
    path.write_text(_urdf_biped())
    import_robot(path, "turned")
    _check_urdf_fk(data, "turned", path, "pelvis")
    robot = load_robot("turned")
    assert robot.joints.names == ("left_hip_pitch", "left_knee", "right_hip_pitch", "right_knee")
    np.testing.assert_allclose(robot.description.joints[0].axis, [0.0, 1.0, 0.0], atol=1e-12)


def test_urdf_round_trip_fk_agrees_with_pinocchio_on_the_source(data):
    robot = _check_urdf_fk(data, "khr1-urdf", KHR1_URDF, "trunk")
    khr1 = load_robot("khr1-21")  # same names (left_/right_ kept), same soles
    assert robot.joints.names == khr1.joints.names
    np.testing.assert_allclose(robot.sole_frames["left_sole"][1], khr1.sole_frames["left_sole"][1])
    box = khr1.description.segment("left_foot").boxes[0]  # its visual mesh kept: the same box
    mesh = trimesh.load(robot.description.segment("left_foot").boxes[0].mesh)
    half = np.array(box.size) / 2
    np.testing.assert_allclose(mesh.bounds, [box.pos - half, box.pos + half], atol=1e-6)


def _check_urdf_fk(data, name: str, path: Path, root: str):
    """FK of the imported robot (Pinocchio) = FK of the source URDF (Pinocchio, free flyer)."""
    robot = load_robot(name)
    table = _table(data, name)
    offs = _offsets(table)
    src = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    sd = src.createData()
    source_of = table["import"]["joints"]
    rng = np.random.default_rng(1)
    for _ in range(N_RANDOM):
        q = _random_qpos(robot, rng)
        T_pin = robot.fk_pinocchio(q)
        qs = pin.neutral(src)
        base = _source_root(T_pin[0], offs, root)
        qs[:3], qs[3:6], qs[6] = base[:3], base[4:7], base[3]  # Pinocchio's quaternion: x y z w
        for j, joint in enumerate(robot.joints.names):
            qs[src.joints[src.getJointId(source_of[joint])].idx_q] = q[7 + j]
        pin.framesForwardKinematics(src, sd, qs)
        for body, seg, T_off in offs:
            T_src = sd.oMf[src.getFrameId(body, pin.BODY)].homogeneous
            T_imp = T_pin[robot.segment_index(seg)] @ T_off
            np.testing.assert_allclose(T_imp, T_src, atol=1e-9, err_msg=body)
    return robot


def test_mirror_map_reflects_a_random_pose(data):
    robot = load_robot("strider")
    mm = MirrorMap.from_robot(robot)
    table = _table(data, "strider")
    for left, mate in table["mirror"].items():  # the table's map is the engine's
        j = robot.joints.index(left)
        assert robot.joints.names[mm.partner[j]] == mate["partner"] and mm.sign[j] == mate["sign"]
    q = np.random.default_rng(7).uniform(robot.joints.lower, robot.joints.upper)
    Ts, Tm = robot.segment_poses(q), robot.segment_poses(mm.mirror_pose(q, "swap"))
    for i, name in enumerate(robot.segment_names):
        k = robot.segment_index(mm.mirror_segment(name))
        np.testing.assert_allclose(Tm[k][:3, 3], M_SAGITTAL @ Ts[i][:3, 3], atol=1e-12)
        np.testing.assert_allclose(
            Tm[k][:3, :3], M_SAGITTAL @ Ts[i][:3, :3] @ M_SAGITTAL, atol=1e-12
        )


def test_imported_robots_are_registered_and_refuse_board_formats(data):
    assert {"strider", "khr1-urdf", "khr1-mjcf"} <= set(shipped_names())
    names = [e.name for e in imported_models()]
    assert names == sorted(names) and {"khr1-mjcf", "khr1-urdf", "strider"} <= set(names)
    robot = load_robot("strider")
    desc = robot.description
    assert desc.servo.value("kp") == 60.0 and not desc.servo.params["kp"].assumed
    assert desc.servo.value("stall_torque") == 4.0
    assert desc.segment("left_foot").boxes[0].mesh.is_file()  # the visual mesh kept
    with pytest.raises(FormatError, match="no channel map"):
        channel_map(robot)


def test_forward_step_simulated_and_enhanced_on_the_imported_robot(data):
    robot = load_robot("strider")
    slow = [1.5 * t for t in DEFAULT_DURATIONS]  # a 0.45 m robot: the KHR-1's phases × 1.5
    step = forward_step(robot, 0.04, "left", lift=0.02, durations=slow)
    assert step.robot == "strider" and step.theta.shape == (9, robot.n_joints)
    model = DynamicModel(robot, SimSettings(nthread=2))
    roll = simulate(model, step)
    assert not roll.fell[0], "the imported robot falls over during its own forward step"
    settings = EnhanceSettings(
        max_iter=1,
        free_keyframes=(2,),
        free_joints=("left_hip_pitch", "left_knee"),
        free_intervals=(),
        threads=2,
    )
    res = enhance(robot, step, settings)
    assert res.motion.robot == "strider" and np.isfinite(res.chi_final)
    assert res.iterations == 1 and res.simulations > 1  # enhanced, not refused as a fall
    assert res.chi_final <= res.chi_initial


def test_cli_enhance_of_an_imported_robot_is_not_export_aware_without_a_flag(data, tmp_path):
    """No channel map, so no board can play the program: `enhance` makes it for the keyframes as
    they are (a warning says so) instead of refusing; the flag is not needed."""
    robot = load_robot("strider")
    slow = [1.5 * t for t in DEFAULT_DURATIONS]
    src = tmp_path / "step.json"
    save_motion(forward_step(robot, 0.04, "left", lift=0.02, durations=slow), src)
    settings = tmp_path / "settings.json"
    free = {"free_keyframes": [2], "free_joints": ["left_knee"], "free_intervals": []}
    settings.write_text(json.dumps({**free, "threads": 2}))
    out = tmp_path / "enhanced.json"
    argv = ["enhance", str(src), "-o", str(out), "--settings", str(settings), "--max-iter", "1"]
    assert main([*argv, "--subdivide", "1", "--quiet"]) == 0
    saved = json.loads(out.read_text())
    assert saved["program"]["export_aware"] is False
