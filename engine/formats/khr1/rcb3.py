"""HeartToHeart3 ``.RCB`` motion (RCB-3): writer and reader (khr1.md §3b).

An INI-like Shift-JIS text: ``[GraphicalEdit]`` (Type 0 = motion, canvas size, Items, Links,
Start, Name, Port, Ctrl), one ``[ItemN]`` per pose (Name, Width, Height, Left, Top, Color, Type 0 =
POS, ``Prm`` = speed code and 24 channel values, 16384 = servo 90°, 32768 on channels without a
servo) and one ``[LinkN]`` per consecutive pair (Main 0, Origin, Final, empty Point). The angle
scale (units per 90°) is a per-channel setting of the RCB-3 profile. Channels follow the KHR-1's
RCB-1 numbering (khr1.md §1.2; the layout of a KHR-1 fitted with an RCB-3 is not public).
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from engine.errors import FormatError
from engine.fileio import write_atomic_files
from engine.formats.khr1.channels import N_CHANNELS, SERVO_MAX_DEG, SERVO_MIN_DEG, ChannelMap
from engine.formats.khr1.fileio import decode_text, read_guarded
from engine.formats.khr1.ini import IniFile, parse_ini
from engine.formats.khr1.quantise import (
    RCB3_UNUSED,
    BoardPoses,
    QuantiseReport,
    motion_of_poses,
    quantise_motion,
    resolve,
    servo_of_values,
)
from engine.formats.khr1.support import guess_support
from engine.formats.khr1.timing import TimingProfile
from engine.motion import Motion

if TYPE_CHECKING:
    from engine.formats.khr1.aliases import HomeLike, ProfileLike, RobotLike


log = logging.getLogger(__name__)

ENCODING = "cp932"  # Shift-JIS as Windows writes it
UNTITLED = "無題"  # HTH3's name for an unnamed motion
COLUMNS, ITEM_W, ITEM_H = 8, 80, 20
ITEM_TYPES = {0: "POS", 1: "SET", 2: "CMP", 7: "scenario entry"}


def rcb3_text(poses: BoardPoses, name: str) -> str:
    """The .RCB text of board poses (RCB-3 units) for a motion called ``name``."""
    n = poses.values.shape[0]
    name = name or UNTITLED
    if any(ch in name for ch in "\r\n") or len(name) > 64:
        raise FormatError(f"motion name {name[:70]!r}: must be one line of at most 64 characters")
    out = ["[GraphicalEdit]", "Type=0", "Width=854", "Height=480", f"Items={n}"]
    out += [f"Links={n - 1}", "Start=0", f"Name={name}", "Port=16777215", "Ctrl=65535"]
    for i, (row, code) in enumerate(zip(poses.values, poses.codes, strict=True)):
        out += [f"[Item{i}]", f"Name=POS[{i}]", f"Width={ITEM_W}", f"Height={ITEM_H}"]
        out += [f"Left={24 + (i % COLUMNS) * 100}", f"Top={24 + (i // COLUMNS) * 48}"]
        out += ["Color=16777215", "Type=0", "Prm=" + ",".join(str(int(v)) for v in [code, *row])]
    for i in range(n - 1):
        out += [f"[Link{i}]", "Main=0", f"Origin={i}", f"Final={i + 1}", "Point="]
    return "\r\n".join(out) + "\r\n"


def write_rcb3(
    motion: Motion,
    robot: RobotLike,
    path: str | Path,
    home: HomeLike = None,
    profile: ProfileLike = None,
) -> tuple[list[Path], QuantiseReport]:
    """Write ``motion`` as an HTH3 .RCB file at ``path`` (atomically); returns files and report."""
    data, report = rcb3_bytes(motion, robot, home, profile)
    return write_atomic_files({Path(path): data}, FormatError), report


def rcb3_bytes(
    motion: Motion, robot: RobotLike, home: HomeLike = None, profile: ProfileLike = None
) -> tuple[bytes, QuantiseReport]:
    """The .RCB file content of ``motion`` (Shift-JIS bytes), and the report."""
    cmap, prof = resolve(robot, "rcb3", profile, home)
    _, report = quantise_motion(motion, robot, "rcb3", prof, cmap)
    text = rcb3_text(report.poses, motion.name)
    try:
        data = text.encode(ENCODING)
    except UnicodeEncodeError as e:
        raise FormatError(
            f"motion name {motion.name!r}: {text[e.start]!r} cannot be stored in Shift-JIS"
        ) from None
    return data, report


def parse_rcb3(
    text: str, cmap: ChannelMap, prof: TimingProfile, source: str
) -> tuple[BoardPoses, str]:
    """Board poses (RCB-3 units) along the link chain from Start, and the motion name."""
    ini = parse_ini(text, source)
    ge = ini.section("GraphicalEdit")
    kind = ini.integer(ge, "Type")
    if kind != 0:
        raise FormatError(
            f"{source}: line {ge.line_of('Type')}: [GraphicalEdit] Type={kind}; only motions "
            f"(Type=0) can be imported" + (" — this is a scenario" if kind == 7 else "")
        )
    n_items, n_links = ini.integer(ge, "Items", 1, 10000), ini.integer(ge, "Links", 0, 10000)
    start = ini.integer(ge, "Start", -1, n_items - 1)
    if start < 0:
        raise FormatError(f"{source}: line {ge.line_of('Start')}: Start=-1: no start item")
    for i in range(n_items):
        ini.section(f"Item{i}")  # every announced item must be there (truncated files fail here)
    chain = _chain(ini, n_items, n_links, start, source)
    values, codes = [], []
    for i in chain:
        item = ini.section(f"Item{i}")
        kind = ini.integer(item, "Type")
        if kind != 0:
            raise FormatError(
                f"{source}: line {item.line}: [Item{i}] is a "
                f"{ITEM_TYPES.get(kind, f'type {kind}')} block; "
                "only POS blocks (Type=0) can be imported as keyframes"
            )
        prm = ini.integers(item, "Prm", 1 + N_CHANNELS, 0, 65535)
        codes.append(_speed(prm[0], prof, source, item.line_of("Prm"), i))
        values.append(_channels(prm[1:], cmap, prof, source, item.line_of("Prm"), i))
    name = ge.get("Name") or ""
    return BoardPoses("rcb3", np.array(values), tuple(codes)), "" if name == UNTITLED else name


def read_rcb3(
    path: str | Path, robot: RobotLike, home: HomeLike = None, profile: ProfileLike = None
) -> Motion:
    """The motion (order 1, τ from the speed codes by the profile) of the .RCB file at ``path``."""
    path = Path(path)
    cmap, prof = resolve(robot, "rcb3", profile, home)
    text = decode_text(read_guarded(path), path, ENCODING)
    poses, name = parse_rcb3(text, cmap, prof, str(path))
    if poses.values.shape[0] < 2:
        raise FormatError(f"{path}: one POS only; a motion needs at least two")
    theta = cmap.from_servo(servo_of_values(poses.values, cmap, prof))
    support = guess_support(robot, theta) if hasattr(robot, "segment_poses") else None
    support = support or ("left_foot",) * (theta.shape[0] - 1)
    return motion_of_poses(poses, cmap, prof, support, name=name or path.stem)


def _chain(ini: IniFile, n_items: int, n_links: int, start: int, source: str) -> list[int]:
    """Item indices from ``start`` along the normal (Main=0) links."""
    nxt: dict[int, int] = {}
    for k in range(n_links):
        link = ini.section(f"Link{k}")
        origin = ini.integer(link, "Origin", 0, n_items - 1)
        final = ini.integer(link, "Final", 0, n_items - 1)
        if ini.integer(link, "Main", 0, 1) == 0:
            if origin in nxt:
                raise FormatError(f"{source}: line {link.line}: item {origin} has two next items")
            nxt[origin] = final
    chain, seen = [start], {start}
    while chain[-1] in nxt:
        i = nxt[chain[-1]]
        if i in seen:
            raise FormatError(
                f"{source}: the links loop back to [Item{i}]; a looping motion has no end and "
                "cannot be imported as a keyframe list"
            )
        chain.append(i)
        seen.add(i)
    if len(chain) < n_items:
        log.warning("%s: %d item(s) not reachable from Start ignored", source, n_items - len(chain))
    return chain


def _speed(code: int, prof, source: str, line: int, item: int) -> int:
    if code not in prof.codes:
        raise FormatError(
            f"{source}: line {line}: [Item{item}] Prm field 1 (speed): {code} is not a speed "
            f"code of profile {prof.name!r} ({prof.codes[0]}…{prof.codes[-1]})"
        )
    return code


def _channels(values: list[int], cmap, prof, source: str, line: int, item: int) -> list[int]:
    v = np.array(values, dtype=float)
    servo = servo_of_values(v[None, :], cmap, prof)[0]
    out = []
    for c in range(N_CHANNELS):
        if not cmap.used[c]:
            if values[c] < RCB3_UNUSED:  # an angle on a channel this robot has no servo on
                raise FormatError(
                    f"{source}: line {line}: [Item{item}] Prm field {c + 2} (channel {c + 1}): "
                    f"{values[c]} is an angle, but robot {cmap.robot} has no servo on channel "
                    f"{c + 1} (32768 marks an unused channel): the file is for another variant; "
                    "import it for that robot"
                )
            out.append(RCB3_UNUSED)
            continue
        where = f"{source}: line {line}: [Item{item}] Prm field {c + 2} (channel {c + 1}, "
        where += f"{cmap.joint_of_channel(c + 1)})"
        if values[c] == RCB3_UNUSED:
            raise FormatError(
                f"{where}: 32768 marks a channel without a servo; if the file is for the "
                f"17-servo KHR-1, import it for robot khr1"
            )
        if values[c] > RCB3_UNUSED:
            raise FormatError(f"{where}: {values[c]} is a command code, not an angle (< 32768)")
        if not SERVO_MIN_DEG <= servo[c] <= SERVO_MAX_DEG:
            raise FormatError(
                f"{where}: {values[c]} is servo {servo[c]:.1f}°, outside {SERVO_MIN_DEG}…"
                f"{SERVO_MAX_DEG}°"
            )
        out.append(values[c])
    return out
