"""Export panel: download the document as HTH CSV, HTH3 .RCB or native JSON, with the
quantisation's timing and angle errors shown before the download.

A board export writes the fresh board program, else the drawn motion (engine/enhance/program.py
``check_export``); the panel shows the played duration beside the designed one and, measured on
the preview service's export channel (automatically for a fresh program, else on *Measure χ as
exported*), χ as designed and as exported (both against the drawn motion), with a warning
when played and designed differ by more than 10 %."""

from __future__ import annotations

import logging
import time

import numpy as np

from engine.enhance.program import check_export
from engine.errors import StudioError
from engine.formats.khr1.exchange import export_bytes as engine_export_bytes
from engine.motion import Motion
from engine.program import MotionDocument
from studio import documents
from studio.panels import Panel, PanelContext, notify
from studio.preview_service import EXPORT
from studio.session import View

log = logging.getLogger(__name__)

FORMATS = ("hth-csv", "rcb3", "json")
REPORT_PERIOD_S = 0.25  # s: while edits stream in, the report waits until they rest this long
SUFFIX = {"hth-csv": ".csv", "rcb3": ".RCB", "json": ".json"}
DIFFER = 0.10  # played vs designed (duration, χ): a warning above this relative difference
MEASURE_DELAY_S = 0.8  # s: quiet time after an edit before the export is measured


def export_bytes(robot, motion: Motion | MotionDocument, fmt: str) -> bytes:
    """The file ``motion`` exports to in ``fmt`` (board formats through engine.formats; a
    document exports its fresh program, else its drawn motion; JSON keeps the program)."""
    if fmt == "json":
        return documents.dump(motion)

    if isinstance(motion, MotionDocument):
        motion = check_export(robot, motion, fmt).motion
    files, _ = engine_export_bytes(motion, robot, fmt)  # one file: no --split in the studio
    return next(iter(files.values()))


def error_text(robot, motion: Motion | MotionDocument, fmt: str) -> str:
    """Markdown: what is exported (program or drawn), what quantisation to ``fmt`` does to it
    (worst timing/angle error) and its duration designed → played (warned above 10 %)."""
    if fmt == "json":
        return "native JSON: exact (no quantisation; the program is kept)"

    doc = motion if isinstance(motion, MotionDocument) else MotionDocument(motion)
    check = check_export(robot, doc, fmt)
    report = check.report
    s = report.summary()
    worst = max(s["keyframes"], key=lambda k: abs(k["tau_error_s"]), default=None)
    at = f" (keyframe {worst['keyframe']})" if worst else ""
    designed, played = report.duration_designed_s, report.duration_played_s
    lines = [
        f"**{fmt}** ({report.profile} profile), exporting the **{check.exported}** motion: "
        f"worst timing error {1000 * report.max_tau_error_s:.1f} ms{at}; duration "
        f"{check.motion.duration:.3f} s → {played:.3f} s; worst angle error "
        f"{report.max_angle_error_deg:.3f}°",
        f"duration designed {designed:.3f} s, played {played:.3f} s",
    ]
    if _differs(played, designed):
        lines.append(f"⚠ **warning: the board plays {played:.3f} s, designed {designed:.3f} s**")
    lines += [f"⚠ **{w}**" for w in check.warnings]
    return "  \n".join(lines)


def chi_text(exported) -> str:
    """Markdown: χ designed and as exported (an Exported of the preview service), warned when
    they differ by more than 10 %."""
    c = exported.check
    if c.chi_designed is None or c.chi_as_exported is None:
        return ""
    text = f"χ designed {c.chi_designed:.6g}, as exported {c.chi_as_exported:.6g}"
    if _differs(c.chi_as_exported, c.chi_designed):
        ratio = c.chi_as_exported / c.chi_designed if c.chi_designed else float("inf")
        text += f"  \n⚠ **warning: as exported χ is {ratio:.2f}× the designed χ**"
    return text


def _differs(played: float, designed: float) -> bool:
    """Whether ``played`` differs from ``designed`` by more than DIFFER (relative)."""
    return not np.isfinite(played) or abs(played - designed) > DIFFER * abs(designed)


