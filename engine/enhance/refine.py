"""Keyframe refinement: split every interval into equal parts with interpolated keyframes.

.. math::
    \\theta_{k-1+i/p} = \\theta_{k-1} + \\tfrac{i}{p}(\\theta_k - \\theta_{k-1}), \\qquad
    \\tau'_{p(k-1)+i} = \\tau_k / p, \\quad i = 1 \\dots p

For a linearly interpolated motion the refined motion has exactly the same servo targets at
every time, so Γ_Kin and χ are unchanged; the enhancer then has p−1 more free keyframes per
interval with which to shape the motion inside each phase (docs/enhancer-goals.md).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from engine.errors import EnhanceError
from engine.motion import LINEAR, Motion


def subdivide(motion: Motion, parts: int) -> Motion:
    """``motion`` with each interval split into ``parts`` equal ones (same targets at all times).

    theta: (K+1, J) [rad] becomes (p·K+1, J), tau (K,) [s] becomes (p·K,), each sub-interval
    keeps its interval's support segment. Only linear motions (order 1) can be refined exactly.
    """
    if not isinstance(parts, int) or isinstance(parts, bool) or parts < 1:
        raise EnhanceError(f"subdivide must be an integer >= 1, got {parts!r}")
    if parts == 1:
        return motion
    if motion.order != LINEAR:
        raise EnhanceError(
            f"subdivide {parts}: only a linear motion (order 1) keeps its targets when refined; "
            f"this motion has order {motion.order}"
        )
    th = np.asarray(motion.theta, dtype=float)
    frac = np.arange(1, parts + 1) / parts  # (p,)
    steps = th[:-1, None, :] + frac[None, :, None] * (th[1:] - th[:-1])[:, None, :]  # (K, p, J)
    steps[:, -1] = th[1:]  # the authored keyframes exactly, not up to rounding
    theta = np.concatenate([th[:1], steps.reshape(-1, th.shape[1])])
    tau = np.repeat(np.asarray(motion.tau, dtype=float) / parts, parts)
    support = tuple(s for s in motion.support for _ in range(parts))
    return dataclasses.replace(motion, theta=theta, tau=tau, support=support)
