"""The motion document: the drawn motion and, optionally, a board program made from it.

The **drawn motion** (Θ, τ, u) is the animator's intent: Γ_Kin and χ always come from it. A
**board program** is what the enhancer made from it for one robot model and one board timing
profile (method.md §8): denser keyframes (``parts`` per drawn phase) that are sent to the board,
with their provenance. A program is *stale* as soon as the drawn motion, the robot model, the
board or its profile differs from what it was made for; a stale program is reported, never
silently used.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass, field
from datetime import UTC, datetime
from typing import TYPE_CHECKING

import numpy as np

from engine.errors import MotionError
from engine.formats.khr1.quantise import FORMAT_BOARD
from engine.formats.khr1.timing import TimingProfile, load_profile
from engine.motion import Motion

if TYPE_CHECKING:
    from engine.formats.khr1.timing import TimingProfile
    from engine.robot import Robot

ANGLE_DECIMALS = 10  # as the native format writes degrees: a saved motion hashes the same


@dataclass(frozen=True)
class BoardProgram:
    """Keyframes for one robot model and one board profile, made from one drawn motion.

    Attributes:
        motion: the program's keyframes (parts·K + 1, J) [rad], τ (parts·K,) [s]; every group
            of ``parts`` phases belongs to one drawn phase and has its support.
        parts: program phases per drawn phase (≥ 1).
        board_format: the export format it was made for (``hth-csv``, ``rcb1-upload``, ``rcb3``).
        profile: the timing profile (shipped name or TOML path); profile_hash: ``sha256:…`` of
            its content.
        drawn_hash: :func:`drawn_hash` of the drawn motion it was made from.
        model_hash: ``Robot.model_hash`` of the robot model it was made for.
        export_aware: whether it was optimised as the board plays it (then simulating it means
            simulating its export).
        chi: its χ against the drawn motion when made (as simulated: exported if export_aware).
        settings: the enhancer settings (EnhanceSettings.to_dict()).
        created: when it was made (ISO 8601, UTC).
    """

    motion: Motion
    parts: int
    board_format: str
    profile: str
    profile_hash: str
    drawn_hash: str
    model_hash: str
    export_aware: bool
    chi: float | None
    settings: dict = field(default_factory=dict, compare=False)
    created: str = ""


@dataclass(frozen=True)
class MotionDocument:
    """A motion file's content: the drawn motion and an optional board program."""

    drawn: Motion
    program: BoardProgram | None = None

    def with_program(self, program: BoardProgram | None) -> MotionDocument:
        """The same drawing with ``program`` attached (None: drawn only)."""
        return MotionDocument(self.drawn, program)

    def baked(self) -> MotionDocument:
        """The program's keyframes as the new drawn motion, without a program (*Bake*)."""
        if self.program is None:
            raise MotionError("bake: this document has no board program")
        m = self.program.motion
        return MotionDocument(Motion(m.robot, m.joints, m.theta, m.tau, m.support, m.order,
                                     self.drawn.name, dict(self.drawn.meta)))  # fmt: skip


@dataclass(frozen=True)
class ProgramStatus:
    """Whether a document's program may be used: ``fresh``, else the ``reasons`` it is stale."""

    present: bool
    fresh: bool
    reasons: tuple[str, ...] = ()

    @property
    def stale(self) -> bool:
        """A program is present but stale."""
        return self.present and not self.fresh


def drawn_hash(motion: Motion) -> str:
    """``sha256:…`` of a drawn motion's content as the native format stores it.

    Covers robot, joints, interpolation order, angles (degrees rounded as written), τ and
    supports; not the name or meta (renaming a motion does not stale its program).
    """
    deg = np.round(np.degrees(np.asarray(motion.theta, dtype=float)), ANGLE_DECIMALS) + 0.0
    record = {
        "robot": motion.robot,
        "joints": list(motion.joints),
        "order": int(motion.order),
        "angles_deg": deg.tolist(),
        "tau": np.asarray(motion.tau, dtype=float).tolist(),
        "support": list(motion.support),
    }
    return "sha256:" + hashlib.sha256(json.dumps(record).encode()).hexdigest()


def profile_hash(profile: TimingProfile) -> str:
    """``sha256:…`` of a timing profile's content (codes, table, scales; not its file path)."""
    return "sha256:" + hashlib.sha256(repr(profile).encode()).hexdigest()


