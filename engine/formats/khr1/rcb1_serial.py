"""Host side of the RCB-1 serial link: upload a motion into a slot, read a slot back (pyserial)."""

from __future__ import annotations

import logging
import time
from typing import Any

import numpy as np
import serial  # pyserial

from engine.errors import FormatError
from engine.formats.khr1 import rcb1_protocol as p
from engine.formats.khr1.channels import CHANNELS_PER_BOARD
from engine.formats.khr1.quantise import BoardPoses

log = logging.getLogger(__name__)

BAUD = 115200  # 8N1 (RN-SER)


class Rcb1Link:
    """An open serial link to the KHR-1's boards; frames are retried like RoadNarrows' host."""

    def __init__(self, port: str, timeout_s: float = 0.25, tries: int = 3) -> None:
        try:
            self.ser = serial.Serial(
                port, BAUD, bytesize=8, parity="N", stopbits=1, timeout=timeout_s
            )
        except (serial.SerialException, OSError) as e:
            raise FormatError(f"{port}: cannot open the serial port: {e}") from None
        self.port, self.tries = port, tries
        try:
            self.ser.dtr = False  # Kondo's cable needs DTR low to pass the board's replies
        except (serial.SerialException, OSError) as e:
            log.debug("%s: DTR not settable (%s); fine for adapters without it", port, e)
        self.ser.reset_input_buffer()

    def close(self) -> None:
        """Close the port."""
        self.ser.close()

    def __enter__(self) -> Rcb1Link:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def request(self, frame: bytes, reply_len: int, what: str) -> bytes:
        """Send ``frame``, return its checked reply of ``reply_len`` bytes (retrying)."""
        for attempt in range(1, self.tries + 1):
            self.ser.write(frame)
            self.ser.flush()
            reply = self.ser.read(reply_len)
            if _reply_ok(frame, reply, reply_len):
                return reply
            log.debug("%s: try %d: reply %s", what, attempt, reply.hex(" "))
            time.sleep(0.01)
            self.ser.reset_input_buffer()
        raise FormatError(
            f"{self.port}: board {frame[1]} did not acknowledge {what} (command 0x{frame[0]:02x}) "
            f"after {self.tries} tries; check the cable, the power and the board ids"
        )


def _reply_ok(frame: bytes, reply: bytes, n: int) -> bool:
    if len(reply) != n or reply[0] != frame[1]:
        return False
    return reply[1] == p.ACK if n == 2 else reply[-1] == p.checksum(reply[:-1])


def upload(port: str, poses: BoardPoses, slot: int, verify: bool = True, **link: Any) -> int:
    """Write ``poses`` into motion ``slot`` of the boards on ``port``; returns the frame count.

    With ``verify`` the slot is read back and compared; a difference raises FormatError.
    """
    frames = p.upload_frames(poses, slot)
    with Rcb1Link(port, **link) as rcb:
        for i, f in enumerate(frames):
            what = f"pose {f[3]} of slot {slot}" if f[0] == p.SET_MOTION_POS else "the pose count"
            rcb.request(f, 2, what)
            log.debug("frame %d/%d acknowledged", i + 1, len(frames))
        if verify:
            back = _read(rcb, slot)
            if back.codes != poses.codes or not np.array_equal(back.values, poses.values):
                raise FormatError(f"{port}: slot {slot} reads back different from what was sent")
    return len(frames)


def read_slot(port: str, slot: int, **link: Any) -> BoardPoses:
    """The poses stored in motion ``slot`` of the boards on ``port``."""
    with Rcb1Link(port, **link) as rcb:
        return _read(rcb, slot)


def _read(rcb: Rcb1Link, slot: int) -> BoardPoses:
    counts = {b: rcb.request(p.get_count(b, slot), 3, "the pose count")[1] for b in p.BOARDS}
    if len(set(counts.values())) != 1:
        raise FormatError(f"{rcb.port}: slot {slot}: the boards hold different counts {counts}")
    n = counts[p.BOARDS[0]]
    values, codes = np.zeros((n, CHANNELS_PER_BOARD * len(p.BOARDS)), dtype=int), []
    for pos in range(n):
        speeds = set()
        for b, board in enumerate(p.BOARDS):
            r = rcb.request(p.get_motion_pos(board, slot, pos), 15, f"pose {pos} of slot {slot}")
            speeds.add(r[1])
            values[pos, b * CHANNELS_PER_BOARD : (b + 1) * CHANNELS_PER_BOARD] = list(r[2:14])
        if len(speeds) != 1:
            raise FormatError(f"{rcb.port}: slot {slot} pose {pos}: boards disagree on the speed")
        codes.append(speeds.pop())
    return BoardPoses("rcb1", values, tuple(codes))
