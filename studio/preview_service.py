"""The studio's one dynamics preview service: one background thread simulates for every panel.

The studio (studio/app.py) owns the one :class:`PreviewService`; a panel subscribes through a named
:class:`PreviewChannel` (the Dynamics panel: the document; the Compare panel: the enhanced motion).
Each channel keeps its own latest request and result: a new request replaces the one waiting in
that channel (only the latest motion is simulated) and may be debounced, so a slider drag does not
start a simulation per step. The one thread (``studio-dynamics``) runs the due request of whichever
channel is due first and calls studio/preview.py's ``simulate_motion`` (the engine's measure: one
batched rollout, which releases the GIL) with the one measure model it builds on first use.

A channel may also ask for a whole document (``request_document``): the service thread then plays
what the CLI's ``gaitstudio simulate`` plays (engine/enhance/program.py ``playing``: the program
when present and fresh, else the drawn motion; optionally as a board export plays it) on the
program's grid and weights, so the studio's χ is the CLI's. ``request_export`` measures what an
export plays (``check_export``: χ as designed and as exported, both against the drawn motion);
``request_robust`` plays it on N perturbed models (``engine.robust``, as ``simulate --robust``).
"""

from __future__ import annotations

import dataclasses
import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from engine.dynamics import DynamicModel
from engine.enhance.program import check_export, playing
from engine.errors import StudioError
from engine.measure import measure_model
from engine.motion import Motion
from engine.program import MotionDocument
from engine.robot import Robot
from engine.robust import robust_measure
from studio.preview import Simulated, simulate_motion

log = logging.getLogger(__name__)

THREAD_NAME = "studio-dynamics"
DOCUMENT = "document"  # the channel of the session's document (Dynamics panel)
ENHANCED = "enhanced"  # the channel of the shown job's enhanced motion (Compare panel)
EXPORT = "export"  # the channel of the document as exported (Export panel: ExportCheck results)
ROBUST = "robust"  # the channel of the document's robustness check (Dynamics panel: Checked)


@dataclass(frozen=True, eq=False)
class _Request:
    version: int
    motion: Motion  # the motion simulated (played; a document's drawn motion)
    drawn: Motion | None  # the motion it is measured against (None: itself)
    not_before: float  # time.monotonic() [s]
    document: MotionDocument | None = None  # a whole document: what it plays is simulated
    as_exported: str | None = None  # the export format it is played as (None: as designed)
    export: bool = False  # measure the export (an ExportCheck) rather than one simulation
    robust: int = 0  # > 0: a robustness check of the document on that many perturbed models
    seed: int = 0  # the robustness check's draw


@dataclass(eq=False)
class _Slot:
    """One channel's state, guarded by the service's condition."""

    pending: _Request | None = None
    result: Any = None  # Simulated (an ExportCheck with its version on the export channel)
    error: str = ""
    busy: bool = False


class PreviewChannel:
    """One subscriber's handle on the service: its latest request and its latest result."""

    def __init__(self, name: str, slot: _Slot, cond: threading.Condition) -> None:
        self.name = name
        self._slot, self._cond = slot, cond

    @property
    def result(self) -> Any:
        """The latest finished simulation of this channel (or None): a Simulated, or on the
        export channel an :class:`Exported`."""
        return self._slot.result

    @property
    def error(self) -> str:
        """Why this channel's last simulation failed ("" if it did not)."""
        return self._slot.error

    @property
    def busy(self) -> bool:
        """Whether a simulation of this channel is running or waiting."""
        with self._cond:
            return self._slot.busy or self._slot.pending is not None

    def request(
        self, version: int, motion: Motion, delay_s: float = 0.0, drawn: Motion | None = None
    ) -> None:
        """Simulate ``motion`` (tagged ``version``) after ``delay_s`` [s], measured against
        ``drawn`` (default: itself); replaces a request of this channel still waiting."""
        self._put(_Request(version, motion, drawn, time.monotonic() + delay_s))

    def request_document(
        self, version: int, doc: MotionDocument, as_exported: str | None = None, delay_s=0.0
    ) -> None:
        """Simulate what ``doc`` plays (its fresh program, else its drawn motion; as the
        ``as_exported`` board plays it if given), measured against its drawn motion."""
        when = time.monotonic() + delay_s
        self._put(_Request(version, doc.drawn, doc.drawn, when, doc, as_exported))

    def request_export(
        self, version: int, doc: MotionDocument, board_format: str, delay_s: float = 0.0
    ) -> None:
        """Measure what exporting ``doc`` to ``board_format`` plays: χ designed and as exported."""
        when = time.monotonic() + delay_s
        self._put(_Request(version, doc.drawn, doc.drawn, when, doc, board_format, True))

    def request_robust(self, version: int, doc: MotionDocument, n: int, seed: int = 0) -> None:
        """Check what ``doc`` plays on ``n`` perturbed models drawn with ``seed`` (a Checked)."""
        self._put(
            _Request(version, doc.drawn, doc.drawn, time.monotonic(), doc, robust=n, seed=seed)
        )

    def _put(self, req: _Request) -> None:
        with self._cond:
            self._slot.pending = req
            self._cond.notify_all()

    def wait(self, version: int, timeout_s: float = 30.0) -> Simulated | None:
        """Block until a simulation tagged ``version`` or later is done; None on timeout [s]."""
        deadline = time.monotonic() + timeout_s
        with self._cond:
            while self._slot.result is None or self._slot.result.version < version:
                left = deadline - time.monotonic()
                if left <= 0:
                    return None
                self._cond.wait(left)
            return self._slot.result


