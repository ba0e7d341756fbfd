"""Loaded robots shared within a process: compiling a model once per robot name is enough."""

from __future__ import annotations

import threading

from engine.robot.robot import Robot, load_robot

_ROBOTS: dict[str, Robot] = {}
_ROBOTS_LOCK = threading.Lock()


def cached_robot(name: str) -> Robot:
    """The loaded robot ``name`` (as ``load_robot``), loaded once per process, thread-safe."""
    with _ROBOTS_LOCK:
        if name not in _ROBOTS:
            _ROBOTS[name] = load_robot(name)
        return _ROBOTS[name]