def resolve_profile(board_format: str, profile=None) -> TimingProfile:
    """The timing profile (object, shipped name or TOML path; None: the board's default)."""

    if isinstance(profile, TimingProfile):
        return profile
    return load_profile(profile or FORMAT_BOARD[board_format])


def expand_support(drawn: Motion, parts: int) -> tuple[str, ...]:
    """The supports (parts·K,) a program of ``drawn`` with ``parts`` per phase must have."""
    return tuple(s for s in drawn.support for _ in range(parts))


def check_fits(program: BoardProgram, drawn: Motion) -> None:
    """Raise MotionError naming what does not fit if ``program`` cannot belong to ``drawn``."""
    m = program.motion
    if m.robot != drawn.robot:
        raise MotionError(f"program: made for robot {m.robot!r}, the motion is for {drawn.robot!r}")
    if tuple(m.joints) != tuple(drawn.joints):
        raise MotionError(
            f"program: joints {list(m.joints)} differ from the motion's {list(drawn.joints)}"
        )
    if not isinstance(program.parts, int) or program.parts < 1:
        raise MotionError(f"program: parts must be an integer >= 1, got {program.parts!r}")
    want = program.parts * drawn.n_phases
    if m.n_phases != want:
        raise MotionError(
            f"program: {m.n_phases} phases do not fit {drawn.n_phases} drawn phases × "
            f"{program.parts} parts = {want}"
        )
    want_support = expand_support(drawn, program.parts)
    if m.support != want_support:
        k = next(i for i, (a, b) in enumerate(zip(m.support, want_support, strict=True)) if a != b)
        raise MotionError(
            f"program: phase {k + 1} has support {m.support[k]!r}, its drawn phase "
            f"{k // program.parts + 1} has {drawn.support[k // program.parts]!r}"
        )

    if program.board_format not in FORMAT_BOARD:
        raise MotionError(
            f"program: unknown board format {program.board_format!r}; formats: "
            f"{sorted(FORMAT_BOARD)}"
        )


def program_status(
    doc: MotionDocument, robot: Robot, board_format: str | None = None, profile=None
) -> ProgramStatus:
    """Fresh, or stale with the reasons: drawn motion, robot model, board or profile changed.

    ``board_format``/``profile`` are the board the program is about to be used for (e.g. an
    export); None: the program's own (only the drawing and the model are checked then).
    """
    p = doc.program
    if p is None:
        return ProgramStatus(False, False, ())
    reasons = []
    if drawn_hash(doc.drawn) != p.drawn_hash:
        reasons.append("the drawn motion was edited after the program was made")
    if robot.model_hash != p.model_hash:
        reasons.append(f"the robot model {robot.name} differs from the one it was made for")

    if board_format is not None and FORMAT_BOARD.get(board_format) != FORMAT_BOARD.get(
        p.board_format
    ):
        reasons.append(f"made for the {p.board_format} board, not {board_format}")
    elif board_format is not None or profile is not None:
        prof = resolve_profile(board_format or p.board_format, profile)
        if profile_hash(prof) != p.profile_hash:
            reasons.append(f"made for timing profile {p.profile!r}, not {prof.name!r}")
    return ProgramStatus(True, not reasons, tuple(reasons))


def make_program(
    robot: Robot,
    drawn: Motion,
    motion: Motion,
    parts: int,
    board_format: str,
    profile,
    export_aware: bool,
    chi: float | None,
    settings: dict | None = None,
) -> BoardProgram:
    """A program of ``motion`` made now from ``drawn`` for ``robot`` and the board's profile."""
    prof = resolve_profile(board_format, profile)
    ref = str(profile) if isinstance(profile, str | os.PathLike) else prof.name
    program = BoardProgram(
        motion=motion,
        parts=parts,
        board_format=board_format,
        profile=ref,
        profile_hash=profile_hash(prof),
        drawn_hash=drawn_hash(drawn),
        model_hash=robot.model_hash,
        export_aware=export_aware,
        chi=None if chi is None or not np.isfinite(chi) else float(chi),
        settings=dict(settings or {}),
        created=datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
    )
    check_fits(program, drawn)
    return program
