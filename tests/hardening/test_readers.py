"""Strict readers (issue 19 items 7 and 8): the native motion file and the board files."""

from __future__ import annotations

import dataclasses
import json

import pytest

from app.cli import main
from app.inputs import robot_by_name
from engine.errors import FormatError, ModelError, MotionError
from engine.formats import strict_json
from engine.formats.khr1 import channel_map, load_profile
from engine.formats.khr1.hth_csv import parse_hth_csv, read_hth_csv, write_hth_csv
from engine.formats.khr1.rcb3 import read_rcb3, write_rcb3
from engine.formats.native import load_motion, motion_from_dict, save_motion
from engine.robot import load_robot
from tests.hardening.helpers import ROOT, small_document, small_motion, write_document


@pytest.fixture(scope="module")
def khr1():
    """The 17-servo KHR-1."""
    return load_robot("khr1")


@pytest.fixture(scope="module")
def khr1_21():
    """The 21-servo KHR-1."""
    return load_robot("khr1-21")


def _angle_doc_text(number: str) -> str:
    """The small motion's JSON with keyframe 1's head_yaw angle written as ``number``."""
    doc = small_document()
    doc["keyframes"][1]["angles"]["head_yaw"] = 12345.0
    return json.dumps(doc).replace("12345.0", number)


