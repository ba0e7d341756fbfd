"""The native JSON motion file: round trip, schema, and every bad input refused without loss."""

from __future__ import annotations

import copy
import dataclasses
import json
import os
from pathlib import Path

import jsonschema
import numpy as np
import pytest

from engine.errors import FormatError, MotionError
from engine.formats import load_motion, motion_from_dict, motion_schema, motion_to_dict, save_motion
from engine.motion import CUBIC, Motion
from engine.robot import load_robot


@pytest.fixture(scope="module")
def robot():
    return load_robot("khr1-21")


@pytest.fixture(scope="module")
def khr1():
    return load_robot("khr1")


def make_motion(robot, order: int = 1) -> Motion:
    home = robot.joints.home
    theta = np.tile(home, (4, 1))
    theta[1, robot.joints.index("left_hip_roll")] += np.radians(5.0)
    theta[2, robot.joints.index("left_knee")] -= np.radians(12.5)
    theta[3, robot.joints.index("head_yaw")] = np.radians(-33.3)
    support = ("right_foot", "right_foot", "left_foot")
    return Motion(
        robot.name,
        robot.joints.names,
        theta,
        [0.3, 0.25, 0.45],
        support,
        order,
        "demo",
        {"by": "test"},
    )


@pytest.mark.parametrize("order", [1, CUBIC])
def test_save_then_load_gives_the_same_motion(tmp_path, robot, khr1, order):
    for rob in (robot, khr1):
        motion = make_motion(rob, order)
        path = tmp_path / f"{rob.name}.json"
        save_motion(motion, path)
        loaded = load_motion(path)
        np.testing.assert_allclose(loaded.theta, motion.theta, atol=1e-11, rtol=0)
        np.testing.assert_array_equal(loaded.tau, motion.tau)
        assert (loaded.robot, loaded.joints, loaded.support) == (
            rob.name,
            rob.joints.names,
            motion.support,
        )
        assert (loaded.order, loaded.name, loaded.meta) == (order, "demo", {"by": "test"})
        first = path.read_bytes()
        save_motion(loaded, path, rob)
        assert path.read_bytes() == first  # stable: a second round trip changes no byte


def test_the_file_is_readable_degrees_by_joint_name(tmp_path, robot):
    path = tmp_path / "m.json"
    save_motion(make_motion(robot), path, robot)
    doc = json.loads(path.read_text())
    assert (doc["format"], doc["version"], doc["robot"]) == ("gaitstudio-motion", 2, "khr1-21")
    assert doc["units"] == {"angles": "deg", "tau": "s"}
    assert "tau" not in doc["keyframes"][0] and "support" not in doc["keyframes"][0]
    assert doc["keyframes"][0]["angles"]["left_knee"] == -30.0
    assert doc["keyframes"][2]["angles"]["left_knee"] == -42.5
    assert doc["keyframes"][3]["angles"]["head_yaw"] == -33.3
    assert doc["keyframes"][1] | {"angles": None} == {
        "tau": 0.3,
        "support": "right_foot",
        "angles": None,
    }
    assert path.read_text().count("\n") > 50  # indented, one value per line


def test_saved_files_match_the_json_schema(tmp_path, robot, khr1):
    schema = motion_schema()
    jsonschema.Draft202012Validator.check_schema(schema)
    for rob in (robot, khr1):
        jsonschema.validate(motion_to_dict(make_motion(rob)), schema)


@pytest.mark.parametrize(
    "edit",
    [
        lambda d: d.update(version=3),
        lambda d: d.pop("keyframes"),
        lambda d: d["keyframes"][0].update(tau=0.2),
        lambda d: d["keyframes"][2].update(tau=-0.1),
        lambda d: d["keyframes"][2].pop("support"),
        lambda d: d.update(interpolation_order=2),
        lambda d: d.update(extra=1),
    ],
)
def test_the_schema_rejects_what_the_loader_rejects(robot, edit):
    doc = motion_to_dict(make_motion(robot))
    edit(doc)
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(doc, motion_schema())
    with pytest.raises((FormatError, MotionError)):
        motion_from_dict(doc, robot)


def test_joint_order_in_the_file_does_not_matter(robot):
    doc = motion_to_dict(make_motion(robot))
    shuffled = copy.deepcopy(doc)
    shuffled["joints"] = doc["joints"][::-1]
    for key in shuffled["keyframes"]:
        key["angles"] = dict(reversed(list(key["angles"].items())))
    assert motion_from_dict(shuffled, robot) == motion_from_dict(doc, robot)


