"""The optimisers on closed-form problems: monotone χ, convergence, fall rule, masks, stops."""

from __future__ import annotations

import json

import numpy as np
import pytest

from engine.enhance.enhance_settings import EnhanceSettings
from engine.enhance.evaluator import Budget, Point
from engine.enhance.gradient import central_gradient, fd_gradient
from engine.enhance.optimise import optimise
from engine.enhance.result import Status
from engine.enhance.space import build_space
from engine.errors import EnhanceError
from engine.motion import Motion

JOINTS = ("a", "b", "c")
LOWER, UPPER = np.full(3, -1.5), np.full(3, 1.5)


def motion3() -> Motion:
    """Three phases, three joints, all zero; intervals 0.5 s."""
    return Motion("toy", JOINTS, np.zeros((4, 3)), np.full(3, 0.5), ("f",) * 3)


class ClosedForm:
    """Residuals r(x) of a smooth least-squares problem in the motion's Θ and τ (no simulation).

    r = [θ₁ − c₁, 3(θ₂ − θ₁²)·…, τ − τ*]: a curved valley (Rosenbrock-like) with minimum χ = 0;
    the robot "falls" where θ[1, 0] > fall_above.
    """

    def __init__(self, space, fall_above: float = np.inf):
        self.space = space
        self.fall_above = fall_above
        self.simulations = 0
        self.simulated_steps = 0
        self.target = np.array([[0.3, -0.2, 0.1], [0.4, 0.2, -0.3]])

    def residuals(self, m: Motion) -> np.ndarray:
        th = m.theta[1:3]
        r1 = th - self.target
        r2 = 3.0 * (th[1] - th[0] ** 2 - (self.target[1] - self.target[0] ** 2))
        r3 = m.tau - np.array([0.4, 0.6, 0.5])
        return np.concatenate([r1.ravel(), r2, r3])

    def __call__(self, zs, base=None, probes=False):
        self.simulations += len(zs)
        out = []
        for z in zs:
            m = self.space.motion(z)
            if m.theta[1, 0] > self.fall_above:
                out.append(Point(z.copy(), np.inf, True, None))
                continue
            r = self.residuals(m)
            out.append(Point(z.copy(), float(np.linalg.norm(r)), False, r))
        return out


def run(settings, fall_above=np.inf, **kw):
    space = build_space(motion3(), LOWER, UPPER, settings.validate())
    ev = ClosedForm(space, fall_above)
    return space, ev, optimise(ev, space, settings, **kw)


@pytest.mark.parametrize("method", ["lm", "nlcg"])
def test_both_methods_converge_and_chi_never_increases(method):
    s = EnhanceSettings(method=method, max_iter=60, fd_step_theta=1e-6, fd_step_tau=1e-6,
                        scale_theta=0.1, scale_tau=0.1, ftol=0.0, gtol=1e-7)  # fmt: skip
    space, ev, out = run(s)
    chis = [t.chi for t in out.trace]
    assert all(b < a for a, b in zip(chis, chis[1:], strict=False))
    assert chis[-1] < 1e-3 * chis[0]
    m = space.motion(out.best.z)
    np.testing.assert_allclose(m.theta[1:3], ev.target, atol=2e-3)
    np.testing.assert_allclose(m.theta[[0, 3]], 0.0)  # first and last keyframes fixed


def test_lm_needs_fewer_simulations_than_nlcg():
    base = dict(max_iter=200, fd_step_theta=1e-6, fd_step_tau=1e-6, ftol=0.0, gtol=1e-6)
    sims = {}
    for method in ("lm", "nlcg"):
        _, ev, out = run(EnhanceSettings(method=method, **base))
        assert out.best.chi < 1e-2 * out.initial.chi
        sims[method] = ev.simulations
    assert sims["lm"] < sims["nlcg"]


def test_forward_gradient_matches_central_difference():
    s = EnhanceSettings(fd_step_theta=1e-6, fd_step_tau=1e-6).validate()
    space = build_space(motion3(), LOWER, UPPER, s)
    ev = ClosedForm(space)
    z = np.linspace(-0.5, 0.5, space.n)
    p = ev(z[None])[0]
    fd = fd_gradient(ev, space, p, Budget(None))
    central = central_gradient(ev, space, p, Budget(None), scale=100.0)
    np.testing.assert_allclose(fd.grad, central, rtol=1e-3, atol=1e-6)
    # and the Jacobian's chain rule: ∇χ = Jᵀ r / χ
    np.testing.assert_allclose(fd.jac.T @ p.residuals / p.chi, central, rtol=1e-3, atol=1e-6)


