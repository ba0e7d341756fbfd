"""The one measure of a simulated motion: the paper's 3 cm step, `gaitstudio simulate` printing it,
the drawn/played split, and the shared grid and weights of the enhancer."""

from __future__ import annotations

import json

import numpy as np
import pytest

from app.cli import main
from engine.dynamics import DynamicModel
from engine.enhance import EnhanceSettings
from engine.enhance.driver import make_reference, make_weights
from engine.errors import EnhanceError, MeasureError
from engine.formats.native import load_motion, save_motion
from engine.gaits import forward_step
from engine.measure import MeasureSettings, measure_model, measure_motion
from engine.motion import Motion
from engine.norm import chi as matrix_chi
from engine.robot import load_robot


@pytest.fixture(scope="module")
def robot():
    return load_robot("khr1-21")


@pytest.fixture(scope="module")
def step(robot):
    return forward_step(robot, 0.03, "left")


@pytest.fixture(scope="module")
def model(robot):
    return measure_model(robot)


@pytest.fixture(scope="module")
def report(model, step):
    return measure_motion(model, step)


def test_the_3cm_step_does_not_fall_and_lands_near_its_reference(report, step):
    assert not report.fell and report.fall_time is None and report.fall_reason == ""
    assert report.duration == pytest.approx(step.duration)
    assert 0.0 < report.chi < 0.1  # reported; the enhancer's job is to lower it
    for side in ("left", "right"):
        foot = report.feet[side]
        np.testing.assert_allclose(
            foot.reference[:3], np.add(foot.start[:3], [0.03, 0, 0]), atol=5e-4
        )
        assert foot.position_error < 0.005 and abs(foot.yaw_error_deg) < 3.0
        assert foot.position_error == pytest.approx(np.hypot(np.hypot(foot.dx, foot.dy), foot.dz))
        assert foot.simulated[0] - foot.start[0] > 0.02  # it really stepped forward


def test_grid_arrays_breakdown_and_segment_errors_agree(report, robot, step):
    n, segments = report.times.shape[0], len(robot.segment_names)
    assert report.times[0] == 0.0
    assert report.times[-1] == pytest.approx(step.duration + MeasureSettings().settle_time)
    assert report.Ts_ref.shape == report.Ts_dyn.shape == (n, segments, 4, 4)
    assert report.segment_error.shape == (n, segments)
    d = report.Ts_dyn[..., :3, 3] - report.Ts_ref[..., :3, 3]
    np.testing.assert_allclose(report.segment_error, np.linalg.norm(d, axis=-1), atol=1e-15)
    b = report.breakdown
    assert float(b.chi) == report.chi
    assert np.sum(b.position2 + b.orientation2) == pytest.approx(report.chi**2, rel=1e-12)
    # the matrix form of the norm (default weights: 1 and 0.1) agrees to rounding
    assert float(matrix_chi(report.Ts_ref, report.Ts_dyn, report.times)) == pytest.approx(
        report.chi, rel=1e-10
    )
    with pytest.raises(ValueError):
        report.times[0] = 1.0  # frozen: the arrays are read-only


def test_any_model_of_the_robot_gives_the_same_numbers(robot, step, report):
    other = measure_motion(DynamicModel(robot), step)  # the dynamics' own default grid (0.02 s)
    assert other.chi == report.chi and other.to_dict() == report.to_dict()


def test_played_is_scored_against_drawn(model, robot, step, report):
    theta = np.array(step.theta)
    theta[1:-1, robot.joints.index("left_shoulder_roll")] += 0.3  # an arm moved: not as drawn
    played = Motion(step.robot, step.joints, theta, step.tau, step.support, name="played")
    against_drawn = measure_motion(model, step, played)
    against_itself = measure_motion(model, played)
    assert against_drawn.chi > report.chi  # it does what was not drawn
    assert against_drawn.chi != against_itself.chi
    np.testing.assert_array_equal(against_drawn.Ts_ref, report.Ts_ref)  # one reference: drawn


def test_the_enhancer_shares_the_grid_and_weights(robot, step, report):
    s = EnhanceSettings()
    assert MeasureSettings.of(s) == MeasureSettings()  # one set of defaults
    _, ref = make_reference(robot, step, s)
    np.testing.assert_array_equal(ref.times, report.times)
    np.testing.assert_array_equal(ref.Ts_world_segment, report.Ts_ref)
    assert make_weights(robot, s).segments == report.breakdown.segments
    with pytest.raises(EnhanceError, match="unknown weights key"):
        make_weights(robot, EnhanceSettings(weights={"pos": 1.0}))
    with pytest.raises(MeasureError, match="unknown weights key"):
        measure_motion(measure_model(robot), step, settings=MeasureSettings(weights={"pos": 1}))
    with pytest.raises(MeasureError, match="not a multiple of the model's timestep"):
        measure_motion(DynamicModel(robot), step, settings=MeasureSettings(sample_dt=0.0123))


def test_simulate_command_prints_json_with_the_agreed_keys(tmp_path, capsys, robot, step, model):
    path = tmp_path / "step.json"
    save_motion(step, path, robot)
    report = measure_motion(model, load_motion(path))  # the file's motion, as saved
    assert main(["simulate", str(path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    measure_keys = {"chi", "fell", "fall_time", "fall_reason", "duration", "feet"}
    assert out.keys() == measure_keys | {"simulated", "stale", "model_id"}  # + what it played
    assert out["simulated"] == "drawn" and out["stale"] is False
    assert out["chi"] == report.chi and out["fell"] is False
    for side in ("left", "right"):
        for what in ("start", "reference", "simulated"):
            assert len(out["feet"][side][what]) == 4
        assert out["feet"][side]["simulated"] == list(report.feet[side].simulated)


def test_simulate_command_text_and_bad_file(tmp_path, capsys, robot, step):
    path = tmp_path / "step.json"
    save_motion(step, path, robot)
    assert main(["simulate", str(path)]) == 0
    text = capsys.readouterr().out
    assert "chi = " in text and "did not fall" in text and "simulated" in text
    assert "dx " in text
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    assert main(["simulate", str(bad)]) == 2
    assert "error" in capsys.readouterr().err
