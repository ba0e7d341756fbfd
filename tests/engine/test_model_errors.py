"""A broken robot description fails with an error naming the file and the field."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest

from engine.errors import ModelError
from engine.robot import load_description, load_robot
from engine.robot.registry import MODELS_DIR

TABLE = MODELS_DIR / "khr1" / "khr1.toml"


@pytest.fixture
def table_copy(tmp_path: Path) -> Path:
    dest = tmp_path / "khr1"
    shutil.copytree(TABLE.parent, dest)
    return dest / "khr1.toml"


def _edit(path: Path, old: str, new: str, count: int = 1) -> None:
    text = path.read_text()
    assert old in text
    path.write_text(text.replace(old, new, count))


def test_missing_file_is_named(tmp_path):
    with pytest.raises(ModelError, match=re.escape(str(tmp_path / "nope.toml"))):
        load_description(tmp_path / "nope.toml")


def test_malformed_table_names_the_file(table_copy):
    _edit(table_copy, 'name = "head_yaw"', 'name = "head_yaw')
    with pytest.raises(ModelError, match=r"khr1\.toml: malformed table"):
        load_description(table_copy)


def test_joint_without_limits_names_the_joint_and_field(table_copy):
    _edit(table_copy, "limits_deg = [-90.0, 90.0]\n", "", 1)
    with pytest.raises(ModelError, match=r"khr1\.toml: joints\[0\] \(head_yaw\)\.limits_deg"):
        load_description(table_copy)


def test_duplicate_channel_is_refused(table_copy):
    _edit(table_copy, "channel = 6\n", "channel = 1\n")
    with pytest.raises(ModelError, match=r"left_shoulder_pitch\)\.channel: channel 1 is already"):
        load_description(table_copy)


def test_limits_outside_the_servo_range_are_refused(table_copy):
    _edit(table_copy, "limits_deg = [-5.0, 175.0]", "limits_deg = [-10.0, 175.0]")
    with pytest.raises(ModelError, match=r"left_shoulder_pitch\)\.limits_deg: .*outside"):
        load_description(table_copy)


def test_non_numeric_mass_is_refused(table_copy):
    _edit(table_copy, "mass = 0.066", 'mass = "heavy"')
    with pytest.raises(ModelError, match=r"segments\[1\] \(head\)\.mass: expected float"):
        load_description(table_copy)


def test_missing_generated_model_file_is_named(table_copy):
    (table_copy.parent / "khr1.xml").unlink()
    with pytest.raises(ModelError, match=r"khr1\.xml: generated model file not found"):
        load_robot(table_copy, variant="khr1")


def test_stale_generated_model_is_refused(table_copy):
    _edit(table_copy, 'name = "head_yaw"', 'name = "neck_yaw"')
    with pytest.raises(ModelError, match=r"khr1\.xml: joints .* differ"):
        load_robot(table_copy, variant="khr1")


def test_unknown_robot_lists_the_known_ones():
    with pytest.raises(ModelError, match=r"unknown robot 'khr9'.*khr1-21"):
        load_robot("khr9")
