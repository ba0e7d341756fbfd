"""A placo HumanoidRobot for a robot variant, with placo's construction chatter sent to logging."""

from __future__ import annotations

import logging
import os
import sys
import tempfile

from engine.robot import Robot

log = logging.getLogger(__name__)

# placo's HumanoidRobot writes these to the C++ stderr on construction; they are expected here
# (segment boxes touch at the joints; the KHR-1 has no camera frames).
_PLACO_NOISE = (
    "WARNING: Robot has the following self collisions",
    "  -",
    "WARNING: Can't find head",
)


def quiet_placo_robot(robot: Robot):
    """``robot.placo_robot()`` with placo's construction chatter routed to logging (debug)."""
    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            probot = robot.placo_robot()
        finally:
            os.dup2(saved, 2)
            os.close(saved)
        tmp.seek(0)
        text = tmp.read().decode(errors="replace")
    for line in text.splitlines():
        level = logging.DEBUG if line.startswith(_PLACO_NOISE) else logging.WARNING
        log.log(level, "placo: %s", line)
    return probot
