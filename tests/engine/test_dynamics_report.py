"""The paper's 3 cm step in the dynamic model, and `gaitstudio simulate` reporting it."""

from __future__ import annotations

import json

import numpy as np
import pytest

from app.cli import main
from engine.dynamics import DynamicModel
from engine.dynamics.report import simulation_report
from engine.formats.native import save_motion
from engine.gaits import forward_step
from engine.robot import load_robot


@pytest.fixture(scope="module")
def robot():
    return load_robot("khr1-21")


@pytest.fixture(scope="module")
def step(robot):
    return forward_step(robot, 0.03, "left")


@pytest.fixture(scope="module")
def report(robot, step):
    return simulation_report(DynamicModel(robot), step)


def test_the_3cm_step_does_not_fall_and_lands_near_its_reference(report, step):
    assert not report.fell and report.fall_time is None
    assert report.duration == pytest.approx(step.duration)
    assert 0.0 < report.chi < 0.1  # reported; the enhancer's job is to lower it
    for side in ("left", "right"):
        foot = report.feet[side]
        np.testing.assert_allclose(
            foot.reference[:3], np.add(foot.start[:3], [0.03, 0, 0]), atol=5e-4
        )
        assert foot.position_error < 0.005 and abs(foot.yaw_error_deg) < 3.0
        assert foot.simulated[0] - foot.start[0] > 0.02  # it really stepped forward


def test_simulate_command_prints_json_with_the_agreed_keys(tmp_path, capsys, robot, step, report):
    path = tmp_path / "step.json"
    save_motion(step, path, robot)
    assert main(["simulate", str(path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert {"chi", "fell", "fall_time", "duration", "feet"} <= out.keys()
    assert out["chi"] == pytest.approx(report.chi, abs=1e-12) and out["fell"] is False
    for side in ("left", "right"):
        for what in ("start", "reference", "simulated"):
            assert len(out["feet"][side][what]) == 4
        assert out["feet"][side]["simulated"] == pytest.approx(list(report.feet[side].simulated))


def test_simulate_command_text_and_bad_file(tmp_path, capsys, robot, step):
    path = tmp_path / "step.json"
    save_motion(step, path, robot)
    assert main(["simulate", str(path)]) == 0
    text = capsys.readouterr().out
    assert "chi = " in text and "did not fall" in text and "simulated" in text
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    assert main(["simulate", str(bad)]) == 2
    assert "error" in capsys.readouterr().err