def set_angle(k: int, joint: str, value):
    return lambda d: d["keyframes"][k]["angles"].__setitem__(joint, value)


def set_key(k: int, field: str, value):
    return lambda d: d["keyframes"][k].__setitem__(field, value)


BAD_DOCUMENTS = [
    # (edit of a valid document, expected error class, pattern after the file name)
    (lambda d: d.update(version=3), FormatError, "version 3 was written by a newer gaitstudio"),
    (lambda d: d.update(version="1"), FormatError, "version: expected an integer"),
    (lambda d: d.update(format="other"), FormatError, "format: expected 'gaitstudio-motion'"),
    (lambda d: d.update(robot="khr9"), FormatError, "robot: unknown robot 'khr9'"),
    (lambda d: d.pop("robot"), FormatError, r"missing field\(s\) \['robot'\]"),
    (lambda d: d.update(keyframe=[]), FormatError, r"unknown field\(s\) \['keyframe'\]"),
    (
        lambda d: d.update(interpolation_order=2),
        FormatError,
        "interpolation_order: expected 1 or 3",
    ),
    (lambda d: d.update(units={"angles": "rad", "tau": "s"}), FormatError, "units: expected"),
    (lambda d: d["joints"].pop(0), MotionError, r"joints: .*missing \['head_yaw'\]"),
    (lambda d: d["joints"].append("tail"), MotionError, r"unknown \['tail'\]"),
    (lambda d: d["joints"].append(d["joints"][0]), FormatError, r"duplicate \['head_yaw'\]"),
    (
        lambda d: d.update(keyframes=d["keyframes"][:1]),
        FormatError,
        "list of >= 2 keyframes, got 1",
    ),
    (set_key(0, "tau", 0.2), FormatError, "keyframe 0: unexpected field.*start pose"),
    (
        lambda d: d["keyframes"][2].pop("tau"),
        FormatError,
        r"keyframe 2: missing field\(s\) \['tau'\]",
    ),
    (
        lambda d: d["keyframes"][1]["angles"].pop("left_knee"),
        FormatError,
        r"keyframe 1: angles: missing joints \['left_knee'\]",
    ),
    (set_angle(3, "toe", 1.0), FormatError, r"keyframe 3: angles: .*unknown joints \['toe'\]"),
    (
        set_angle(1, "left_knee", "12"),
        FormatError,
        "keyframe 1, joint left_knee: angle: expected a number, got '12'",
    ),
    (
        set_angle(2, "left_knee", True),
        FormatError,
        "keyframe 2, joint left_knee: angle: expected a number, got True",
    ),
    (
        set_angle(2, "right_knee", float("nan")),
        FormatError,
        "keyframe 2, joint right_knee: angle: nan is not finite",
    ),
    (
        set_angle(3, "left_knee", 30.0),
        MotionError,
        r"keyframe 3, joint left_knee: angle 30° .* outside its limits \[-95°, 0°\]",
    ),
    (set_angle(0, "head_yaw", -91.0), MotionError, "keyframe 0, joint head_yaw: angle -91°"),
    (set_key(2, "tau", 0.0), MotionError, "keyframe 2: tau 0.0 s must be finite and > 0"),
    (set_key(3, "tau", -0.5), MotionError, "keyframe 3: tau -0.5 s"),
    (set_key(1, "tau", "fast"), FormatError, "keyframe 1: tau: expected a number, got 'fast'"),
    (set_key(1, "tau", float("inf")), FormatError, "keyframe 1: tau: inf is not finite"),
    (
        set_key(2, "support", "left_toe"),
        MotionError,
        "keyframe 2: unknown support segment 'left_toe'",
    ),
    (set_key(2, "support", 3), FormatError, "keyframe 2: support: expected a segment name, got 3"),
    (
        lambda d: d["keyframes"].__setitem__(1, [1, 2]),
        FormatError,
        r"keyframe 1: expected an object",
    ),
]


@pytest.mark.parametrize(("edit", "error", "pattern"), BAD_DOCUMENTS)
def test_bad_files_are_refused_naming_file_keyframe_joint_and_value(
    tmp_path, robot, edit, error, pattern
):
    doc = motion_to_dict(make_motion(robot))
    edit(doc)
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(doc, indent=1))  # NaN and Infinity are written as JSON extensions
    before = path.read_bytes()
    with pytest.raises(error, match=pattern) as info:
        load_motion(path)
    assert str(info.value).startswith(f"{path}: ")
    assert path.read_bytes() == before