@pytest.mark.parametrize("digits", [401, 5001])
def test_401_digit_number(tmp_path, capsys, digits):
    path = write_document(tmp_path / "big.json", _angle_doc_text("9" * digits))
    with pytest.raises(FormatError, match=rf"a number of {digits} characters"):
        load_motion(path)
    assert main(["motion", "validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert "a number of" in err and "Traceback" not in err and len(err.splitlines()) == 1


def test_5001_digit_float_and_exponent_numbers(tmp_path):
    for number in ("1" * 5001 + ".5", "1e" + "9" * 500, "0." + "0" * 600 + "1"):
        path = write_document(tmp_path / "f.json", _angle_doc_text(number))
        with pytest.raises(FormatError, match="a number of"):
            load_motion(path)


def test_overflowing_float_is_refused_as_not_finite(tmp_path):
    path = write_document(tmp_path / "inf.json", _angle_doc_text("1e999"))
    with pytest.raises(FormatError, match="inf is not finite"):
        load_motion(path)


def test_deep_nesting(tmp_path, capsys):
    doc = small_document()
    text = json.dumps(doc).replace(
        '"meta": {}', '"meta": {"x": ' + "[" * 100_000 + "]" * 100_000 + "}"
    )
    path = write_document(tmp_path / "deep.json", text)
    with pytest.raises(FormatError, match=r"nested 100002 levels deep; at most 32"):
        load_motion(path)
    assert main(["simulate", str(path)]) == 2
    assert "nested" in capsys.readouterr().err


def test_deep_nesting_of_a_dict_from_python_is_refused():
    doc = small_document()
    inner: dict = {}
    doc["meta"] = {"x": inner}
    for _ in range(100):
        inner["y"] = {}
        inner = inner["y"]
    with pytest.raises(FormatError, match="nested more than 32 levels"):
        motion_from_dict(doc)


def test_brackets_inside_strings_do_not_count_as_nesting():
    assert strict_json.nesting_depth('{"a": "[[[[{{{{", "b": ["\\"]]]]"]}') == 2


def test_lone_surrogate_name_refused_before_enhance(tmp_path, capsys):
    text = json.dumps(small_document()).replace('"name": "small"', '"name": "step\\ud800"')
    path = write_document(tmp_path / "sur.json", text)
    out, log = tmp_path / "out.json", tmp_path / "log.jsonl"
    with pytest.raises(FormatError, match=r"name: character 4 \('\\ud800'\) is a lone surrogate"):
        load_motion(path)
    argv = ["enhance", str(path), "-o", str(out), "--log", str(log), "--max-iter", "1"]
    assert main(argv) == 2
    captured = capsys.readouterr()
    assert "lone surrogate" in captured.err and "iter" not in captured.out  # nothing ran
    assert not out.exists() and not log.exists()


def test_lone_surrogate_in_a_motion_built_in_python_is_refused(khr1_21, tmp_path):

    bad = dataclasses.replace(small_motion(), name="x\udcff")
    with pytest.raises(MotionError, match="name: character 1"):
        save_motion(bad, tmp_path / "x.json", khr1_21)
    assert not (tmp_path / "x.json").exists()


def test_duplicate_json_keys(tmp_path):
    text = json.dumps(small_document()).replace('"name": "small"', '"name": "a", "name": "b"')
    path = write_document(tmp_path / "dup.json", text)
    with pytest.raises(FormatError, match="duplicate key 'name'"):
        load_motion(path)
    text = json.dumps(small_document()).replace(
        '"head_yaw": 0.0', '"head_yaw": 0.0, "head_yaw": 5', 1
    )
    with pytest.raises(FormatError, match="duplicate key 'head_yaw'"):
        load_motion(write_document(tmp_path / "dup2.json", text))


def test_interpolation_order_float(tmp_path):
    for bad in (3.0, 1.0, True, "3"):
        with pytest.raises(FormatError, match="interpolation_order: expected 1 or 3"):
            motion_from_dict(small_document(interpolation_order=bad))
    assert motion_from_dict(small_document(interpolation_order=3)).order == 3


def test_robot_field_is_not_a_path(tmp_path, capsys):
    table = ROOT / "models" / "khr1" / "khr1.toml"
    for robot in (str(table), "../models/khr1/khr1.toml", "khr1.xml", "/etc/passwd"):
        with pytest.raises(FormatError, match=r"robot: unknown robot .* --robot-file FILE"):
            motion_from_dict(small_document(robot=robot))
    path = write_document(tmp_path / "p.json", small_document(robot=str(table)))
    assert main(["motion", "validate", str(path)]) == 2
    assert "unknown robot" in capsys.readouterr().err


def test_robot_file_option_loads_a_table_explicitly(tmp_path, capsys):
    path = write_document(tmp_path / "m.json", small_document())
    table = ROOT / "models" / "khr1" / "khr1.toml"
    assert main(["motion", "validate", str(path), "--robot-file", str(table)]) == 0
    assert "valid (khr1-21" in capsys.readouterr().out
    assert main(["motion", "validate", str(path), "--robot-file", str(tmp_path / "no.toml")]) == 2
    assert "description file not found" in capsys.readouterr().err


def test_robot_option_is_a_name_not_a_path(tmp_path, capsys):
    table = ROOT / "models" / "khr1" / "khr1.toml"
    out = tmp_path / "s.json"
    assert main(["motion", "step", "--robot", str(table), "-o", str(out)]) == 2
    assert "unknown robot" in capsys.readouterr().err and not out.exists()


# --- board files -------------------------------------------------------------------------------


def _golden_csv_with(field_value: str) -> str:
    lines = (ROOT / "tests" / "formats" / "golden" / "two_pose.csv").read_text().splitlines()
    fields = lines[2].split(",")
    fields[5 + 3] = field_value  # channel 6 (a servo channel of both variants)
    lines[2] = ",".join(fields)
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("value", ["1_0", "１０", "٣", "1 0", "+" + "9" * 30, "0x1f", "1e1"])
def test_board_digits_underscore_and_fullwidth(khr1, tmp_path, value):
    cmap, prof = channel_map(khr1), load_profile("rcb1")
    with pytest.raises(FormatError, match=r"line 3, field 9 \(channel 6\): .* is not an integer"):
        parse_hth_csv(_golden_csv_with(value), cmap, prof, "t.csv")
    assert parse_hth_csv(_golden_csv_with("10"), cmap, prof, "t.csv").values.shape == (2, 24)


def test_board_digits_in_rcb3_files(khr1, tmp_path):
    files, _ = write_rcb3(small_motion("khr1"), khr1, tmp_path / "m.RCB")
    text = files[0].read_bytes().decode("shift_jis")
    bad = text.replace("Type=0", "Type=０", 1)
    (tmp_path / "bad.RCB").write_bytes(bad.encode("shift_jis"))
    with pytest.raises(FormatError, match="is not an integer"):
        read_rcb3(tmp_path / "bad.RCB", khr1)
    bad = text.replace("Type=0", "Type=0_0", 1)
    (tmp_path / "bad.RCB").write_bytes(bad.encode("shift_jis"))
    with pytest.raises(FormatError, match="is not an integer"):
        read_rcb3(tmp_path / "bad.RCB", khr1)


def test_khr1_21_csv_as_khr1_refused(khr1, khr1_21, tmp_path, capsys):
    files, _ = write_hth_csv(small_motion("khr1-21"), khr1_21, tmp_path / "m21.csv")
    with pytest.raises(FormatError, match=r"robot khr1 has no servo on channel 4"):
        read_hth_csv(files[0], khr1)
    assert read_hth_csv(files[0], khr1_21).n_joints == 21
    out = tmp_path / "m.json"
    assert main(["import", str(files[0]), "--robot", "khr1", "-o", str(out)]) == 2
    assert "no servo on channel" in capsys.readouterr().err and not out.exists()


def test_khr1_21_rcb3_as_khr1_refused(khr1, khr1_21, tmp_path):
    files, _ = write_rcb3(small_motion("khr1-21"), khr1_21, tmp_path / "m21.RCB")
    with pytest.raises(FormatError, match=r"robot khr1 has no servo on channel 4"):
        read_rcb3(files[0], khr1)
    assert read_rcb3(files[0], khr1_21).n_joints == 21


def test_khr1_csv_still_reads_for_both_variants(khr1, khr1_21, tmp_path):
    files, _ = write_hth_csv(small_motion("khr1"), khr1, tmp_path / "m17.csv")
    assert read_hth_csv(files[0], khr1).n_joints == 17
    # 225 on a servo channel means "at home" (HTH): the 21-servo robot reads it, extras at home
    assert read_hth_csv(files[0], khr1_21).n_joints == 21


def test_unknown_robot_names_list_the_known_ones():
    with pytest.raises(ModelError, match=r"known robots: \['khr1', 'khr1-21'\]"):
        robot_by_name("khr2")


def test_huge_integers_in_a_document_from_python_are_refused():
    doc = small_document()
    doc["keyframes"][1]["angles"]["head_yaw"] = 10**5000  # never written as a string
    with pytest.raises(FormatError, match="an integer of 16610 bits is not finite"):
        motion_from_dict(doc)
