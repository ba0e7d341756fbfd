"""What the studio's commands accept: the widgets' limits, checked again on the server.

A client can send any value for any widget (studio/guards.py refuses values outside a widget's
own min/max/options before a callback runs); the checks here are the ones a widget cannot
express — index lists bounded by the motion's keyframe count before they are expanded, the
enhancer form's ranges, finite poses — and the session's commands (studio/session.py) and the
*Enhance* panel call them, so every path goes through them. Motions themselves are held to the
engine's budgets (engine/budgets.py: τ, duration, keyframe count) by every session commit.
"""

from __future__ import annotations

import math
import re
from typing import Any

import numpy as np

from engine.errors import EnhanceError, MotionError
from engine.kinematics.rotations import is_rotation
from engine.robust.ranges import ROBUST_MAX

MAX_TEXT_CHARS = 4096  # the longest index list or joint list accepted [characters]
POSE_TARGET_MAX_M = 5.0  # a gizmo target farther than this from the origin is refused [m]

# The *Enhance* form's numeric fields: (low, high, whole number). The widgets in
# studio/panels/enhance.py have the same bounds where they have one (tests check they agree);
# the others are bounded here (and by engine/budgets.py at submit time).
ENHANCE_FIELDS: dict[str, tuple[float, float, bool]] = {
    "max_iter": (0, 500, True),
    "time_limit": (0.0, 7 * 24 * 3600.0, False),
    "feet_weight": (0.0, 1e3, False),
    "head_weight": (0.0, 1e3, False),
    "ftol": (0.0, 1.0, False),
    "subdivide": (0, 8, True),  # 0: automatic parts per interval
    "robust": (0, ROBUST_MAX, True),  # perturbed models per gradient; 0: the nominal model
    "robust_seed": (0, 2**31 - 1, True),
    "robust_lambda": (0.0, 10.0, False),  # weight of χ's spread over the models
}
ENHANCE_CHOICES = {"method": ("lm", "nlcg"), "limb": ("all", "legs", "arms", "head")}


def number(value: Any, what: str, low: float, high: float, whole: bool = False) -> float:
    """``value`` as a float if it is a finite number in [low, high] (whole if asked), else
    EnhanceError naming ``what`` and the range."""
    ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    try:
        x = float(value) if ok else math.nan
    except OverflowError:
        x = math.inf
    if not (math.isfinite(x) and low <= x <= high) or (whole and x != int(x)):
        kind = "a whole number" if whole else "a number"
        raise EnhanceError(f"{what} must be {kind} in [{low:g}, {high:g}], got {value!r:.40}")
    return x


def indices(text: Any, what: str, highest: int) -> tuple[int, ...] | None:
    """'' → None (the default set), 'none' → (), '1, 3-5' → (1, 3, 4, 5): every index in
    0…``highest``, checked before any range is expanded (so '1-5000000' costs nothing)."""
    if not isinstance(text, str):
        raise EnhanceError(f"{what}: expected text, got {type(text).__name__}")
    if len(text) > MAX_TEXT_CHARS:
        raise EnhanceError(f"{what}: longer than {MAX_TEXT_CHARS} characters")
    text = text.strip().lower()
    if not text:
        return None
    if text == "none":
        return ()
    out: dict[int, None] = {}
    for part in re.split(r"[,\s]+", text):
        m = re.fullmatch(r"(\d{1,9})(?:-(\d{1,9}))?", part)
        if m is None:
            raise EnhanceError(f"{what}: {part[:40]!r} is not an index or a range like 2-4")
        a, b = int(m.group(1)), int(m.group(2) or m.group(1))
        if b < a:
            raise EnhanceError(f"{what}: {part!r} runs backwards")
        if b > highest:
            raise EnhanceError(
                f"{what}: {b} is beyond the motion's last index {highest} (in {part[:40]!r})"
            )
        out.update(dict.fromkeys(range(a, b + 1)))
    return tuple(out)


def check_enhance_form(form: dict[str, Any], n_phases: int) -> None:
    """Refuse an *Enhance* form a client could have sent past the widgets (EnhanceError)."""
    for name, (low, high, whole) in ENHANCE_FIELDS.items():
        if name in form:
            number(form[name], name, low, high, whole)
    for name, options in ENHANCE_CHOICES.items():
        if name in form and form[name] not in options:
            raise EnhanceError(f"{name} must be one of {list(options)}, got {form[name]!r:.40}")
    for name in ("free_keyframes", "free_intervals"):
        if name in form:
            indices(form[name], name.replace("_", " "), n_phases)
    joints = form.get("joints", "")
    if not isinstance(joints, str) or len(joints) > MAX_TEXT_CHARS:
        raise EnhanceError(f"free joints: expected text of at most {MAX_TEXT_CHARS} characters")


def tau(value: Any, low: float = 0.01, high: float = 10.0) -> float:
    """An interval τ [s] from a client: finite, in the τ field's [low, high] (MotionError)."""
    try:
        return number(value, "τ [s]", low, high)
    except EnhanceError as e:
        raise MotionError(str(e)) from None


def key_index(value: Any, what: str, highest: int) -> int:
    """A keyframe or phase index from a client: a whole number in 0…``highest`` (MotionError)."""
    ok = isinstance(value, (int, np.integer)) and not isinstance(value, bool)
    if not ok or not 0 <= int(value) <= highest:
        raise MotionError(f"{what} {value!r:.40} is not an index in 0…{highest}")
    return int(value)


def pose(q: Any, n_joints: int) -> np.ndarray:
    """Joint angles (J,) [rad] from a client: J finite numbers (MotionError)."""
    try:
        a = np.asarray(q, dtype=float)
    except (TypeError, ValueError, OverflowError) as e:
        raise MotionError(f"a pose is {n_joints} angles [rad]: {e}") from None
    if a.shape != (n_joints,) or not np.all(np.isfinite(a)):
        raise MotionError(f"a pose is {n_joints} finite angles [rad], got shape {a.shape}")
    return a


def target(T: Any) -> np.ndarray:
    """A gizmo target pose (4, 4) [m] from a client: finite, a rotation, in reach (MotionError)."""
    try:
        a = np.asarray(T, dtype=float)
    except (TypeError, ValueError, OverflowError) as e:
        raise MotionError(f"a target pose is a 4×4 matrix: {e}") from None
    if a.shape != (4, 4) or not np.all(np.isfinite(a)):
        raise MotionError(f"a target pose is a finite 4×4 matrix, got shape {a.shape}")
    far = np.linalg.norm(a[:3, 3]) > POSE_TARGET_MAX_M
    if far or not is_rotation(a[:3, :3], 1e-4):  # orthonormal to 1e-4, det > 0
        raise MotionError(
            f"a target pose is a rotation and a position within {POSE_TARGET_MAX_M:g} m"
        )
    return a
