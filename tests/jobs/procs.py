"""Helpers for the tests that run real `gaitstudio worker` processes on a real enhancer."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from engine.jobs import JobStore
from engine.motion import Motion

STARTED: list[subprocess.Popen] = []  # processes started by the running test

# Short intervals so a dead worker is noticed within a couple of seconds [s].
FAST_ENV = {
    "GAITSTUDIO_HEARTBEAT": "0.2",
    "GAITSTUDIO_STALE_AFTER": "4.0",
    "GAITSTUDIO_POLL": "0.1",
}

# A tiny enhancement: two shoulder angles of keyframe 1, so a gradient is three simulations.
TINY = {
    "method": "lm",
    "max_iter": 2,
    "free_keyframes": [1],
    "free_joints": ["left_shoulder_roll", "right_shoulder_roll"],
    "free_intervals": [],
    "threads": 1,
}

# Long enough to be caught running (~0.7 s per iteration): keyframe 1 and τ free, no early stop.
LONG = {**TINY, "free_joints": None, "free_intervals": None, "gtol": 0.0, "ftol": 0.0}


def arm_motion(robot) -> Motion:
    """Standing, both arms swung out fast (0.25 s) and back: the servos lag, so χ > 0 [rad]."""
    theta = np.tile(robot.joints.home, (3, 1))
    for name in ("left_shoulder_roll", "right_shoulder_roll"):
        theta[1, robot.joints.index(name)] = 1.2
    return Motion(
        robot.name, robot.joints.names, theta, [0.25, 0.25], ("left_foot",) * 2, name="arms"
    )


def start_worker(
    data_dir: Path, *args: str, log_name: str = "worker", env: dict[str, str] | None = None
) -> subprocess.Popen:
    """Start `gaitstudio worker` as a real process on the store in ``data_dir`` (``env``: more
    environment variables, e.g. a fault injection point)."""
    env = {**os.environ, **FAST_ENV, **(env or {})}
    log = (data_dir / f"{log_name}-{time.monotonic_ns()}.log").open("wb")
    cmd = [
        sys.executable,
        "-m",
        "app",
        "-v",
        "--data-dir",
        str(data_dir),
        "worker",
        *args,
    ]  # INFO: its log lines
    return _spawn(cmd, env, log)


def _spawn(cmd: list[str], env: dict, log) -> subprocess.Popen:
    """Start ``cmd`` in its own process group (it and its children), remembered for cleanup."""
    proc = subprocess.Popen(
        cmd, env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True
    )
    STARTED.append(proc)
    return proc


def kill_started() -> None:
    """SIGKILL the process group of every process a test started that is still running."""
    while STARTED:
        proc = STARTED.pop()
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


def start_serve(data_dir: Path) -> subprocess.Popen:
    """Start `gaitstudio serve --workers 1` (studio on a free loopback port) on ``data_dir``."""
    env = {**os.environ, **FAST_ENV}
    log = (data_dir / f"worker-serve-{time.monotonic_ns()}.log").open("wb")
    cmd = [sys.executable, "-m", "app", "--data-dir", str(data_dir), "serve", "--port", "0",
           "--workers", "1"]  # fmt: skip
    return _spawn(cmd, env, log)


def wait_for(predicate, timeout: float, what: str, interval: float = 0.05):
    """Poll ``predicate()`` until truthy (returned) or fail after ``timeout`` [s]."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(interval)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


def all_terminal(store: JobStore, ids) -> bool:
    """True once every job in ``ids`` has ended."""
    return all(store.get(i).state.terminal for i in ids)


def worker_logs(data_dir: Path) -> str:
    """Every worker log in ``data_dir`` (for failure messages)."""
    return "\n".join(p.read_text(errors="replace") for p in sorted(data_dir.glob("worker*.log")))


def gaitstudio(data_dir: Path, *args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    """Run the `gaitstudio` command line as a real process on the store in ``data_dir``."""
    cmd = [sys.executable, "-m", "app", "--data-dir", str(data_dir), *args]
    env = {**os.environ, **FAST_ENV}
    return subprocess.run(
        cmd, capture_output=True, text=True, timeout=timeout, env=env, check=False
    )
