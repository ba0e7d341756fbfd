"""GUI panels: small builders whose callbacks only send commands to the Session."""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass

import viser

from engine.errors import StudioError
from engine.robot import Robot
from studio.session import Session

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class PanelContext:
    """What every panel needs: the server (shared GUI), the session and the robot."""

    server: viser.ViserServer
    session: Session
    robot: Robot

    def run(self, client: viser.ClientHandle | None, command: Callable, *args) -> None:
        """Run a session command; a StudioError becomes a notice to ``client`` (or everyone)."""
        try:
            command(*args)
        except StudioError as e:
            log.info("refused: %s", e)
            notify(self.server, client, "Not done", str(e), color="red")


def notify(server, client, title: str, body: str, color: str = "blue") -> None:
    """Show a notice to one client (or all clients when ``client`` is None)."""
    target = client if client is not None else server
    target.add_notification(title, body, color=color, auto_close_seconds=8.0)
