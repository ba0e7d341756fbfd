"""Whole board units for sub-poses: the rounding whose linear playing stays nearest the design.

A slow keyframe is played as sub-poses on the drawn straight line (:mod:`.playback`). Rounding
each sub-pose to the nearest whole unit on its own turns a slow ramp into a staircase; instead
each channel's interior sub-poses are rounded down or up so that the board's piecewise-linear
playing through them has the least integrated squared error against the exact line. With errors
e_j = v_j − x_j at the poses and durations h_j, the error of the linear segment between two poses
integrates to

.. math::
    \\int (e)^2\\,dt = \\tfrac{h_j}{3}\\,(e_j^2 + e_j e_{j+1} + e_{j+1}^2)

so the choice is a chain: a two-state Viterbi pass per channel (all channels at once) finds the
exact optimum. Keyframe poses keep their rounding; a pose whose largest move would exceed
``max_move`` (the move below which the board's time does not depend on it) is avoided.
"""

from __future__ import annotations

import numpy as np

BIG = 1e9  # cost of a sub-pose move beyond max_move (avoided whenever nearest rounding avoids it)


def round_along(
    exact: np.ndarray,
    fixed: np.ndarray,
    keep: np.ndarray,
    h: np.ndarray,
    unit_deg: np.ndarray,
    max_move: np.ndarray,
) -> np.ndarray:
    """Whole board values (P+1, C) of poses whose exact values are ``exact`` (P+1, C) [units].

    The chain splits at the fixed poses (the first and the last must be fixed), so all the
    stretches between them are solved at once (padded with copies of their end pose).

    Args:
        exact: the exact (unrounded) board values on the designed line (P+1, C) [units].
        fixed: the whole values of the poses in ``keep`` (P+1, C) (others ignored).
        keep: (P+1,) poses whose values are fixed (the keyframes), the first and last included.
        h: planned duration of each pose's move (P,) [s].
        unit_deg: degrees per board unit of each channel (C,).
        max_move: per move (P,), the largest channel move [deg] to stay within (inf: none).
    """
    exact = np.asarray(exact, dtype=float)
    keys = np.flatnonzero(keep)
    n = exact.shape[0]
    if keys.size < 2 or keys[0] != 0 or keys[-1] != n - 1:
        raise ValueError("round_along needs the first and the last pose fixed")
    lo = np.floor(exact)
    cand = np.stack([lo, lo + 1.0], axis=-1)  # (P+1, C, 2)
    cand[keep] = np.asarray(fixed, dtype=float)[keep][..., None]
    err = cand - exact[..., None]
    starts, ends = keys[:-1], keys[1:]
    width = int(np.max(ends - starts))
    pos = starts[:, None] + np.arange(width + 1)[None, :]  # (S, L+1) pose of each position
    inside = pos < ends[:, None]  # a move from this position is one of the stretch's
    pos = np.minimum(pos, ends[:, None])
    hp = np.where(inside[:, :-1], np.asarray(h, dtype=float)[np.minimum(pos[:, :-1], n - 2)], 0.0)
    lim = np.where(inside[:, :-1], np.asarray(max_move)[np.minimum(pos[:, :-1], n - 2)], np.inf)
    c_all, e_all = cand[pos], err[pos]  # (S, L+1, C, 2)
    unit = np.asarray(unit_deg, dtype=float)[None, :, None, None]
    cost = np.zeros(c_all.shape[:1] + c_all.shape[2:])  # (S, C, 2)
    back = np.zeros(c_all.shape, dtype=np.int8)
    for i in range(1, width + 1):
        a, b = e_all[:, i - 1, :, :, None], e_all[:, i, :, None, :]  # (S, C, from, to)
        step = hp[:, i - 1, None, None, None] / 3.0 * (a * a + a * b + b * b)
        move = np.abs(c_all[:, i, :, None, :] - c_all[:, i - 1, :, :, None]) * unit
        total = cost[..., None] + step + BIG * (move > lim[:, i - 1, None, None, None] + 1e-9)
        back[:, i] = np.argmin(total, axis=2)
        cost = np.min(total, axis=2)
    state = np.argmin(cost, axis=-1)  # (S, C)
    out = np.empty(exact.shape)
    for i in range(width, -1, -1):
        here = np.take_along_axis(c_all[:, i], state[..., None], axis=-1)[..., 0]  # (S, C)
        out[pos[:, i]] = here
        state = np.take_along_axis(back[:, i], state[..., None], axis=-1)[..., 0]
    return out
