"""Studio documents: parse uploads defensively, dump downloads, autosave atomically."""

from __future__ import annotations

import json
import logging
import threading
from pathlib import Path

import numpy as np

from engine.errors import FormatError, MotionError, StudioError
from engine.fileio import write_atomic
from engine.formats import strict_json
from engine.formats.document import document_from_dict, document_to_dict
from engine.formats.native import motion_to_dict
from engine.motion import Motion, validate_motion
from engine.program import MotionDocument
from engine.robot import Robot

log = logging.getLogger(__name__)

MAX_UPLOAD_BYTES = 2_000_000  # a 21-joint motion of 1000 keyframes is ≈ 0.5 MB of JSON
AUTOSAVE_PERIOD_S = 0.5


def parse(data: bytes, robot: Robot, name: str = "upload") -> Motion:
    """The drawn Motion of ``robot`` from native JSON bytes, or FormatError saying what is wrong."""
    return parse_document(data, robot, name).drawn


def parse_document(data: bytes, robot: Robot, name: str = "upload") -> MotionDocument:
    """The document (drawn motion and board program, native v1 or v2) of ``robot`` from JSON
    bytes, or FormatError saying what is wrong."""
    if len(data) > MAX_UPLOAD_BYTES:
        raise FormatError(
            f"{name}: {len(data)} bytes is larger than the {MAX_UPLOAD_BYTES} allowed"
        )
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise FormatError(f"{name}: not UTF-8 text ({e.reason} at byte {e.start})") from e
    # duplicate keys, huge numbers, deep nesting, lone surrogates: refused before parsing
    obj = strict_json.loads(text, name)  # (NaN/Infinity: refused by check_for_robot)
    if not isinstance(obj, dict):
        raise FormatError(f"{name}: a motion document is a JSON object, got {type(obj).__name__}")
    try:
        doc = document_from_dict(obj, robot, name)
    except StudioError as e:
        raise FormatError(str(e)) from e
    except (KeyError, TypeError, ValueError, OverflowError, RecursionError) as e:
        text = str(e)[:200]
        raise FormatError(f"{name}: not a motion document ({type(e).__name__}: {text})") from None
    try:
        check_for_robot(doc.drawn, robot)
        if doc.program is not None:
            check_for_robot(doc.program.motion, robot)
    except MotionError as e:
        raise FormatError(f"{name}: {e}") from e
    return doc


def read(path: Path, robot: Robot) -> MotionDocument:
    """The document in file ``path``; its size is checked before it is read (FormatError)."""
    size = path.stat().st_size
    if size > MAX_UPLOAD_BYTES:
        raise FormatError(f"{path}: {size} bytes is larger than the {MAX_UPLOAD_BYTES} allowed")
    return parse_document(path.read_bytes(), robot, str(path))


def check_for_robot(motion: Motion, robot: Robot) -> Motion:
    """``motion`` if it fits ``robot`` (joints, finite, limits, supports, and the engine's budgets:
    τ, duration, keyframe count, engine/budgets.py), else MotionError."""
    if tuple(motion.joints) != robot.joints.names:
        raise MotionError(
            f"motion joints {list(motion.joints)} differ from "
            f"{robot.name}'s {list(robot.joints.names)}"
        )
    bad = np.argwhere(~np.isfinite(motion.theta))
    if bad.size:  # say where, as the CLI's file reader does
        k, j = (int(v) for v in bad[0])
        raise MotionError(
            f"keyframe {k}, joint {motion.joints[j]}: {motion.theta[k, j]} is not finite"
        )
    bad = np.flatnonzero(~np.isfinite(motion.tau))
    if bad.size:
        k = int(bad[0]) + 1
        raise MotionError(f"keyframe {k}: tau {motion.tau[k - 1]} is not finite")
    if motion.n_phases < 1 or np.any(motion.tau <= 0):
        raise MotionError(f"a motion needs ≥ 1 phase with every τ > 0 s, got τ = {motion.tau}")
    lo, hi = robot.joints.lower - 1e-6, robot.joints.upper + 1e-6
    bad = np.argwhere((motion.theta < lo) | (motion.theta > hi))
    if bad.size:
        k, j = (int(v) for v in bad[0])
        raise MotionError(
            f"keyframe {k}: {motion.joints[j]} = {np.degrees(motion.theta[k, j]):.1f}° is outside "
            f"its limits [{np.degrees(lo[j]):.0f}°, {np.degrees(hi[j]):.0f}°]"
        )
    unknown = sorted(set(motion.support) - set(robot.segment_names))
    if unknown:
        raise MotionError(f"unknown support segments {unknown}; segments: {robot.segment_names}")
    validate_motion(motion, robot)
    return motion


def dump(doc: Motion | MotionDocument) -> bytes:
    """Native JSON bytes of a motion or a document with its program (what `save` downloads,
    autosave writes and `open` reads back)."""
    data = motion_to_dict(doc) if isinstance(doc, Motion) else document_to_dict(doc)
    return json.dumps(data, indent=1, allow_nan=False).encode("utf-8")


def new_motion(robot: Robot) -> Motion:
    """A fresh document: the home pose twice, one 0.5 s phase on the left foot."""
    home = np.array(robot.joints.home)
    return Motion(robot.name, robot.joints.names, np.stack([home, home]), [0.5], ("left_foot",))


class Autosaver:
    """Writes the latest document to ``path`` at most every AUTOSAVE_PERIOD_S (own thread)."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self._pending: Motion | MotionDocument | None = None
        self._cond = threading.Condition()
        self._thread = threading.Thread(target=self._run, name="autosave", daemon=True)
        self._thread.start()

    def request(self, motion: Motion | MotionDocument) -> None:
        """Schedule ``motion`` (a motion or a document) to be written (the latest request wins)."""
        with self._cond:
            self._pending = motion
            self._cond.notify()

    def flush(self) -> None:
        """Write any pending motion now (from the calling thread)."""
        with self._cond:
            motion, self._pending = self._pending, None
        if motion is not None:
            self._write(motion)

    def _run(self) -> None:
        while True:
            with self._cond:
                while self._pending is None:
                    self._cond.wait()
            self._cond_wait(AUTOSAVE_PERIOD_S)
            self.flush()

    def _cond_wait(self, seconds: float) -> None:
        threading.Event().wait(seconds)

    def _write(self, motion: Motion | MotionDocument) -> None:
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            write_atomic(self.path, dump(motion), StudioError)
        except (OSError, StudioError) as e:  # the studio keeps running; the user sees it in the log
            log.error("autosave to %s failed: %s", self.path, e)


def load_autosave(path: Path, robot: Robot) -> MotionDocument | None:
    """The autosaved document at ``path`` if it exists and is valid, else None (logged)."""
    if not path.is_file():
        return None
    try:
        return read(path, robot)
    except (FormatError, MotionError, OSError) as e:
        log.warning("ignoring autosave %s: %s", path, e)
        return None
