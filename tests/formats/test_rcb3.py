"""HTH3 .RCB: golden file, round trips, Shift-JIS names, link chains, bad files, fuzzing."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from engine.errors import FormatError
from engine.formats.khr1 import channel_map, load_profile, quantise_motion
from engine.formats.khr1.rcb3 import parse_rcb3, read_rcb3, write_rcb3
from tests.formats.conftest import GOLDEN, sway_motion, two_pose_motion

V20 = 234.4 + (226.0 - 234.4) * (20 - 10) / (25 - 10)  # °/s of code 20, interpolated


def test_golden_file_reads_as_the_two_pose_motion(khr1):
    m = read_rcb3(GOLDEN / "two_pose.RCB", khr1)
    want = two_pose_motion(khr1, 0.0)
    assert m.name == "一歩"
    assert np.degrees(np.abs(m.theta - want.theta)).max() <= 0.5 * 90 / 256 + 1e-9
    head_move = (16469 - 16384) * 90 / 256  # the largest move, degrees
    assert m.tau[0] == pytest.approx(head_move / V20)


def test_writer_reproduces_the_golden_file_byte_for_byte(khr1, tmp_path):
    files, report = write_rcb3(two_pose_motion(khr1, 0.1306), khr1, tmp_path / "s.RCB")
    assert files[0].read_bytes() == (GOLDEN / "two_pose.RCB").read_bytes()
    assert report.poses.codes == (30, 20)


@pytest.mark.parametrize("variant", ["khr1", "khr1_21"])
def test_round_trip_within_quantisation_and_byte_identical_reexport(request, variant, tmp_path):
    robot = request.getfixturevalue(variant)
    motion = sway_motion(robot, 7, seed=4)
    files, _ = write_rcb3(motion, robot, tmp_path / "a.RCB")
    back = read_rcb3(files[0], robot)
    played, _ = quantise_motion(motion, robot, "rcb3")
    np.testing.assert_allclose(back.theta, played.theta, atol=1e-12)
    np.testing.assert_allclose(back.tau, played.tau, atol=1e-12)
    assert np.degrees(np.abs(back.theta - motion.theta)).max() <= 90 / 256 + 1e-9  # one unit
    again, _ = write_rcb3(back, robot, tmp_path / "b.RCB")
    assert again[0].read_bytes() == files[0].read_bytes()


def test_per_servo_angle_scale_comes_from_the_profile(khr1, tmp_path):
    text = (GOLDEN.parent.parent.parent / "engine/formats/khr1/profiles/rcb3.toml").read_text()
    (tmp_path / "p.toml").write_text(text.replace('# "5" = 260.0', '"6" = 260.0'))
    m = two_pose_motion(khr1, 0.13)
    _, report = quantise_motion(m, khr1, "rcb3", tmp_path / "p.toml")
    assert report.poses.values[1, 5] == 16384 + round(30 * 260 / 90)
    assert report.poses.values[1, 13] == 16484  # other channels keep 256 units per 90°


def test_unnamed_motion_is_saved_as_mudai_and_read_back_unnamed(khr1, tmp_path):
    m = sway_motion(khr1, 3)
    m = type(m)(m.robot, m.joints, m.theta, m.tau, m.support, name="")
    files, _ = write_rcb3(m, khr1, tmp_path / "u.RCB")
    assert "Name=無題".encode("cp932") in files[0].read_bytes()
    assert read_rcb3(files[0], khr1).name == "u"


def test_a_name_shift_jis_cannot_store_is_refused_and_nothing_written(khr1, tmp_path):
    m = sway_motion(khr1, 3)
    m = type(m)(m.robot, m.joints, m.theta, m.tau, m.support, name="step 🦶")
    (tmp_path / "x.RCB").write_bytes(b"old")
    with pytest.raises(FormatError, match="Shift-JIS"):
        write_rcb3(m, khr1, tmp_path / "x.RCB")
    assert (tmp_path / "x.RCB").read_bytes() == b"old"


def _golden_text() -> str:
    return (GOLDEN / "two_pose.RCB").read_bytes().decode("cp932")


def _edit(old: str, new: str) -> str:
    text = _golden_text()
    assert old in text
    return text.replace(old, new, 1)


PRM1 = "Prm=20,16142,16128,16384"


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", "no .sections."),
        (_edit("[Link0]", "[Link0"), "malformed section header"),
        (_edit("Type=0\r\nWidth=854", "Type=7\r\nWidth=854"), "line 2: .* Type=7.*scenario"),
        (_edit(PRM1, "Prm=20,16142"), r"line 28: \[Item1\] Prm: 23 values, expected 25"),
        (_edit(PRM1, "Prm=20,16142,abc,16384"), r"Prm field 3: 'abc' is not an integer"),
        (_edit(PRM1, "Prm=0,16142,16128,16384"), r"Prm field 1 .speed.: 0 is not a speed"),
        (_edit(PRM1, "Prm=20,32770,16128,16384"), r"channel 1, left_shoulder_pitch.*command code"),
        (_edit(PRM1, "Prm=20,15000,16128,16384"), r"channel 1.*outside 0…180"),
        (_edit(PRM1, "Prm=20,32768,16128,16384"), r"channel 1.*without a servo.*robot khr1"),
        (_edit(PRM1, "Prm=20,70000,16128,16384"), "70000 is outside 0…65535"),
        (_edit("Items=2", "Items=3"), r"section \[Item2\] is missing"),
        (_edit("Final=1", "Final=0"), "loop back"),
        (_edit("[Item1]\r\nName=POS[1]", "[Item1]\r\nName=SET[1]\r\nName=x"), "appears twice"),
        (_edit("Type=0\r\nPrm=20", "Type=2\r\nPrm=20"), r"\[Item1\] is a CMP block"),
        (_edit("Origin=0\r\n", ""), r"\[Link0\] has no Origin="),
        (_edit("Links=1", "Links=0"), "one POS only"),
    ],
)
def test_bad_files_give_line_and_field(khr1, tmp_path, text, message):
    p = tmp_path / "bad.RCB"
    p.write_bytes(text.encode("cp932"))
    with pytest.raises(FormatError, match=message):
        read_rcb3(p, khr1)


def test_binary_garbage_is_refused(khr1, tmp_path):
    (tmp_path / "g.RCB").write_bytes(b"[GraphicalEdit]\r\n\x81\x00\xff" * 3)
    with pytest.raises(FormatError, match="NUL byte"):
        read_rcb3(tmp_path / "g.RCB", khr1)
    (tmp_path / "h.RCB").write_bytes(b"[GraphicalEdit]\r\nName=\x85\x40\r\n")
    with pytest.raises(FormatError, match="line 2: .*not cp932"):
        read_rcb3(tmp_path / "h.RCB", khr1)


@settings(
    max_examples=150,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(
    cut=st.integers(0, 2000),
    junk=st.text(alphabet="[]=,-0123456789ItemLinkPrmTypeStartOrigFinalMain\r\n", max_size=40),
)
def test_fuzzed_files_either_parse_or_raise_format_error(khr1, cut, junk):
    text = _golden_text()
    cut = min(cut, len(text))
    fuzzed = text[:cut] + junk + text[cut:]
    try:
        poses, _ = parse_rcb3(fuzzed, channel_map(khr1), load_profile("rcb3"), "fuzz")
    except FormatError:
        return
    assert poses.values.shape[1] == 24


def test_huge_file_is_refused(khr1, tmp_path):
    (tmp_path / "big.RCB").write_bytes(b"[GraphicalEdit]\r\n" + b"Name=x\r\n" * 200_000)
    with pytest.raises(FormatError, match="more than a board file can be"):
        read_rcb3(tmp_path / "big.RCB", khr1)
