"""The studio's sidebar: every GUI panel, built in order from one context, driven as one.

The panels follow the protocol of studio/panels/base.py; :data:`PANELS` is the one registry (a
panel module's panel is listed here, in the order its folder appears). The studio's redraw path
(studio/app.py) calls ``refresh`` once per session version, ``draw`` on every redraw, asks
``stale`` whether a throttled panel waits, and ``stop`` at shutdown.
"""

from __future__ import annotations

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
from studio.session import View

log = logging.getLogger(__name__)

P = TypeVar("P", bound=Panel)

PANELS: tuple[type[Panel], ...] = (
    DocumentPanel,
    LibraryPanel,
    HistoryPanel,
    KeyframePanel,
    JointPanel,
    IKPanel,
    PlaybackPanel,
    DynamicsPanel,
    JobsPanel,
    EnhancePanel,
    ComparePanel,
    ExportPanel,
)


class Sidebar:
    """One instance of every registered panel, built from ``ctx`` in registry order."""

    def __init__(self, ctx: PanelContext, kinds: tuple[type[Panel], ...] = PANELS) -> None:
        self._panels: dict[type[Panel], Panel] = {}
        for kind in kinds:
            self._panels[kind] = kind(ctx)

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
