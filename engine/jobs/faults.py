"""Fault injection for the job store's tests: SIGKILL the process at a chosen write.

Only active when ``$GAITSTUDIO_FAULT_KILL_AT_WRITE`` is set (the tests set it for the worker
processes they kill); a normal run never sets it and every call here is a no-op.
"""

from __future__ import annotations

import itertools
import logging
import os
import signal
import threading

log = logging.getLogger(__name__)

# Tests only: "N" SIGKILLs this process just before the commit of its N-th job write (claim,
# note, iteration, finish, release; heartbeats and re-queues are timed, not sequenced, and are
# not counted), "N:after" just after that commit. Unset in normal use.
FAULT_ENV = "GAITSTUDIO_FAULT_KILL_AT_WRITE"
_writes = itertools.count(1)
_writes_lock = threading.Lock()


def _fault_spec() -> tuple[int, str] | None:
    raw = os.environ.get(FAULT_ENV, "")
    if not raw:
        return None
    n, _, when = raw.partition(":")
    return int(n), when or "before"


_FAULT = _fault_spec()


def write_number(counted: bool) -> int:
    """The number of this counted write in the process (0 when faults are off or uncounted)."""
    if _FAULT is None or not counted:
        return 0
    with _writes_lock:
        return next(_writes)


def fault_point(n: int, when: str) -> None:
    """The fault injection point of the write path: SIGKILL at write ``n`` if asked (tests)."""
    if _FAULT is not None and (n, when) == _FAULT:
        log.warning("fault injection: SIGKILL %s the commit of write %d", when, n)
        os.kill(os.getpid(), signal.SIGKILL)
