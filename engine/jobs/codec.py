"""How the job store keeps motions: JSON text that round-trips every float exactly."""

from __future__ import annotations

import json

import numpy as np

from engine.errors import JobError
from engine.motion import Motion


def motion_to_json(motion: Motion) -> str:
    """Motion → JSON text (angles [rad], intervals [s]); floats round-trip bit for bit."""
    record = {
        "robot": motion.robot,
        "name": motion.name,
        "joints": list(motion.joints),
        "theta": np.asarray(motion.theta, dtype=float).tolist(),
        "tau": np.asarray(motion.tau, dtype=float).tolist(),
        "support": list(motion.support),
        "order": int(motion.order),
    }
    return json.dumps(record, allow_nan=False)


def motion_from_json(text: str) -> Motion:
    """JSON text written by :func:`motion_to_json` → Motion."""
    try:
        r = json.loads(text)
        return Motion(
            robot=r["robot"],
            joints=tuple(r["joints"]),
            theta=np.array(r["theta"], dtype=float),
            tau=np.array(r["tau"], dtype=float),
            support=tuple(r["support"]),
            order=int(r["order"]),
            name=r.get("name", ""),
        )
    except (KeyError, TypeError, ValueError) as e:
        raise JobError(f"job store: stored motion is unreadable: {e}") from e