class ExportPanel(Panel):
    """The *Export* folder: format, the error report (throttled while edits stream), *Download*."""

    def __init__(self, ctx: PanelContext) -> None:
        self._ctx = ctx
        gui = ctx.server.gui
        with gui.add_folder("Export"):
            self.format = gui.add_dropdown(
                "Format", FORMATS, initial_value="hth-csv",
                hint="hth-csv: Heart to Heart CSV; rcb3: HTH3 .RCB; json: the native document",
            )  # fmt: skip
            self.download = gui.add_button(
                "Download export", hint="the document in this format (the fresh program if any)"
            )
            self.report = gui.add_markdown("")
            self.chi = gui.add_markdown("")
            self.measure = gui.add_button(
                "Measure χ as exported", hint="simulate the design and what the board plays"
            )
        self.measured = ctx.preview.channel(EXPORT)
        self._shown: tuple[MotionDocument, str] | None = None
        self._latest: MotionDocument | None = None  # the document last given to refresh
        self._edit_time = -np.inf  # monotonic time [s] of the last document change seen
        self.format.on_update(lambda e: self._update(self._ctx.session.document))
        self.download.on_click(lambda e: self.send(e.client))
        self.measure.on_click(lambda e: self.measure_now())

    def measure_now(self, delay_s: float = 0.0) -> None:
        """Measure χ designed and as exported of the document in the background."""
        doc, fmt = self._ctx.session.document, str(self.format.value)
        if fmt == "json":
            return
        self.chi.content = "*χ as exported: measuring…*"
        self.measured.request_export(self._ctx.session.version, doc, fmt, delay_s)

    def refresh(self, view: View) -> None:
        """Recompute the error report for a changed document: at once after a rest, else once
        the edits (a drag streams them) rest REPORT_PERIOD_S; ``stale`` says when the shown
        report lags the document."""
        now = time.monotonic()
        rested = now - self._edit_time >= REPORT_PERIOD_S
        self._latest, self._edit_time = view.document, now
        if rested:  # the first edit after a rest at once; a stream's last once it rests
            self._update(view.document)

    def stale(self) -> bool:
        """Whether the report shown is of an older document than the last one refreshed."""
        return self._latest is not None and (
            self._shown is None or self._shown[0] is not self._latest
        )

    def draw(self, t: float, view: View) -> None:
        """Bring a stale report up to date (once the throttle period has passed)."""
        if self.stale() and time.monotonic() - self._edit_time >= REPORT_PERIOD_S:
            self._update(self._latest)
        r = self.measured.result
        shown = self._shown
        if r is not None and shown is not None and r.document is shown[0]:
            if r.board_format == shown[1]:
                text = chi_text(r)
                if self.chi.content != text:
                    self.chi.content = text

    def _update(self, doc: MotionDocument | None) -> None:
        fmt = str(self.format.value)
        self.measure.disabled = fmt == "json"  # exact: nothing to measure
        if doc is None or (self._shown is not None and self._shown == (doc, fmt)):
            return
        self._shown = (doc, fmt)
        self.chi.content = ""
        try:
            self.report.content = error_text(self._ctx.robot, doc, fmt)
        except StudioError as e:
            self.report.content = f"**cannot export:** {e}"
            return
        if fmt != "json" and doc.program is not None and self._ctx.session.program_status().fresh:
            self.measure_now(MEASURE_DELAY_S)  # a fresh program: measured once it rests

    def send(self, client) -> None:
        """Send the exported file to ``client`` as a download (a notice if it cannot be)."""
        if client is None:
            return
        doc, fmt = self._ctx.session.document, str(self.format.value)
        motion = doc.drawn
        try:
            data = export_bytes(self._ctx.robot, doc, fmt)
        except StudioError as e:
            notify(self._ctx.server, client, "Not exported", str(e), color="red")
            return
        name = (motion.name or "motion").replace("/", "_") + SUFFIX[fmt]
        client.send_file_download(name, data, save_immediately=True)
