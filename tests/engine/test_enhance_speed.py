"""Broyden-updated Jacobians for lm (issue 17): what they claim against full finite differences,
determinism, cancellation within one batch, settings. Closed-form residuals (no simulation)
except the last test, on the real model."""

from __future__ import annotations

import json

import numpy as np
import pytest

from engine.enhance import EnhanceSettings, Status, enhance
from engine.enhance.broyden import JacobianModel
from engine.enhance.evaluator import Budget
from engine.enhance.gradient import fd_gradient
from engine.enhance.optimise import optimise
from engine.enhance.space import build_space
from engine.errors import EnhanceError
from engine.robot import load_robot
from tests.engine.test_enhance_optimisers import LOWER, UPPER, ClosedForm, motion3, run
from tests.jobs.procs import LONG, arm_motion

FINE = dict(fd_step_theta=1e-6, fd_step_tau=1e-6, ftol=0.0, gtol=1e-7)


class Counting(ClosedForm):
    """ClosedForm that records how many batches ran and after which should_stop poll."""

    def __init__(self, space):
        super().__init__(space)
        self.batches = 0

    def __call__(self, zs, base=None, probes=False):
        self.batches += 1
        return super().__call__(zs, base, probes)


def _space(settings):
    return build_space(motion3(), LOWER, UPPER, settings.validate())


def test_broyden_jacobian_is_the_full_fd_one_when_fresh_and_meets_the_secant_condition():
    s = EnhanceSettings(jacobian="broyden", **FINE)
    space = _space(s)
    ev = ClosedForm(space)
    p = ev(np.full((1, space.n), 0.1))[0]
    model = JacobianModel(ev, space, "broyden", 8)
    J, dropped, fresh = model.get(p, Budget(None))
    fd = fd_gradient(ev, space, p, Budget(None))
    assert fresh and not dropped.any()
    assert np.array_equal(J, fd.jac)  # fresh: the full forward differences, bit for bit
    np.testing.assert_allclose(model.gram, J.T @ J, rtol=1e-12, atol=1e-12)
    rng = np.random.default_rng(1)
    trials = ev(p.z + 0.05 * rng.normal(size=(3, space.n)))
    model.observe(p, trials, 0)
    J2, _, fresh2 = model.get(trials[0], Budget(None))
    assert not fresh2  # updated, not re-differenced: no simulation was spent
    # the secant condition holds for the last trial to rounding (tolerance 1e-10 relative) …
    dz, dr = trials[-1].z - p.z, trials[-1].residuals - p.residuals
    np.testing.assert_allclose(J2 @ dz, dr, rtol=1e-10, atol=1e-12)
    # … and the kept Gram matrix is JᵀJ of the updated matrix (1e-10 relative)
    np.testing.assert_allclose(model.gram, J2.T @ J2, rtol=1e-10, atol=1e-10)
    # along the step it is as close to the full FD Jacobian at the new point as the secant is
    # (a curved valley: the full matrix itself is not claimed, only this directional agreement)
    fd2 = fd_gradient(ev, space, trials[0], Budget(None))
    d = trials[0].z - p.z
    err = np.linalg.norm((J2 - fd2.jac) @ d) / np.linalg.norm(fd2.jac @ d)
    assert err < 0.1


def test_a_stalled_model_differences_its_largest_columns_again_exactly():
    s = EnhanceSettings(jacobian="broyden", **FINE)
    space = _space(s)
    ev = ClosedForm(space)
    p = ev(np.full((1, space.n), 0.1))[0]
    model = JacobianModel(ev, space, "broyden", 8)
    model.get(p, Budget(None))
    q = ev(p.z[None] + 0.2)[0]
    model.observe(p, [q], 0)
    model.memory = model.memory.stalled_copy()
    before, sims = model.jac.copy(), ev.simulations
    J, _, fresh = model.get(q, Budget(None))
    cols = model._chosen_last
    k = round(space.n / 3)
    assert not fresh and len(cols) == k and ev.simulations - sims == k  # a third, not all
    fd = fd_gradient(ev, space, q, Budget(None))
    assert np.array_equal(J[:, cols], fd.jac[:, cols])  # the differenced columns: exact FD
    rest = np.setdiff1d(np.arange(space.n), cols)
    assert np.array_equal(J[:, rest], before[:, rest])  # the others keep their updated values
    np.testing.assert_allclose(model.gram, J.T @ J, rtol=1e-10, atol=1e-10)
    chosen_norms = np.linalg.norm(before[:, cols], axis=0)
    assert chosen_norms.min() >= np.linalg.norm(before[:, rest], axis=0).max()


