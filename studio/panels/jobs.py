"""Jobs panel: the jobs with their state, the selected job's live χ plot (uPlot, log axis),
progress, gradient norm and simulations/s, *Cancel* and the HTML report download.

The plot lives in the shared GUI, so a reloaded page or a new tab is sent its full data at once.
"""

from __future__ import annotations

import logging
import threading

import numpy as np
import viser
from viser import uplot

from engine.errors import StudioError
from engine.reporting import job_report_html
from studio.jobs_view import HistoryPoint, JobRecord
from studio.panels import Panel, PanelContext, notify

log = logging.getLogger(__name__)

NONE = "(no jobs)"


def job_label(rec: JobRecord) -> str:
    """'#3 running · it 2 · χ 0.0123' for the job list."""
    j, n = rec.job, len(rec.history)
    chi = f" · χ {j.best_chi:.4g}" if j.best_chi is not None else ""
    return f"#{j.id} {j.state} · it {max(n - 1, 0)}{chi}"


def plot_data(history: list[HistoryPoint]) -> tuple[np.ndarray, np.ndarray]:
    """(iteration, χ) arrays of a history (a non-finite χ, a fall, is NaN: a gap)."""
    it = np.array([h.iteration for h in history], dtype=float)
    chi = np.array([np.nan if h.chi is None else h.chi for h in history], dtype=float)
    return it, chi


class JobsPanel(Panel):
    """The *Jobs* folder: the job shown (the job view's selection) follows the last launched one
    or the list; it is redrawn after every change of a job."""

    def __init__(self, ctx: PanelContext) -> None:
        self._ctx, self._jobs = ctx, ctx.jobs
        self._lock = threading.RLock()
        gui = ctx.server.gui
        with gui.add_folder("Jobs") as folder:
            self.list = gui.add_dropdown("Job", (NONE,), initial_value=NONE)
            self.progress = gui.add_progress_bar(0.0, animated=False)
            self.status = gui.add_markdown("")
            self._folder = folder
            self.plot: viser.GuiUplotHandle | None = None  # made with its first data (below)
            self.cancel = gui.add_button(
                "Cancel job", hint="stop the shown job (its best motion so far is kept)",
                disabled=True,
            )  # fmt: skip
            self.report = gui.add_button(
                "Download report", hint="the shown job's HTML report", disabled=True
            )
        self.list.on_update(lambda e: self._picked())
        self.cancel.on_click(lambda e: self.cancel_selected(e.client))
        self.report.on_click(lambda e: self._report(e.client))
        self._jobs.subscribe(self._job_changed)
        self.show_jobs()

    @property
    def selected(self) -> int | None:
        """The id of the job shown (None while there is none)."""
        return self._jobs.selected

    def select(self, job_id: int) -> None:
        """Show job ``job_id``."""
        self._jobs.select(job_id)

    def _job_changed(self, job_id: int) -> None:
        self.show_jobs(job_id)
        self._ctx.wake()

    def _picked(self) -> None:
        value = self.list.value
        if value.startswith("#"):
            job_id = int(value[1:].split()[0])
            if job_id != self.selected:
                self.select(job_id)

    def cancel_selected(self, client=None) -> None:
        """Cancel the shown job (a notice if it cannot be)."""
        if self.selected is None:
            return
        try:
            self._jobs.cancel(self.selected)
        except StudioError as e:
            notify(self._ctx.server, client, "Not cancelled", str(e), color="red")

    def show_jobs(self, job_id: int | None = None) -> None:
        """Redraw the list and, if ``job_id`` is the shown job (or None), its plot and status."""
        with self._lock:
            recs = [r for i in self._jobs.ids() if (r := self._jobs.record(i)) is not None]
            labels = tuple(job_label(r) for r in recs) or (NONE,)
            shown = next((r for r in recs if r.job.id == self.selected), None)
            with self._ctx.server.atomic():
                if tuple(self.list.options) != labels:
                    self.list.options = labels
                current = job_label(shown) if shown else NONE
                if self.list.value != current:
                    self.list.value = current
                if shown is None:
                    self.cancel.disabled = self.report.disabled = True
                elif job_id is None or job_id == shown.job.id:
                    self._show(shown)

    def plot_values(self) -> tuple[list[float], list[float]]:
        """The plotted (iterations, χ) as the browser was sent them ([] before any)."""
        if self.plot is None or not self.plot.visible:
            return [], []
        return [float(v) for v in self.plot.data[0]], [float(v) for v in self.plot.data[1]]

    def _plot(self, data: tuple[np.ndarray, np.ndarray]) -> None:
        """Update the χ plot; it is created with its first points (a uPlot made empty is not
        redrawn by viser's client when data arrive) and hidden while there are none."""
        if len(data[0]) == 0:
            if self.plot is not None:
                self.plot.visible = False
            return
        if self.plot is None:
            with self._folder:
                self.plot = self._ctx.server.gui.add_uplot(
                    data=data,
                    series=(
                        uplot.Series(label="iteration"),
                        uplot.Series(label="χ", stroke="#1f6fd0", width=2),
                    ),
                    scales={"x": uplot.Scale(time=False, auto=True), "y": uplot.Scale(distr=3)},
                    title="χ per iteration (log)",
                    aspect=1.6,
                    order=self.status.order + 0.5,
                )
            return
        self.plot.data = data
        self.plot.visible = True

    def _show(self, rec: JobRecord) -> None:
        j, h = rec.job, rec.history
        self._plot(plot_data(h))
        budget = max(int(j.settings.get("max_iter") or 1), 1)
        done = max(len(h) - 1, 0)
        terminal = j.state.terminal
        self.progress.value = 100.0 if terminal else min(100.0 * done / budget, 100.0)
        self.progress.animated = str(j.state) == "running"
        last = h[-1] if h else None
        lines = [f"**job {j.id}** {j.state} — attempt {j.attempts}/{j.max_attempts}"]
        if rec.requeued:
            lines.append(f"re-queued {rec.requeued}× (a worker died); resumed from its best")
        if last is not None:
            chi = "fell" if last.chi is None else f"{last.chi:.5g}"
            grad = "-" if last.grad_norm is None else f"{last.grad_norm:.3g}"
            lines.append(
                f"iteration {last.iteration}/{budget} · χ {chi} · ‖∇χ‖ {grad} · "
                f"{last.sims_per_s:.0f} sims/s"
            )
        if j.error:
            lines.append(f"*{j.error}*")
        self.cancel.disabled = terminal
        self.report.disabled = False
        self.status.content = "  \n".join(lines)

    def _report(self, client: viser.ClientHandle | None) -> None:
        job_id = self.selected
        if job_id is None or client is None:
            return
        notify(self._ctx.server, client, "Report", f"writing the report of job {job_id}…")

        def work() -> None:  # simulations: off the GUI's threads

            try:
                html = job_report_html(self._jobs.store, job_id)
            except StudioError as e:
                notify(self._ctx.server, client, "No report", str(e), color="red")
                return
            client.send_file_download(
                f"job-{job_id}-report.html", html.encode("utf-8"), save_immediately=True
            )

        threading.Thread(target=work, name="studio-report", daemon=True).start()
