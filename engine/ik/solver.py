"""Headless IK posing over placo: hold a support foot, move segments to targets, keep balance.

One :class:`PoseSolver` per robot (and per thread). A solve sets the pose, then runs a
quadratic program per iteration (placo's ``KinematicsSolver``) with

- the support segment held where it is: a **hard** frame task (it does not move at all),
- every target segment or frame pulled to its target pose: **soft** frame tasks,
- the centre of mass xy over the support foot's sole: soft (optional), and then guaranteed: a
  pose whose CoM left the sole goes back towards the start pose until it is over it again
  (engine/ik/balance.py; ``reached`` is then False and the message says so),
- the trunk upright (its world rotation's roll and pitch → 0, yaw kept): soft (optional),
- posture regularisation towards the starting angles: soft, tiny,
- the URDF's joint limits as hard inequalities.

Soft tasks compete: weighted least squares over the linearised errors,

.. math::
    \\min_{\\Delta q} \\sum_i w_i \\lVert J_i \\Delta q - e_i \\rVert^2
    \\quad \\text{s.t.}\\quad J_s \\Delta q = e_s,\\; q_{lo} \\le q + \\Delta q \\le q_{hi}

After the soft iterations, targets that came close are **locked in**: a few more iterations with
the targets hard, so a reachable target is met exactly rather than traded against balance (an
``interactive`` solve locks a close start in at once and stops once a step is below
``CONVERGED_STEP_RAD``). If that is infeasible (placo: "Infeasible QP"), the soft result stands:
an unreachable target ends at the nearest reachable pose, ``reached = False`` and a message.

Joints not on the chain from the trunk to the support or to a target are left where they are
(masked out of the QP) unless ``locked`` says otherwise, so dragging a foot never swings the arms.

Threads: a PoseSolver owns one placo robot whose state every solve overwrites, and placo is not
thread-safe. Calls on one solver are therefore serialised by an internal lock (a GUI server's
thread pool may call it from anywhere); to solve in parallel, use one solver per thread.
"""

from __future__ import annotations

import logging
import math
import threading
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, replace

import numpy as np

from engine.errors import ModelError
from engine.ik.balance import keep_com_over_sole
from engine.ik.placo_robot import quiet_placo_robot
from engine.ik.result import IKResult, IKWeights
from engine.ik.tasks import TRUNK, QPTasks, shape_of
from engine.kinematics.rotations import is_rotation, pose_error
from engine.robot import Robot

log = logging.getLogger(__name__)

FEET = ("left_foot", "right_foot")
LOCK_IN = (5e-3, 0.1)  # (m, rad): targets this close after the soft iterations are made hard
LOCK_IN_ITERATIONS = 5  # QP steps with the targets hard
CONVERGED_STEP_RAD = 1e-5  # a QP step this small (every joint, trunk rad/m) ends the iterations
QP_CACHE = 4  # problem shapes whose placo QP is kept for the next solve (a drag: 1–2)