def test_broyden_lm_converges_with_fewer_simulations_than_fd_and_never_raises_chi():
    sims = {}
    for jac in ("fd", "broyden"):
        s = EnhanceSettings(method="lm", max_iter=200, jacobian=jac, jacobian_refresh=5, **FINE)
        space, ev, out = run(s)
        chis = [t.chi for t in out.trace]
        assert all(b < a for a, b in zip(chis, chis[1:], strict=False))
        assert out.best.chi < 1e-3 * out.initial.chi
        sims[jac] = ev.simulations
    assert sims["broyden"] < sims["fd"]


def test_broyden_lm_is_deterministic_and_cancels_before_the_next_batch():
    s = EnhanceSettings(method="lm", max_iter=40, jacobian="broyden", jacobian_refresh=3, **FINE)
    a, b = run(s), run(s)
    assert [t.chi for t in a[2].trace] == [t.chi for t in b[2].trace]
    assert a[1].simulations == b[1].simulations
    for stop_after in (1, 2, 5, 9):  # polls: inside the FD batch, trials, a later refresh
        space = _space(s)
        ev = Counting(space)
        out = optimise(ev, space, s, should_stop=lambda e=ev, n=stop_after: e.batches >= n)
        assert out.status is Status.CANCELLED
        assert ev.batches == stop_after  # not one batch after the stop was asked for
    # a resumed Broyden state rebuilds its matrix through the same budget: cancellable too
    state = run(s.replace(max_iter=2))[2].trace[-1].state
    space = _space(s)
    ev = Counting(space)
    out = optimise(ev, space, s, should_stop=lambda: ev.batches >= 1, resume=state)
    assert out.status is Status.CANCELLED and ev.batches == 1


@pytest.mark.parametrize(
    "kw, words",
    [
        ({"jacobian": "bfgs"}, "unknown jacobian 'bfgs'"),
        ({"jacobian": 3}, "jacobian must be a string"),
        ({"jacobian_refresh": 0}, r"jacobian_refresh must be an integer in \[1, 1000\]"),
        ({"jacobian_refresh": 1.5}, "jacobian_refresh must be an integer"),
    ],
)
def test_bad_jacobian_settings_are_clear_errors(kw, words):
    with pytest.raises(EnhanceError, match=words):
        EnhanceSettings(**kw).validate()


def test_jacobian_settings_round_trip_as_jobs_carry_them():
    s = EnhanceSettings(jacobian="broyden", jacobian_refresh=5).validate()
    back = EnhanceSettings.from_dict(json.loads(json.dumps(s.to_dict())))
    assert back == s and back.to_dict()["jacobian"] == "broyden"
    assert EnhanceSettings().jacobian == "fd"  # today's lm stays the default (docs: why)


@pytest.fixture(scope="module")
def robot():
    return load_robot("khr1-21")


def test_broyden_on_the_real_model_is_deterministic_and_lowers_chi(robot):
    s = EnhanceSettings.from_dict({**LONG, "max_iter": 3, "jacobian": "broyden"})
    a, b = (enhance(robot, arm_motion(robot), s) for _ in range(2))
    assert [t.chi for t in a.trace] == [t.chi for t in b.trace]
    assert a.simulations == b.simulations and a.simulated_steps == b.simulated_steps
    assert a.chi_final < a.chi_initial
    np.testing.assert_array_equal(a.motion.theta, b.motion.theta)