class PreviewService:
    """The one background simulation thread of a studio and its channels; ``on_done()`` is
    called (from that thread) after every finished request."""

    def __init__(self, robot: Robot, on_done: Callable[[], None]) -> None:
        self.robot = robot
        self._on_done = on_done
        self._cond = threading.Condition()
        self._slots: dict[str, _Slot] = {}
        self._channels: dict[str, PreviewChannel] = {}
        self._stop = False
        self._model: DynamicModel | None = None
        self._thread = threading.Thread(target=self._run, name=THREAD_NAME, daemon=True)
        self._thread.start()

    def channel(self, name: str) -> PreviewChannel:
        """The channel ``name`` (made on first use; the same object for the same name)."""
        with self._cond:
            if name not in self._channels:
                self._slots[name] = _Slot()
                self._channels[name] = PreviewChannel(name, self._slots[name], self._cond)
            return self._channels[name]

    def stop(self) -> None:
        """End the background thread (a simulation running finishes first)."""
        with self._cond:
            self._stop = True
            self._cond.notify_all()

    def _next(self) -> tuple[str, _Request] | None:
        """(channel, request) of the channel due first (waits for one); None once stopped."""
        with self._cond:
            while not self._stop:
                waiting = {n: s.pending for n, s in self._slots.items() if s.pending is not None}
                if not waiting:
                    self._cond.wait()
                    continue
                name = min(waiting, key=lambda n: waiting[n].not_before)
                left = waiting[name].not_before - time.monotonic()
                if left > 0:
                    self._cond.wait(left)
                    continue
                slot = self._slots[name]
                slot.pending, slot.busy = None, True
                return name, waiting[name]
            return None

    def _run(self) -> None:
        while (job := self._next()) is not None:
            name, req = job
            try:
                if self._model is None:
                    self._model = measure_model(self.robot)  # one model for every channel
                if req.document is not None:
                    result = self._document(req)
                elif req.drawn is None:
                    result = simulate_motion(self._model, req.motion, version=req.version)
                else:
                    result = simulate_motion(self._model, req.drawn, req.motion, req.version)
                error = ""
            except StudioError as e:
                log.info("dynamics preview (%s) refused: %s", name, e)
                result, error = None, str(e)
            except Exception as e:  # one failed request must not end the thread of every panel
                log.exception("dynamics preview (%s) failed", name)
                result, error = None, f"simulation failed: {e}"
            with self._cond:
                slot = self._slots[name]
                if result is not None:
                    slot.result = result
                slot.error, slot.busy = error, False
                self._cond.notify_all()
            self._on_done()

    def _document(self, req: _Request) -> Any:
        """What a document plays, simulated as ``gaitstudio simulate`` does (or its export)."""

        doc = req.document
        assert doc is not None and self._model is not None
        if req.robust:
            play = playing(self.robot, doc)
            t0 = time.perf_counter()
            report = robust_measure(
                self.robot, doc.drawn, play.motion, req.robust, req.seed, play.settings
            )
            return Checked(req.version, doc, play.simulated, report, time.perf_counter() - t0)
        if req.export:
            assert req.as_exported is not None
            check = check_export(self.robot, doc, req.as_exported, measure=True)
            return Exported(req.version, doc, req.as_exported, check)
        play = playing(self.robot, doc, req.as_exported)
        sim = simulate_motion(self._model, doc.drawn, play.motion, req.version, play.settings)
        stale = play.status.reasons if play.status.stale else ()
        return dataclasses.replace(
            sim, simulated=play.simulated, as_exported=req.as_exported, stale=stale
        )


@dataclass(frozen=True, eq=False)
class Exported:
    """A measured export of one document version: ``check`` (engine's ExportCheck: what is
    written, designed vs played times, χ designed and as exported against the drawn motion)."""

    version: int
    document: MotionDocument
    board_format: str
    check: Any


@dataclass(frozen=True, eq=False)
class Checked:
    """A robustness check of one document version: what it plays (``simulated``: program or
    drawn) on N perturbed models (``report``: engine.robust's RobustReport), wall time [s]."""

    version: int
    document: MotionDocument
    simulated: str
    report: Any
    wall_s: float
