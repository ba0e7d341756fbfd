"""The studio's sidebar: every GUI panel, built in order from one context, driven as one.

The panels follow the protocol of studio/panels/base.py; :data:`LAYOUT` is the one registry:
where each panel goes and in which order. The main panel (docked right) has the document and the
keyframe controls at its top, always in view, then one tab per kind of work (:data:`TABS`); the
timeline (keyframe handles, lanes, playhead) is its own panel, floating along the bottom of the
3D view. The studio's redraw path (studio/app.py) calls ``refresh`` once per session version,
``draw`` on every redraw, asks ``stale`` whether a throttled panel waits, and ``stop`` at shutdown.
"""

from __future__ import annotations

import contextlib
import logging
from collections.abc import Iterator
from typing import TypeVar, cast

from studio.panels import Panel, PanelContext
from studio.panels.compare import ComparePanel
from studio.panels.document import DocumentPanel
from studio.panels.dynamics import DynamicsPanel
from studio.panels.enhance import EnhancePanel
from studio.panels.export import ExportPanel
from studio.panels.history import HistoryPanel
from studio.panels.ik import IKPanel
from studio.panels.jobs import JobsPanel
from studio.panels.joints import JointPanel
from studio.panels.keyframes import KeyframePanel
from studio.panels.library import LibraryPanel
from studio.panels.playback import PlaybackPanel
from studio.panels.program import ProgramPanel
from studio.panels.timeline import TimelinePanel
from studio.session import View

log = logging.getLogger(__name__)

P = TypeVar("P", bound=Panel)

TOP = "top"  # the main panel, above the tabs: always in view
TIMELINE = "timeline"  # the floating timeline panel
TABS = ("Pose", "Dynamics", "Enhance & jobs", "Export", "Library")
LAYOUT: tuple[tuple[str, tuple[type[Panel], ...]], ...] = (
    (TOP, (DocumentPanel, KeyframePanel)),
    (TIMELINE, (TimelinePanel, PlaybackPanel)),
    ("Pose", (JointPanel, IKPanel, HistoryPanel)),
    ("Dynamics", (DynamicsPanel,)),
    ("Enhance & jobs", (EnhancePanel, JobsPanel, ComparePanel)),
    ("Export", (ProgramPanel, ExportPanel)),
    ("Library", (LibraryPanel,)),
)
PANELS: tuple[type[Panel], ...] = tuple(kind for _, kinds in LAYOUT for kind in kinds)
MAIN_WIDTH_PX = 430  # the main panel's width [CSS px]
TIMELINE_BOX_PX = (8, -8, 820)  # the timeline's x, y (negative: from the bottom), width [CSS px]


class Sidebar:
    """One instance of every registered panel, built from ``ctx`` in registry order."""

    def __init__(self, ctx: PanelContext, layout=LAYOUT) -> None:
        gui = ctx.server.gui
        self._panels: dict[type[Panel], Panel] = {}
        gui.main_panel.dock_right()
        gui.main_panel.set_width(MAIN_WIDTH_PX)
        self.timeline = gui.add_panel()
        tabs = None
        self.tabs: dict[str, object] = {}
        for place, kinds in layout:
            if place == TOP:
                container = contextlib.nullcontext()
            elif place == TIMELINE:
                container = self.timeline.add_tab("Timeline")
            else:
                tabs = tabs or gui.add_tab_group()
                container = self.tabs[place] = tabs.add_tab(place)
            with container:
                for kind in kinds:
                    self._panels[kind] = kind(ctx)
        x, y, width = TIMELINE_BOX_PX
        self.timeline.float(x=x, y=y, width=width)

    def __getitem__(self, kind: type[P]) -> P:
        """The panel of class ``kind``."""
        return cast(P, self._panels[kind])

    def __iter__(self) -> Iterator[Panel]:
        """The panels in registry order."""
        return iter(self._panels.values())

    def refresh(self, view: View) -> None:
        """Every panel reflects the changed session ``view``."""
        for panel in self:
            panel.refresh(view)

    def draw(self, t: float, view: View) -> None:
        """Every panel follows the time ``t`` [s] being shown and its background results."""
        for panel in self:
            panel.draw(t, view)

    def stale(self) -> bool:
        """Whether some panel has a throttled update waiting."""
        return any(panel.stale() for panel in self)

    def stop(self) -> None:
        """Stop every panel (a failure is logged; the others still stop)."""
        for panel in self:
            try:
                panel.stop()
            except Exception:
                log.exception("stopping %s failed", type(panel).__name__)