class PoseSolver:
    """IK posing of one robot with placo (calls serialised by a lock; placo is not thread-safe).

    Args:
        robot: the loaded robot variant.
        weights: soft task weights.
        tolerance: (position [m], rotation [rad]) within which a target counts as reached.
    """

    def __init__(
        self,
        robot: Robot,
        weights: IKWeights | None = None,
        tolerance: tuple[float, float] = (5e-4, 5e-3),
    ) -> None:
        import placo  # noqa: PLC0415 - slow to import; only IK users pay for it

        self._placo = placo
        self.robot = robot
        self.weights = weights or IKWeights()
        self.tolerance = (float(tolerance[0]), float(tolerance[1]))
        self._probot = quiet_placo_robot(robot)
        self._names = robot.joints.names
        self._lower = np.asarray(robot.joints.lower)
        self._upper = np.asarray(robot.joints.upper)
        self._frames = {n: n for n in robot.segment_names} | {
            f: seg for f, (seg, _) in robot.sole_frames.items()
        }
        self._chains = _chains(robot)
        self._lock = threading.Lock()
        self._qps: dict[tuple, QPTasks] = {}  # shape → its QP, oldest first

    @property
    def frame_names(self) -> list[str]:
        """Names usable as support or target: every segment and every named frame (soles)."""
        return list(self._frames)

    def solve(
        self,
        q: np.ndarray,
        T_world_trunk: np.ndarray,
        support: str | None,
        targets: Mapping[str, np.ndarray],
        *,
        com: bool = True,
        trunk_upright: bool = True,
        iterations: int = 10,
        locked: Iterable[str] | None = None,
        position_only: Iterable[str] = (),
        interactive: bool = False,
    ) -> IKResult:
        """Pose the robot so that ``targets`` are met with ``support`` held still.

        Args:
            q: starting joint angles (J,) [rad] in ``robot.joints`` order (clipped into limits).
            T_world_trunk: starting trunk pose (4, 4) [m].
            support: segment or frame held still (hard), e.g. ``"right_foot"``; None holds the
                trunk still instead (unless the trunk is itself a target).
            targets: segment or frame name → desired world pose T_world_<name> (4, 4) [m].
            com: keep the centre of mass xy over the support foot's sole (soft; off while the
                trunk itself is a target, which then decides where the mass goes).
            trunk_upright: keep the trunk's roll and pitch at zero, its yaw as it is (soft).
            iterations: soft QP iterations (each followed by forward kinematics).
            locked: joint names not to move; None locks every joint off the support/target chains.
            position_only: targets whose orientation is left free (e.g. a hand of a 3-DoF arm).
            interactive: a gizmo drag's solve: fewer QP steps to the same pose (~1e-5 rad).

        Returns:
            The posed robot; an unreachable target gives reached=False and a message.
        """
        q0, T0 = self._check_inputs(q, T_world_trunk, support, targets, iterations)
        with self._lock:
            return self._solve(q0, T0, support, targets, com, trunk_upright, iterations, locked,
                               position_only, interactive)  # fmt: skip

    def _solve(self, q0, T0, support, targets, com, trunk_upright, iterations, locked,
               position_only, interactive=False) -> IKResult:  # fmt: skip
        notes = []
        q_in = np.clip(q0, self._lower, self._upper)
        if np.any(q_in != q0):
            bad = [self._names[i] for i in np.flatnonzero(q_in != q0)]
            notes.append(f"start pose clipped into joint limits at {bad}")
        self._set_state(q_in, T0)
        prob = _Problem(
            support=support,
            T_support=None if support is None else self._probot.get_T_world_frame(support).copy(),
            T_targets={n: np.array(T, dtype=float) for n, T in targets.items()},
            position_only=frozenset(position_only),
            free=frozenset(self._free_joints(support, targets, locked)),
            base_free=support is not None or TRUNK in targets,
            balance=_balance_point(self.robot, support)
            if com and support in FEET and TRUNK not in targets
            else None,
            upright=trunk_upright and TRUNK not in targets,
            q_posture=q_in,
            interactive=bool(interactive),
        )
        if not self._locked_in_from_start(prob):
            if not self._iterate(prob, iterations, hard_targets=False):
                notes.append("the QP became infeasible; kept the last feasible pose")
            elif prob.T_targets and not self._short(prob, LOCK_IN):
                saved = self._probot.state.q.copy()
                if not self._iterate(prob, LOCK_IN_ITERATIONS, hard_targets=True):
                    self._restore(saved)
        # the balance task is soft; balance is set only with a support foot (so T_support too)
        if prob.balance is not None and prob.support is not None and prob.T_support is not None:
            note = keep_com_over_sole(self._probot, self.robot, self._names, q_in, prob.support,
                                      prob.T_support)  # fmt: skip
            notes += [note] if note else []
        return self._result(prob, notes)

    # --- internals -------------------------------------------------------------------------

    def _check_inputs(self, q, T_world_trunk, support, targets, iterations):
        q = np.asarray(q, dtype=float)
        if q.shape != (len(self._names),) or not np.all(np.isfinite(q)):
            raise ValueError(f"q must be ({len(self._names)},) finite [rad], got {q.shape}")
        T = _check_pose("T_world_trunk", T_world_trunk)
        for name in ([support] if support is not None else []) + list(targets):
            if name not in self._frames:
                raise ModelError(f"unknown segment or frame {name!r}; known: {self.frame_names}")
        for name, T_target in targets.items():
            _check_pose(f"target {name!r}", T_target)
        if support is not None and support in targets:
            raise ValueError(f"{support!r} cannot be both the support and a target")
        if iterations < 1:
            raise ValueError(f"iterations must be ≥ 1, got {iterations}")
        return q, T

    def _set_state(self, q: np.ndarray, T_world_trunk: np.ndarray) -> None:
        for name, value in zip(self._names, q, strict=True):
            self._probot.set_joint(name, float(value))
        self._probot.set_T_world_fbase(T_world_trunk)
        self._probot.update_kinematics()

    def _restore(self, state_q: np.ndarray) -> None:
        self._probot.state.q = state_q
        self._probot.update_kinematics()

    def _free_joints(self, support, targets, locked) -> set[str]:
        if locked is not None:
            return set(self._names) - set(locked)
        free: set[str] = set()
        for name in ([support] if support is not None else []) + list(targets):
            free |= self._chains[self._frames[name]]
        return free

    def _locked_in_from_start(self, prob: _Problem) -> bool:
        """Lock a close start (a drag's next event) in at once: the soft-then-hard optimum in
        fewer steps. True if that worked; else the state is back at the start."""
        if not prob.interactive or not prob.T_targets or self._short(prob, LOCK_IN):
            return False
        saved = self._probot.state.q.copy()
        if self._iterate(prob, LOCK_IN_ITERATIONS, hard_targets=True) and not self._short(prob):
            return True
        self._restore(saved)
        return False

    def _iterate(self, prob: _Problem, iterations: int, *, hard_targets: bool) -> bool:
        """Run ``iterations`` QP steps (fewer once converged, if interactive); False if one was
        infeasible.

        Each QP step is first order, so the hard support drifts a little while it moves; near a
        joint limit the next step may be infeasible and cannot take the drift back. Then a repair
        pass holds only the support; failing that, the last state with the support in place stays.
        """
        solver = self._build(prob, hard_targets)
        good = self._probot.state.q.copy()
        feasible = True
        for _ in range(iterations):
            try:
                dq = solver.solve(True)
            except RuntimeError as e:
                log.debug("IK step infeasible (%s)", e)
                feasible = False
                break
            self._probot.update_kinematics()
            if self._support_held(prob):
                good = self._probot.state.q.copy()
            if (
                prob.interactive and np.max(np.abs(dq)) < CONVERGED_STEP_RAD
            ):  # converged (steps shrink ~10× each)
                break
        if not self._support_held(prob) and not self._repair(prob):
            self._restore(good)
        return feasible

    def _repair(self, prob: _Problem) -> bool:
        """Pull the support back onto its pose, nothing else; True if it got there."""
        only = replace(
            prob, T_targets={}, balance=None, upright=False, q_posture=self._joint_values()
        )
        solver = self._build(only, hard_targets=False)
        for _ in range(10):
            try:
                solver.solve(True)
            except RuntimeError:
                return False
            self._probot.update_kinematics()
            if self._support_held(prob):
                return True
        return False

    def _joint_values(self) -> np.ndarray:
        return np.array([self._probot.get_joint(n) for n in self._names])

    def _support_held(self, prob: _Problem) -> bool:
        if prob.support is None or prob.T_support is None:
            return True
        dp, dr = self._errors({prob.support: prob.T_support})[prob.support]
        return dp <= self.tolerance[0] and dr <= self.tolerance[1]

    def _build(self, prob: _Problem, hard_targets: bool):
        """A placo KinematicsSolver holding ``prob``'s tasks: for an interactive solve the one of
        its shape, re-aimed (engine/ik/tasks.py; the last few shapes are kept), else a new one
        (so that other solves give the same answer whatever was solved before)."""
        if not prob.interactive:
            return QPTasks(self._placo, self._probot, self._names, prob, hard_targets,
                           self.weights).solver  # fmt: skip
        key = shape_of(prob, hard_targets, self.weights)
        tasks = self._qps.pop(key, None)
        if tasks is None:
            tasks = QPTasks(self._placo, self._probot, self._names, prob, hard_targets,
                            self.weights)  # fmt: skip
        else:
            tasks.aim(prob)
        self._qps[key] = tasks  # the most recent last
        while len(self._qps) > QP_CACHE:
            self._qps.pop(next(iter(self._qps)))
        return tasks.solver

    def _errors(self, T_targets: Mapping[str, np.ndarray]) -> dict[str, tuple[float, float]]:
        """Per target: (position error [m], rotation angle [rad])."""
        return {n: pose_error(self._probot.get_T_world_frame(n), T) for n, T in T_targets.items()}

    def _short(self, prob: _Problem, tolerance: tuple[float, float] | None = None,
               errors: dict[str, tuple[float, float]] | None = None,
               ) -> dict[str, tuple[float, float]]:  # fmt: skip
        """The targets off by more than ``tolerance`` (m, rad; default the solver's), from their
        ``errors`` (default: measured now)."""
        errors = self._errors(prob.T_targets) if errors is None else errors
        tp, tr = tolerance or self.tolerance
        return {
            n: (dp, dr)
            for n, (dp, dr) in errors.items()
            if dp > tp or (dr > tr and n not in prob.position_only)
        }

    def _result(self, prob: _Problem, notes: list[str]) -> IKResult:
        errors = self._errors(prob.T_targets)
        short = self._short(prob, errors=errors)
        if prob.support is not None and prob.T_support is not None:
            errors[prob.support] = e = self._errors({prob.support: prob.T_support})[prob.support]
            if e[0] > self.tolerance[0] or e[1] > self.tolerance[1]:
                short[prob.support] = e
        msgs = [
            f"{n}: unreachable, stopped {dp * 1000:.2f} mm / {np.degrees(dr):.1f}° from the "
            "target (nearest reachable pose)"
            for n, (dp, dr) in short.items()
        ]
        q = np.clip(
            self._joint_values(), self._lower, self._upper
        )  # placo's limits hold to ~1e-12; make it exact
        return IKResult(
            q=q,
            T_world_trunk=self._probot.get_T_world_fbase().copy(),
            reached=not short,
            errors=errors,
            message="; ".join(msgs + notes),
            com=np.array(self._probot.com_world()),
        )


