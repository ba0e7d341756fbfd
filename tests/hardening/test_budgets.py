"""Budgets (issue 19 items 1 and 8): refused before any allocation, naming field and range."""

from __future__ import annotations

import time

import numpy as np
import pytest

from app.cli import main
from engine import budgets
from engine.dynamics import DynamicModel, SimSettings, simulate
from engine.enhance import EnhanceSettings, enhance
from engine.errors import EnhanceError, MotionError, SimulationError
from engine.formats.native import load_motion, motion_from_dict
from engine.jobs.submission import prepare
from engine.motion import Motion, validate_motion
from engine.robot import load_robot
from tests.hardening.helpers import peak_rss_bytes, small_document, small_motion, write_document


@pytest.fixture(scope="module")
def robot():
    """The 21-servo KHR-1."""
    return load_robot("khr1-21")


def test_limits_come_from_the_robot_table(robot):
    lim = robot.description.limits
    assert (lim.tau_max_s, lim.duration_max_s, lim.keyframes_max) == (10.0, 120.0, 1000)
    assert "khr1.toml" in lim.source


def test_tau_1e4_refused_before_allocation(tmp_path, capsys):
    doc = small_document()
    doc["keyframes"][1]["tau"] = 1e4
    path = write_document(tmp_path / "long.json", doc)
    before = peak_rss_bytes()
    t0 = time.perf_counter()
    with pytest.raises(MotionError, match=r"tau 10000 s .* at most 10 s \(limits.tau_max_s"):
        load_motion(path)
    for argv in (["simulate", str(path)], ["enhance", str(path), "-o", str(tmp_path / "o.json")]):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert "limits.tau_max_s" in err and "Traceback" not in err
    assert time.perf_counter() - t0 < 5.0
    assert peak_rss_bytes() - before < 200 * 2**20
    assert not (tmp_path / "o.json").exists()


def test_tau_1e9_motion_built_in_python_is_refused_by_the_simulator(robot):
    m = small_motion()
    huge = Motion(m.robot, m.joints, m.theta, [1e9, 0.3, 0.3], m.support)
    with pytest.raises(MotionError, match="tau_max_s"):
        validate_motion(huge, robot)
    before = peak_rss_bytes()
    with pytest.raises(SimulationError, match="samples per simulation|physics steps"):
        simulate(DynamicModel(robot), huge)
    assert peak_rss_bytes() - before < 100 * 2**20


def test_duration_beyond_the_robot_bound_refused(robot):
    m = small_motion(n=13, tau=9.5)  # every τ allowed, 123.5 s in all
    with pytest.raises(MotionError, match=r"duration 123.5 s .* at most 120 s"):
        validate_motion(m, robot)


def test_too_many_keyframes_refused_before_parsing():
    doc = small_document()
    doc["keyframes"] = doc["keyframes"][:1] + [doc["keyframes"][1]] * 100_000
    with pytest.raises(MotionError, match=r"100001 keyframes, more than the 1000"):
        motion_from_dict(doc)


def test_settle_time_1e9_refused_at_submit(robot):
    with pytest.raises(EnhanceError, match=r"settle_time must be in \[0, 10\] s, got 1000000000.0"):
        prepare(small_motion(), {"settle_time": 1e9})


def test_sample_dt_1e_12_refused(robot):
    with pytest.raises(EnhanceError, match=r"sample_dt must be in \[0.0001, 1\] s, got 1e-12"):
        prepare(small_motion(), {"sample_dt": 1e-12})
    with pytest.raises(EnhanceError, match="multiple of the model's timestep"):
        prepare(small_motion(), {"sample_dt": 0.003})


def test_threads_100000_refused(robot):
    with pytest.raises(EnhanceError, match=r"threads must be in \[1, 256\], got 100000"):
        prepare(small_motion(), {"threads": 100000})
    with pytest.raises(SimulationError, match="nthread must be in"):
        SimSettings(nthread=100000)


def test_max_iter_beyond_the_cap_refused():
    with pytest.raises(EnhanceError, match=r"max_iter must be in \[0, 10000\]"):
        EnhanceSettings(max_iter=100_000).validate()


def test_tau_max_setting_beyond_the_robot_bound_refused(robot):
    with pytest.raises(EnhanceError, match=r"tau_max must be in \(tau_min, 10\] s"):
        prepare(small_motion(), {"tau_max": 50.0})


def test_enhance_memory_estimate_refused_with_the_numbers(robot):
    m = small_motion(n=12, tau=9.9)  # 118.8 s: a valid motion, but its gradient is too big
    with pytest.raises(EnhanceError, match=r"need about [\d,]+ MiB, more than the 1,024 MiB"):
        enhance(robot, m, EnhanceSettings(max_iter=1, sample_dt=0.002))


def test_simulation_estimate_counts_the_batch(robot):
    small = budgets.simulation_bytes(robot.mj_model, 1, 1000, 100, keep=True)
    ten = budgets.simulation_bytes(robot.mj_model, 10, 1000, 100, keep=True)
    assert ten - small >= 9 * 1000 * robot.mj_model.nu * 8  # servo targets of 9 more
    with pytest.raises(SimulationError, match="MiB"):
        budgets.check_simulation_budget(robot.mj_model, 4096, 60_000, 6_000)


def test_a_normal_motion_passes_every_budget(robot):
    m = small_motion()
    validate_motion(m, robot)
    budgets.check_enhance_budget(m, EnhanceSettings().validate(), robot)
    assert np.isfinite(simulate(DynamicModel(robot), m).positions).all()


@pytest.mark.parametrize("name", ["fd_step_theta", "settle_time", "tau_max", "max_iter", "threads"])
def test_an_int_too_large_for_a_float_is_refused_not_overflowing(name):
    with pytest.raises(EnhanceError, match=name):
        prepare(small_motion(), {name: 10**400})


def test_an_integer_of_thousands_of_digits_is_named_not_printed():
    for name in ("settle_time", "seed", "max_iter"):
        with pytest.raises(EnhanceError, match=rf"{name} must be .* got an integer of 16610 bits"):
            EnhanceSettings(**{name: 10**5000}).validate()
