"""Jacobian columns from the dynamics linearised along the iterate's run (``linearise``).

Along the iterate's simulation (state x_m before physics step m, servo targets u_m) a change
δz of the decision vector moves the state by S_m δz:

.. math::
    S_0 = 0, \\qquad S_{m+1} = A_m S_m + B_m U_m, \\qquad J_i = G_i\\, S^{q}_{m_i}

A_m = ∂x_{m+1}/∂x_m (nx, nx), B_m = ∂x_{m+1}/∂u_m (nx, nu), nx = 2·nv + na, in the state's
tangent space, are MuJoCo's ``mjd_transitionFD`` (forward differences of one physics step, ε =
1e-6) at every state of the run, replayed by one batched rollout and split over the model's
threads (derivatives at recorded states, not a simulation stepped from Python). U_m = ∂u_m/∂z
(nu, c) is the servo targets' change per unit z of each column, from the motions the evaluator
simulates (an export transform included); G_i = ∂r_i/∂q (R, nv) is the forward difference of
sample i's residuals over the joint positions (batched forward kinematics). The replay must
reproduce the iterate's residuals exactly, else nothing is linearised.

Measured (docs/enhancer-goals.md): these columns agree with finite differences for the angles
whose servo targets change only well before the first change of support, and fail around
contacts that make and break (the landing) and for the intervals; :func:`linear_columns` picks
only the former, and finite differences (the paper's fall rule) do the rest
(:func:`hybrid_jacobian`).
"""

from __future__ import annotations

import logging
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass

import mujoco
import numpy as np
from mujoco.batch import Batch
from threadpoolctl import threadpool_limits

from engine.dynamics import DynamicModel
from engine.dynamics.dynamic_model import STATE_SPEC
from engine.enhance.evaluator import Budget, Point
from engine.enhance.gradient import fd_gradient
from engine.enhance.problem import SimulationEvaluator
from engine.enhance.space import DecisionSpace
from engine.errors import EnhanceError
from engine.kinematics.rotations import quat_exp, quat_mul
from engine.motion import Motion
from engine.norm.pq import PQReference, residuals_pq

log = logging.getLogger(__name__)

EPS = 1e-6  # state and servo target perturbation [rad, m, rad/s]: the measured one
LEAD = 0.1  # [s] a linearised column's servo targets settle this long before support changes
ROWS = 1024  # forward-kinematics rows per batched call (bounds the batch's memory)
CHUNK_STEPS = 256  # physics steps whose transition matrices exist at a time
REPLAY_TOL = 1e-9  # the replay must reproduce the iterate's residuals to this


@dataclass(frozen=True, eq=False)
class ControlChange:
    """One column's servo target change per unit z: ``block`` (rows, nu) from step ``first``."""

    first: int
    block: np.ndarray

    @property
    def last(self) -> int:
        """The last physics step it changes (−1 if none)."""
        return self.first + self.block.shape[0] - 1


@dataclass(frozen=True, eq=False)
class RunInputs:
    """What the iterate z simulates: its motion, servo targets (M, nu) [rad] for the physics
    steps 0…M−1, and each angle column's servo target change per unit z, by column index."""

    motion: Motion
    ctrl: np.ndarray
    changes: dict[int, ControlChange]


def linear_columns(run: RunInputs, dt: float) -> np.ndarray:
    """The columns to linearise (sorted): the angles whose servo targets stop changing ``LEAD``
    s before the motion's first change of support, none if it never changes (dt: physics step
    [s])."""
    support = run.motion.support
    change = next((k for k, s in enumerate(support) if s != support[0]), None)
    if change is None:
        return np.zeros(0, dtype=int)
    t_change = float(np.sum(run.motion.tau[:change]))
    cols = [i for i, c in sorted(run.changes.items()) if (c.last + 1) * dt <= t_change - LEAD]
    return np.array(cols, dtype=int)


