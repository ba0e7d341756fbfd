"""Linearised Jacobian columns (issue 17, ``linearise``): what they claim against full finite
differences on the real model, the replay, the fall-back, determinism, cancellation, settings."""

from __future__ import annotations

import json

import mujoco
import numpy as np
import pytest

from engine.enhance import EnhanceSettings, Status, enhance
from engine.enhance.broyden import JacobianModel
from engine.enhance.driver import make_reference, make_weights
from engine.enhance.evaluator import Budget, Stop
from engine.enhance.gradient import fd_gradient
from engine.enhance.linearised import (
    Lineariser,
    _integrate,
    _rotating_joints,
    hybrid_jacobian,
    linear_columns,
)
from engine.enhance.local_backend import LocalBackend
from engine.enhance.problem import SimulationEvaluator
from engine.enhance.space import build_space
from engine.enhance.state import BroydenMemory, LMState
from engine.errors import EnhanceError
from engine.gaits import forward_step
from engine.robot import load_robot

# Measured on this problem (docs/enhancer-goals.md): the chosen block differs from forward
# differences by 0.16 (Frobenius, relative); the tolerance leaves room for other machines' BLAS.
CHOSEN_TOL = 0.3


@pytest.fixture(scope="module")
def problem():
    robot = load_robot("khr1")
    motion = forward_step(robot, 0.03, "left")
    settings = EnhanceSettings()
    space = build_space(motion, robot.joints.lower, robot.joints.upper, settings)
    sim, reference = make_reference(robot, motion, settings)
    weights = make_weights(robot, settings)
    ev = SimulationEvaluator(robot, space, LocalBackend(), reference, weights, sim, True, None)
    point = ev(np.zeros((1, space.n)))[0]
    return robot, motion, space, ev, point


def test_chosen_columns_agree_with_full_finite_differences(problem):
    _, motion, space, ev, point = problem
    lin = Lineariser(ev)
    run = lin.inputs(point.z)
    changes = run.changes
    cols = linear_columns(run, lin.model.timestep)
    # the angles of keyframes whose servo targets settle before the first support change only
    change_t = float(np.sum(motion.tau[: list(motion.support).index("left_foot")]))
    assert cols.size and np.all(cols < space.n_theta)
    assert all((changes[int(i)].last + 1) * lin.model.timestep <= change_t - 0.1 for i in cols)
    fd = fd_gradient(ev, space, point, Budget(None))
    assert point.residuals is not None and fd.jac is not None
    J = lin.jacobian(run, point.residuals, cols, Budget(None))
    assert J is not None
    err = np.linalg.norm(J - fd.jac[:, cols]) / np.linalg.norm(fd.jac[:, cols])
    assert err < CHOSEN_TOL
    # the hybrid: linearised where chosen, the other columns exactly today's differences
    jac, dropped, linearised = hybrid_jacobian(lin, space, point, Budget(None))
    rest = np.setdiff1d(np.arange(space.n), cols)
    assert np.array_equal(jac[:, rest], fd.jac[:, rest]) and not dropped.any()
    assert np.array_equal(np.flatnonzero(linearised), cols)
    np.testing.assert_array_equal(jac[:, cols], J)  # deterministic for a thread count


def test_servo_target_changes_by_keyframe_are_those_of_one_column_at_a_time(problem):
    *_, space, ev, point = problem
    lin = Lineariser(ev)
    z = point.z + 0.01 * np.arange(space.n) / space.n  # not the base: a general iterate
    grouped = lin.inputs(z)
    assert len(lin._groups()) < space.n_theta  # grouped by keyframe here
    lin._groups = lambda: [np.array([i]) for i in range(space.n_theta)]
    single = lin.inputs(z)
    assert grouped.changes.keys() == single.changes.keys()
    for i, c in single.changes.items():
        g = grouped.changes[i]
        assert g.first == c.first and np.array_equal(g.block, c.block)  # bit for bit
    assert np.array_equal(grouped.ctrl, single.ctrl)


