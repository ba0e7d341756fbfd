"""The studio's physics half: dynamics preview, enhancer jobs, compare & accept, export.

Built once by the Studio (studio/app.py); ``draw`` is called from its one redraw path with the
time being shown.
"""

from __future__ import annotations

import logging

from studio.jobs_view import JobsView
from studio.panels import PanelContext
from studio.panels.compare import ComparePanel
from studio.panels.dynamics import DynamicsPanel
from studio.panels.enhance import EnhancePanel
from studio.panels.export import ExportPanel
from studio.panels.jobs import JobsPanel
from studio.session import View

log = logging.getLogger(__name__)


class Part2:
    """The panels of part 2 and the job store view; ``panels`` get ``show(view)`` per change."""

    def __init__(self, ctx: PanelContext, data_dir, wake) -> None:
        self._wake = wake
        self.dynamics = DynamicsPanel(ctx, wake)
        self.jobs = JobsView(data_dir, self._job_changed)
        self.jobs.robot = ctx.robot  # jobs carry the studio's model (overlay, --set values)
        self.jobs_panel = JobsPanel(ctx, self.jobs)
        self.enhance = EnhancePanel(ctx, self.jobs, self.jobs_panel.select)
        self.compare = ComparePanel(ctx, self.jobs_panel, wake)
        self.export = ExportPanel(ctx)
        self.panels = [self.dynamics, self.enhance, self.jobs_panel, self.compare, self.export]

    def _job_changed(self, job_id: int) -> None:
        self.jobs_panel.refresh(job_id)
        self._wake()

    def draw(self, t: float, view: View) -> None:
        """Pose the ghost and the enhanced overlay at time t [s]."""
        self.dynamics.draw(t, view)
        r = self.dynamics.preview.result  # the document's simulation, if it is current
        self.compare.draw(t, view.motion, r if r is not None and r.motion is view.motion else None)

    def stop(self) -> None:
        """Stop the background threads and close the job store."""
        self.dynamics.stop()
        self.compare.stop()
        self.jobs.close()