def hybrid_jacobian(lin: Lineariser, space: DecisionSpace, point: Point, budget: Budget
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """J (m, n), dropped (n,) and linearised (n,) at ``point``: :func:`linear_columns`
    linearised, the rest (and all, if the replay disagrees) by forward differences with the
    paper's fall rule; ``linearised`` marks the columns that were not differenced."""
    assert point.residuals is not None  # lm points carry residuals
    run = lin.inputs(point.z)
    cols = linear_columns(run, lin.model.timestep)
    jl = lin.jacobian(run, point.residuals, cols, budget) if cols.size else None
    rest = np.setdiff1d(np.arange(space.n), cols) if jl is not None else None
    fd = fd_gradient(lin.ev, space, point, budget, cols=rest)
    assert fd.jac is not None
    linearised = np.zeros(space.n, dtype=bool)
    if jl is None:
        return fd.jac, fd.dropped, linearised
    jac = fd.jac  # the differences' own (F-ordered) array: filled in, not copied
    jac[:, cols] = jl
    linearised[cols] = True
    return jac, fd.dropped, linearised


class Lineariser:
    """Linearised Jacobian columns of a simulation evaluator's residuals (see the module)."""

    def __init__(self, evaluator: object) -> None:
        if not isinstance(evaluator, SimulationEvaluator):
            raise EnhanceError("linearise needs the simulation evaluator (a MuJoCo model)")
        self.ev = evaluator
        self.model = DynamicModel(evaluator.robot, evaluator.sim)
        self._rot = _rotating_joints(self.model.mj_model)
        self._batch: Batch | None = None
        self._pq: PQReference | None = None

    def inputs(self, z: np.ndarray) -> RunInputs:
        """The motion, servo targets and angle columns' target changes of the iterate z (n,)."""
        ev, sp = self.ev, self.ev.space
        n_steps = int(self.model.steps_of(ev.reference.times)[-1])
        motion = ev.motion(z)
        base = self.model.controls(motion, n_steps)
        out, channel = {}, self._channel
        for group in self._groups():
            dz = np.zeros(sp.n)
            dz[group] = sp.fd_step[group]
            d = (self.model.controls(ev.motion(z + dz), n_steps) - base) / sp.fd_step[group[0]]
            for i in group:
                di = d if len(group) == 1 else np.where(channel[i], d, 0.0)
                rows = np.flatnonzero(np.any(di != 0.0, axis=1))
                lo, hi = (int(rows[0]), int(rows[-1]) + 1) if rows.size else (0, 0)
                out[int(i)] = ControlChange(lo, di[lo:hi].copy())
        return RunInputs(motion, base, out)

    def _groups(self) -> list[np.ndarray]:
        """Angle columns whose servo targets can be differenced together: those of one
        keyframe, each joint driving its own channels (the board interpolates every joint on
        its own), bit for bit as one at a time; one at a time under an export transform."""
        sp = self.ev.space
        cols = np.arange(sp.n_theta)
        if self.ev.transform is not None or not np.all(sp.fd_step[cols] == sp.fd_step[0]):
            return [np.array([i]) for i in cols]
        keys = sp.theta_idx[:, 0]
        return [cols[keys == k] for k in np.unique(keys)]

    @property
    def _channel(self) -> np.ndarray:
        """(n_theta, nu) whether angle column i's joint drives servo channel c."""
        sp, joint_of = self.ev.space, np.asarray(self.ev.robot.mj_ctrl_joint)
        return sp.theta_idx[:, 1][:, None] == joint_of[None, :]

    def jacobian(
        self, run: RunInputs, residuals: np.ndarray, cols: np.ndarray, budget: Budget
    ) -> np.ndarray | None:
        """The Jacobian columns ``cols`` (m, c) of the residuals at the iterate of ``run``, whose
        residuals are ``residuals`` (m,); None if the replay does not reproduce them."""
        m, ctrl = self.model, run.ctrl
        sample_steps = m.steps_of(self.ev.reference.times)
        n_steps = ctrl.shape[0]
        budget.check()
        states = self._replay(run.motion, ctrl)
        G, r0 = self._residual_rows(states[sample_steps], budget)
        if np.max(np.abs(r0.reshape(-1) - residuals)) > REPLAY_TOL:
            log.warning("linearise: the replay differs from the iterate; differencing instead")
            return None
        mm, R = m.mj_model, G.shape[1]
        nv, nx = mm.nv, 2 * mm.nv + mm.na
        jac = np.zeros((residuals.size, len(cols)), order="F")  # as the hybrid's columns
        S = np.zeros((nx, len(cols)))
        sample_of = {int(s): i for i, s in enumerate(sample_steps)}
        last_u = max(run.changes[int(c)].last for c in cols)  # B is needed up to this step
        with ThreadPoolExecutor(m.threads) as pool, threadpool_limits(1, user_api="blas"):

            def start(lo: int) -> tuple[np.ndarray, np.ndarray, list[Future], int]:
                hi = min(lo + CHUNK_STEPS, n_steps)
                nb = min(max(last_u + 1 - lo, 0), hi - lo)
                return *self._transitions(states[lo:hi], ctrl[lo:hi], pool, nb), nb

            ahead = start(0)
            for lo in range(0, n_steps, CHUNK_STEPS):  # small products: one BLAS thread each
                budget.check()
                hi = min(lo + CHUNK_STEPS, n_steps)
                A, B, running, nb = ahead
                for f in running:
                    f.result()
                if hi < n_steps:  # the next chunk's transitions while this one propagates
                    ahead = start(hi)
                U = _controls_block(run.changes, cols, lo, nb + lo, mm.nu)  # (nb, nu, c)
                for k in range(hi - lo):
                    i = sample_of.get(lo + k)
                    if i is not None:
                        jac[i * R : (i + 1) * R] = G[i] @ S[:nv]
                    S = A[k] @ S + B[k] @ U[k] if k < nb else A[k] @ S
            i = sample_of[n_steps]
            jac[i * R : (i + 1) * R] = G[i] @ S[:nv]
        self.ev.simulations += 1  # the replay
        # the replay, then one-step differences: nominal, states, servo targets up to last_u
        self.ev.simulated_steps += n_steps * (nx + 2) + min(last_u + 1, n_steps) * mm.nu
        return jac

    # --- internals -------------------------------------------------------------------------

    def _batch_rows(self) -> Batch:
        """The reused batch for forward kinematics (ROWS rows, the model's threads)."""
        if self._batch is None:
            b = Batch(self.model.mj_model, ROWS, self.model.threads)
            for name in ("qpos", "xpos", "xquat"):
                b.bind(name)  # outputs are copied out only for fields bound before a call
            self._batch = b
        return self._batch

    def _replay(self, motion: Motion, ctrl: np.ndarray) -> np.ndarray:
        """States (M + 1, nstate) before every physics step and at the end: one rollout."""
        one = Batch(self.model.mj_model, 1, 1)
        x0 = self.model.initial_state(motion)
        one.state[0] = x0
        rec = one.rollout(ctrl.shape[0], ctrl[None], record=(STATE_SPEC,))[STATE_SPEC]
        return np.vstack([x0[None], rec[0]])

    def _transitions(self, states: np.ndarray, ctrl: np.ndarray, pool: ThreadPoolExecutor,
                     nb: int) -> tuple[np.ndarray, np.ndarray, list[Future]]:  # fmt: skip
        """A (T, nx, nx) at T states (T, nstate) with servo targets (T, nu), and B (nb, nx, nu)
        at the first nb of them (the servo-target columns cost ≈ a sixth of a transition),
        filled by the returned futures of the pool."""
        mm = self.model.mj_model
        T, nx = states.shape[0], 2 * mm.nv + mm.na
        A, B = np.empty((T, nx, nx)), np.empty((nb, nx, mm.nu))

        def work(lo: int, hi: int) -> None:
            d = mujoco.MjData(mm)
            for k in range(lo, hi):
                mujoco.mj_setState(mm, d, states[k], STATE_SPEC)
                d.ctrl[:] = ctrl[k]
                b = B[k] if k < nb else None
                mujoco.mjd_transitionFD(mm, d, EPS, False, A[k], b, None, None)

        edges = np.linspace(0, T, self.model.threads + 1).astype(int)
        spans = zip(edges[:-1], edges[1:], strict=True)
        return A, B, [pool.submit(work, int(lo), int(hi)) for lo, hi in spans]

    def _residual_rows(self, states: np.ndarray, budget: Budget) -> tuple[np.ndarray, np.ndarray]:
        """G (N, R, nv) and the residuals (N, R) at N sample states (N, nstate)."""
        if self._pq is None:
            self._pq = PQReference.of(self.ev.reference, self.ev.weights)
        N, nv = states.shape[0], self.model.mj_model.nv
        d = nv + 1  # the state itself, then one perturbation per joint velocity direction
        rows = np.repeat(states, d, axis=0)
        dq = np.zeros((N, d, nv))
        dq[:, 1:] = EPS * np.eye(nv)
        budget.check()
        pos, quat = self._kinematics(rows, dq.reshape(-1, nv))
        samples = np.repeat(np.arange(N), d).reshape(N, d)
        shape = (N, d) + pos.shape[1:]
        r = residuals_pq(self._pq, pos.reshape(shape), quat.reshape(shape[:-1] + (4,)),
                         samples=samples).reshape(N, d, -1)  # fmt: skip
        G = np.transpose((r[:, 1:] - r[:, :1]) / EPS, (0, 2, 1))
        return G, r[:, 0]

    def _kinematics(self, rows: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Segment positions (R, J+1, 3) [m] and quaternions (R, J+1, 4) of state rows
        (R, nstate) with their joint positions moved by the tangents dq (R, nv)."""
        b = self._batch_rows()
        bodies = self.ev.robot.mj_body_ids
        pos, quat = [], []
        for lo in range(0, rows.shape[0], ROWS):
            hi = min(lo + ROWS, rows.shape[0])
            b.state[: hi - lo] = rows[lo:hi]
            qpos = b.bind("qpos")
            qpos[: hi - lo] = _integrate(self._rot, np.array(qpos[: hi - lo]), dq[lo:hi])
            b.forward(np.arange(hi - lo, dtype=np.int32), int(mujoco.mjtStage.mjSTAGE_POS))
            pos.append(np.array(b.bind("xpos")[: hi - lo][:, bodies]))
            quat.append(np.array(b.bind("xquat")[: hi - lo][:, bodies]))
        return np.concatenate(pos), np.concatenate(quat)


def _rotating_joints(mm: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(qpos addresses of plain coordinates, their dof addresses, (k, 2) quaternion qpos
    address and angular dof address of each free or ball joint's rotation)."""
    lin_q, lin_v, rot = [], [], []
    for j in range(mm.njnt):
        kind, qa, va = int(mm.jnt_type[j]), int(mm.jnt_qposadr[j]), int(mm.jnt_dofadr[j])
        if kind == mujoco.mjtJoint.mjJNT_FREE:
            lin_q += [qa, qa + 1, qa + 2]
            lin_v += [va, va + 1, va + 2]
            rot.append((qa + 3, va + 3))
        elif kind == mujoco.mjtJoint.mjJNT_BALL:
            rot.append((qa, va))
        else:
            lin_q.append(qa)
            lin_v.append(va)
    return np.array(lin_q, int), np.array(lin_v, int), np.array(rot, int).reshape(-1, 2)


def _integrate(layout, qpos: np.ndarray, dq: np.ndarray) -> np.ndarray:
    """qpos (R, nq) moved by tangents dq (R, nv), as mj_integratePos (rotations in the joint's
    local frame)."""
    lin_q, lin_v, rot = layout
    out = np.array(qpos, dtype=float)
    out[:, lin_q] += dq[:, lin_v]
    for qa, va in rot:
        out[:, qa : qa + 4] = quat_mul(out[:, qa : qa + 4], quat_exp(dq[:, va : va + 3]))
    return out


def _controls_block(changes: dict[int, ControlChange], cols: np.ndarray, lo: int, hi: int,
                    nu: int) -> np.ndarray:  # fmt: skip
    """U (hi − lo, nu, c): the columns' servo target changes per unit z on steps lo…hi−1."""
    U = np.zeros((hi - lo, nu, len(cols)))
    for c, i in enumerate(cols):
        ch = changes[int(i)]
        a, b = max(lo, ch.first), min(hi, ch.first + ch.block.shape[0])
        if a < b:
            U[a - lo : b - lo, :, c] = ch.block[a - ch.first : b - ch.first]
    return U
