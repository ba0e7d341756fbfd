"""Playing the designed timing: each keyframe as sub-poses whose speed codes add up to its time.

The boards store a speed code per pose, not a duration, and a code's duration depends on the
pose's largest move (:mod:`engine.formats.khr1.timing`). The RCB-1's slowest level moves at
0.0178 s per degree (at least 10°), so a phase with a small move cannot take as long as drawn in
one pose. Phase k (τ_k [s], largest move M_k [deg]) is therefore played as sub-poses, chosen in
time order (the clock's error never accumulates) among:

- *fine* sub-poses, each moving less than the profile's min_move_deg so that its duration is the
  code's alone, whose codes are picked by an exact subset sum so that they add up to the time
  still to play: the fewest n with a sum within FINE_OK_S of it. Their angles lie on the drawn
  straight line at the fraction of the phase their played time has reached, so the board moves
  at the drawn speed throughout and each sub-pose is where the design is at that moment;
- else, from the fewest sub-poses the board can play slowly enough,

.. math::
    n_k = \\min\\{n \\ge 1 : \\tau_k / n \\le \\max_c d_c(M_k / n)\\}

  the codes that track the designed sub-pose times greedily;

whichever leads or lags the design least at its sub-poses (POSE_COST_S per extra pose). The
sub-poses' whole units are then chosen along the line (:mod:`engine.formats.khr1.rounding`).
Each keyframe is played within one *timing quantum* of its designed time: the gap between the
two durations around τ_k/n_k. A phase too fast for the fastest code, or sub-poses cut by the
board's pose limit, is reported as not close.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from engine.formats.khr1.rounding import round_along
from engine.formats.khr1.timing import TimingProfile

POSE_LIMIT = {"rcb1": 100}  # poses per motion the board holds (RN-CMD RCB1NumOfMotionPos)
MAX_PARTS = 64  # sub-poses per keyframe at most
EXTRA_PARTS = 3  # sub-poses beyond the fewest tried per keyframe, for a closer time
POSE_COST_S = 0.005  # a sub-pose more must bring the keyframe's time this much closer [s]
FINE_MARGIN_DEG = 1.0  # fine sub-poses move at most min_move_deg − this (rounding stays within)
MAX_FINE_CODES = 16  # fine codes summed exactly only for boards with few codes (RCB-1)
TICK_S = 5e-4  # resolution of the exact sum of fine durations [s]
FINE_OK_S = 0.001  # fine sub-poses this close to the designed times are taken at once [s]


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
    exact: np.ndarray | None = None,
) -> Playback:
    """The sub-poses, codes and played times of keyframe board values (K+1, 24).

    Args:
        values: board values (K+1, 24) of the keyframes (whole units).
        used: (24,) channels with a servo.
        servo_of: board values (N, 24) → servo positions (N, 24) [deg].
        tau: designed intervals (K,) [s].
        prof: the board's timing profile.
        limit: the most poses the motion may have (None: no limit).
        exact: the keyframes' exact (unrounded) board values (K+1, 24) [units], the line the
            sub-poses follow (default ``values``).
    """
    values = np.asarray(values, dtype=np.int64)
    exact = values.astype(float) if exact is None else np.asarray(exact, dtype=float)
    servo = servo_of(values)[:, used]
    moves = np.max(np.abs(np.diff(servo, axis=0)), axis=1) if len(servo) > 1 else np.zeros(0)
    fine_min = [_fine_fewest(float(t), float(m), prof) for t, m in zip(tau, moves, strict=True)]
    coarse = [_parts(float(t), float(m), prof) for t, m in zip(tau, moves, strict=True)]
    base = [
        f if f is not None and f <= MAX_PARTS else c for f, c in zip(fine_min, coarse, strict=True)
    ]
    base = _fit(base, limit)
    coarse = [min(c, b) for c, b in zip(coarse, base, strict=True)]
    spare = None if limit is None else limit - 1 - sum(base)
    designed = np.concatenate([[0.0], np.cumsum(tau)])
    codes, key_pose, quantum, parts, fracs, planned = [prof.start_code], [0], [], [], [], []
    clock = 0.0  # played time so far [s]
    for k, n0 in enumerate(base):
        most = n0 + (EXTRA_PARTS if spare is None else min(EXTRA_PARTS, spare))
        span = (coarse[k], n0, most)
        lead = round(clock - float(designed[k]), 12)  # played ahead of the design [s]
        n, options, picks, frac, q = _choose(lead, float(tau[k]), float(moves[k]), span, prof)
        if spare is not None:
            spare -= n - n0
        d = options[picks]
        clock += float(np.sum(d))
        fracs.append(frac)
        planned += list(d)
        codes += [prof.codes[i] for i in picks]
        key_pose.append(key_pose[-1] + n)
        parts.append(n)
        quantum.append(q)
    all_values = _sub_values(
        values, exact, fracs, key_pose, np.array(planned), used, servo_of, prof
    )
    all_servo = servo_of(all_values)[:, used]
    sub_moves = np.max(np.abs(np.diff(all_servo, axis=0)), axis=1)
    times = np.concatenate([[0.0], np.cumsum(prof.durations_of(codes[1:], sub_moves))])
    return Playback(
        values=all_values,
        codes=tuple(codes),
        parts=tuple(parts),
        key_pose=tuple(key_pose),
        designed=designed,
        played=times[key_pose],
        quantum=np.array(quantum),
    )


@functools.lru_cache(maxsize=4096)
def _choose(lead: float, tau: float, move: float, span, prof: TimingProfile):
    """(n, options, picks, fractions, quantum [s]), read-only: how to play one phase of ``tau``
    [s] and largest move ``move`` [deg] when the played time is ``lead`` [s] ahead of its
    designed start, for ``span`` = (fewest, fewest fine, most) poses (cached: an enhancer's
    candidates differ in a few phases only).

    Candidates: one pose (or the fewest) played exactly; else the fine codes (sub-poses that
    move less than the profile's min_move_deg, so their time does not depend on the move) whose
    durations add up to the phase's time; else the codes tracking the designed sub-pose times
    greedily. The cost is the largest time by which the played trajectory leads or lags the
    designed one at a sub-pose [s], plus POSE_COST_S per pose beyond the fewest.
    """
    clock, start = lead, 0.0
    lo, lo_fine, most = span
    most = max(most, lo)

    def scored(n, options, picks):
        d = options[picks]
        frac = _fractions(d, move, prof)
        lag = clock + np.cumsum(d) - (start + frac * tau)
        cost = float(np.max(np.abs(lag))) + POSE_COST_S * (n - lo)
        out = (np.array(options), np.asarray(picks, dtype=int), frac)
        for a in out:
            a.setflags(write=False)
        return cost, float(np.max(np.abs(lag))), (n, *out, _quantum(options, tau / n))

    def greedy(n):
        options = prof.durations(move / n)
        return scored(n, options, _track(clock, start, tau, n, options)[0])

    first = greedy(lo)
    if first[1] <= 1e-9:
        return first[2]  # played exactly (one pose at a code's own duration)
    cands = [first]
    fine = _fine_options(tau, move, prof)
    if fine is not None:
        for n, picks in _exact_sums(fine, start + tau - clock, max(lo_fine, lo), most):
            cands.append(scored(n, fine, picks))
            if cands[-1][1] <= FINE_OK_S:
                return cands[-1][2]  # the fewest fine sub-poses on time
    cands += [greedy(n) for n in range(lo + 1, most + 1)]
    return min(cands, key=lambda c: c[0])[2]


def _fine_options(tau: float, move: float, prof: TimingProfile) -> np.ndarray | None:
    """Durations (C,) [s] of sub-poses small enough that their time does not depend on their
    move, with the longer ones that would move a sub-pose too far at the phase's mean speed
    set to inf; None if the profile times every move (rate kinds without min_move_deg)."""
    d = prof.durations(0.0)
    if prof.kind in ("fixed", "frames") or move <= 0:
        return d
    if prof.min_move_deg <= FINE_MARGIN_DEG:
        return None
    cap = (prof.min_move_deg - FINE_MARGIN_DEG) * tau / move  # longest sub-pose allowed [s]
    return np.where(d <= cap + 1e-12, d, np.inf)


def _fine_fewest(tau: float, move: float, prof: TimingProfile) -> int | None:
    """The fewest fine sub-poses (all within min_move_deg) that can last ``tau`` [s]."""
    d = _fine_options(tau, move, prof)
    if d is None or not np.any(np.isfinite(d)):
        return None
    return max(1, math.ceil(tau / float(np.max(d[np.isfinite(d)])) - 1e-9))


def _exact_sums(options: np.ndarray, target: float, n0: int, n1: int):
    """Yield, for n = n0…n1, n codes (indices into ``options`` [s], inf = not allowed) whose
    durations add up nearest to ``target`` [s] (a subset sum over TICK_S steps), slowest first."""
    ok = np.flatnonzero(np.isfinite(options))
    if ok.size == 0 or ok.size > MAX_FINE_CODES or target <= 0:
        return
    ticks = np.maximum(1, np.round(options[ok] / TICK_S).astype(int))
    goal = target / TICK_S
    top = int(round(goal)) + int(ticks.max()) + 1
    reach = np.zeros(top + 1, dtype=bool)
    reach[0] = True
    parents = []
    for n in range(1, n1 + 1):
        new = np.zeros_like(reach)
        par = np.full(top + 1, -1, dtype=np.int64)
        for i, t in enumerate(ticks):
            src = reach[: top + 1 - t]
            par[t:][src & ~new[t:]] = i
            new[t:] |= src
        parents.append(par)
        reach = new
        hits = np.flatnonzero(reach)
        if n < n0 or hits.size == 0:
            continue
        at = int(hits[np.argmin(np.abs(hits - goal))])
        picks = []
        for par in reversed(parents):
            i = int(par[at])
            picks.append(int(ok[i]))
            at -= int(ticks[i])
        yield n, sorted(picks, key=lambda i: -options[i])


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
    """The gap [s] between the playable durations around ``mean`` [s] (the end gap outside;
    options set to inf are not playable here)."""
    d = np.unique(np.round(options[np.isfinite(options)], 12))
    if d.size < 2:
        return 0.0
    gaps = np.diff(d)
    i = int(np.clip(np.searchsorted(d, mean) - 1, 0, gaps.size - 1))
    return float(gaps[i])


def _sub_values(values, exact, fracs, key_pose, planned, used, servo_of, prof) -> np.ndarray:
    """Whole board values (P+1, 24) of all poses: the keyframes as given, the sub-poses on the
    exact line at their fractions, rounded along it (:func:`.rounding.round_along`) so that no
    fine sub-pose moves further than the profile's min_move_deg."""
    rows = [exact[0]]
    for k, frac in enumerate(fracs):
        a, b = exact[k], exact[k + 1]
        rows += list(a + frac[:, None] * (b - a))
    line = np.array(rows)[:, used]
    keep = np.zeros(line.shape[0], dtype=bool)
    keep[list(key_pose)] = True
    out = np.repeat(values[:1], line.shape[0], axis=0)  # unused channels keep their marker
    out[list(key_pose)] = values
    unit = np.abs(servo_of(values[:1] + 1) - servo_of(values[:1]))[0, used]  # [deg per unit]
    limit = np.full(planned.shape, np.inf)
    if prof.kind not in ("fixed", "frames"):
        exact_moves = np.max(np.abs(np.diff(line, axis=0)) * unit, axis=1)
        limit[exact_moves <= prof.min_move_deg - 0.5] = prof.min_move_deg
    out[:, used] = round_along(line, out[:, used], keep, planned, unit, limit)
    return out
