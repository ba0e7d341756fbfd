"""The enhancer on the real MuJoCo model: small problems (0.9 s motions, few free variables)."""

from __future__ import annotations

import copy
import dataclasses
import pickle

import numpy as np
import pytest

from engine.enhance import EnhanceSettings, Status, enhance
from engine.enhance.backend import SimBatch, concat_evaluations
from engine.enhance.driver import make_reference
from engine.enhance.evaluator import Budget
from engine.enhance.gradient import central_gradient, fd_gradient
from engine.enhance.local_backend import LocalBackend
from engine.enhance.problem import SimulationEvaluator
from engine.enhance.space import build_space
from engine.errors import EnhanceError
from engine.formats.khr1 import quantise_motion
from engine.motion import Motion
from engine.norm import Weights
from engine.robot import load_robot

ARM, KNEE = "left_shoulder_pitch", "left_knee"


@pytest.fixture(scope="module")
def robot():
    return load_robot("khr1-21")


@pytest.fixture(scope="module")
def weak(robot):
    """The same robot with servo gains at 30 %: it lags behind every target."""
    mj = copy.deepcopy(robot.mj_model)
    mj.actuator_gainprm[:, 0] *= 0.3
    mj.actuator_biasprm[:, 1] *= 0.3
    return dataclasses.replace(robot, mj_model=mj)


def arm_motion(robot) -> Motion:
    """Three 0.3 s phases: raise the left arm and bend the left knee a little, then home."""
    names = robot.joints.names
    th = np.tile(robot.joints.home, (4, 1))
    th[1, names.index(ARM)] += 0.8
    th[2, names.index(ARM)] += 0.3
    th[1:3, names.index(KNEE)] += 0.2
    return Motion(robot.name, names, th, [0.3, 0.3, 0.3], ("left_foot",) * 3)


SMALL = dict(free_keyframes=(1, 2), free_joints=(ARM, KNEE), threads=2)


@pytest.mark.parametrize("method", ["lm", "nlcg"])
def test_both_methods_improve_a_motion_the_weak_servos_miss(weak, method):
    m = arm_motion(weak)
    seen = []
    s = EnhanceSettings(method=method, max_iter=4, free_intervals=(), **SMALL)
    res = enhance(weak, m, s, iter_callback=seen.append)
    chis = [t.chi for t in res.trace]
    assert [t.iteration for t in seen] == list(range(len(chis)))
    assert all(b < a for a, b in zip(chis, chis[1:], strict=False))  # χ strictly falls
    assert res.chi_final < 0.95 * res.chi_initial
    assert res.chi_final == chis[-1] and res.motion.theta.shape == m.theta.shape
    np.testing.assert_array_equal(res.motion.theta[[0, 3]], m.theta[[0, 3]])  # ends fixed
    np.testing.assert_array_equal(res.motion.tau, m.tau)  # intervals were fixed
    # the reported χ is the simulation's χ of the returned motion against the authored reference
    sim, ref = make_reference(weak, m, s)
    again = LocalBackend().evaluate(weak, SimBatch((res.motion,), ref, Weights.default(weak), sim))
    assert again.chi[0] == res.chi_final
    assert seen[-1].simulations == res.simulations and not any(t.fell for t in seen)


def _evaluator(robot, m, reuse, **kw):
    s = EnhanceSettings(**{**SMALL, **kw}).validate()
    space = build_space(m, robot.joints.lower, robot.joints.upper, s)
    sim, ref = make_reference(robot, m, s)
    ev = SimulationEvaluator(robot, space, LocalBackend(), ref, Weights.default(robot), sim, reuse)
    return space, ev