def test_fall_flips_the_step_and_drops_components_falling_both_ways():
    s = EnhanceSettings(free_joints=("a", "b"), free_intervals=(), free_keyframes=(1,))
    space = build_space(motion3(), LOWER, UPPER, s.validate())
    h = s.fd_step_theta / s.scale_theta
    # θ[1,a] sits just below the fall edge: +h falls, −h does not → flipped
    ev = ClosedForm(space, fall_above=0.5 * h * s.scale_theta)
    p = ev(np.zeros((1, space.n)))[0]
    fd = fd_gradient(ev, space, p, Budget(None))
    assert fd.flipped.tolist() == [True, False] and not fd.dropped.any()
    expect = (ev(np.array([[-h, 0.0]]))[0].chi - p.chi) / -h
    assert fd.grad[0] == pytest.approx(expect)
    # a fall edge on both sides (a point balanced inside a sliver of D) → dropped, derivative 0
    ev2 = ClosedForm(space, fall_above=0.5 * h * s.scale_theta)
    p2 = Point(np.array([0.0, 0.0]), p.chi, False, p.residuals)
    ev2.fall_above = -np.inf  # every probe falls
    fd2 = fd_gradient(ev2, space, p2, Budget(None))
    assert fd2.dropped.all() and np.all(fd2.grad == 0) and not fd2.flipped.any()
    assert ev2.simulations == 2 * space.n  # forward batch, then the flipped batch


def test_optimiser_stays_inside_D_and_joint_limits():
    for method in ("lm", "nlcg"):
        _, _, out = run(EnhanceSettings(method=method, max_iter=30), fall_above=0.25)
        for t in out.trace:
            assert not t.fell and t.motion.theta[1, 0] <= 0.25
            assert np.all(t.motion.theta <= UPPER) and np.all(t.motion.tau >= 0.02)


def test_fixed_duration_is_held():
    for method in ("lm", "nlcg"):
        space, _, out = run(EnhanceSettings(method=method, fixed_duration=True, max_iter=20))
        m = space.motion(out.best.z)
        assert m.duration == pytest.approx(1.5, abs=1e-9)
        assert out.best.chi < out.initial.chi


def test_cancellation_returns_best_so_far():
    calls = {"n": 0}

    def stop():
        calls["n"] += 1
        return calls["n"] > 6

    seen = []
    _, _, out = run(EnhanceSettings(method="nlcg"), should_stop=stop, iter_callback=seen.append)
    assert out.status is Status.CANCELLED
    assert out.best.chi == min(t.chi for t in seen) and len(seen) >= 2


def test_mask_limits_what_changes():
    s = EnhanceSettings(free_keyframes=(2,), free_joints=("b",), free_intervals=(3,))
    space, _, out = run(s)
    assert space.n == 2
    m = space.motion(out.best.z)
    base = motion3()
    changed = m.theta != base.theta
    assert changed.sum() <= 1 and not changed[:, [0, 2]].any() and not changed[[0, 1, 3]].any()
    assert m.tau[0] == base.tau[0] and m.tau[1] == base.tau[1]


@pytest.mark.parametrize(
    "kw, words",
    [
        ({"method": "bfgs"}, "unknown method 'bfgs'"),
        ({"fd_step_theta": -1e-3}, "fd_step_theta must be a finite number > 0, got -0.001"),
        ({"fd_step_tau": float("nan")}, "fd_step_tau"),
        ({"free_joints": ()}, "empty mask"),
        ({"free_keyframes": (0,)}, "keyframe 0 is the start pose"),
        ({"max_iter": -1}, "max_iter"),
        ({"tau_min": 1.0, "tau_max": 0.5}, "tau_max"),
        ({"time_limit": 0}, "time_limit"),
    ],
)
def test_bad_settings_give_clear_errors(kw, words):
    with pytest.raises(EnhanceError, match=words.replace("(", r"\(")):
        EnhanceSettings(**kw).validate()


@pytest.mark.parametrize(
    "kw, words",
    [
        ({"free_keyframes": (1,), "free_joints": ("a",), "free_intervals": ()}, None),
        ({"free_keyframes": (7,)}, "out of range"),
        ({"free_joints": ("zz",)}, "free_joints \\['zz'\\] unknown"),
        (
            {
                "free_keyframes": (1,),
                "free_joints": ("a",),
                "fixed_duration": True,
                "free_intervals": (2,),
            },
            None,
        ),  # fmt: skip
    ],
)
def test_masks_are_checked_against_the_motion(kw, words):
    s = EnhanceSettings(**kw).validate()
    if words is None:
        build_space(motion3(), LOWER, UPPER, s)
    else:
        with pytest.raises(EnhanceError, match=words):
            build_space(motion3(), LOWER, UPPER, s)


def test_empty_mask_and_out_of_bounds_start_are_errors():
    with pytest.raises(EnhanceError, match="empty mask"):
        build_space(motion3(), LOWER, UPPER, EnhanceSettings(free_keyframes=(3,),
                    free_joints=("a",), free_intervals=()).replace(free_keyframes=()))  # fmt: skip
    m = motion3()
    with pytest.raises(EnhanceError, match="keyframe 1, joint 'b'"):
        build_space(m, LOWER, np.array([1.5, -0.1, 1.5]), EnhanceSettings())


def test_settings_round_trip_through_json():

    s = EnhanceSettings(method="nlcg", free_joints=("a", "b"), time_limit=3.0)
    back = EnhanceSettings.from_dict(json.loads(json.dumps(s.to_dict())))
    assert back == s
    with pytest.raises(EnhanceError, match="unknown enhance setting"):
        EnhanceSettings.from_dict({"metod": "lm"})
