"""Heart-To-Heart CSV (KHR-1 / RCB-1): writer and reader (khr1.md §3).

Line 1 is a header (readers skip it). Every further line is one pose::

    index,0,speed,rel1,…,rel24

``index`` and the second field are not interpreted (their meaning in HTH is unknown; the writer
puts the pose number and 0), ``speed`` is the RCB-1 level 0–7 and ``rel_c`` the servo position of
channel c relative to the board's home pose (absolute = home + rel), 225 on channels without a
servo. An RCB-1 motion holds at most 100 poses; longer motions are refused or split into files
that each start where the last one ended. Lines end in CRLF, as on Windows.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from engine.errors import FormatError
from engine.fileio import write_atomic_files
from engine.formats.khr1.channels import N_CHANNELS, SERVO_MAX_DEG, SERVO_MIN_DEG, ChannelMap
from engine.formats.khr1.fileio import board_int, decode_text, read_guarded
from engine.formats.khr1.quantise import (
    RCB1_UNUSED,
    BoardPoses,
    QuantiseReport,
    motion_of_poses,
    quantise_motion,
    resolve,
)
from engine.formats.khr1.support import guess_support
from engine.formats.khr1.timing import TimingProfile
from engine.motion import Motion

if TYPE_CHECKING:
    from engine.formats.khr1.aliases import HomeLike, ProfileLike, RobotLike


log = logging.getLogger(__name__)

MAX_POSES = 100  # RCB-1 positions per motion (RN-CMD RCB1NumOfMotionPos)
N_FIELDS = 3 + N_CHANNELS
HEADER = "No,Flag,Speed," + ",".join(f"CH{c}" for c in range(1, N_CHANNELS + 1))


def hth_csv_text(poses: BoardPoses, cmap: ChannelMap) -> str:
    """The CSV text of board poses (≤ 100, absolute degrees), written relative to the home."""
    if poses.values.shape[0] > MAX_POSES:
        raise FormatError(
            f"{poses.values.shape[0]} poses: an RCB-1 motion holds at most {MAX_POSES}"
        )
    home = np.array(cmap.home_servo_deg)
    lines = [HEADER]
    for i, (row, code) in enumerate(zip(poses.values, poses.codes, strict=True)):
        rel = [
            str(int(v - home[c])) if cmap.used[c] else str(RCB1_UNUSED) for c, v in enumerate(row)
        ]
        lines.append(",".join([str(i), "0", str(code), *rel]))
    return "\r\n".join(lines) + "\r\n"


def split_poses(poses: BoardPoses, max_poses: int = MAX_POSES) -> list[BoardPoses]:
    """Chunks of ≤ ``max_poses`` poses; each later one starts with the previous one's last pose."""
    n = poses.values.shape[0]
    if n <= max_poses:
        return [poses]
    out, start = [], 0
    while start < n - 1:
        stop = min(start + max_poses, n)
        out.append(BoardPoses(poses.board, poses.values[start:stop], poses.codes[start:stop]))
        start = stop - 1
    return out


def write_hth_csv(
    motion: Motion,
    robot: RobotLike,
    path: str | Path,
    home: HomeLike = None,
    profile: ProfileLike = None,
    split: bool = False,
) -> tuple[list[Path], QuantiseReport]:
    """Write ``motion`` as HTH CSV at ``path`` (atomically); returns the files and the report.

    More than 100 poses raise FormatError unless ``split``: then ``stem_1.csv``, ``stem_2.csv``…
    """
    targets, report = hth_csv_files(motion, robot, path, home, profile, split)
    return write_atomic_files(targets, FormatError), report


def hth_csv_files(
    motion: Motion,
    robot: RobotLike,
    path: str | Path,
    home: HomeLike = None,
    profile: ProfileLike = None,
    split: bool = False,
) -> tuple[dict[Path, bytes], QuantiseReport]:
    """The HTH CSV file(s) of ``motion`` named after ``path`` (path → bytes) and the report."""
    path = Path(path)
    cmap, prof = resolve(robot, "hth-csv", profile, home)
    _, report = quantise_motion(motion, robot, "hth-csv", prof, cmap)
    chunks = split_poses(report.poses)
    if len(chunks) > 1 and not split:
        raise FormatError(
            f"{motion.name or 'motion'}: {report.poses.values.shape[0]} poses, but an RCB-1 motion "
            f"holds at most {MAX_POSES}; shorten it or split it into {len(chunks)} files (--split)"
        )
    if len(chunks) == 1:
        targets = {path: hth_csv_text(chunks[0], cmap).encode("ascii")}
    else:
        targets = {
            path.with_name(f"{path.stem}_{i + 1}{path.suffix}"): hth_csv_text(c, cmap).encode(
                "ascii"
            )
            for i, c in enumerate(chunks)
        }
    return targets, report


