"""Making, playing and measuring board programs: the compiler from drawing to board.

``build_program(robot, doc)`` runs the enhancer on the document's drawn motion for one board
(by default export-aware: it simulates what the board plays, whole degrees, speed codes and
sub-poses) and attaches the result as the document's program, leaving the drawn keyframes as
they were. ``playing(robot, doc)`` says what a document makes the robot do — the program when it
is present and fresh, else the drawn motion, optionally as exported — and ``measure_document``
measures that against the drawn motion (``engine.measure``, the enhancer's grid and weights).
"""

from __future__ import annotations

import dataclasses
import logging
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from engine.enhance.driver import enhance
from engine.enhance.enhance_settings import EnhanceSettings
from engine.enhance.result import EnhanceResult, IterLog
from engine.formats.khr1 import quantise_motion
from engine.formats.khr1.playback import POSE_LIMIT
from engine.formats.khr1.quantise import FORMAT_BOARD
from engine.measure import Measurement, MeasureSettings, measure_model, measure_motion
from engine.motion import Motion, interpolate
from engine.program import MotionDocument, ProgramStatus, make_program, program_status

log = logging.getLogger(__name__)

DEFAULT_FORMAT = "hth-csv"
MAX_AUTO_PARTS = 4  # docs/enhancer-goals.md: 4 parts per phase reach ≥ 5× on the paper's steps


