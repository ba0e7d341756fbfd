"""HTH CSV: golden file, round trips, byte-identical re-export, splitting, bad files, fuzzing."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from engine.errors import FormatError
from engine.formats.khr1 import channel_map, load_profile, quantise_motion
from engine.formats.khr1.hth_csv import parse_hth_csv, read_hth_csv, write_hth_csv
from engine.motion import Motion
from tests.formats.conftest import GOLDEN, sway_motion, two_pose_motion

ROW0 = "0,0,4,0,0,0,225,225,0,0,0,0,225,225,225,0,0,0,0,0,225,0,0,0,0,0,225"
HEADER = "No,Flag,Speed," + ",".join(f"CH{c}" for c in range(1, 25))


def test_golden_file_reads_as_the_two_pose_motion(khr1):
    m = read_hth_csv(GOLDEN / "two_pose.csv", khr1)
    want = two_pose_motion(khr1, 0.0)
    np.testing.assert_allclose(m.theta, want.theta, atol=1e-12)
    assert m.tau[0] == pytest.approx(30 * 0.0034)  # speed 3, largest move 30° (head yaw)
    assert m.order == 1 and m.name == "two_pose"


def test_writer_reproduces_the_golden_file_byte_for_byte(khr1, tmp_path):
    files, report = write_hth_csv(two_pose_motion(khr1, 0.102), khr1, tmp_path / "s.csv")
    assert files[0].read_bytes() == (GOLDEN / "two_pose.csv").read_bytes()
    assert report.poses.codes == (4, 3) and abs(report.tau_error[0]) < 1e-12


@pytest.mark.parametrize("variant", ["khr1", "khr1_21"])
def test_round_trip_within_quantisation_and_byte_identical_reexport(request, variant, tmp_path):
    robot = request.getfixturevalue(variant)
    motion = sway_motion(robot, 8, seed=1)
    files, report = write_hth_csv(motion, robot, tmp_path / "a.csv")
    back = read_hth_csv(files[0], robot)
    played, rep = quantise_motion(motion, robot, "hth-csv")
    keys = list(rep.playback.key_pose)
    assert np.degrees(np.abs(back.theta[keys] - motion.theta)).max() <= 0.5 + 1e-9
    np.testing.assert_allclose(back.theta, played.theta, atol=1e-12)
    np.testing.assert_allclose(back.tau, played.tau, atol=1e-12)
    again, _ = write_hth_csv(back, robot, tmp_path / "b.csv")
    assert again[0].read_bytes() == files[0].read_bytes()


def test_csv_is_relative_to_home_so_a_trimmed_home_gives_the_same_file(khr1, tmp_path):
    trim = [3, 0, -2, 0, 0, 4, -5, 0, 2, 0, 0, 0, 1, -7, 6, 0, 2, 0, -1, 3, -4, 0, 5, 0]
    (tmp_path / "home.toml").write_text(f"trim_deg = {trim}")
    m = sway_motion(khr1, 4)
    a, _ = write_hth_csv(m, khr1, tmp_path / "a.csv")
    b, _ = write_hth_csv(m, khr1, tmp_path / "b.csv", home=tmp_path / "home.toml")
    assert a[0].read_bytes() == b[0].read_bytes()


def test_more_than_100_poses_is_refused_or_split(khr1, tmp_path):
    m = sway_motion(khr1, 150, seed=2)
    (tmp_path / "long.csv").write_text("keep me")
    with pytest.raises(FormatError, match="150 poses.*at most 100.*--split"):
        write_hth_csv(m, khr1, tmp_path / "long.csv")
    assert (tmp_path / "long.csv").read_text() == "keep me"
    files, _ = write_hth_csv(m, khr1, tmp_path / "long.csv", split=True)
    assert [f.name for f in files] == ["long_1.csv", "long_2.csv"]
    a, b = (read_hth_csv(f, khr1) for f in files)
    assert a.n_phases + 1 == 100 and b.n_phases + 1 == 51
    np.testing.assert_allclose(a.theta[-1], b.theta[0])  # the second file starts where 1 ends
    played, _ = quantise_motion(m, khr1, "hth-csv")
    np.testing.assert_allclose(np.concatenate([a.tau, b.tau]), played.tau, atol=1e-12)


def _text(*rows: str) -> str:
    return "\r\n".join([HEADER, *rows]) + "\r\n"


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", "line 1: empty file"),
        (HEADER + "\r\n", "no pose rows"),
        (_text(ROW0, ROW0[:30]), "line 3: 13 fields, expected 27"),
        (_text(ROW0, ROW0 + ",0"), "line 3: 28 fields"),
        (
            _text(ROW0, ROW0.replace("0,0,4,0", "0,0,4,x")),
            "line 3, field 4 .channel 1.: 'x' is not",
        ),
        (_text(ROW0, ROW0.replace("0,0,4", "0,0,9")), "line 3, field 3 .speed.: 9 is not a speed"),
        (_text(ROW0, ROW0.replace("0,0,4,0,0,0", "0,0,4,0,0,100")), r"field 6 .channel 3.*190°"),
        (_text(ROW0, ROW0.replace("0,0,4,0", "0,0,4,-6")), "channel 1, left_shoulder_pitch"),
        (_text(*[ROW0] * 101), "101 poses; an RCB-1 motion holds at most 100"),
        (_text(ROW0), "one pose only"),
    ],
)
def test_bad_files_give_line_and_field(khr1, tmp_path, text, message):
    p = tmp_path / "bad.csv"
    p.write_text(text, newline="")
    with pytest.raises(FormatError, match=message):
        read_hth_csv(p, khr1)


def test_binary_garbage_and_huge_files_are_refused(khr1, tmp_path):
    (tmp_path / "bin.csv").write_bytes(bytes(range(256)) * 4)
    with pytest.raises(FormatError, match="NUL byte"):
        read_hth_csv(tmp_path / "bin.csv", khr1)
    (tmp_path / "hi.csv").write_bytes(HEADER.encode() + b"\r\n\xe9\xff")
    with pytest.raises(FormatError, match="line 2: byte .* not ascii"):
        read_hth_csv(tmp_path / "hi.csv", khr1)
    (tmp_path / "huge.csv").write_bytes(b"0," * (1 << 20))
    with pytest.raises(FormatError, match="more than a board file can be"):
        read_hth_csv(tmp_path / "huge.csv", khr1)
    with pytest.raises(FormatError, match="not found"):
        read_hth_csv(tmp_path / "none.csv", khr1)


def test_225_on_a_servo_channel_means_home(khr1, tmp_path):
    p = tmp_path / "h.csv"
    p.write_text(_text(ROW0, ROW0.replace("0,0,4,0,0,0", "1,0,4,225,0,0")))
    m = read_hth_csv(p, khr1)
    np.testing.assert_allclose(m.theta[1], khr1.joints.home)


@settings(
    max_examples=150,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(
    rows=st.lists(
        st.lists(st.one_of(st.integers(-300, 300), st.text(max_size=3)), min_size=0, max_size=30),
        max_size=5,
    )
)
def test_fuzzed_rows_either_parse_or_raise_format_error(khr1, rows):
    text = HEADER + "\n" + "\n".join(",".join(str(v) for v in r) for r in rows)
    cmap, prof = channel_map(khr1), load_profile("rcb1")
    try:
        poses = parse_hth_csv(text, cmap, prof, "fuzz")
    except FormatError:
        return
    assert poses.values.shape[1] == 24
    assert set(poses.codes) <= set(range(8))


@settings(
    max_examples=60,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(data=st.binary(max_size=400))
def test_fuzzed_bytes_never_crash_the_reader(khr1, tmp_path_factory, data):
    p = tmp_path_factory.mktemp("fz") / "f.csv"
    p.write_bytes(data)
    try:
        m = read_hth_csv(p, khr1)
    except FormatError:
        return
    assert isinstance(m, Motion)