def test_prefix_reuse_equals_full_simulation(robot):
    m = arm_motion(robot)
    results = {}
    late = dict(free_keyframes=(2,), free_intervals=(2, 3))  # phases 2 and 3 only
    for reuse in (True, False):
        space, ev = _evaluator(robot, m, reuse, **late)
        p = ev(np.zeros((1, space.n)))[0]
        before = ev.simulated_steps
        fd = fd_gradient(ev, space, p, Budget(None))
        steps = ev.simulated_steps - before
        results[reuse] = (np.array([q.chi for q in fd.probes]), fd.jac, steps)
    chi_r, jac_r, steps_r = results[True]
    chi_f, jac_f, steps_f = results[False]
    np.testing.assert_allclose(chi_r, chi_f, rtol=0, atol=1e-9)
    np.testing.assert_allclose(jac_r, jac_f, rtol=0, atol=1e-6)
    assert steps_r < 0.75 * steps_f  # later keyframes skip their unchanged prefix


def test_gradient_matches_central_difference(robot):
    space, ev = _evaluator(robot, arm_motion(robot), True)
    p = ev(np.zeros((1, space.n)))[0]
    fd = fd_gradient(ev, space, p, Budget(None))
    central = central_gradient(ev, space, p, Budget(None))
    assert np.linalg.norm(fd.grad - central) < 0.05 * np.linalg.norm(central)
    chain = fd.jac.T @ p.residuals / p.chi  # ∇χ = Jᵀ r / χ, to first order in the FD step
    assert np.linalg.norm(chain - fd.grad) < 0.05 * np.linalg.norm(fd.grad)