def parse_hth_csv(text: str, cmap: ChannelMap, prof: TimingProfile, source: str) -> BoardPoses:
    """Board poses (absolute degrees) of CSV ``text``; errors name the line and field."""
    lines = text.splitlines()
    if not lines or not lines[0].strip():
        raise FormatError(f"{source}: line 1: empty file, expected a header line and pose rows")
    rows = [(n, ln) for n, ln in enumerate(lines[1:], start=2) if ln.strip()]
    if not rows:
        raise FormatError(f"{source}: no pose rows after the header line")
    if len(rows) > MAX_POSES:
        raise FormatError(
            f"{source}: {len(rows)} poses; an RCB-1 motion holds at most {MAX_POSES} (line "
            f"{rows[MAX_POSES][0]} is pose {MAX_POSES + 1})"
        )
    home = np.array(cmap.home_servo_deg)
    values, codes = [], []
    for n, line in rows:
        fields = [f.strip() for f in line.split(",")]
        if len(fields) != N_FIELDS:
            raise FormatError(
                f"{source}: line {n}: {len(fields)} fields, expected {N_FIELDS} "
                f"(two leading fields, the speed, {N_CHANNELS} channels)"
            )
        speed = _int(fields[2], source, n, 3, "speed")
        if speed not in prof.codes:
            raise FormatError(
                f"{source}: line {n}, field 3 (speed): {speed} is not a speed level of profile "
                f"{prof.name!r} ({prof.codes[0]}…{prof.codes[-1]})"
            )
        row = []
        for c in range(N_CHANNELS):
            rel = _int(fields[3 + c], source, n, 4 + c, f"channel {c + 1}")
            row.append(_absolute(rel, c, home, cmap, source, n))
        values.append(row)
        codes.append(speed)
    return BoardPoses("rcb1", np.array(values), tuple(codes))


def read_hth_csv(
    path: str | Path, robot: RobotLike, home: HomeLike = None, profile: ProfileLike = None
) -> Motion:
    """The motion (order 1, τ from the speed levels by the profile) of the HTH CSV at ``path``."""
    path = Path(path)
    cmap, prof = resolve(robot, "hth-csv", profile, home)
    text = decode_text(read_guarded(path), path, "ascii")
    poses = parse_hth_csv(text, cmap, prof, str(path))
    if poses.values.shape[0] < 2:
        raise FormatError(f"{path}: one pose only; a motion needs at least two")
    theta = cmap.from_servo(np.where(cmap.used, poses.values, np.nan))
    support = guess_support(robot, theta) if hasattr(robot, "segment_poses") else None
    support = support or ("left_foot",) * (theta.shape[0] - 1)
    return motion_of_poses(poses, cmap, prof, support, name=path.stem)


def _int(field: str, source: str, line: int, col: int, what: str) -> int:
    v = board_int(field)
    if v is None:
        raise FormatError(
            f"{source}: line {line}, field {col} ({what}): {field[:20]!r} is not an integer"
        )
    return v


def _absolute(rel: int, c: int, home: np.ndarray, cmap: ChannelMap, source: str, line: int) -> int:
    if not cmap.used[c]:
        if rel != RCB1_UNUSED:  # a position on a channel this robot has no servo on
            raise FormatError(
                f"{source}: line {line}, field {4 + c} (channel {c + 1}): {rel} is a position, "
                f"but robot {cmap.robot} has no servo on channel {c + 1} (225 marks an unused "
                f"channel): the file is for another variant; import it for that robot"
            )
        return RCB1_UNUSED
    if rel == RCB1_UNUSED:
        return int(home[c])  # HTH: 225 on a channel means "at home"
    v = int(home[c]) + rel
    if not SERVO_MIN_DEG <= v <= SERVO_MAX_DEG:
        raise FormatError(
            f"{source}: line {line}, field {4 + c} (channel {c + 1}, "
            f"{cmap.joint_of_channel(c + 1)}): {rel:+d} from home {home[c]:g}° gives {v}°, "
            f"outside the servo's "
            f"{SERVO_MIN_DEG}…{SERVO_MAX_DEG}°"
        )
    return v
