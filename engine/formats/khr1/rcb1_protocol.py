"""RCB-1 serial protocol (KHR-1): frames, checksums and the motion-upload stream (khr1.md §3).

A frame is the command bytes followed by one checksum byte, (sum of the preceding bytes) & 0x7F.
Uploading a motion into slot m: for each pose p, ``F9 id m p speed c1…c12 sum`` to board 0 and to
board 1, then ``F7 id m count sum`` to both. A board answers ``[id, 0x06]`` (ACK) or, for a read,
``[id, data…, sum]``. Command bytes are ≥ 0xE8 and never occur in a frame's data (ids ≤ 31,
slots ≤ 39, positions ≤ 99, speeds ≤ 7, channel values ≤ 0xE2, trims ≤ 39), so a stream can be
split into frames by its command bytes.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from engine.errors import FormatError
from engine.fileio import write_atomic_files
from engine.formats.khr1.channels import CHANNELS_PER_BOARD, N_CHANNELS
from engine.formats.khr1.fileio import read_guarded
from engine.formats.khr1.quantise import (
    BoardPoses,
    QuantiseReport,
    motion_of_poses,
    quantise_motion,
    resolve,
)
from engine.formats.khr1.support import guess_support
from engine.motion import Motion

if TYPE_CHECKING:
    from engine.formats.khr1.aliases import HomeLike, ProfileLike, RobotLike


ACK = 0x06
BOARDS = (0, 1)  # the KHR-1's two RCB-1s
N_SLOTS, MAX_POSES, MAX_BOARD_ID, MAX_SPEED = 40, 100, 31, 7
SPECIAL_MIN, SPECIAL_MAX = 0xDD, 0xE2  # red-servo special positions; 0xE1 = 225 (unused)

SET_ID, GET_ID, SET_POS, GET_POS, SET_HOME, GET_HOME = 0xFF, 0xFE, 0xFD, 0xFC, 0xFB, 0xFA
SET_MOTION_POS, GET_MOTION_POS, SET_COUNT, GET_COUNT = 0xF9, 0xF8, 0xF7, 0xF6
SET_SW, GET_SW, PLAY_MOTION, SET_TRIM, GET_TRIM = 0xF1, 0xF0, 0xEF, 0xE9, 0xE8

# Request length including the checksum (RN-CMD RCB1CmdInfo), and reply length.
REQUEST_LEN = {
    SET_ID: 4, GET_ID: 2, SET_POS: 16, GET_POS: 3, SET_HOME: 3, GET_HOME: 3,
    SET_MOTION_POS: 18, GET_MOTION_POS: 5, SET_COUNT: 5, GET_COUNT: 4,
    SET_SW: 4, GET_SW: 3, PLAY_MOTION: 4, SET_TRIM: 15, GET_TRIM: 3,
}  # fmt: skip
REPLY_LEN = {GET_POS: 14, GET_HOME: 14, GET_MOTION_POS: 15, GET_COUNT: 3, GET_SW: 3, GET_TRIM: 14}


def checksum(data: bytes) -> int:
    """The RCB-1 7-bit checksum: sum of ``data`` & 0x7F."""
    return sum(data) & 0x7F


def frame(*values: int) -> bytes:
    """A frame of ``values`` (each 0…255) with its checksum appended."""
    body = bytes(values)
    return body + bytes([checksum(body)])


def set_motion_pos(board: int, slot: int, pos: int, speed: int, channels: Sequence[float]) -> bytes:
    """0xF9: store pose ``pos`` of motion ``slot`` on ``board``: speed and 12 values [deg]."""
    ch = [int(v) for v in channels]
    if len(ch) != CHANNELS_PER_BOARD:
        raise FormatError(f"0xF9 needs {CHANNELS_PER_BOARD} channel values, got {len(ch)}")
    check_fields(board=board, slot=slot, pos=pos, speed=speed, channels=ch)
    return frame(SET_MOTION_POS, board, slot, pos, speed, *ch)


def set_count(board: int, slot: int, count: int) -> bytes:
    """0xF7: set the pose count of motion ``slot`` on ``board``."""
    check_fields(board=board, slot=slot, count=count)
    return frame(SET_COUNT, board, slot, count)


def get_motion_pos(board: int, slot: int, pos: int) -> bytes:
    """0xF8: read pose ``pos`` of motion ``slot`` from ``board``."""
    check_fields(board=board, slot=slot, pos=pos)
    return frame(GET_MOTION_POS, board, slot, pos)


def get_count(board: int, slot: int) -> bytes:
    """0xF6: read the pose count of motion ``slot`` from ``board``."""
    check_fields(board=board, slot=slot)
    return frame(GET_COUNT, board, slot)


def check_fields(**f: Any) -> None:
    """Raise FormatError naming the first field outside the board's range."""
    limits = {"board": MAX_BOARD_ID, "slot": N_SLOTS - 1, "pos": MAX_POSES - 1}
    limits |= {"speed": MAX_SPEED, "count": MAX_POSES}
    for key, hi in limits.items():
        if key in f and not 0 <= f[key] <= hi:
            raise FormatError(f"RCB-1 {key} {f[key]} is outside 0…{hi}")
    for i, v in enumerate(f.get("channels", ())):
        if not (0 <= v <= 180 or SPECIAL_MIN <= v <= SPECIAL_MAX):
            raise FormatError(f"RCB-1 channel value {v} (slot {i + 1}) is not 0…180 or 0xDD…0xE2")


