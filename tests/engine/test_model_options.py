"""Model options (issue #13): each changes the simulation the way it should, natively batched."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from engine.dynamics import DynamicModel, record_nominal, simulate
from engine.motion import Motion
from engine.robot import load_description, load_robot
from engine.robot.mjcf import build_mjcf
from engine.robot.overrides import apply_overrides, overrides_from_sets
from engine.robot.registry import MODELS_DIR
from engine.robot.rig import foot_rig, rig_angle, rollout_rig, servo_rig

TABLE = MODELS_DIR / "khr1" / "khr1.toml"


@pytest.fixture(scope="module")
def base():
    return load_description(TABLE, "khr1-21")


def _with(base, *sets):
    return apply_overrides(base, overrides_from_sets(list(sets)))


def test_overrides_at_the_table_values_give_the_committed_model_byte_for_byte(base):
    same = _with(base, "servo.kp=15", "floor.friction=1.0", "foot.contact=box", "foot.condim=3")
    assert build_mjcf(same) == (MODELS_DIR / "khr1" / "khr1-21.xml").read_text()


# --- the single-servo rig: a servo of the robot holding a pendulum at ±30° -----------------------


def _servo_play_deg(desc, angle_deg=30.0, n=1500) -> float:
    """Difference of the pendulum's steady error between holding at +a and at −a [deg]."""
    m = servo_rig(desc, "left_knee", 0.1, 0.1)
    a = math.radians(angle_deg)
    target = np.concatenate([np.full(n, a), np.full(n, -a)])
    q = rollout_rig(m, np.repeat(target[None, :, None], m.nu, axis=2))
    th = rig_angle(m, q[0])
    return math.degrees((th[-1] + a) - (th[n - 1] - a))


@pytest.mark.parametrize("width", [0.5, 1.0, 2.0])
def test_backlash_adds_its_width_to_the_play_of_a_single_servo(base, width):
    play0 = _servo_play_deg(base)
    play = _servo_play_deg(_with(base, f"servo.backlash_deg={width}"))
    assert play - play0 == pytest.approx(width, rel=0.10)


def test_dead_band_adds_twice_its_half_width_and_punch_pushes_back(base):
    play0 = _servo_play_deg(base)
    band = _servo_play_deg(_with(base, "servo.deadband_deg=1.0")) - play0
    assert band == pytest.approx(2.0, rel=0.10)  # ±1° without torque
    punched = _servo_play_deg(_with(base, "servo.deadband_deg=1.0", "servo.punch=0.05")) - play0
    assert punched < band - 0.1  # the punch's extra torque outside the band cuts the sag


def test_lower_stretch_sags_more_and_lower_speed_moves_slower(base):
    play0 = _servo_play_deg(base)
    soft = _servo_play_deg(_with(base, "servo.stretch=30")) - play0
    assert soft == pytest.approx(play0, rel=0.15)  # half the gain: twice the sag
    m_fast = servo_rig(base, "left_knee", 0.1, 0.1)
    m_slow = servo_rig(_with(base, "servo.speed=40"), "left_knee", 0.1, 0.1)
    ctrl = np.full((1, 150, 1), math.radians(60))
    fast = rig_angle(m_fast, rollout_rig(m_fast, ctrl)[0])[-1]
    slow = rig_angle(m_slow, rollout_rig(m_slow, ctrl)[0])[-1]
    assert slow < 0.8 * fast  # after 0.3 s the servo at 40/127 of its voltage is behind


# --- the foot rig: one sole carrying half the robot, twisted about the vertical ----------------


def _twist_deg(desc, torque, n=1000) -> float:
    m = foot_rig(desc, "left_foot", 0.6)
    x = np.zeros((1, n, m.nbody * 6))
    x[0, :, 6 + 5] = torque  # body 1 (the foot), torque about world z [N·m]
    return math.degrees(rollout_rig(m, np.zeros((1, n, 0)), x)[0, -1, 3])


