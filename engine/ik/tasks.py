"""The placo QP of one IK solve, built once per problem shape and re-aimed for the next solve.

A gizmo drag solves the same problem (same support, targets, free joints, tasks and weights)
dozens of times a second with new target poses; building placo's ``KinematicsSolver`` and its
tasks is a third of such a solve's Python time. :class:`QPTasks` builds it for one problem shape
and ``aim`` sets every task's target for the next solve (the same targets a fresh build would
set, read from the placo robot's state at the time of the call). placo's solver keeps a little
state across ``solve`` calls, so a re-aimed QP's first step is not bit for bit a new one's; the
solves converge to the same pose (measured over a 120-event drag: within 1e-10 rad). Only
interactive solves (a drag's events) re-aim; every other solve builds its QP anew, so that its
answer does not depend on what was solved before.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from engine.ik.result import IKWeights

if TYPE_CHECKING:
    from engine.ik.solver import _Problem

TRUNK = "trunk"


def shape_of(prob: _Problem, hard_targets: bool, weights: IKWeights) -> tuple:
    """What decides the QP's structure (hashable): one :class:`QPTasks` serves every problem of
    the same shape."""
    return (
        prob.support,
        tuple(prob.T_targets),
        prob.position_only,
        prob.free,
        prob.base_free,
        prob.balance,
        prob.upright,
        hard_targets,
        weights,
    )


class QPTasks:
    """A placo ``KinematicsSolver`` with the tasks of one problem shape (see ``shape_of``)."""

    def __init__(self, placo, probot, names: tuple[str, ...], prob: _Problem, hard_targets: bool,
                 weights: IKWeights) -> None:  # fmt: skip
        self._probot, self._names = probot, names
        w = weights
        solver = placo.KinematicsSolver(probot)
        solver.enable_joint_limits(True)
        solver.enable_velocity_limits(False)
        solver.mask_fbase(not prob.base_free)
        for name in names:
            if name not in prob.free:
                solver.mask_dof(name)
        self._support = None
        if prob.support is not None and prob.T_support is not None:
            self._support = solver.add_frame_task(prob.support, prob.T_support)
            self._support.configure(f"support:{prob.support}", "hard", 1.0, 1.0)
        prio = "hard" if hard_targets else "soft"
        self._targets = {}
        for name, T in prob.T_targets.items():
            if name in prob.position_only:
                task = solver.add_position_task(name, T[:3, 3])
                task.configure(f"target:{name}", prio, w.target_position)
            else:
                task = solver.add_frame_task(name, T)
                task.configure(f"target:{name}", prio, w.target_position, w.target_orientation)
            self._targets[name] = task
        self._com = None
        if prob.balance is not None:
            self._com = solver.add_com_task(self._balance_target(prob))
            self._com.configure("com", "soft", w.com)
            self._com.mask.set_axises("xy")
        self._trunk = None
        if prob.upright:
            self._trunk = solver.add_orientation_task(TRUNK, self._upright_target())
            self._trunk.configure("trunk", "soft", w.trunk)
        self._posture = solver.add_joints_task()
        self._posture.set_joints(self._posture_target(prob))
        self._posture.configure("posture", "soft", w.posture)
        self.solver = solver

    def aim(self, prob: _Problem) -> QPTasks:
        """Set every task's target from ``prob`` (of this shape) and the robot's current state."""
        if self._support is not None:
            self._support.T_world_frame = prob.T_support
        for name, task in self._targets.items():
            T = prob.T_targets[name]
            if name in prob.position_only:
                task.target_world = T[:3, 3]
            else:
                task.T_world_frame = T
        if self._com is not None:
            self._com.target_world = self._balance_target(prob)
        if self._trunk is not None:
            self._trunk.R_world_frame = self._upright_target()
        self._posture.set_joints(self._posture_target(prob))
        return self

    def _balance_target(self, prob: _Problem) -> np.ndarray:
        return self._probot.get_T_world_frame(prob.balance)[:3, 3]

    def _upright_target(self) -> np.ndarray:
        return upright(self._probot.get_T_world_fbase())

    def _posture_target(self, prob: _Problem) -> dict[str, float]:
        return {n: float(v) for n, v in zip(self._names, prob.q_posture, strict=True)}


def upright(T_world_trunk: np.ndarray) -> np.ndarray:
    """The rotation (3, 3) with the trunk's current yaw and no roll or pitch."""
    x = T_world_trunk[:3, 0]
    yaw = np.arctan2(x[1], x[0])
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
