"""Loaded robots shared within a process: compiling a model once per robot model is enough."""

from __future__ import annotations

import threading
from typing import Any

from engine.robot.robot import Robot, load_robot, load_robot_spec

_ROBOTS: dict[str, Robot] = {}
_ROBOTS_LOCK = threading.Lock()


def cached_robot(name: str, spec: dict[str, Any] | None = None) -> Robot:
    """The loaded robot ``name`` (as ``load_robot``), or the model ``spec`` describes (an
    overlay, ``--set`` values: ``Robot.robot_spec()``), loaded once per process, thread-safe."""
    key = name if not spec else f"{name}|{spec.get('model_id')}"
    with _ROBOTS_LOCK:
        if key not in _ROBOTS:
            _ROBOTS[key] = load_robot_spec(spec) if spec else load_robot(name)
        return _ROBOTS[key]
