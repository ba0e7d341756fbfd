"""`gaitstudio motion step|show|validate`: writes a loadable step, refuses impossible settings."""

from __future__ import annotations

import json

import numpy as np
import pytest

from app.cli import main
from engine.formats.native import load_motion


@pytest.mark.parametrize(("robot", "foot"), [("khr1-21", "left"), ("khr1", "right")])
def test_step_writes_a_motion_file_that_loads_back(tmp_path, capsys, robot, foot):
    out = tmp_path / "step.json"
    argv = ["motion", "step", "--robot", robot, "--length", "0.03", "--foot", foot, "-o", str(out)]
    assert main(argv) == 0
    motion = load_motion(out)
    assert motion.robot == robot and motion.n_phases == 8
    assert motion.support[0] == ("right_foot" if foot == "left" else "left_foot")
    np.testing.assert_allclose(motion.theta[0], motion.theta[-1], atol=1e-12)
    assert str(out) in capsys.readouterr().out


def test_show_and_validate_print_the_keyframes(tmp_path, capsys):
    out = tmp_path / "step.json"
    assert main(["motion", "step", "-o", str(out)]) == 0
    capsys.readouterr()
    assert main(["motion", "validate", str(out)]) == 0
    assert "valid" in capsys.readouterr().out
    assert main(["motion", "show", str(out)]) == 0
    text = capsys.readouterr().out
    assert "left_hip_pitch" in text and "right_foot" in text and "4.300" in text
    assert main(["motion", "show", "--json", str(out)]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["robot"] == "khr1-21" and len(data["keyframes"]) == 9


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["--length", "-0.01"], "--length must be"),
        (["--length", "0.2"], "IK cannot reach keyframe 3"),
        (["--lift", "0"], "lift"),
    ],
)
def test_impossible_settings_fail_clearly_and_keep_the_old_file(tmp_path, capsys, args, expected):
    out = tmp_path / "step.json"
    out.write_text("old content")
    assert main(["motion", "step", *args, "-o", str(out)]) == 2
    assert expected in capsys.readouterr().err
    assert out.read_text() == "old content"


def test_validate_rejects_a_broken_file(tmp_path, capsys):
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    assert main(["motion", "validate", str(bad)]) == 2
    assert "bad.json" in capsys.readouterr().err