def test_chunked_backend_is_bit_identical(robot):
    """Splitting a batch into chunks (as a distributed backend does) changes nothing."""
    space, ev = _evaluator(robot, arm_motion(robot), True)
    zs = np.eye(space.n) * 0.5
    nominal = ev.nominal(np.zeros(space.n))
    batch = SimBatch(tuple(ev.motion(z) for z in zs), ev.reference, ev.weights, ev.sim, nominal)
    local = LocalBackend()
    whole = local.evaluate(robot, batch)
    one_thread = LocalBackend(threads=1)  # as a worker running one chunk per core would
    parts = concat_evaluations([one_thread.evaluate(robot, b) for b in batch.split(3)])
    assert len(batch.split(3)) == -(-space.n // 3)
    for name in ("chi", "fell", "residuals", "steps", "final_Ts_world_segment"):
        assert np.array_equal(getattr(whole, name), getattr(parts, name)), name
    assert pickle.loads(pickle.dumps(batch)).motions[1] == batch.motions[1]


def test_cancellation_returns_the_best_motion_so_far(weak):
    polls = {"n": 0}

    def should_stop():
        polls["n"] += 1
        return polls["n"] > 4

    s = EnhanceSettings(method="lm", max_iter=20, free_intervals=(), **SMALL)
    res = enhance(weak, arm_motion(weak), s, should_stop=should_stop)
    assert res.status is Status.CANCELLED
    assert res.iterations >= 1 and res.chi_final < res.chi_initial
    assert res.chi_final == min(t.chi for t in res.trace)
    np.testing.assert_array_equal(res.motion.theta, res.trace[-1].motion.theta)


def test_a_motion_that_falls_is_reported_not_enhanced(robot):
    names = robot.joints.names
    th = np.tile(robot.joints.home, (3, 1))
    for j in ("left_ankle_pitch", "right_ankle_pitch"):
        th[1, names.index(j)] = robot.joints.lower[names.index(j)]  # throw the robot over
    m = Motion(robot.name, names, th, [0.1, 0.8], ("left_foot",) * 2)
    res = enhance(robot, m, EnhanceSettings(max_iter=2, **SMALL))
    assert res.status is Status.INITIAL_FALL and res.trace[0].fell
    assert res.simulations == 1 and np.array_equal(res.motion.theta, m.theta)


def test_enhance_rejects_bad_input(robot):
    m = arm_motion(robot)
    with pytest.raises(EnhanceError, match="unknown method"):
        enhance(robot, m, EnhanceSettings(method="newton"))
    with pytest.raises(EnhanceError, match="free_joints \\['nose'\\] unknown"):
        enhance(robot, m, EnhanceSettings(free_joints=("nose",)))
    with pytest.raises(EnhanceError, match="unknown weights key"):
        enhance(robot, m, EnhanceSettings(weights={"pos": 1.0}, max_iter=0))


def test_export_aware_enhancement_returns_what_the_board_plays(robot):

    m = arm_motion(robot)
    s = EnhanceSettings(max_iter=2, export_aware=True, fd_step_theta=np.radians(1.0),
                        free_intervals=(), check_derivatives=True, **SMALL)  # fmt: skip
    res = enhance(robot, m, s)
    assert res.chi_final < res.chi_initial
    played = quantise_motion(res.motion, robot, "hth-csv")[0]
    np.testing.assert_array_equal(played.theta, res.played.theta)  # what was simulated
    np.testing.assert_array_equal(played.tau, res.played.tau)
    assert res.motion.n_phases == m.n_phases  # the decision motion: a variant of the drawing
    np.testing.assert_array_equal(res.trace[-1].motion.theta, res.motion.theta)  # events too
    # whole degrees and speed codes make χ piecewise constant: forward and central differences
    # of 1° agree only roughly
    assert res.derivative_error is not None and res.derivative_error < 0.5
    with pytest.raises(EnhanceError, match="export_aware needs fd_step_theta >= 1 degree"):
        EnhanceSettings(export_aware=True).validate()


def test_enhancement_is_deterministic(weak):
    s = EnhanceSettings(method="lm", max_iter=2, free_intervals=(), **SMALL)
    a, b = (enhance(weak, arm_motion(weak), s) for _ in range(2))
    assert [t.chi for t in a.trace] == [t.chi for t in b.trace]
    np.testing.assert_array_equal(a.motion.theta, b.motion.theta)


def test_a_probe_that_falls_is_flipped_on_the_real_model(robot):
    """At the edge of D (found by bisection) the forward probe falls and −h is used instead."""
    names = robot.joints.names
    L, R = names.index("left_ankle_pitch"), names.index("right_ankle_pitch")

    def motion(a):
        th = np.tile(robot.joints.home, (3, 1))
        th[1, R] = robot.joints.upper[R]
        th[1, L] = robot.joints.home[L] + a
        return Motion(robot.name, names, th, [0.1, 0.8], ("left_foot",) * 2)

    s = EnhanceSettings(free_keyframes=(1,), free_joints=("left_ankle_pitch",), free_intervals=())
    sim, ref = make_reference(robot, motion(0.0), s)
    backend, w = LocalBackend(), Weights.default(robot)

    def falls(amps):
        batch = SimBatch(tuple(motion(a) for a in amps), ref, w, sim)
        return backend.evaluate(robot, batch).fell

    amps = np.linspace(0.0, robot.joints.upper[L] - robot.joints.home[L], 12)
    f = falls(amps)
    i = next(i for i in range(1, len(amps)) if f[i] and not f[i - 1] and amps[i - 1] > 0)
    lo, hi = amps[i - 1], amps[i]  # stands at lo, falls at hi
    while hi - lo > 2.5e-4:
        grid = np.linspace(lo, hi, 8)
        g = falls(grid)
        j = int(np.argmax(g))
        lo, hi = grid[j - 1], grid[j]
    space = build_space(motion(lo), robot.joints.lower, robot.joints.upper, s.validate())
    ev = SimulationEvaluator(robot, space, backend, ref, w, sim)
    p = ev(np.zeros((1, 1)))[0]
    assert not p.fell
    fd = fd_gradient(ev, space, p, Budget(None))
    assert fd.flipped.tolist() == [True] and not fd.dropped.any()
    back = ev(-space.fd_step[None])[0]  # the −h probe, simulated on its own
    assert fd.grad[0] == pytest.approx((back.chi - p.chi) / -space.fd_step[0], rel=1e-12)
