"""Export panel: download the document as HTH CSV, HTH3 .RCB or native JSON, with the
quantisation's timing and angle errors shown before the download."""

from __future__ import annotations

import logging
import tempfile
import time
from pathlib import Path

import numpy as np

from engine.errors import StudioError
from engine.formats.khr1 import quantise_motion
from engine.formats.khr1.exchange import export_motion
from engine.motion import Motion
from studio import documents
from studio.panels import Panel, PanelContext, notify
from studio.session import View

log = logging.getLogger(__name__)

FORMATS = ("hth-csv", "rcb3", "json")
REPORT_PERIOD_S = 0.25  # s: while edits stream in, the report is recomputed at most this often
SUFFIX = {"hth-csv": ".csv", "rcb3": ".RCB", "json": ".json"}


def export_bytes(robot, motion: Motion, fmt: str) -> bytes:
    """The file ``motion`` exports to in ``fmt`` (board formats through engine.formats)."""
    if fmt == "json":
        return documents.dump(motion)

    with tempfile.TemporaryDirectory(prefix="gaitstudio-export-") as tmp:
        path = Path(tmp) / f"motion{SUFFIX[fmt]}"
        files, _ = export_motion(motion, robot, fmt, path)
        return files[0].read_bytes()


def error_text(robot, motion: Motion, fmt: str) -> str:
    """Markdown: what quantisation to ``fmt`` does to the motion (worst timing/angle error)."""
    if fmt == "json":
        return "native JSON: exact (no quantisation)"

    played, report = quantise_motion(motion, robot, fmt)
    s = report.summary()
    worst = max(s["keyframes"], key=lambda k: abs(k["tau_error_s"]), default=None)
    at = f" (keyframe {worst['keyframe']})" if worst else ""
    return (
        f"**{fmt}** ({report.profile} profile): worst timing error "
        f"{1000 * report.max_tau_error_s:.1f} ms{at}; duration {motion.duration:.3f} s → "
        f"{played.duration:.3f} s; worst angle error {report.max_angle_error_deg:.3f}°"
    )


class ExportPanel(Panel):
    """The *Export* folder: format, the error report (throttled while edits stream), *Download*."""

    def __init__(self, ctx: PanelContext) -> None:
        self._ctx = ctx
        gui = ctx.server.gui
        with gui.add_folder("Export", expand_by_default=False):
            self.format = gui.add_dropdown("Format", FORMATS, initial_value="hth-csv")
            self.report = gui.add_markdown("")
            self.download = gui.add_button("Download export")
        self._shown: tuple[Motion, str] | None = None
        self._latest: Motion | None = None  # the document last given to refresh
        self._time = -np.inf  # monotonic time [s] of the last report computed
        self.format.on_update(lambda e: self._update(self._ctx.session.motion))
        self.download.on_click(lambda e: self.send(e.client))

    def refresh(self, view: View) -> None:
        """Recompute the error report for a changed document, at most every REPORT_PERIOD_S
        (a drag streams edits); ``stale`` says when the shown report lags the document."""
        self._latest = view.motion
        if time.monotonic() - self._time >= REPORT_PERIOD_S:
            self._time = time.monotonic()
            self._update(view.motion)

    def stale(self) -> bool:
        """Whether the report shown is of an older document than the last one refreshed."""
        return self._latest is not None and (
            self._shown is None or self._shown[0] is not self._latest
        )

    def draw(self, t: float, view: View) -> None:
        """Bring a stale report up to date (once the throttle period has passed)."""
        if self.stale() and time.monotonic() - self._time >= REPORT_PERIOD_S:
            self._time = time.monotonic()
            self._update(self._latest)

    def _update(self, motion: Motion) -> None:
        fmt = str(self.format.value)
        if self._shown == (motion, fmt):
            return
        self._shown = (motion, fmt)
        try:
            self.report.content = error_text(self._ctx.robot, motion, fmt)
        except StudioError as e:
            self.report.content = f"**cannot export:** {e}"

    def send(self, client) -> None:
        """Send the exported file to ``client`` as a download (a notice if it cannot be)."""
        if client is None:
            return
        motion, fmt = self._ctx.session.motion, str(self.format.value)
        try:
            data = export_bytes(self._ctx.robot, motion, fmt)
        except StudioError as e:
            notify(self._ctx.server, client, "Not exported", str(e), color="red")
            return
        name = (motion.name or "motion").replace("/", "_") + SUFFIX[fmt]
        client.send_file_download(name, data, save_immediately=True)