def auto_parts(n_phases: int, board_format: str = DEFAULT_FORMAT) -> int:
    """Parts per drawn phase: as many as help χ (4) and fit the board's pose limit (RCB-1: 100)."""

    limit = POSE_LIMIT.get(FORMAT_BOARD.get(board_format, ""))
    if limit is None:
        return MAX_AUTO_PARTS
    return max(1, min(MAX_AUTO_PARTS, (limit - 1) // max(n_phases, 1)))


def program_settings(
    settings: EnhanceSettings,
    n_phases: int,
    board_format: str = DEFAULT_FORMAT,
    profile: str | None = None,
    parts: int | None = None,
    export_aware: bool = True,
) -> EnhanceSettings:
    """The enhancer settings of a program: parts (auto if None), the board, export-awareness.

    Export-aware programs need finite-difference steps of at least one degree (the board stores
    whole degrees): a smaller ``fd_step_theta`` is raised to 1° [rad].
    """
    changes: dict = {"subdivide": parts or auto_parts(n_phases, board_format)}
    changes |= {"export_aware": export_aware, "export_format": board_format}
    changes["export_profile"] = None if profile is None else str(profile)
    one_degree = math.radians(1.0)
    if export_aware and settings.fd_step_theta < one_degree:
        changes["fd_step_theta"] = one_degree
    return settings.replace(**changes).validate()


def warm_start(doc: MotionDocument, parts: int) -> Motion | None:
    """Where to start from: the document's program (fresh or stale), resampled to ``parts``."""
    p = doc.program
    if p is None or p.motion.n_phases != p.parts * doc.drawn.n_phases:
        return None
    if p.parts == parts:
        return p.motion
    return resample(p.motion, doc.drawn, p.parts, parts)


def resample(program: Motion, drawn: Motion, old: int, new: int) -> Motion:
    """``program`` (old parts per drawn phase) as ``new`` parts: its targets at new knots."""
    times = program.times
    knots, tau = [0.0], []
    for k in range(drawn.n_phases):
        a, b = times[k * old], times[(k + 1) * old]
        knots += list(a + (b - a) * np.arange(1, new + 1) / new)
        tau += [(b - a) / new] * new
    theta = interpolate(program, np.array(knots))
    support = tuple(s for s in drawn.support for _ in range(new))
    return dataclasses.replace(program, theta=theta, tau=np.array(tau), support=support)


def build_program(
    robot,
    doc: MotionDocument,
    settings: EnhanceSettings = EnhanceSettings(),  # noqa: B008 - frozen, immutable default
    *,
    board_format: str = DEFAULT_FORMAT,
    profile: str | None = None,
    parts: int | None = None,
    export_aware: bool = True,
    iter_callback: Callable[[IterLog], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
    backend=None,
) -> tuple[MotionDocument, EnhanceResult]:
    """Enhance ``doc``'s drawn motion into a program for the board; returns (document, result).

    The drawn motion is not changed; the new document carries the program (χ against the drawn
    motion, as the board plays it when ``export_aware``). A program already in ``doc`` (fresh or
    stale) is the starting point.
    """

    settings = program_settings(
        settings, doc.drawn.n_phases, board_format, profile, parts, export_aware
    )
    start = warm_start(doc, settings.subdivide)
    res = enhance(
        robot,
        doc.drawn,
        settings,
        iter_callback=iter_callback,
        should_stop=should_stop,
        backend=backend,
        start=start,
    )
    chi = res.chi_final
    if settings.robust:  # the result's χ is the robust objective; the program's is the model's
        played = res.played or res.motion
        m = measure_motion(measure_model(robot, settings), doc.drawn, played, settings)
        chi = math.inf if m.fell else m.chi
    program = make_program(
        robot,
        doc.drawn,
        res.motion,
        settings.subdivide,
        board_format,
        profile,
        export_aware,
        chi,
        settings.to_dict(),
    )
    return doc.with_program(program), res


@dataclass(frozen=True)
class Playing:
    """What a document makes the robot do: the motion simulated and where it came from.

    Attributes:
        motion: the motion simulated (the board's playing of it when exported).
        simulated: ``"program"`` or ``"drawn"``.
        status: the program's status (present/fresh/stale and why).
        exported: the export's QuantiseReport when the motion is as exported, else None.
        settings: the measure's grid and weights (the program's, else the defaults).
    """

    motion: Motion
    simulated: str
    status: ProgramStatus
    exported: object | None
    settings: MeasureSettings


def playing(
    robot,
    doc: MotionDocument,
    as_exported: str | None = None,
    profile: str | None = None,
    home=None,
) -> Playing:
    """The program when present and fresh (as its board plays it if it was made export-aware),
    else the drawn motion; ``as_exported`` FORMAT: exactly what that export plays."""

    status = program_status(doc, robot, as_exported, profile)
    p = doc.program
    spec = MeasureSettings()
    if p is not None:
        known = {
            k: p.settings[k] for k in ("sample_dt", "settle_time", "weights") if k in p.settings
        }
        spec = dataclasses.replace(spec, **known)
    if status.fresh and p is not None:
        motion, source = p.motion, "program"
        fmt = as_exported or (p.board_format if p.export_aware else None)
        prof = profile if as_exported else (profile or _profile_ref(p))
    else:
        if status.stale:
            log.warning(
                "the program is stale (%s): the drawn motion is used", "; ".join(status.reasons)
            )
        motion, source, fmt, prof = doc.drawn, "drawn", as_exported, profile
    report = None
    if fmt is not None:
        motion, report = quantise_motion(motion, robot, fmt, prof, home)
    return Playing(motion, source, status, report if as_exported else None, spec)


def measure_document(
    robot, doc: MotionDocument, play: Playing | None = None, threads: int | None = None
) -> Measurement:
    """Simulate what ``doc`` plays (``play``, default ``playing(robot, doc)``) against its
    drawn motion, on the enhancer's grid and weights."""
    play = play or playing(robot, doc)
    return measure_motion(
        measure_model(robot, play.settings, threads), doc.drawn, play.motion, play.settings
    )


def _profile_ref(program) -> str | None:
    """The profile a program names (shipped name or path), for re-playing it."""
    return program.profile


@dataclass(frozen=True)
class ExportCheck:
    """What an export of a document writes and how close the board plays it to the design.

    Attributes:
        motion: the motion exported (the fresh program, else the drawn motion).
        exported: ``"program"`` or ``"drawn"``; status: the program's status for this board.
        report: the export's QuantiseReport (designed vs played times, angle errors).
        warnings: lines to show loudly (a stale program, keyframes the board cannot come close to).
        chi_designed, chi_as_exported: χ against the drawn motion of ``motion`` as designed and
            of what the board plays (None unless measured).
    """

    motion: Motion
    exported: str
    status: ProgramStatus
    report: object
    warnings: tuple[str, ...]
    chi_designed: float | None = None
    chi_as_exported: float | None = None


def check_export(
    robot,
    doc: MotionDocument,
    board_format: str,
    profile: str | None = None,
    home=None,
    measure: bool = False,
) -> ExportCheck:
    """The motion an export writes (fresh program, else drawn), its report and warnings; with
    ``measure`` also χ as designed and as exported, both against the drawn motion."""

    status = program_status(doc, robot, board_format, profile)
    warnings = []
    if status.stale:
        warnings.append(
            "warning: the board program is stale (" + "; ".join(status.reasons) + "): "
            "exporting the drawn motion; run `gaitstudio enhance` again"
        )
    fresh = status.fresh and doc.program is not None
    motion = doc.program.motion if fresh and doc.program is not None else doc.drawn
    played, report = quantise_motion(motion, robot, board_format, profile, home)
    late = report.not_close()
    if late:
        playback = report.playback
        assert playback is not None  # not_close() is only non-empty with a playback
        err = {k: 1000 * float(playback.time_error[k - 1]) for k in late}
        listed = ", ".join(f"{k} ({e:+.0f} ms)" for k, e in err.items())
        warnings.append(
            f"warning: the board cannot play keyframe(s) {listed} within one timing quantum of "
            f"their designed time ({report.duration_designed_s:.3f} s designed, "
            f"{report.duration_played_s:.3f} s played)"
        )
    chi_designed = chi_played = None
    if measure:
        spec = playing(robot, doc).settings
        model = measure_model(robot, spec)
        chi_designed = measure_motion(model, doc.drawn, motion, spec).chi
        chi_played = measure_motion(model, doc.drawn, played, spec).chi
    exported = "program" if fresh else "drawn"
    return ExportCheck(motion, exported, status, report, tuple(warnings), chi_designed, chi_played)


def attach_result(
    robot, drawn: Motion, motion: Motion, settings: EnhanceSettings, chi: float | None
) -> MotionDocument:
    """The document of a finished enhancement run elsewhere (a job): ``drawn`` with ``motion``
    (the run's best, ``settings.subdivide`` parts per phase) attached as its program."""
    board_format = settings.export_format or DEFAULT_FORMAT
    program = make_program(
        robot,
        drawn,
        motion,
        settings.subdivide,
        board_format,
        settings.export_profile,
        settings.export_aware,
        chi,
        settings.to_dict(),
    )
    return MotionDocument(drawn, program)
