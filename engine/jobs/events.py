"""Following the job store's event stream from a cursor (what the studio streams χ from).

An event's ``id`` is its cursor: ask for the events after the last one you saw. Waiting does not
re-read any table while nothing changed: it watches SQLite's ``PRAGMA data_version`` (bumped by
every commit of another connection) and only then runs one indexed ``id > cursor`` query.

    feed = EventFeed(store, job_id=7)            # or cursor=store.last_event_id() to skip the past
    for event in feed.wait(timeout=1.0):         # [] after 1 s of silence
        if event.kind == "iteration": plot(event.data["iteration"], event.data["chi"])

    sub = subscribe(data_dir, on_event, job_id=7)   # callback on a background thread
    sub.stop()
"""

from __future__ import annotations

import logging
import os
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path

from engine.jobs.records import JobEvent, JobState
from engine.jobs.store import JobStore
from engine.paths import job_store_path

log = logging.getLogger(__name__)

TERMINAL_KINDS = frozenset(str(s) for s in JobState if s.terminal)
CHECK_INTERVAL = 0.05  # [s] between data_version checks while waiting


class EventFeed:
    """New events of one job (or of all jobs) since a cursor; not thread-safe, one per reader."""

    def __init__(self, store: JobStore, job_id: int | None = None, cursor: int = 0) -> None:
        self.store = store
        self.job_id = job_id
        self.cursor = int(cursor)
        self._seen_version: tuple[int, int] | None = None

    def poll(self, limit: int = 1000) -> list[JobEvent]:
        """The events after the cursor (at most ``limit``), advancing the cursor past them."""
        events = self.store.events(self.cursor, self.job_id, limit)
        if events:
            self.cursor = events[-1].id
        return events

    def wait(self, timeout: float, limit: int = 1000) -> list[JobEvent]:
        """Block up to ``timeout`` [s] for events after the cursor; [] if none came."""
        deadline = time.monotonic() + timeout
        while True:
            version = self.store.change_token()
            if version != self._seen_version:
                self._seen_version = version
                events = self.poll(limit)
                if events:
                    return events
            left = deadline - time.monotonic()
            if left <= 0:
                return []
            time.sleep(min(CHECK_INTERVAL, left))

    def follow(
        self, stop: threading.Event | None = None, until_terminal: bool = True
    ) -> Iterator[JobEvent]:
        """Yield events as they come, until ``stop`` is set or (one job) it ends."""
        while stop is None or not stop.is_set():
            for event in self.wait(0.5):
                yield event
                if until_terminal and self.job_id is not None and event.kind in TERMINAL_KINDS:
                    return


class Subscription:
    """A background thread delivering events to a callback; ``stop()`` ends it."""

    def __init__(self, thread: threading.Thread, stop_event: threading.Event) -> None:
        self._thread = thread
        self._stop = stop_event

    def stop(self, timeout: float = 5.0) -> None:
        """Stop delivering and wait for the thread to end."""
        self._stop.set()
        self._thread.join(timeout)

    @property
    def alive(self) -> bool:
        """True while the thread runs."""
        return self._thread.is_alive()


def subscribe(
    data_dir: str | os.PathLike | None,
    callback: Callable[[JobEvent], None],
    *,
    job_id: int | None = None,
    cursor: int = 0,
    store_path: Path | None = None,
) -> Subscription:
    """Call ``callback(event)`` on a background thread for every event after ``cursor``."""
    stop_event = threading.Event()
    path = store_path or job_store_path(data_dir)

    def run() -> None:
        with JobStore(path) as store:
            feed = EventFeed(store, job_id, cursor)
            for event in feed.follow(stop_event, until_terminal=False):
                callback(event)

    thread = threading.Thread(target=run, name="gaitstudio-job-events", daemon=True)
    thread.start()
    return Subscription(thread, stop_event)
