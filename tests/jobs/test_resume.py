"""The enhancer resumed from the optimiser state of any iteration ends exactly where the
uninterrupted run ends (both methods), and the state's JSON form round-trips every bit."""

from __future__ import annotations

import json

import numpy as np
import pytest

from engine.enhance import EnhanceSettings, Status, enhance
from engine.enhance.state import CGState, LMState, OptimiserState
from engine.errors import EnhanceError
from tests.jobs.procs import LONG, TINY, arm_motion


def _roundtrip(state: OptimiserState) -> OptimiserState:
    return OptimiserState.from_dict(json.loads(json.dumps(state.to_dict(), allow_nan=False)))


def test_state_json_round_trips_every_bit():
    rng = np.random.default_rng(3)
    g, d = rng.normal(size=5), rng.normal(size=5) / 3.0
    for method, mstate in (("lm", LMState(0.1 / 3.0)), ("nlcg", CGState(g, d, 1 / 7))):
        state = OptimiserState(
            method, 4, rng.normal(size=5), 1 / 3, np.array([np.inf, -0.0, 1e-310]), np.pi,
            mstate, Status.NO_IMPROVEMENT,
        )  # fmt: skip
        back = _roundtrip(state)
        assert back.method == method and back.iteration == 4 and back.stop == state.stop
        assert back.z.tobytes() == state.z.tobytes() and back.chi == state.chi
        assert back.residuals.tobytes() == state.residuals.tobytes()
        assert back.chi_initial == np.pi
        assert back.method_state.to_dict() == mstate.to_dict()
    with pytest.raises(EnhanceError, match="not an optimiser state"):
        OptimiserState.from_dict({"method": "lm"})


@pytest.mark.parametrize(
    "settings",
    [
        {**TINY, "max_iter": 3, "gtol": 0.0, "ftol": 0.0},  # lm: damping μ carried
        {**LONG, "method": "nlcg", "max_iter": 3},  # nlcg: previous gradient, direction, α
        # lm with Broyden updates: the matrix is rebuilt by re-simulating its record
        {**LONG, "max_iter": 3, "jacobian": "broyden", "jacobian_refresh": 2},
    ],
    ids=["lm", "nlcg", "lm-broyden"],
)
def test_resume_from_any_iteration_ends_like_the_uninterrupted_run(robot, settings):
    motion = arm_motion(robot)
    s = EnhanceSettings.from_dict(settings)
    full = enhance(robot, motion, s)
    assert full.iterations == 3 and full.status == Status.MAX_ITER
    for entry in full.trace:
        resumed = enhance(robot, motion, s, resume=_roundtrip(entry.state))
        assert resumed.chi_final == full.chi_final  # bit for bit, not only to 1e-9
        assert resumed.iterations == full.iterations and resumed.status == full.status
        assert resumed.chi_initial == full.chi_initial
        assert [t.iteration for t in resumed.trace] == list(range(entry.iteration + 1, 4))
        assert [t.chi for t in resumed.trace] == [t.chi for t in full.trace[entry.iteration + 1 :]]
        assert np.array_equal(resumed.motion.theta, full.motion.theta)
        assert np.array_equal(resumed.motion.tau, full.motion.tau)


def test_a_state_from_another_run_is_refused(robot):
    motion = arm_motion(robot)
    s = EnhanceSettings.from_dict({**TINY, "max_iter": 0})
    state = enhance(robot, motion, s).trace[0].state
    with pytest.raises(EnhanceError, match="method"):
        enhance(robot, motion, s.replace(method="nlcg"), resume=state)
    with pytest.raises(EnhanceError, match="free components"):
        enhance(robot, motion, s.replace(free_keyframes=(1, 2)), resume=state)
