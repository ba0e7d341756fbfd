"""A worker: slots that claim queued jobs, run them, and re-queue jobs whose worker died."""

from __future__ import annotations

import logging
import os
import socket
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from engine.errors import JobError
from engine.jobs.job_runner import run_claimed
from engine.jobs.store import JobStore

log = logging.getLogger(__name__)


def _env_float(name: str, default: float) -> float:
    raw = os.environ.get(name)
    if raw is None or raw == "":
        return default
    try:
        return float(raw)
    except ValueError:
        raise JobError(f"${name} must be a number of seconds, got {raw!r}") from None


@dataclass(frozen=True)
class WorkerSettings:
    """How a worker behaves; intervals in seconds.

    Attributes:
        concurrency: jobs run at once (one thread each; the simulations release the GIL).
        heartbeat_interval: how often a running job's heartbeat is touched [s].
        stale_after: a running job silent this long is presumed orphaned and re-queued [s].
        poll_interval: how often an idle slot looks for work [s].
        max_jobs: stop after this many jobs (all slots together); None: no limit.
        exit_when_idle: stop once the queue is empty (batch use: drain the queue and exit).
    """

    concurrency: int = 1
    heartbeat_interval: float = 5.0
    stale_after: float = 30.0
    poll_interval: float = 1.0
    max_jobs: int | None = None
    exit_when_idle: bool = False

    def __post_init__(self) -> None:
        if self.concurrency < 1:
            raise JobError(f"concurrency must be at least 1, got {self.concurrency}")
        if not self.heartbeat_interval > 0 or not self.poll_interval > 0:
            raise JobError("heartbeat and poll intervals must be positive seconds")
        if not self.stale_after > 2 * self.heartbeat_interval:
            raise JobError(
                f"stale_after ({self.stale_after} s) must exceed twice the heartbeat interval "
                f"({self.heartbeat_interval} s), else live jobs get re-queued"
            )

    @classmethod
    def from_env(cls, **overrides: Any) -> WorkerSettings:
        """Defaults, then $GAITSTUDIO_HEARTBEAT / _STALE_AFTER / _POLL [s], then ``overrides``."""
        values: dict[str, Any] = {
            "heartbeat_interval": _env_float("GAITSTUDIO_HEARTBEAT", cls.heartbeat_interval),
            "stale_after": _env_float("GAITSTUDIO_STALE_AFTER", cls.stale_after),
            "poll_interval": _env_float("GAITSTUDIO_POLL", cls.poll_interval),
        }
        values.update({k: v for k, v in overrides.items() if v is not None})
        return cls(**values)


class Worker:
    """Runs jobs from the store at ``store_path`` until :meth:`stop` (or idle/max_jobs)."""

    def __init__(
        self,
        store_path: str | os.PathLike,
        settings: WorkerSettings = WorkerSettings(),
        *,
        backend: Any = None,
        name: str | None = None,
    ) -> None:
        self.store_path = Path(store_path)
        self.settings = settings
        self.backend = backend
        self.name = name or f"{socket.gethostname()}:{os.getpid()}"
        self._stop = threading.Event()
        self._count_lock = threading.Lock()
        self.jobs_started = 0
        self.failures: list[str] = []  # why slots stopped on an error of their own (not a job's)
        JobStore(self.store_path).close()  # refuse a bad store file before any thread starts

    def stop(self) -> None:
        """Ask every slot to stop: running jobs are handed back to the queue (not failed)."""
        self._stop.set()

    def run(self) -> int:
        """Run the slots until stopped; returns the number of jobs this worker started.

        A bad job fails alone (its reason stored) and the slot goes on; a slot that fails itself
        (the store became unusable, …) stops the worker: ``failures`` says why.
        """
        n = self.settings.concurrency
        log.info("worker %s: %d slot(s) on %s", self.name, n, self.store_path)
        threads = [
            threading.Thread(target=self._slot, args=(i,), name=f"slot-{i}", daemon=True)
            for i in range(self.settings.concurrency)
        ]
        for t in threads:
            t.start()
        for t in threads:
            while t.is_alive():
                t.join(0.2)
        return self.jobs_started

    def _take_budget(self) -> bool:
        with self._count_lock:
            limit = self.settings.max_jobs
            if limit is not None and self.jobs_started >= limit:
                return False
            self.jobs_started += 1
            return True

    def _slot(self, index: int) -> None:
        try:
            self._slot_loop(index)
        except Exception as e:  # the slot itself failed: stop the worker, say why, exit non-zero
            log.exception("worker %s slot %d failed", self.name, index)
            with self._count_lock:
                self.failures.append(f"slot {index}: {type(e).__name__}: {e}")
            self._stop.set()

    def _slot_loop(self, index: int) -> None:
        s = self.settings
        slot_name = f"{self.name}/{index}"
        with JobStore(self.store_path) as store:
            while not self._stop.is_set():
                store.requeue_stale(s.stale_after)
                if not self._take_budget():
                    return
                claimed = store.claim(slot_name)
                if claimed is None:
                    with self._count_lock:
                        self.jobs_started -= 1
                    if s.exit_when_idle:
                        return
                    self._stop.wait(s.poll_interval)
                    continue
                job, claim = claimed
                log.info("%s: job %d attempt %d", slot_name, job.id, claim.attempt)
                state = run_claimed(
                    store,
                    job,
                    claim,
                    heartbeat_interval=s.heartbeat_interval,
                    shutdown=self._stop,
                    backend=self.backend,
                )
                log.info("%s: job %d -> %s", slot_name, job.id, state or "handed back")
