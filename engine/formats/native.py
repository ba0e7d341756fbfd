"""The native motion file: versioned, human-readable JSON (docs/motion-format.md).

::

    {"format": "gaitstudio-motion", "version": 2, "robot": "khr1-21", "name": "step",
     "interpolation_order": 1, "units": {"angles": "deg", "tau": "s"},
     "joints": ["head_yaw", ...],
     "keyframes": [{"angles": {"head_yaw": 0.0, ...}},
                   {"tau": 0.4, "support": "left_foot", "angles": {...}}, ...],
     "meta": {}}

Keyframe 0 is the start pose (no tau, no support); keyframe k ≥ 1 ends phase k after ``tau``
seconds with segment ``support`` unyielding. Angles are degrees keyed by joint name. Saving is
atomic (``engine.fileio``): a failed save leaves the old file as it was.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from engine.budgets import check_keyframe_count, is_finite, limits_of
from engine.errors import FormatError, ModelError, MotionError
from engine.fileio import write_atomic
from engine.formats import strict_json
from engine.motion import LINEAR, Motion, validate_motion
from engine.robot.registry import shipped_names

if TYPE_CHECKING:
    from engine.robot import Robot

log = logging.getLogger(__name__)

FORMAT = "gaitstudio-motion"
VERSION = 2  # 2: an optional board program beside the drawn motion (engine/formats/document.py)
UNITS = {"angles": "deg", "tau": "s"}
SCHEMA_PATH = Path(__file__).with_name("motion.schema.json")
MAX_FILE_BYTES = 8 << 20  # 8 MiB: a 1,000-keyframe motion of 21 joints is about 1 MiB
ANGLE_DECIMALS = 10  # degrees are written rounded to 1e-10° (≈ 2e-12 rad)

_TOP_REQUIRED = ("format", "version", "robot", "joints", "keyframes")
_TOP_OPTIONAL = ("name", "interpolation_order", "units", "meta", "program")


def motion_schema() -> dict:
    """The JSON Schema (draft 2020-12) of the native format, as a dict."""
    return json.loads(SCHEMA_PATH.read_text(encoding="utf-8"))


def motion_to_dict(motion: Motion) -> dict[str, Any]:
    """The native-format document of ``motion`` (angles in degrees, tau in seconds)."""
    deg = np.round(np.degrees(motion.theta), ANGLE_DECIMALS) + 0.0  # + 0.0 turns −0.0 into 0.0
    keyframes: list[dict[str, Any]] = []
    for k, row in enumerate(deg):
        key: dict[str, Any] = {}
        if k > 0:
            key["tau"] = float(motion.tau[k - 1])
            key["support"] = motion.support[k - 1]
        key["angles"] = {j: float(a) for j, a in zip(motion.joints, row, strict=True)}
        keyframes.append(key)
    return {
        "format": FORMAT,
        "version": VERSION,
        "robot": motion.robot,
        "name": motion.name,
        "interpolation_order": motion.order,
        "units": dict(UNITS),
        "joints": list(motion.joints),
        "keyframes": keyframes,
        "meta": dict(motion.meta),
    }


def motion_from_dict(data: Any, robot: Robot | None = None, source: str = "<motion>") -> Motion:
    """Parse and validate a native-format document; errors start with ``source`` (a file name).

    The robot is loaded by the document's name unless given. Columns follow the robot's joint
    order whatever the order of the document's ``joints`` list. A version 2 document's board
    program is not read here (``engine.formats.document.document_from_dict`` reads it).

    Raises:
        FormatError: malformed document, future version, unknown robot.
        MotionError: valid document, invalid motion for the robot (angle limits, τ, support, …).
    """
    header = _parse_header(data, source)
    robot = _robot_for(header["robot"], robot, source)
    names = tuple(robot.joints.names)
    file_joints = header["joints"]
    if set(file_joints) != set(names):
        missing = [j for j in names if j not in file_joints]
        unknown = [j for j in file_joints if j not in names]
        raise MotionError(
            f"{source}: joints: robot {robot.name} needs {list(names)}; "
            f"missing {missing}, unknown {unknown}"
        )
    if isinstance(data["keyframes"], list):  # counted before any is parsed (engine/budgets.py)
        check_keyframe_count(len(data["keyframes"]), limits_of(robot), source)
    strict_json.check_text(data, source)  # lone surrogates, from any caller
    theta, tau, support = _parse_keyframes(data["keyframes"], names, source)
    motion = Motion(
        robot=header["robot"],
        joints=names,
        theta=np.radians(theta),
        tau=tau,
        support=support,
        order=header["interpolation_order"],
        name=header["name"],
        meta=header["meta"],
    )
    try:
        validate_motion(motion, robot)
    except MotionError as e:
        raise MotionError(f"{source}: {e}") from e
    return motion


def load_motion(path: str | Path, robot: Robot | None = None) -> Motion:
    """Read a native motion file; the robot is loaded by its name unless given."""
    return motion_from_dict(read_motion_document(path), robot, source=str(path))


def read_motion_document(path: str | Path) -> Any:
    """The JSON document of a motion file, read strictly (size, duplicates, numbers, depth)."""
    path = Path(path)
    try:
        with path.open("rb") as f:
            raw = f.read(MAX_FILE_BYTES + 1)
        if len(raw) > MAX_FILE_BYTES:
            raise FormatError(f"{path}: larger than a motion file may be ({MAX_FILE_BYTES} bytes)")
        text = raw.decode("utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise FormatError(f"{path}: cannot read motion file: {e}") from e
    return strict_json.loads(text, str(path))  # duplicate keys, huge numbers, depth, surrogates


def save_motion(motion: Motion, path: str | Path, robot: Robot | None = None) -> None:
    """Validate ``motion`` and write it atomically to ``path`` (a failure keeps the old file)."""
    path = Path(path)
    robot = _robot_for(motion.robot, robot, str(path))
    try:
        validate_motion(motion, robot)
    except MotionError as e:
        raise MotionError(f"{path}: not saved: {e}") from e
    try:
        text = json.dumps(motion_to_dict(motion), indent=2, ensure_ascii=False, allow_nan=False)
    except (TypeError, ValueError) as e:
        raise FormatError(f"{path}: not saved: the motion cannot be written as JSON: {e}") from e
    write_atomic(path, text + "\n", FormatError)
    log.info("saved motion %r (%d keyframes) to %s", motion.name, motion.n_phases + 1, path)


def _robot_for(name: str, robot: Robot | None, source: str) -> Robot:
    """The given robot, or the shipped robot ``name`` (an unknown name is a FormatError)."""
    if robot is not None:
        if robot.name != name:
            raise MotionError(f"{source}: motion is for robot {name!r}, not {robot.name!r}")
        return robot

    known = shipped_names()
    if name not in known:  # never a path: MuJoCo must not open files a document points at
        raise FormatError(
            f"{source}: robot: unknown robot {name!r}; known robots: {known} (a robot described "
            "in a file is given with --robot-file FILE)"
        )
    from engine.robot import load_robot  # noqa: PLC0415 - MuJoCo, Pinocchio: with the first robot

    try:
        return load_robot(name)
    except ModelError as e:
        raise FormatError(f"{source}: robot: {e}") from e


def _parse_header(data: Any, source: str) -> dict[str, Any]:
    """Check the top-level fields; return robot, joints, name, order, meta."""
    if not isinstance(data, dict):
        raise FormatError(f"{source}: a motion file is a JSON object, got {type(data).__name__}")
    missing = [k for k in _TOP_REQUIRED if k not in data]
    if missing:
        raise FormatError(f"{source}: missing field(s) {missing}")
    unknown = sorted(set(data) - set(_TOP_REQUIRED) - set(_TOP_OPTIONAL))
    if unknown:
        raise FormatError(f"{source}: unknown field(s) {unknown} (extras belong in 'meta')")
    if data["format"] != FORMAT:
        raise FormatError(f"{source}: format: expected {FORMAT!r}, got {data['format']!r}")
    version = data["version"]
    if not isinstance(version, int) or isinstance(version, bool) or version < 1:
        raise FormatError(f"{source}: version: expected an integer >= 1, got {version!r}")
    if version > VERSION:
        raise FormatError(
            f"{source}: version {version} was written by a newer gaitstudio; "
            f"this one reads versions up to {VERSION}"
        )
    order = data.get("interpolation_order", LINEAR)
    if type(order) is not int or order not in (1, 3):  # 3.0 and true are not orders
        raise FormatError(f"{source}: interpolation_order: expected 1 or 3, got {order!r}")
    if data.get("units", UNITS) != UNITS:
        raise FormatError(f"{source}: units: expected {UNITS}, got {data['units']!r}")
    for key, kind in (("robot", str), ("name", str), ("meta", dict), ("joints", list)):
        if key in data and not isinstance(data[key], kind):
            raise FormatError(f"{source}: {key}: expected {kind.__name__}, got {data[key]!r}")
    joints = data["joints"]
    bad = [j for j in joints if not isinstance(j, str)]
    dupes = sorted({j for j in joints if isinstance(j, str) and joints.count(j) > 1})
    if bad or dupes:
        raise FormatError(f"{source}: joints: non-string {bad} or duplicate {dupes} names")
    return {
        "robot": data["robot"],
        "joints": tuple(joints),
        "name": data.get("name", ""),
        "interpolation_order": order,
        "meta": data.get("meta", {}),
    }


def _parse_keyframes(keyframes: Any, names: tuple[str, ...], source: str):
    """Angles (K+1, J) [deg] in ``names`` order, tau (K,) [s], support (K,) from the list."""
    if not isinstance(keyframes, list) or len(keyframes) < 2:
        n = len(keyframes) if isinstance(keyframes, list) else type(keyframes).__name__
        raise FormatError(f"{source}: keyframes: expected a list of >= 2 keyframes, got {n}")
    theta = np.empty((len(keyframes), len(names)))
    tau, support = [], []
    for k, key in enumerate(keyframes):
        where = f"{source}: keyframe {k}"
        if not isinstance(key, dict):
            raise FormatError(f"{where}: expected an object, got {key!r}")
        allowed = {"angles"} if k == 0 else {"angles", "tau", "support"}
        extra = sorted(set(key) - allowed)
        if extra:
            hint = " (keyframe 0 is the start pose: no tau, no support)" if k == 0 else ""
            raise FormatError(f"{where}: unexpected field(s) {extra}{hint}")
        missing = sorted(allowed - set(key))
        if missing:
            raise FormatError(f"{where}: missing field(s) {missing}")
        theta[k] = _parse_angles(key["angles"], names, where)
        if k > 0:
            tau.append(_number(key["tau"], f"{where}: tau"))
            if not isinstance(key["support"], str):
                raise FormatError(
                    f"{where}: support: expected a segment name, got {key['support']!r}"
                )
            support.append(key["support"])
    return theta, np.array(tau), tuple(support)


def _parse_angles(angles: Any, names: tuple[str, ...], where: str) -> list[float]:
    """The angles [deg] of one keyframe in ``names`` order."""
    if not isinstance(angles, dict):
        raise FormatError(f"{where}: angles: expected an object joint → degrees, got {angles!r}")
    missing = [j for j in names if j not in angles]
    unknown = [j for j in angles if j not in names]
    if missing or unknown:
        raise FormatError(f"{where}: angles: missing joints {missing}, unknown joints {unknown}")
    return [_number(angles[j], f"{where}, joint {j}: angle") for j in names]


def _number(value: Any, where: str) -> float:
    """A finite JSON number as float, or a FormatError naming ``where`` and the value."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise FormatError(f"{where}: expected a number, got {value!r}")
    if not is_finite(value):  # an int too large for a float is not finite either
        shown = (
            repr(value) if isinstance(value, float) else f"an integer of {value.bit_length()} bits"
        )
        raise FormatError(f"{where}: {shown} is not finite")
    return float(value)
