"""Playing the designed timing: each keyframe as sub-poses whose speed codes add up to its time.

The boards store a speed code per pose, not a duration, and a code's duration depends on the
pose's largest move (:mod:`engine.formats.khr1.timing`). The RCB-1's slowest level moves at
0.0178 s per degree (at least 10°), so a phase with a small move cannot take as long as drawn in
one pose. Phase k (τ_k [s], largest move M_k [deg]) is therefore played as the fewest sub-poses
n_k for which τ_k/n_k is within the durations the board has for a move of M_k/n_k:

.. math::
    n_k = \\min\\{n \\ge 1 : \\tau_k / n \\le \\max_c d_c(M_k / n)\\}

The codes of all sub-poses are chosen in time order so that the played time tracks the
designed time (each code the one whose duration brings the played time nearest to the
sub-pose's designed end time: the error never accumulates), and the sub-poses' angles lie on
the drawn straight line at the fraction of the phase their played time has reached (so the
board moves at the drawn speed throughout). Each keyframe is then played within one *timing
quantum* of its designed time: the gap between the two durations around τ_k/n_k. A phase too fast
for the fastest code, or sub-poses cut by the board's pose limit, is reported as not close.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from engine.formats.khr1.timing import TimingProfile

POSE_LIMIT = {"rcb1": 100}  # poses per motion the board holds (RN-CMD RCB1NumOfMotionPos)
MAX_PARTS = 64  # sub-poses per keyframe at most
EXTRA_PARTS = 3  # sub-poses beyond the fewest tried per keyframe, for a closer time
POSE_COST_S = 0.005  # a sub-pose more must bring the keyframe's time this much closer [s]


@dataclass(frozen=True)
class Playback:
    """How a motion's K+1 keyframes are played as P+1 board poses.

    Attributes:
        values: board values of every pose (P+1, 24) (whole units).
        codes: speed code of every pose (P+1,), codes[0] is the start code (not set here).
        parts: sub-poses per phase (K,), Σ parts = P.
        key_pose: pose index of each keyframe (K+1,).
        designed: designed keyframe times t_0…t_K (K+1,) [s].
        played: played keyframe times (K+1,) [s].
        quantum: timing quantum of each keyframe 1…K (K,) [s].
    """

    values: np.ndarray
    codes: tuple[int, ...]
    parts: tuple[int, ...]
    key_pose: tuple[int, ...]
    designed: np.ndarray
    played: np.ndarray
    quantum: np.ndarray

    @property
    def time_error(self) -> np.ndarray:
        """Played − designed time of keyframes 1…K (K,) [s]."""
        return (self.played - self.designed)[1:]

    @property
    def close(self) -> np.ndarray:
        """Whether each keyframe 1…K is played within one quantum of its time (K,)."""
        return np.abs(self.time_error) <= self.quantum + 1e-9


def pose_limit(board: str, n_keyframes: int) -> int | None:
    """Poses the board can hold for a motion of ``n_keyframes`` (never fewer than it has)."""
    limit = POSE_LIMIT.get(board)
    return None if limit is None else max(limit, n_keyframes)


def plan(
    values: np.ndarray,
    used: np.ndarray,
    servo_of,
    tau: np.ndarray,
    prof: TimingProfile,
    limit: int | None,
) -> Playback:
    """The sub-poses, codes and played times of keyframe board values (K+1, 24).

    Args:
        values: board values (K+1, 24) of the keyframes (whole units).
        used: (24,) channels with a servo.
        servo_of: board values (N, 24) → servo positions (N, 24) [deg].
        tau: designed intervals (K,) [s].
        prof: the board's timing profile.
        limit: the most poses the motion may have (None: no limit).
    """
    values = np.asarray(values, dtype=np.int64)
    servo = servo_of(values)[:, used]
    moves = np.max(np.abs(np.diff(servo, axis=0)), axis=1) if len(servo) > 1 else np.zeros(0)
    fewest = [_parts(float(t), float(m), prof) for t, m in zip(tau, moves, strict=True)]
    fewest = _fit(fewest, limit)
    spare = None if limit is None else limit - 1 - sum(fewest)
    designed = np.concatenate([[0.0], np.cumsum(tau)])
    rows, codes, key_pose, quantum, parts = [values[0]], [prof.start_code], [0], [], []
    clock = 0.0  # played time so far [s]
    for k, n0 in enumerate(fewest):
        most = n0 + (EXTRA_PARTS if spare is None else min(EXTRA_PARTS, spare))
        best = None
        for n in range(n0, max(n0, most) + 1):
            options = prof.durations(float(moves[k]) / n)
            picks, end = _track(clock, designed[k], float(tau[k]), n, options)
            cost = abs(end - designed[k + 1]) + POSE_COST_S * (n - n0)
            if best is None or cost < best[0] - 1e-12:
                best = (cost, n, options, picks, end)
        assert best is not None  # the range above holds n0 at least
        _, n, options, picks, clock = best
        if spare is not None:
            spare -= n - n0
        frac = _fractions(options[picks], float(moves[k]), prof)
        a, b = values[k].astype(float), values[k + 1].astype(float)
        sub = np.floor(a + frac[:, None] * (b - a) + 0.5).astype(np.int64)
        sub[-1] = values[k + 1]
        rows += list(sub)
        codes += [prof.codes[i] for i in picks]
        key_pose.append(len(rows) - 1)
        parts.append(n)
        quantum.append(_quantum(options, float(tau[k]) / n))
    all_values = np.array(rows)
    all_servo = servo_of(all_values)[:, used]
    sub_moves = np.max(np.abs(np.diff(all_servo, axis=0)), axis=1)
    durations = [prof.duration(c, float(m)) for c, m in zip(codes[1:], sub_moves, strict=True)]
    times = np.concatenate([[0.0], np.cumsum(durations)])
    return Playback(
        values=all_values,
        codes=tuple(codes),
        parts=tuple(parts),
        key_pose=tuple(key_pose),
        designed=designed,
        played=times[key_pose],
        quantum=np.array(quantum),
    )


def _fractions(d: np.ndarray, move: float, prof: TimingProfile) -> np.ndarray:
    """Where along the phase each sub-pose ends (n,): in proportion to the durations ``d`` [s]
    (the drawn speed throughout) where the durations do not depend on the moves (moves within
    the profile's min_move_deg, or a fixed/frames profile), else equal moves (so the codes'
    durations are what was planned)."""
    frac = np.cumsum(d) / np.sum(d)
    fixed = prof.kind in ("fixed", "frames")
    if fixed or np.max(np.diff(frac, prepend=0.0)) * move <= prof.min_move_deg + 1e-9:
        return frac
    return np.arange(1, d.size + 1) / d.size


def _track(clock: float, start: float, tau: float, n: int, options: np.ndarray):
    """Codes (n,) (indices into ``options`` [s]) tracking the designed sub-pose end times of a
    phase that starts at ``start`` [s], when ``clock`` [s] has been played; and the end clock."""
    picks = []
    for t in start + tau * np.arange(1, n + 1) / n:
        i = int(np.argmin(np.abs(clock + options - t)))
        picks.append(i)
        clock += float(options[i])
    return picks, clock


def _parts(tau: float, move: float, prof: TimingProfile) -> int:
    """The fewest sub-poses n whose mean duration τ/n the board can play slowly enough."""
    for n in range(1, MAX_PARTS + 1):
        if tau / n <= float(np.max(prof.durations(move / n))) + 1e-12:
            return n
    return MAX_PARTS


def _fit(parts: list[int], limit: int | None) -> list[int]:
    """``parts`` cut (largest first) until 1 + Σ parts ≤ ``limit``."""
    parts = list(parts)
    if limit is None:
        return parts
    while 1 + sum(parts) > limit and max(parts, default=1) > 1:
        parts[int(np.argmax(parts))] -= 1
    return parts


def _quantum(options: np.ndarray, mean: float) -> float:
    """The gap [s] between the playable durations around ``mean`` [s] (the end gap outside)."""
    d = np.unique(np.round(options, 12))
    if d.size < 2:
        return 0.0
    gaps = np.diff(d)
    i = int(np.clip(np.searchsorted(d, mean) - 1, 0, gaps.size - 1))
    return float(gaps[i])