def test_a_replay_that_does_not_reproduce_the_iterate_falls_back_to_differences(problem):
    *_, ev, point = problem
    lin = Lineariser(ev)
    wrong = point.residuals + 1e-6
    assert lin.jacobian(lin.inputs(point.z), wrong, np.array([0]), Budget(None)) is None


def test_cancellation_stops_the_linearisation_before_its_next_chunk(problem):
    *_, ev, point = problem
    lin = Lineariser(ev)
    run = lin.inputs(point.z)
    cols = linear_columns(run, lin.model.timestep)
    polls = []

    def stop() -> bool:
        polls.append(1)
        return len(polls) > 3

    with pytest.raises(Stop):
        lin.jacobian(run, point.residuals, cols, Budget(None, stop))
    assert len(polls) == 4  # replay, kinematics, first chunk, then the stop


def test_tangent_integration_is_mujocos():
    robot = load_robot("khr1")
    mm = robot.mj_model
    rng = np.random.default_rng(3)
    qpos = np.tile(mm.qpos0, (5, 1))
    qpos[:, 3:7] = rng.normal(size=(5, 4))
    qpos[:, 3:7] /= np.linalg.norm(qpos[:, 3:7], axis=1, keepdims=True)
    dq = 0.3 * rng.normal(size=(5, mm.nv))
    ours = _integrate(_rotating_joints(mm), qpos, dq)
    for q, d, o in zip(qpos, dq, ours, strict=True):
        ref = q.copy()
        mujoco.mj_integratePos(mm, ref, d, 1.0)
        np.testing.assert_allclose(o, ref, atol=1e-12)


def test_linearised_lm_lowers_chi_deterministically_with_fewer_simulations(problem):
    robot, motion, *_ = problem
    a, b, fd = (
        enhance(robot, motion, EnhanceSettings(max_iter=1, linearise=lin))
        for lin in (True, True, False)
    )
    assert a.status is not Status.CANCELLED and a.chi_final < a.chi_initial
    assert a.chi_final == b.chi_final and np.array_equal(a.motion.theta, b.motion.theta)
    # the linearised columns need no probe each (on 9 keyframes the linearisation costs more
    # physics steps than it saves: 271 012 against 196 162; on 4 parts it saves, see the docs)
    assert a.simulations < fd.simulations
    assert a.chi_final <= 1.05 * fd.chi_final  # a step as good (measured: 0.015367, 0.015336)


def test_a_linearised_jacobian_never_stops_the_run_an_exact_one_is_taken_first(problem):
    *_, space, ev, point = problem
    for kind in ("fd", "broyden"):
        model = JacobianModel(ev, space, kind, 8, linearise=True)
        model.get(point, Budget(None))
        assert model.linearised.any() and not model.trusted  # its small step cannot stop a run
        model.invalidate(exact=True)
        J, _, fresh = model.get(point, Budget(None))
        fd = fd_gradient(ev, space, point, Budget(None))
        assert fresh and model.trusted and not model.linearised.any()
        assert np.array_equal(J, fd.jac)  # every column differenced, bit for bit
        if kind == "broyden":
            assert model.memory is not None and model.memory.exact
        model.get(point, Budget(None))
        assert kind == "broyden" or model.linearised.any()  # then linearised again


def test_the_exact_flags_survive_a_saved_state():
    mem = BroydenMemory(np.zeros(2), 0.5, np.ones(3), (), exact=True)
    back = LMState.from_dict(json.loads(json.dumps(LMState(0.1, mem, True).to_dict())))
    assert back.exact_next and back.jacobian is not None and back.jacobian.exact
    old = LMState.from_dict({"mu": 0.1})  # states saved before the flags: both off
    assert not old.exact_next


@pytest.mark.parametrize("changes", [{"method": "nlcg"}, {"robust": 2}])
def test_linearise_is_refused_off_lm_on_the_nominal_model(changes):
    with pytest.raises(EnhanceError, match="linearise applies to lm on the nominal model"):
        EnhanceSettings(linearise=True, **changes).validate()


def test_linearise_needs_a_simulation_evaluator():
    with pytest.raises(EnhanceError, match="simulation evaluator"):
        Lineariser(object())
