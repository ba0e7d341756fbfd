"""Whole-robot trials: the CSV an owner fills in, and the same outcomes predicted by the model.

CSV header (exact)::

    motion,trial,left_x_mm,left_y_mm,left_yaw_deg,right_x_mm,right_y_mm,right_yaw_deg,fell

``motion``: a motion file, relative to the CSV; x, y: the sole's final position minus its start
position [mm], world axes of the start (x forward, y left); yaw: final minus start [deg],
counter-clockwise positive; fell: 0/1. Every error names the file, the line and the field.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from engine.dynamics import DynamicModel, simulate
from engine.errors import CalibrationError
from engine.kinematics import sole_poses, yaw_of
from engine.motion import Motion

HEADER = (
    "motion,trial,left_x_mm,left_y_mm,left_yaw_deg,right_x_mm,right_y_mm,right_yaw_deg,fell"
).split(",")
OUTCOME = HEADER[2:8]  # the six measured numbers of a trial, in this order


@dataclass(frozen=True)
class Trial:
    """One measured trial: motion file, trial label, outcome (6,) [mm, mm, deg ×2], fell."""

    motion: Path
    trial: str
    outcome: tuple[float, ...]
    fell: bool
    line: int


def read_trials(path: str | Path) -> list[Trial]:
    """The trials of the CSV at ``path`` (CalibrationError names file, line and field)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise CalibrationError(f"{path}: cannot read trials: {e}") from e
    rows = list(csv.reader(text.splitlines()))
    if not rows or [c.strip() for c in rows[0]] != HEADER:
        got = ",".join(rows[0]) if rows else "(empty file)"
        raise CalibrationError(f"{path}:1: header must be {','.join(HEADER)}, got {got}")
    out = []
    for n, row in enumerate(rows[1:], 2):
        if not row or not "".join(row).strip():
            continue
        if len(row) != len(HEADER):
            raise CalibrationError(f"{path}:{n}: expected {len(HEADER)} fields, got {len(row)}")
        cells = dict(zip(HEADER, (c.strip() for c in row), strict=True))
        motion = path.parent / cells["motion"]
        if not motion.is_file():
            raise CalibrationError(f"{path}:{n}: motion: file {motion} not found")
        values = []
        for key in OUTCOME:
            try:
                v = float(cells[key])
            except ValueError:
                raise CalibrationError(f"{path}:{n}: {key}: not a number: {cells[key]!r}") from None
            if not math.isfinite(v):
                raise CalibrationError(f"{path}:{n}: {key}: not finite: {cells[key]!r}")
            values.append(v)
        if cells["fell"] not in ("0", "1"):
            raise CalibrationError(f"{path}:{n}: fell: must be 0 or 1, got {cells['fell']!r}")
        out.append(Trial(motion, cells["trial"], tuple(values), cells["fell"] == "1", n))
    if not out:
        raise CalibrationError(f"{path}: no trials")
    return out


def write_trials(path: Path, rows: Sequence[tuple[str, str, Sequence[float], bool]]) -> str:
    """The CSV text of ``rows`` (motion, trial, outcome (6,), fell); returns it (not written)."""
    lines = [",".join(HEADER)]
    for motion, trial, outcome, fell in rows:
        nums = ",".join(f"{v:.3f}" for v in outcome)
        lines.append(f"{motion},{trial},{nums},{int(bool(fell))}")
    return "\n".join(lines) + "\n"


def predict(model: DynamicModel, motions: Sequence[Motion]) -> tuple[np.ndarray, np.ndarray]:
    """Outcomes (M, 6) [mm, mm, deg, mm, mm, deg] and falls (M,) of ``motions``, one batch.

    All motions are simulated together to the end of the longest (the servos hold each motion's
    last keyframe after it ends, as the real robot stands still before it is measured).
    """
    times = model.sample_times(max(m.duration for m in motions))
    roll = simulate(model, list(motions), times)
    Ts = roll.Ts_world_segment[:, [0, -1]]  # (M, 2, J+1, 4, 4): start and end
    soles = sole_poses(model.robot, Ts)
    out = np.empty((len(motions), 6))
    for k, side in enumerate(("left_sole", "right_sole")):
        T = soles[side]
        out[:, 3 * k : 3 * k + 2] = 1000.0 * (T[:, 1, :2, 3] - T[:, 0, :2, 3])
        yaw = np.degrees(yaw_of(T[:, 1, :3, :3]) - yaw_of(T[:, 0, :3, :3]))
        out[:, 3 * k + 2] = (yaw + 180.0) % 360.0 - 180.0
    return out, roll.fell.copy()