def test_unreadable_files_are_refused_naming_the_file(tmp_path):
    bad = tmp_path / "truncated.json"
    bad.write_text('{"format": "gaitstudio-motion", "version": 1,\n "robot": ')
    with pytest.raises(FormatError, match=r"truncated.json: not valid JSON: .* line 2, column"):
        load_motion(bad)
    binary = tmp_path / "binary.json"
    binary.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(FormatError, match="binary.json: cannot read"):
        load_motion(binary)
    with pytest.raises(FormatError, match="missing.json: cannot read"):
        load_motion(tmp_path / "missing.json")
    listed = tmp_path / "list.json"
    listed.write_text("[1, 2]")
    with pytest.raises(FormatError, match="list.json: a motion file is a JSON object, got list"):
        load_motion(listed)


def test_a_motion_for_another_variant_is_refused(tmp_path, robot, khr1):
    path = tmp_path / "khr1.json"
    save_motion(make_motion(khr1), path)
    with pytest.raises(MotionError, match="is for robot 'khr1', not 'khr1-21'"):
        load_motion(path, robot)


def with_angle(motion: Motion, k: int, joint: str, value: float) -> Motion:
    theta = motion.theta.copy()
    theta[k, motion.joints.index(joint)] = value
    return dataclasses.replace(motion, theta=theta)


BAD_SAVES = [
    (
        lambda m: with_angle(m, 2, "left_knee", np.nan),
        MotionError,
        "keyframe 2, joint left_knee: angle nan",
    ),
    (
        lambda m: with_angle(m, 1, "left_knee", 0.5),
        MotionError,
        "keyframe 1, joint left_knee: angle 28.65°",
    ),
    (lambda m: dataclasses.replace(m, tau=[0.3, 0.0, 0.4]), MotionError, "keyframe 2: tau 0.0 s"),
    (
        lambda m: dataclasses.replace(m, support=("right_foot", "x", "left_foot")),
        MotionError,
        "keyframe 2: unknown support segment 'x'",
    ),
    (lambda m: dataclasses.replace(m, robot="khr9"), FormatError, "robot: unknown robot 'khr9'"),
    (
        lambda m: dataclasses.replace(m, robot="khr1"),
        MotionError,
        "has 21 joints, robot khr1 has 17",
    ),
    (
        lambda m: dataclasses.replace(m, meta={"when": object()}),
        FormatError,
        "cannot be written as JSON",
    ),
    (
        lambda m: dataclasses.replace(m, meta={"score": float("nan")}),
        FormatError,
        "cannot be written as JSON",
    ),
]


@pytest.mark.parametrize(("change", "error", "pattern"), BAD_SAVES)
def test_a_refused_save_leaves_the_old_file_untouched(tmp_path, robot, change, error, pattern):
    path = tmp_path / "motion.json"
    save_motion(make_motion(robot), path, robot)
    before = path.read_bytes()
    with pytest.raises(error, match=pattern) as info:
        save_motion(change(make_motion(robot)), path)
    assert str(info.value).startswith(f"{path}: ")
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["motion.json"]  # no temporary left


def test_a_failed_write_leaves_the_old_file_untouched(tmp_path, robot, monkeypatch):
    path = tmp_path / "motion.json"
    save_motion(make_motion(robot), path, robot)
    os.chmod(path, 0o640)
    before = path.read_bytes()

    def disk_full(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "replace", disk_full)
    changed = dataclasses.replace(make_motion(robot), name="changed")
    with pytest.raises(FormatError, match="motion.json: could not write: .*No space left"):
        save_motion(changed, path, robot)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["motion.json"]
    monkeypatch.undo()
    save_motion(changed, path, robot)
    assert load_motion(path, robot).name == "changed"
    assert (path.stat().st_mode & 0o777) == 0o640  # the file's permissions survive a save


def test_saving_onto_a_folder_or_into_a_missing_folder_fails_cleanly(tmp_path, robot):
    folder = tmp_path / "taken"
    folder.mkdir()
    with pytest.raises(FormatError, match="taken: could not write"):
        save_motion(make_motion(robot), folder, robot)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["taken"]
    assert not any(folder.iterdir())
    with pytest.raises(FormatError, match="could not write"):
        save_motion(make_motion(robot), tmp_path / "nowhere" / "m.json", robot)


def test_load_motion_accepts_str_paths(tmp_path, robot):
    path = tmp_path / "m.json"
    save_motion(make_motion(robot), str(path), robot)
    assert load_motion(str(path), robot) == load_motion(Path(path), robot)
