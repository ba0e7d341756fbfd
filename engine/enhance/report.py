"""Where the feet end: final sole poses of a simulated motion against the authored reference."""

from __future__ import annotations

import numpy as np

from engine.enhance.settings import EnhanceSettings
from engine.kinematics.placement import sole_poses
from engine.kinematics.rotations import yaw_of
from engine.motion import Motion


def foot_errors(
    robot,
    motion: Motion,
    authored: Motion | None = None,
    settings: EnhanceSettings = EnhanceSettings(),  # noqa: B008 - frozen, immutable default
) -> dict[str, dict]:
    """Final error of each sole, simulated ``motion`` vs Γ_Kin of ``authored`` (default motion).

    Both are taken at the last sample of the enhancer's grid (T₀ + settle_time of the authored
    motion). Returns sole name → {"dx", "dy", "dz", "position_m" [m], "yaw_deg" [deg], "fell",
    "chi"}; dx is along the world x axis (forward), so for a forward step it is the step length
    error.
    """
    from engine.dynamics import DynamicModel, simulate
    from engine.enhance.driver import make_reference

    authored = authored or motion
    sim, ref = make_reference(robot, authored, settings)
    rollout = simulate(DynamicModel(robot, sim), motion, ref.times)
    ref_soles = sole_poses(robot, ref.Ts_world_segment[-1])
    dyn_soles = sole_poses(robot, rollout.final_poses()[0])
    out = {}
    for name, T_ref in ref_soles.items():
        T_dyn = dyn_soles[name]
        d = T_dyn[:3, 3] - T_ref[:3, 3]
        yaw = yaw_of(T_ref[:3, :3].T @ T_dyn[:3, :3])
        out[name] = {
            "dx": float(d[0]),
            "dy": float(d[1]),
            "dz": float(d[2]),
            "position_m": float(np.linalg.norm(d)),
            "yaw_deg": float(np.rad2deg(yaw)),
            "fell": bool(rollout.fell[0]),
        }
    return out