def upload_frames(poses: BoardPoses, slot: int, boards: Sequence[int] = BOARDS) -> list[bytes]:
    """The frames that write ``poses`` (≤ 100) into motion ``slot`` of both boards."""
    n = poses.values.shape[0]
    if n > MAX_POSES:
        raise FormatError(f"{n} poses: an RCB-1 motion slot holds at most {MAX_POSES}")
    if not 0 <= slot < N_SLOTS:
        raise FormatError(f"slot {slot}: the RCB-1 has motion slots 0…{N_SLOTS - 1}")
    out = []
    for p, (row, code) in enumerate(zip(poses.values, poses.codes, strict=True)):
        for b, board in enumerate(boards):
            ch = row[b * CHANNELS_PER_BOARD : (b + 1) * CHANNELS_PER_BOARD]
            out.append(set_motion_pos(board, slot, p, code, ch))
    out += [set_count(board, slot, n) for board in boards]
    return out


def split_frames(data: bytes, source: str = "stream") -> list[bytes]:
    """The frames of a byte stream; a bad length, command or checksum raises FormatError."""
    out, i = [], 0
    while i < len(data):
        cmd = data[i]
        n = REQUEST_LEN.get(cmd)
        if n is None:
            raise FormatError(f"{source}: byte {i}: 0x{cmd:02x} is not an RCB-1 command")
        f = data[i : i + n]
        if len(f) < n:
            raise FormatError(f"{source}: byte {i}: command 0x{cmd:02x} truncated ({len(f)}/{n})")
        if f[-1] != checksum(f[:-1]):
            raise FormatError(
                f"{source}: byte {i}: command 0x{cmd:02x}: checksum 0x{f[-1]:02x}, "
                f"expected 0x{checksum(f[:-1]):02x}"
            )
        out.append(bytes(f))
        i += n
    return out


@dataclass(frozen=True)
class Upload:
    """An upload stream read back: the slot and the board poses."""

    slot: int
    poses: BoardPoses


def parse_upload(data: bytes, source: str = "stream") -> Upload:
    """The slot and poses an upload stream writes (F9 per pose per board, F7 per board)."""
    rows: dict[int, dict[int, tuple[int, bytes]]] = {}
    counts, slots = {}, set()
    for f in split_frames(data, source):
        if f[0] == SET_MOTION_POS:
            board, slot, pos, speed = f[1], f[2], f[3], f[4]
            check_fields(board=board, slot=slot, pos=pos, speed=speed, channels=list(f[5:17]))
            rows.setdefault(pos, {})[board] = (speed, f[5:17])
        elif f[0] == SET_COUNT:
            board, slot = f[1], f[2]
            check_fields(board=board, slot=slot, count=f[3])
            counts[board] = f[3]
        else:
            raise FormatError(f"{source}: command 0x{f[0]:02x} does not belong in an upload")
        slots.add(slot)
    if len(slots) != 1:
        raise FormatError(f"{source}: the stream writes slots {sorted(slots)}, expected one")
    if set(counts) != set(BOARDS) or set(counts.values()) != {len(rows)}:
        raise FormatError(f"{source}: pose counts {counts} do not match {len(rows)} poses")
    values, codes = [], []
    for p in range(len(rows)):
        if set(rows.get(p, {})) != set(BOARDS):
            raise FormatError(f"{source}: pose {p} is not written to both boards {BOARDS}")
        (s0, c0), (s1, c1) = rows[p][0], rows[p][1]
        if s0 != s1:
            raise FormatError(f"{source}: pose {p}: speed {s0} on board 0 but {s1} on board 1")
        values.append(list(c0) + list(c1))
        codes.append(s0)
    return Upload(slots.pop(), BoardPoses("rcb1", np.array(values), tuple(codes)))


def write_rcb1_upload(
    motion: Motion,
    robot: RobotLike,
    path: str | Path,
    slot: int = 0,
    home: HomeLike = None,
    profile: ProfileLike = None,
) -> tuple[list[Path], QuantiseReport]:
    """Write the upload byte stream of ``motion`` into ``slot`` at ``path`` (atomically)."""
    data, report = rcb1_upload_bytes(motion, robot, slot, home, profile)
    return write_atomic_files({Path(path): data}, FormatError), report


def rcb1_upload_bytes(
    motion: Motion,
    robot: RobotLike,
    slot: int = 0,
    home: HomeLike = None,
    profile: ProfileLike = None,
) -> tuple[bytes, QuantiseReport]:
    """The upload byte stream of ``motion`` into ``slot``, and the report."""
    cmap, prof = resolve(robot, "rcb1-upload", profile, home)
    _, report = quantise_motion(motion, robot, "rcb1-upload", prof, cmap)
    return b"".join(upload_frames(report.poses, slot)), report


def read_rcb1_upload(
    path: str | Path, robot: RobotLike, home: HomeLike = None, profile: ProfileLike = None
) -> Motion:
    """The motion an upload byte stream at ``path`` writes (τ from the speeds by the profile)."""
    cmap, prof = resolve(robot, "rcb1-upload", profile, home)
    up = parse_upload(read_guarded(path), str(path))
    if up.poses.values.shape[0] < 2:
        raise FormatError(f"{path}: one pose only; a motion needs at least two")
    if up.poses.values.shape[1] != N_CHANNELS:
        raise FormatError(f"{path}: expected {N_CHANNELS} channels per pose")
    bad = cmap.used & (up.poses.values > 180)
    if bad.any():
        p, c = np.argwhere(bad)[0]
        raise FormatError(
            f"{path}: pose {p}, channel {c + 1} ({cmap.joint_of_channel(c + 1)}): special "
            f"position 0x{up.poses.values[p, c]:02x} on a servo channel cannot be imported"
        )
    theta = cmap.from_servo(np.where(cmap.used, up.poses.values, np.nan))
    support = guess_support(robot, theta) if hasattr(robot, "segment_poses") else None
    support = support or ("left_foot",) * (theta.shape[0] - 1)
    return motion_of_poses(up.poses, cmap, prof, support, name=Path(path).stem)
