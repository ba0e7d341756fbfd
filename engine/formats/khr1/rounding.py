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

    Args:
        exact: the exact (unrounded) board values on the designed line (P+1, C) [units].
        fixed: the whole values of the poses in ``keep`` (P+1, C) (others ignored).
        keep: (P+1,) poses whose values are fixed (the keyframes).
        h: planned duration of each pose's move (P,) [s].
        unit_deg: degrees per board unit of each channel (C,).
        max_move: per move (P,), the largest channel move [deg] to stay within (inf: none).
    """
    exact = np.asarray(exact, dtype=float)
    n, c = exact.shape
    lo = np.floor(exact)
    cand = np.stack([lo, lo + 1.0], axis=-1)  # (P+1, C, 2)
    fixed_v = np.asarray(fixed, dtype=float)
    cand[keep] = fixed_v[keep][..., None]
    err = cand - exact[..., None]
    cost = np.zeros((c, 2))
    back = np.zeros((n, c, 2), dtype=np.int8)
    for j in range(1, n):
        a, b = err[j - 1][:, :, None], err[j][:, None, :]  # (C, 2 from, 2 to)
        step = h[j - 1] / 3.0 * (a * a + a * b + b * b)
        move = np.abs(cand[j][:, None, :] - cand[j - 1][:, :, None]) * unit_deg[:, None, None]
        step = step + BIG * (move > max_move[j - 1] + 1e-9)
        total = cost[:, :, None] + step
        back[j] = np.argmin(total, axis=1)
        cost = np.min(total, axis=1)
    state = np.argmin(cost, axis=1)
    out = np.empty((n, c))
    rows = np.arange(c)
    for j in range(n - 1, -1, -1):
        out[j] = cand[j, rows, state]
        state = back[j, rows, state]
    return out
