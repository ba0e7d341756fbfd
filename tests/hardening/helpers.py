"""Shared pieces of the hardening tests: a small valid motion document and peak-memory probes."""

from __future__ import annotations

import functools
import json
import resource
from pathlib import Path

import numpy as np

from engine.formats.native import motion_to_dict
from engine.motion import Motion
from engine.robot import load_robot

ROOT = Path(__file__).resolve().parents[2]
MEMORY_LIMIT_BYTES = 1 << 30  # the fuzz must-show: the process stays below 1 GB


@functools.cache
def cached_robot(name: str):
    """A shipped robot, loaded once per test process."""
    return load_robot(name)


def small_motion(robot_name: str = "khr1-21", tau: float = 0.3, n: int = 3) -> Motion:
    """Home, a small knee bend, home again: ``n`` phases of ``tau`` seconds on the left foot."""
    r = cached_robot(robot_name)
    theta = np.tile(r.joints.home, (n + 1, 1))
    theta[1:n, r.joints.index("left_knee")] += 0.1
    return Motion(r.name, r.joints.names, theta, [tau] * n, ("left_foot",) * n, name="small")


def small_document(robot_name: str = "khr1-21", **changes) -> dict:
    """The native-format document of :func:`small_motion`, top-level fields replaced."""
    return {**motion_to_dict(small_motion(robot_name)), **changes}


def write_document(path: Path, doc: dict | str) -> Path:
    """Write ``doc`` (a dict as JSON, or raw text) to ``path``."""
    path.write_text(doc if isinstance(doc, str) else json.dumps(doc), encoding="utf-8")
    return path


def peak_rss_bytes() -> int:
    """This process's peak resident set size so far [bytes] (Linux reports KiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
