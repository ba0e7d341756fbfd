"""One model option at a time on a drawn step: χ, each foot's turn, the landing error.

``sensitivity(rows, motion_of)`` simulates the motion once per row (each a set of ``--set``
values over the table) through the batched dynamic model and reports, per row: χ against the
motion's own kinematic reference, the yaw change of each sole (final − start) [deg], the
stepping foot's landing error (final simulated − final drawn position) [mm], and whether the
robot fell. ``FULL_ROWS`` is the table of issue #13; ``QUICK_ROWS`` a short version of it.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass

from engine.measure import measure_model, measure_motion
from engine.robot import load_robot
from engine.robot.overrides import overrides_from_sets

log = logging.getLogger(__name__)

FULL_ROWS: tuple[tuple[str, ...], ...] = (
    (),
    ("floor.friction=0.5",),
    ("floor.friction=0.15",),
    ("foot.condim=4",),
    ("foot.condim=4", "floor.impratio=10"),
    ("servo.kp=12",),
    ("servo.kp=18",),
    ("servo.stall_torque=0.8",),
    ("servo.backlash_deg=0.5",),
    ("servo.backlash_deg=1.0",),
    ("servo.backlash_deg=2.0",),
    ("servo.deadband_deg=1.0",),
    ("servo.deadband_deg=2.0",),
    ("servo.deadband_deg=1.0", "servo.punch=0.05"),
    ("servo.stretch=40",),
    ("servo.speed=80",),
    ("foot.contact=corners",),
    ("foot.contact=point",),
    ("foot.contact=point", "foot.condim=4", "floor.impratio=10"),
)
QUICK_ROWS: tuple[tuple[str, ...], ...] = (
    (),
    ("floor.friction=0.15",),
    ("servo.backlash_deg=1.0",),
    ("servo.deadband_deg=1.0",),
    ("foot.contact=point",),
)


@dataclass(frozen=True)
class SensitivityRow:
    """One row: the values set, χ, each sole's turn [deg], the landing error [mm], the fall."""

    sets: tuple[str, ...]
    model_id: str
    chi: float
    left_turn_deg: float
    right_turn_deg: float
    landing_error_mm: float
    fell: bool
    wall_s: float

    def to_dict(self) -> dict:
        """JSON-ready row."""
        return {**asdict(self), "sets": list(self.sets)}


def sensitivity(
    rows: Sequence[Sequence[str]],
    motion_of: Callable,
    robot_name: str = "khr1-21",
    stepping: str = "left",
) -> list[SensitivityRow]:
    """Simulate ``motion_of(robot)`` on each row's model; ``stepping``: the foot that steps."""
    out = []
    for sets in rows:
        t0 = time.perf_counter()
        robot = load_robot(robot_name, overrides=overrides_from_sets(list(sets)))
        motion = motion_of(robot)
        rep = measure_motion(measure_model(robot), motion)  # χ on the enhancer's grid
        turn = {side: _wrap(f.simulated[3] - f.start[3]) for side, f in rep.feet.items()}
        row = SensitivityRow(
            sets=tuple(sets),
            model_id=robot.model_id,
            chi=rep.chi,
            left_turn_deg=turn["left"],
            right_turn_deg=turn["right"],
            landing_error_mm=1000.0 * rep.feet[stepping].position_error,
            fell=rep.fell,
            wall_s=time.perf_counter() - t0,
        )
        log.info("%s: chi %.4g, turns %+.2f/%+.2f deg, landing %.2f mm%s", ",".join(sets) or
                 "table", row.chi, row.left_turn_deg, row.right_turn_deg, row.landing_error_mm,
                 " (fell)" if row.fell else "")  # fmt: skip
        out.append(row)
    return out


def markdown(rows: Sequence[SensitivityRow], title: str) -> str:
    """The table as Markdown."""
    lines = [
        f"# {title}",
        "",
        "| values set over the table | χ | left turn ° | right turn ° | landing error mm | fell |",
        "| --- | ---: | ---: | ---: | ---: | --- |",
    ]
    for r in rows:
        lines.append(
            f"| {', '.join(r.sets) or '(the table)'} | {r.chi:.4f} | {r.left_turn_deg:+.2f} | "
            f"{r.right_turn_deg:+.2f} | {r.landing_error_mm:.2f} | {'yes' if r.fell else 'no'} |"
        )
    return "\n".join(lines) + "\n"


def _wrap(deg: float) -> float:
    return float((deg + 180.0) % 360.0 - 180.0)
