"""`--set NAME=VALUE` and `--robot-file OVERLAY` on the simulating commands; bad ones refused."""

from __future__ import annotations

import json

import pytest

from app.cli import main
from engine.errors import ModelError
from engine.formats.native import save_motion
from engine.robot import load_robot
from engine.robot.overlay import load_overlay
from tests.jobs.procs import TINY, arm_motion

OVERLAY = """# my robot, measured
base = "khr1-21"
description = "test robot"
source = "sim-to-sim test"

[servo]
kp = { value = 12.0, uncertainty = 0.5, source = "bench fit" }
backlash_deg = 1.0

[servo.left_knee]
kp = 11.0

[floor]
friction = 0.6

[foot]
contact = "corners"
"""


@pytest.fixture(scope="module")
def motion_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("motion") / "arms.json"
    save_motion(arm_motion(load_robot("khr1-21")), path)
    return path


def _run(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def test_set_changes_the_model_and_its_identity(motion_file, capsys):
    rc, out, _ = _run(capsys, "simulate", str(motion_file), "--json")
    plain = json.loads(out)
    argv = ["--set", "servo.kp=8", "--set", "servo.backlash_deg=1.0", "--set",
            "floor.friction=0.5", "--set", "foot.contact=point"]  # fmt: skip
    rc, out, _ = _run(capsys, "simulate", str(motion_file), "--json", *argv)
    assert rc == 0
    changed = json.loads(out)
    assert plain["model_id"] == "khr1-21" and changed["model_id"].startswith("khr1-21+")
    assert changed["chi"] != plain["chi"]


@pytest.mark.parametrize(
    ("item", "expected"),
    [
        ("servo.kpp=10", "unknown model option 'servo.kpp'"),
        ("servo.left_kne.kp=10", "unknown joint 'left_kne'"),
        ("floor.friction=-0.5", "floor.friction=-0.5: -0.5 is outside the physical range (0, 3]"),
        ("servo.backlash_deg=45", "45 deg is outside the physical range [0, 10] deg"),
        ("foot.contact=sphere", "'sphere' is not one of ['box', 'corners', 'point']"),
        ("foot.condim=5", "5 is not one of [3, 4, 6]"),
        ("servo.kp", "expected NAME=VALUE"),
    ],
)
def test_bad_set_names_and_values_are_refused(motion_file, capsys, item, expected):
    rc, _, err = _run(capsys, "simulate", str(motion_file), "--set", item)
    assert rc == 2
    assert expected in err


def test_an_overlay_is_a_model_with_its_sources_and_hash(tmp_path, motion_file, capsys):
    path = tmp_path / "mine.toml"
    path.write_text(OVERLAY)
    robot = load_robot(path)
    assert robot.name == "khr1-21" and robot.overlay is not None
    desc = robot.description
    assert desc.servo_value("left_knee", "kp") == 11.0
    assert desc.servo_value("right_knee", "kp") == 12.0
    assert desc.option("servo.kp").uncertainty == (11.5, 12.5)
    assert f"{path}:7: servo.kp (bench fit)" == desc.option("servo.kp").source
    assert desc.foot["contact"].value == "corners"
    rc, out, _ = _run(capsys, "simulate", str(motion_file), "--json", "--robot-file", str(path))
    assert rc == 0 and json.loads(out)["model_id"] == robot.model_id
    # the hash follows the overlay's content and the --set values
    path.write_text(OVERLAY.replace("friction = 0.6", "friction = 0.7"))
    assert load_robot(path).model_id != robot.model_id
    rc, out, _ = _run(capsys, "models", "show", "khr1-21", "--robot-file", str(path))
    assert rc == 0
    assert "floor.friction" in out and f"{path}:14: floor.friction" in out


@pytest.mark.parametrize(
    ("old", "new", "expected"),
    [
        ("kp = { value = 12.0", "kp = { value = 12.0,,", ":7: malformed overlay"),
        ("backlash_deg = 1.0", "backlash_deg = 20.0", ":8: servo.backlash_deg: 20 deg is outside"),
        ("[servo.left_knee]", "[servo.left_kneee]", ":11: servo.left_kneee.kp: unknown joint"),
        ("friction = 0.6", "frction = 0.6", ":14: floor.frction: unknown model option"),
        ('base = "khr1-21"', 'base = "khr9"', "unknown robot 'khr9'"),
        ('base = "khr1-21"\n', 'base = "khr1-21"\ncolour = "red"\n', ":3: colour: unknown key"),
        ("uncertainty = 0.5", "uncertainty = -1", ":7: servo.kp: uncertainty must be"),
        ('contact = "corners"', "contact = 3", ":17: foot.contact: 3 is not one of"),
    ],
)
def test_malformed_overlays_are_refused_naming_file_line_and_field(
    tmp_path, motion_file, capsys, old, new, expected
):
    path = tmp_path / "bad.toml"
    assert old in OVERLAY
    path.write_text(OVERLAY.replace(old, new, 1))
    with pytest.raises(ModelError) as e:
        load_robot(path)
    assert str(path) in str(e.value) and expected in str(e.value)
    rc, _, err = _run(capsys, "simulate", str(motion_file), "--robot-file", str(path))
    assert rc == 2 and expected in err


def test_overlay_for_another_robot_is_refused_for_the_motion(tmp_path, motion_file, capsys):
    path = tmp_path / "khr1.toml"
    path.write_text(
        OVERLAY.replace('"khr1-21"', '"khr1"').replace("[servo.left_knee]\nkp = 11.0", "")
    )
    assert load_overlay(path).base == "khr1"
    rc, _, err = _run(capsys, "simulate", str(motion_file), "--robot-file", str(path))
    assert rc == 2 and "motion is for robot 'khr1-21', not 'khr1'" in err


def test_serve_refuses_a_bad_model_value_before_starting(capsys):
    rc, _, err = _run(capsys, "serve", "--port", "0", "--workers", "0", "--set", "servo.kp=0")
    assert rc == 2 and "servo.kp=0: 0 N·m/rad is outside the physical range (0, 1000]" in err


def test_enhance_runs_on_the_model_set_on_its_command_line(motion_file, tmp_path, capsys):

    settings = tmp_path / "tiny.json"
    settings.write_text(json.dumps(TINY))
    outs = []
    for extra in ([], ["--set", "servo.backlash_deg=1.5", "--set", "servo.kp=9"]):
        out = tmp_path / f"enhanced{len(extra)}.json"
        argv = ["enhance", str(motion_file), "-o", str(out), "--settings", str(settings),
                "--max-iter", "1", "--quiet", *extra]  # fmt: skip
        rc, text, _ = _run(capsys, *argv)
        assert rc == 0 and out.is_file()
        outs.append(text.split("chi: ")[1].split(" ->")[0])
    assert outs[0] != outs[1]  # the initial χ of the same motion on another model


def test_a_shipped_overlay_loads_by_name(capsys):
    """`--robot-file paper-dymola` is models/khr1/overlays/paper-dymola.toml (item 4's model)."""
    rc, out, _ = _run(capsys, "models", "show", "khr1-21", "--robot-file", "paper-dymola")
    assert rc == 0
    assert "paper-dymola.toml" in out and "floor.impratio" in out and "point" in out
    rc, _, err = _run(capsys, "models", "show", "khr1-21", "--robot-file", "no-such-overlay")
    assert rc == 2 and "robot description file not found" in err and "paper-dymola" in err
