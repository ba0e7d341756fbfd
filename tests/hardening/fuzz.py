"""The fuzz suite's machinery: example counts, hostile values, a hang guard and a memory watch.

``GAITSTUDIO_FUZZ_EXAMPLES`` scales every property's ``max_examples`` (``make test`` runs the
small default; ``make bench``'s bench_fuzz raises it).
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading
import time
from datetime import timedelta

from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

SCALE = float(os.environ.get("GAITSTUDIO_FUZZ_EXAMPLES", "1"))
HANG_S = float(os.environ.get("GAITSTUDIO_FUZZ_HANG_S", "60"))  # one example longer: a hang
MEMORY_GROWTH_MAX = 1 << 30  # the must-show: below 1 GB


def fuzz_settings(examples: int, deadline_s: float):
    """Hypothesis settings: ``examples`` × SCALE examples, each within ``deadline_s``."""
    return settings(
        max_examples=max(1, int(examples * SCALE)),
        deadline=timedelta(seconds=deadline_s),
        database=None,
        derandomize=SCALE <= 1,  # make test: the same examples every run
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
    )


# Values that broke commands on main (issue 19): huge and odd numbers, odd digits, odd text.
HOSTILE_NUMBERS = [
    "0", "1", "-1", "2", "3.0", "1e9", "1e-12", "1e999", "-1e999", "nan", "inf", "-inf",
    "100000", str(2**63), str(-(2**63) - 1), "9" * 401, "9" * 5001, "1_0", "１０", "0x10",
    "", " ", "1e", "--", "٣", "2.5",
]  # fmt: skip
HOSTILE_TEXT = ["", "x", "\udcff", "a\x00b", "é", "../../etc/passwd", "-", "--help", "☃" * 50]
hostile_number = st.sampled_from(HOSTILE_NUMBERS) | st.integers().map(str) | st.floats().map(str)
hostile_text = st.sampled_from(HOSTILE_TEXT) | st.text(max_size=12)


json_values = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(-(10**30), 10**30)
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.text(max_size=8),
    lambda inner: (
        st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=6), inner, max_size=4)
    ),
    max_leaves=12,
)


class Hang(Exception):
    """An example ran longer than HANG_S seconds."""


@contextlib.contextmanager
def no_hang(seconds: float = HANG_S):
    """Raise Hang in the main thread if the body runs longer than ``seconds``."""

    def on_alarm(signum, frame):
        raise Hang(f"example still running after {seconds} s")

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGALRM, on_alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def current_rss_bytes() -> int:
    """This process's resident set size now [bytes] (Linux /proc)."""
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


class MemoryWatch:
    """Samples the RSS every 5 ms while open; ``growth`` is the peak above the start [bytes]."""

    def __init__(self) -> None:
        self.start = self.peak = current_rss_bytes()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        while not self._stop.is_set():
            self.peak = max(self.peak, current_rss_bytes())
            time.sleep(0.005)

    def __enter__(self) -> MemoryWatch:
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._thread.join()
        self.peak = max(self.peak, current_rss_bytes())

    @property
    def growth(self) -> int:
        """Peak RSS above the RSS when the watch started [bytes]."""
        return self.peak - self.start
