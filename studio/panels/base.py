"""The panel protocol: what every GUI panel of the studio is and the one context it is built from.

A panel is built once from a :class:`PanelContext` (its GUI controls go into the shared GUI, its
callbacks send commands to the session), then follows one lifecycle driven by the studio's one
redraw path (studio/app.py):

- ``refresh(view)`` after the session changed (a new version: an edit, a selection, undo);
- ``draw(t, view)`` on every redraw, with the time [s] being shown (the playhead or the selected
  keyframe's time), for what follows the time or a background result rather than the document;
- ``stale()`` says it has a throttled update waiting (the redraw loop comes back for it soon);
- ``stop()`` at shutdown.

A panel overrides only the steps it takes part in; nothing else calls into a panel's privates.
"""

from __future__ import annotations

import logging
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import viser

from engine.errors import StudioError
from engine.robot import Robot
from studio.jobs_view import JobsView
from studio.preview_service import PreviewService
from studio.session import Session, View

if TYPE_CHECKING:
    from studio.workspaces import Workspaces

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class PanelContext:
    """What every panel is built from: the server (shared GUI and scene), the session (the one
    document, commands only), the robot, ``wake`` (ask the redraw loop for a redraw soon), the
    studio's one dynamics ``preview`` service, its ``jobs`` (the job store view), its
    ``data_dir`` (None: ``$GAITSTUDIO_DATA``, else the user's; the motion library lives there)
    its ``board_port`` (the serial port of `serve --board-port`; None: no uploads) and the
    process's ``workspaces`` (studio/workspaces.py; None: this studio opens no others)."""

    server: viser.ViserServer
    session: Session
    robot: Robot
    wake: Callable[[], None]
    preview: PreviewService
    jobs: JobsView
    data_dir: str | Path | None = None
    board_port: str | None = None
    workspaces: Workspaces | None = None

    def run(self, client: viser.ClientHandle | None, command: Callable, *args) -> None:
        """Run a session command; a StudioError becomes a notice to ``client`` (or everyone)."""
        try:
            command(*args)
        except StudioError as e:
            log.info("refused: %s", e)
            notify(self.server, client, "Not done", str(e), color="red")


class Panel(ABC):
    """One GUI panel: built from the context, refreshed per session change, drawn per redraw,
    stopped at shutdown (the steps it has no part in do nothing)."""

    @abstractmethod
    def __init__(self, ctx: PanelContext) -> None:
        """Add the panel's controls (and scene nodes) and connect their callbacks."""

    def refresh(self, view: View) -> None:  # noqa: B027 (a step a panel may take no part in)
        """Reflect a changed session ``view`` (called once per new session version)."""

    def draw(self, t: float, view: View) -> None:  # noqa: B027
        """Follow the time ``t`` [s] being shown and background results (every redraw)."""

    def stale(self) -> bool:
        """Whether a throttled update waits to be drawn (the loop redraws again shortly)."""
        return False

    def stop(self) -> None:  # noqa: B027
        """Release what the panel started (at shutdown)."""


def notify(server, client, title: str, body: str, color: str = "blue") -> None:
    """Show a notice to one client (or all clients when ``client`` is None)."""
    targets = [client] if client is not None else list(server.get_clients().values())
    for target in targets:  # viser's notifications are per client
        target.add_notification(title, body, color=color, auto_close_seconds=8.0)
