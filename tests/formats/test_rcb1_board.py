"""Upload to a simulated RCB-1 chain on a pseudo-terminal: acknowledged, read back identical."""

from __future__ import annotations

import numpy as np
import pytest
import serial

from engine.errors import FormatError
from engine.formats.khr1 import BoardPoses, quantise_motion
from engine.formats.khr1 import rcb1_protocol as p
from engine.formats.khr1.rcb1_serial import read_slot, upload
from tests.formats.conftest import sway_motion
from tests.formats.rcb1_board import PtyBoard, Rcb1Chain


def test_upload_stream_reads_back_identical_from_the_board(khr1_21):
    _, report = quantise_motion(sway_motion(khr1_21, 12, seed=6), khr1_21, "rcb1-upload")
    with PtyBoard() as board:
        n = upload(board.port, report.poses, slot=7)
        back = read_slot(board.port, 7)
        assert board.chain.rejected == 0
    assert n == 2 * report.poses.values.shape[0] + 2
    assert back.codes == report.poses.codes
    np.testing.assert_array_equal(back.values, report.poses.values)


def test_board_acknowledges_good_frames_and_is_silent_on_bad_ones():
    chain = Rcb1Chain()
    good = p.set_motion_pos(1, 3, 0, 5, [90] * 12)
    assert chain.feed(good) == bytes([1, p.ACK])
    bad = bytearray(good)
    bad[-1] ^= 1
    assert chain.feed(bytes(bad)) == b"" and chain.rejected == 1
    assert chain.feed(p.frame(0xF9, 1, 40, 0, 5, *[90] * 12)) == b""  # slot 40 does not exist
    assert chain.feed(p.frame(0xF9, 5, 0, 0, 5, *[90] * 12)) == b""  # no board 5 on the chain
    assert chain.feed(b"\x11\x22" + p.get_count(1, 3)[:2]) == b""  # garbage, half a frame
    assert chain.feed(p.get_count(1, 3)) == bytes([1, 0, 1])  # no count set yet: 0
    reply = chain.feed(p.get_motion_pos(1, 3, 0))
    assert list(reply) == [1, 5, *[90] * 12, p.checksum(bytes([1, 5, *[90] * 12]))]


def test_a_board_that_never_answers_gives_a_clear_error():
    chain = Rcb1Chain(board_ids=(0,))  # board 1 missing: its frames go unanswered
    poses = BoardPoses("rcb1", np.full((2, 24), 90), (4, 4))
    with PtyBoard(chain) as board, pytest.raises(FormatError, match="board 1 did not acknowledge"):
        upload(board.port, poses, slot=0, timeout_s=0.05, tries=2)


def test_bad_port_is_a_clear_error(tmp_path):
    with pytest.raises(FormatError, match="cannot open the serial port"):
        upload(str(tmp_path / "ttyNONE"), BoardPoses("rcb1", np.full((2, 24), 90), (4, 4)), 0)


def test_the_pty_is_a_real_serial_port():
    with PtyBoard() as board, serial.Serial(board.port, 115200, timeout=0.5) as s:
        s.write(p.frame(p.GET_HOME, 0))
        assert s.read(14)[0] == 0
