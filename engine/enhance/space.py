"""The decision vector x = (Θ, τ) of the free components, in a scaled space z, with its bounds.

.. math::
    z_i = (x_i - x_{0,i}) / s_i, \\qquad s_i = s_\\theta \\text{ [rad] or } s_\\tau \\text{ [s]}

Only free components appear in z (angles keyframe-major, then intervals). Bounds are the joint
limits and [tau_min, tau_max]; with a fixed total duration, Σ τ stays at its initial value.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from engine.enhance.enhance_settings import EnhanceSettings
from engine.errors import EnhanceError
from engine.motion import Motion


@dataclass(frozen=True, eq=False)
class DecisionSpace:
    """Maps scaled vectors z (n,) to motions and back; knows bounds, FD steps and phases.

    Attributes:
        base: the motion z = 0 stands for.
        theta_idx: (n_theta, 2) keyframe and joint index of each free angle.
        tau_idx: (n_tau,) 0-based tau index of each free interval.
        scale: (n,) s_i [rad or s]; fd_step: (n,) FD step in z units (h_i / s_i).
        lower, upper: (n,) bounds in z.
        phase: (n,) first phase k (1…K) a change of the component affects.
        fixed_duration: whether Σ τ is held.
    """

    base: Motion
    theta_idx: np.ndarray
    tau_idx: np.ndarray
    scale: np.ndarray
    fd_step: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    phase: np.ndarray
    fixed_duration: bool

    @property
    def n(self) -> int:
        """Number of free components."""
        return int(self.scale.shape[0])

    @property
    def n_theta(self) -> int:
        """Number of free angles (the first n_theta components of z)."""
        return int(self.theta_idx.shape[0])

    def motion(self, z: np.ndarray) -> Motion:
        """The motion at z (n,)."""
        x = self.scale * np.asarray(z, dtype=float)
        theta = np.array(self.base.theta)
        tau = np.array(self.base.tau)
        k, j = self.theta_idx[:, 0], self.theta_idx[:, 1]
        theta[k, j] += x[: self.n_theta]
        tau[self.tau_idx] += x[self.n_theta :]
        return dataclasses.replace(self.base, theta=theta, tau=tau)

    def project(self, z: np.ndarray) -> np.ndarray:
        """The nearest admissible z (n,): inside the bounds, Σ τ held if fixed_duration."""
        z = np.clip(np.asarray(z, dtype=float), self.lower, self.upper)
        if not self.fixed_duration or self.n_theta == self.n:
            return z
        t = slice(self.n_theta, self.n)
        for _ in range(50):
            excess = float(np.sum(z[t]))  # Σ of scaled τ changes; must be 0
            if abs(excess) < 1e-12:
                break
            room = (z[t] > self.lower[t]) if excess > 0 else (z[t] < self.upper[t])
            if not np.any(room):
                break
            z[t] = np.where(room, z[t] - excess / np.count_nonzero(room), z[t])
            z[t] = np.clip(z[t], self.lower[t], self.upper[t])
        return z

    def tangent(self, fixed: np.ndarray | None = None) -> np.ndarray:
        """Orthonormal basis (n, d) of the steps that keep ``fixed`` (n,) components and Σ τ."""
        held = np.zeros(0, dtype=int) if fixed is None else np.flatnonzero(fixed)
        duration = self.fixed_duration and self.n > self.n_theta
        if held.size == 0 and not duration:
            return np.eye(self.n)
        rows = np.zeros((held.size + int(duration), self.n))  # one unit row per held component
        rows[np.arange(held.size), held] = 1.0
        if duration:
            rows[-1, self.n_theta :] = 1.0
        _, s, vt = np.linalg.svd(rows, full_matrices=True)
        rank = int(np.sum(s > 1e-9))
        return vt[rank:].T

    def free_directions(self, z: np.ndarray, d: np.ndarray) -> np.ndarray:
        """Mask (n,) of components of direction d not blocked by an active bound at z."""
        at_lo = (z <= self.lower + 1e-12) & (d < 0)
        at_hi = (z >= self.upper - 1e-12) & (d > 0)
        return ~(at_lo | at_hi)


def build_space(
    motion: Motion, lower_rad: np.ndarray, upper_rad: np.ndarray, settings: EnhanceSettings
) -> DecisionSpace:
    """The decision space of ``motion`` under the masks and bounds of ``settings``.

    Args:
        lower_rad, upper_rad: joint limits (J,) [rad] in motion.joints order.
    """
    K = motion.n_phases
    keys = _free_keyframes(settings, K)
    cols = _free_joints(settings, motion)
    ints = _free_intervals(settings, K)
    theta_idx = np.array([(k, j) for k in keys for j in cols], dtype=int).reshape(-1, 2)
    tau_idx = np.array([k - 1 for k in ints], dtype=int)
    n_th, n_ta = len(theta_idx), len(tau_idx)
    if n_th + n_ta == 0:
        raise EnhanceError("empty mask: no keyframe angle and no interval is free")
    if settings.fixed_duration and n_ta == 1 and n_th == 0:
        raise EnhanceError("fixed_duration with a single free interval leaves nothing free")
    scale = np.concatenate([np.full(n_th, settings.scale_theta), np.full(n_ta, settings.scale_tau)])
    h = np.concatenate([np.full(n_th, settings.fd_step_theta), np.full(n_ta, settings.fd_step_tau)])
    th0 = motion.theta[theta_idx[:, 0], theta_idx[:, 1]]
    ta0 = motion.tau[tau_idx]
    lo = np.concatenate([np.asarray(lower_rad)[theta_idx[:, 1]], np.full(n_ta, settings.tau_min)])
    hi = np.concatenate([np.asarray(upper_rad)[theta_idx[:, 1]], np.full(n_ta, settings.tau_max)])
    x0 = np.concatenate([th0, ta0])
    _check_inside(motion, theta_idx, tau_idx, x0, lo, hi)
    phase = np.concatenate([theta_idx[:, 0], tau_idx + 1]).astype(int)
    return DecisionSpace(
        base=motion,
        theta_idx=theta_idx,
        tau_idx=tau_idx,
        scale=scale,
        fd_step=h / scale,
        lower=(lo - x0) / scale,
        upper=(hi - x0) / scale,
        phase=phase,
        fixed_duration=settings.fixed_duration,
    )


def _free_keyframes(settings: EnhanceSettings, K: int) -> list[int]:
    if settings.free_keyframes is None:
        return list(range(1, K))
    bad = [k for k in settings.free_keyframes if not 1 <= k <= K]
    if bad:
        raise EnhanceError(f"free_keyframes {bad} out of range: this motion has keyframes 1…{K}")
    return sorted(set(settings.free_keyframes))


def _free_joints(settings: EnhanceSettings, motion: Motion) -> list[int]:
    if settings.free_joints is None:
        return list(range(motion.n_joints))
    bad = [n for n in settings.free_joints if n not in motion.joints]
    if bad:
        raise EnhanceError(f"free_joints {bad} unknown; joints: {list(motion.joints)}")
    return sorted(motion.joints.index(n) for n in set(settings.free_joints))


def _free_intervals(settings: EnhanceSettings, K: int) -> list[int]:
    if settings.free_intervals is None:
        return list(range(1, K + 1))
    bad = [k for k in settings.free_intervals if not 1 <= k <= K]
    if bad:
        raise EnhanceError(f"free_intervals {bad} out of range: this motion has intervals 1…{K}")
    return sorted(set(settings.free_intervals))


def _check_inside(motion, theta_idx, tau_idx, x0, lo, hi) -> None:
    bad = np.flatnonzero((x0 < lo - 1e-9) | (x0 > hi + 1e-9))
    if bad.size == 0:
        return
    i = int(bad[0])
    if i < len(theta_idx):
        k, j = theta_idx[i]
        what = f"keyframe {k}, joint {motion.joints[j]!r}"
        unit = "rad"
    else:
        what, unit = f"interval {tau_idx[i - len(theta_idx)] + 1} (tau)", "s"
    raise EnhanceError(
        f"the initial motion is outside the bounds at {what}: {x0[i]:.6g} {unit} "
        f"not in [{lo[i]:.6g}, {hi[i]:.6g}]"
    )