def test_point_contact_foot_turns_under_a_yaw_moment_the_box_foot_resists(base):
    box = _twist_deg(base, 0.1)
    corners = _twist_deg(_with(base, "foot.contact=corners"), 0.1)
    point = _twist_deg(_with(base, "foot.contact=point"), 0.1)
    assert abs(box) < 3.0 and abs(corners) < 3.0  # 4 contacts 5 cm apart: creep only
    assert point > 45.0  # one contact point: nothing resists a twist


def test_torsional_friction_resists_a_twist_only_with_condim_4(base):
    # 0.015 N·m is half of what torsional friction can hold (0.005 m · 0.6 kg · g)
    free = _twist_deg(_with(base, "foot.contact=point", "floor.impratio=10"), 0.015)
    held = _twist_deg(
        _with(base, "foot.contact=point", "foot.condim=4", "floor.impratio=10"), 0.015
    )
    assert free > 45.0
    assert held < 0.25 * free


def test_lower_floor_friction_lets_the_foot_slide(base):
    def slide(desc):
        m = foot_rig(desc, "left_foot", 0.6)
        x = np.zeros((1, 500, m.nbody * 6))
        x[0, :, 6 + 0] = 3.0  # 3 N forward: half of μ·m·g at μ = 1
        return rollout_rig(m, np.zeros((1, 500, 0)), x)[0, -1, 0]

    assert abs(slide(base)) < 0.002
    assert slide(_with(base, "floor.friction=0.3")) > 0.05


# --- the whole robot: every option in the batched rollouts, prefix reuse exact -----------------

WHOLE = [
    ("servo.backlash_deg=1.0",),
    ("servo.deadband_deg=1.0", "servo.punch=0.05"),
    ("foot.contact=corners", "foot.condim=4"),
    ("foot.contact=point", "foot.condim=6", "floor.impratio=10"),
    ("servo.stretch=40", "servo.speed=100", "servo.left_knee.kp=12", "floor.friction=0.5"),
]


@pytest.mark.parametrize("sets", WHOLE, ids=",".join)
def test_every_option_runs_batched_and_reuses_prefixes_exactly(sets, monkeypatch):
    robot = load_robot("khr1-21", overrides=overrides_from_sets(list(sets)))
    assert robot.model_id.startswith("khr1-21+")
    model = DynamicModel(robot)
    home = robot.joints.home
    theta = np.array([home, home + 0.05 * np.sign(np.arange(home.size) % 3 - 1), home])
    theta = np.clip(theta, robot.joints.lower, robot.joints.upper)
    motion = Motion(robot.name, robot.joints.names, theta, [0.3, 0.3], ["left_foot"] * 2)
    variant_theta = theta.copy()
    variant_theta[2, 3] += 0.02
    variant = Motion(robot.name, robot.joints.names, variant_theta, [0.3, 0.3], ["left_foot"] * 2)

    def no_python_steps(*args, **kwargs):
        raise AssertionError("a per-step Python call to MuJoCo")

    for name in ("mj_step", "mj_step1", "mj_step2", "mj_forward"):
        monkeypatch.setattr(mujoco, name, no_python_steps)
    rollout, nominal = record_nominal(model, motion)
    full = simulate(model, [variant, motion])
    pre = simulate(model, [variant, motion], prefix=nominal)
    monkeypatch.undo()
    assert not rollout.fell[0]
    np.testing.assert_allclose(pre.positions, full.positions, rtol=0, atol=1e-9)
    np.testing.assert_allclose(full.positions[1], rollout.positions[0], rtol=0, atol=1e-9)
    assert pre.steps.sum() < full.steps.sum()
    base_model = DynamicModel(load_robot("khr1-21"))
    plain = simulate(base_model, motion)
    assert np.abs(plain.positions[0] - full.positions[1]).max() > 1e-6  # the option acts
