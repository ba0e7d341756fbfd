"""Timeline commands on the session: retime a keyframe (drag its handle), select one (a click).

Retiming keyframe k to time t moves only that keyframe: the interval before it (τ_{k−1}) and the
one after it (τ_k, if k is not the last keyframe) change, every other keyframe keeps its time.
A drag streams many retimes of one keyframe; they share one undo group, so the whole drag is one
undo step (studio/history.py coalesces them). viser's multi-slider does not report where a drag
ends, so :class:`RetimeGestures` decides: retimes of the same keyframe with no other change of
the session between them and less than GESTURE_IDLE_S apart are one gesture, however slowly a
loaded browser sends them (and the page's mouse-up closes the group, as every gesture's:
studio/history.py).

A click on a keyframe (its handle, or its mark on the strip) reaches the server as the text
"k n" that the page's hook (studio/browser_hooks.py) writes into a hidden box; the page is a
client like any other, so :func:`select_clicked` takes only that form and a keyframe the motion
has, and ignores anything else with a log line.
"""

from __future__ import annotations

import logging
import math
import re
import time

import numpy as np

from engine import motion_edit as edit
from engine.errors import MotionError
from engine.motion import Motion
from studio import validation
from studio.session import Session

log = logging.getLogger(__name__)

TAU_MIN_S = 0.01  # [s] the shortest interval a retime leaves (the τ field's minimum)
GESTURE_IDLE_S = 10.0  # [s] a pause this long ends a drag's undo step
_CLICK = re.compile(r"([0-9]{1,6}) [0-9]{1,16}")  # "k n": keyframe k, the page's n-th click


def retimed(motion: Motion, k: int, t_s: float) -> Motion:
    """``motion`` with keyframe k (1…K) moved to time ``t_s`` [s], clipped so both neighbouring
    intervals stay ≥ TAU_MIN_S; the other keyframes keep their times."""
    K = motion.n_phases
    if not 1 <= k <= K:
        raise MotionError(f"keyframe {k} cannot be retimed: keyframe 0 is the start (t = 0 s)")
    times = np.asarray(motion.times, dtype=float)
    lo = times[k - 1] + TAU_MIN_S
    hi = times[k + 1] - TAU_MIN_S if k < K else math.inf
    t = float(np.clip(t_s, lo, hi))
    out = edit.set_tau(motion, k - 1, t - times[k - 1])
    if k < K:
        out = edit.set_tau(out, k, times[k + 1] - t)
    return out


class RetimeGestures:
    """Tells one handle drag from the next: :meth:`group` is the undo group of a retime."""

    def __init__(self) -> None:
        self._serial = 0
        self._last: tuple[int, int, float] | None = None  # (keyframe, version after, time [s])

    def group(self, session: Session, k: int) -> tuple[str, int]:
        """The undo group of retiming keyframe k now: the last one's if it continues it."""
        now = time.monotonic()
        last = self._last
        if last is None or last[:2] != (k, session.version) or now - last[2] > GESTURE_IDLE_S:
            self._serial += 1
        self._last = (k, -1, now)
        return ("retime", self._serial)

    def done(self, session: Session, k: int) -> None:
        """Note the session's version after retiming keyframe k (the gesture may go on)."""
        if self._last is not None and self._last[0] == k:
            self._last = (k, session.version, self._last[2])


def retime(session: Session, k: int, t_s: float, group: object = None) -> None:
    """Move keyframe k of the session's motion to ``t_s`` [s] and select it; ``group`` (default
    per keyframe) joins the retimes of one drag into one undo step."""
    k = validation.key_index(k, "keyframe", session.motion.n_phases)
    if isinstance(t_s, bool) or not isinstance(t_s, (int, float, np.number)):
        raise MotionError(f"keyframe {k}: a time is a number [s], got {t_s!r:.40}")
    if not math.isfinite(float(t_s)):
        raise MotionError(f"keyframe {k}: time must be finite, got {t_s}")
    t = float(t_s)
    group = ("retime", k) if group is None else group
    session.edit_motion(lambda m: retimed(m, k, t), k, group, f"retime keyframe {k}")


def select_clicked(session: Session, text: object) -> int | None:
    """Select the keyframe that a click on the timeline names ("k n", from the page's hook) and
    return it; anything else, or a keyframe the motion does not have, is ignored (None, logged)."""
    match = _CLICK.fullmatch(text) if isinstance(text, str) else None
    if match is None:
        log.warning('keyframe click ignored: %r is not "k n"', str(text)[:40])
        return None
    try:
        k = validation.key_index(int(match.group(1)), "clicked keyframe", session.motion.n_phases)
        session.select(k)
    except MotionError as e:  # a stale page: the motion has fewer keyframes now
        log.warning("keyframe click ignored: %s", e)
        return None
    return k
