"""RCB-1 upload stream: checksums, golden bytes, parse back, bad streams."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from engine.errors import FormatError
from engine.formats.khr1 import quantise_motion
from engine.formats.khr1.rcb1_protocol import (
    checksum,
    frame,
    parse_upload,
    read_rcb1_upload,
    set_motion_pos,
    split_frames,
    write_rcb1_upload,
)
from tests.formats.conftest import GOLDEN, sway_motion, two_pose_motion


def test_checksum_is_the_7_bit_sum():
    assert checksum(bytes([0xF7, 0x00, 0x02, 0x02])) == (0xF7 + 4) & 0x7F == 0x7B
    assert frame(0xFC, 1) == bytes([0xFC, 1, (0xFC + 1) & 0x7F])


def test_writer_reproduces_the_golden_stream(khr1, tmp_path):
    files, _ = write_rcb1_upload(two_pose_motion(khr1, 0.102), khr1, tmp_path / "s.rcb1", slot=2)
    golden = (GOLDEN / "two_pose.rcb1").read_bytes()
    assert files[0].read_bytes() == golden
    frames = split_frames(golden)
    assert [f[0] for f in frames] == [0xF9] * 4 + [0xF7] * 2
    assert [len(f) for f in frames] == [18] * 4 + [5] * 2


def test_golden_stream_reads_as_the_two_pose_motion(khr1):
    up = parse_upload((GOLDEN / "two_pose.rcb1").read_bytes())
    assert up.slot == 2 and up.poses.codes == (4, 3)
    m = read_rcb1_upload(GOLDEN / "two_pose.rcb1", khr1)
    np.testing.assert_allclose(m.theta, two_pose_motion(khr1, 0).theta, atol=1e-12)


@pytest.mark.parametrize("variant", ["khr1", "khr1_21"])
def test_round_trip_and_byte_identical_reexport(request, variant, tmp_path):
    robot = request.getfixturevalue(variant)
    motion = sway_motion(robot, 9, seed=5)
    files, _ = write_rcb1_upload(motion, robot, tmp_path / "a.rcb1", slot=39)
    back = read_rcb1_upload(files[0], robot)
    played, _ = quantise_motion(motion, robot, "rcb1-upload")
    np.testing.assert_allclose(back.theta, played.theta, atol=1e-12)
    np.testing.assert_allclose(back.tau, played.tau, atol=1e-12)
    again, _ = write_rcb1_upload(back, robot, tmp_path / "b.rcb1", slot=39)
    assert again[0].read_bytes() == files[0].read_bytes()


def test_fields_outside_the_board_range_are_refused():
    with pytest.raises(FormatError, match="slot 40 is outside 0…39"):
        set_motion_pos(0, 40, 0, 4, [90] * 12)
    with pytest.raises(FormatError, match="speed 8"):
        set_motion_pos(0, 0, 0, 8, [90] * 12)
    with pytest.raises(FormatError, match="channel value 200"):
        set_motion_pos(0, 0, 0, 4, [200] + [90] * 11)


def test_slot_out_of_range_writes_nothing(khr1, tmp_path):
    with pytest.raises(FormatError, match="slots 0…39"):
        write_rcb1_upload(two_pose_motion(khr1, 0.1), khr1, tmp_path / "x.rcb1", slot=40)
    assert not (tmp_path / "x.rcb1").exists()


def test_bad_streams_name_the_byte():
    golden = (GOLDEN / "two_pose.rcb1").read_bytes()
    with pytest.raises(FormatError, match="byte 72: command 0xf7 truncated"):
        parse_upload(golden[:-8])
    broken = bytearray(golden)
    broken[10] ^= 1
    with pytest.raises(FormatError, match="byte 0: command 0xf9: checksum"):
        parse_upload(bytes(broken))
    with pytest.raises(FormatError, match="byte 0: 0x41 is not an RCB-1 command"):
        parse_upload(b"ABC")
    with pytest.raises(FormatError, match="pose counts"):
        parse_upload(golden[:-5])


@settings(max_examples=150, deadline=None, database=None)
@given(st.binary(max_size=120))
def test_fuzzed_streams_either_parse_or_raise_format_error(data):
    try:
        up = parse_upload(data)
    except FormatError:
        return
    assert up.poses.values.shape[1] == 24