@dataclass(frozen=True)
class _Problem:
    """One solve's tasks: what is held, what is pulled where, what may move."""

    support: str | None
    T_support: np.ndarray | None
    T_targets: dict[str, np.ndarray]
    position_only: frozenset[str]
    free: frozenset[str]
    base_free: bool
    balance: str | None
    upright: bool
    q_posture: np.ndarray
    interactive: bool = False  # a gizmo drag: stop once converged, lock in a close start at once


def _check_pose(what: str, T: np.ndarray) -> np.ndarray:
    T = np.asarray(T, dtype=float)
    if T.shape != (4, 4) or not math.isfinite(T.sum()):
        raise ValueError(f"{what} must be a finite (4, 4) transform, got shape {T.shape}")
    if not is_rotation(T[:3, :3]):
        raise ValueError(f"{what}: the rotation part is not a rotation matrix")
    return T


def _balance_point(robot: Robot, support: str) -> str:
    """The frame whose xy the centre of mass is kept over: the support foot's sole."""
    for frame, (segment, _) in robot.sole_frames.items():
        if segment == support:
            return frame
    return support


def _chains(robot: Robot) -> dict[str, set[str]]:
    """Segment name → the joints on the chain from the trunk to that segment."""
    parent_joint = {j.child: j for j in robot.description.joints}
    out: dict[str, set[str]] = {}
    for seg in robot.segment_names:
        chain, s = set(), seg
        while s in parent_joint:
            chain.add(parent_joint[s].name)
            s = parent_joint[s].parent
        out[seg] = chain
    return out
