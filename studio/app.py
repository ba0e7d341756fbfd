"""Starts the studio server: the robot in the scene, served on loopback by default."""

from __future__ import annotations

import logging
import threading

import viser

from engine.robot import load_robot
from studio.scene import RobotView

log = logging.getLogger(__name__)


def start_studio(
    host: str = "127.0.0.1", port: int = 8080, robot: str = "khr1-21"
) -> viser.ViserServer:
    """Start a studio server on ``host:port`` showing ``robot`` in its home pose; returns it."""
    if host not in ("127.0.0.1", "localhost", "::1"):
        log.warning("the studio is bound to %s: anyone who can reach it can edit", host)
    r = load_robot(robot)
    server = viser.ViserServer(host=host, port=port, label="gaitstudio")
    server.scene.add_grid("/floor", width=1.0, height=1.0, cell_size=0.05)
    view = RobotView(server, r)
    view.show_qpos(r.home_qpos())
    server.gui.add_markdown(f"**gaitstudio** — {r.name}, {r.n_joints} servos, home pose")
    log.info("studio on http://%s:%d", host, server.get_port())
    return server


def serve_forever(host: str, port: int, robot: str) -> None:
    """Run the studio until interrupted."""
    server = start_studio(host, port, robot)
    try:
        threading.Event().wait()
    finally:
        server.stop()
