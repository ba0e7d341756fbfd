"""Local worker processes for `gaitstudio serve`: started with the studio, stopped with it."""

from __future__ import annotations

import logging
import os
import signal
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

from engine.jobs.store import JobStore
from engine.paths import job_store_path

log = logging.getLogger(__name__)


@dataclass
class LocalWorkers:
    """Handle on the `gaitstudio worker` subprocesses started by :func:`start_local_workers`."""

    store_path: Path
    processes: list[subprocess.Popen] = field(default_factory=list)

    @property
    def pids(self) -> list[int]:
        """The worker processes' ids."""
        return [p.pid for p in self.processes]

    def stop(self, timeout: float = 10.0) -> None:
        """SIGTERM the workers (their jobs go back to the queue); SIGKILL after ``timeout`` [s]."""
        for p in self.processes:
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
        for p in self.processes:
            try:
                p.wait(timeout)
            except subprocess.TimeoutExpired:
                log.warning("worker %d did not stop in %.0f s; killing it", p.pid, timeout)
                p.kill()
                p.wait()
        self.processes.clear()


def start_local_workers(
    data_dir: str | os.PathLike | None, n: int, *, concurrency: int = 1
) -> LocalWorkers:
    """Start ``n`` `gaitstudio worker` processes on the job store in ``data_dir``."""
    path = job_store_path(data_dir)
    JobStore(path).close()  # create/migrate once, and refuse a bad file before spawning
    handle = LocalWorkers(path)
    cmd = [sys.executable, "-m", "app", "--data-dir", str(path.parent), "worker"]
    cmd += ["--concurrency", str(concurrency)]
    for _ in range(n):
        handle.processes.append(subprocess.Popen(cmd, stdin=subprocess.DEVNULL))
    log.info("started %d local worker(s): pids %s", n, handle.pids)
    return handle
