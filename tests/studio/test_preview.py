"""The dynamics preview: the engine's simulation beside the reference, off the caller's thread, on
the studio's one preview service shared by its channels."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from engine.dynamics import simulate
from engine.measure import measure_model, measure_motion
from engine.motion import Motion
from engine.robot import load_robot
from studio.panels.dynamics import _status_text
from studio.panels.timeline import W, axis_end, sim_lane
from studio.preview import simulate_motion
from studio.preview_service import DOCUMENT, ENHANCED, THREAD_NAME, PreviewService
from tests.jobs.procs import arm_motion


@pytest.fixture(scope="module")
def robot():
    return load_robot("khr1-21")


@pytest.fixture(scope="module")
def model(robot):
    return measure_model(robot)


def violent(robot) -> Motion:
    """Every joint to its far limit in 0.1 s: the robot falls."""
    home, lo, hi = robot.joints.home, robot.joints.lower, robot.joints.upper
    far = np.where(hi - home > home - lo, hi, lo)
    theta = np.array([home, far, far])
    return Motion(robot.name, robot.joints.names, theta, [0.1, 0.9], ("left_foot",) * 2)


def test_the_preview_shows_the_engines_measure(robot, model):
    m = arm_motion(robot)
    r = simulate_motion(model, m, version=7)
    engine = measure_motion(model, m)
    assert r.chi == engine.chi and r.measurement.to_dict() == engine.to_dict()
    np.testing.assert_array_equal(r.times, engine.times)
    direct = simulate(model, m, engine.times)
    np.testing.assert_allclose(r.Ts_dyn, direct.Ts_world_segment[0], atol=1e-12)
    np.testing.assert_array_equal(r.Ts_ref, engine.Ts_ref)
    assert r.version == 7 and r.motion is m and r.drawn is m and not r.fell and r.fall_time is None
    assert r.segment_error(0.0).max() < 1e-3  # at rest in keyframe 0 [m]
    assert r.segment_error(0.25).max() > r.segment_error(0.0).max()  # the arms lag the servos
    assert f"χ {engine.chi:.6g}" in _status_text(r) and "simulated in" in _status_text(r)


def test_a_played_motion_is_measured_against_the_drawn_one(robot, model):
    drawn = arm_motion(robot)
    played = Motion(drawn.robot, drawn.joints, drawn.theta, drawn.tau * 1.2, drawn.support)
    r = simulate_motion(model, drawn, played)
    assert r.motion is played and r.drawn is drawn
    assert r.chi == measure_motion(model, drawn, played).chi != measure_motion(model, played).chi


def test_a_fall_is_reported_with_its_time_and_marked_on_the_strip(robot, model):
    r = simulate_motion(model, violent(robot))
    direct = simulate(model, violent(robot), r.times)
    assert r.fell and r.fall_time == pytest.approx(float(direct.fall_time[0]))
    assert r.fall_reason == direct.fall_reason[0] != ""
    # the timeline's simulated lane marks it on the drawn motion's axis (not the settle grid's)
    end = axis_end(r.drawn.duration)
    lane = sim_lane(r, r.drawn, end)
    x = W * r.fall_time / end
    assert f"M{x - 6:.1f},4 L{x + 6:.1f},16" in lane  # the ✕ at the fall time
    assert f"fell {r.fall_time:.2f} s" in lane


def test_requests_coalesce_and_run_off_the_callers_thread(robot):
    done = threading.Event()
    threads = []

    def on_done():
        threads.append(threading.current_thread().name)
        done.set()

    service = PreviewService(robot, on_done)
    try:
        preview = service.channel(DOCUMENT)
        m = arm_motion(robot)
        for v in (1, 2, 3):  # debounced: only the last one is simulated
            preview.request(v, m, delay_s=0.3)
        r = preview.wait(3, timeout_s=60)
        assert r is not None and r.version == 3 and r.motion is m
        assert threads == [THREAD_NAME] == ["studio-dynamics"]
        assert not preview.busy
    finally:
        service.stop()


def test_a_motion_for_another_robot_is_refused_with_the_reason(robot):
    service = PreviewService(robot, lambda: None)
    try:
        preview = service.channel(DOCUMENT)
        m = arm_motion(robot)
        bad = Motion("khr1-17", m.joints, m.theta, m.tau, m.support)
        preview.request(1, bad)
        for _ in range(200):
            if preview.error:
                break
            threading.Event().wait(0.05)
        assert "khr1-17" in preview.error and preview.result is None
    finally:
        service.stop()


def test_channels_share_one_thread_and_keep_their_own_results(robot):
    done = []
    before = {t.ident for t in threading.enumerate() if t.name == THREAD_NAME}
    service = PreviewService(robot, lambda: done.append(threading.current_thread().name))
    try:
        started = [t for t in threading.enumerate() if t.name == THREAD_NAME]
        assert len([t for t in started if t.ident not in before]) == 1
        document, enhanced = service.channel(DOCUMENT), service.channel(ENHANCED)
        assert service.channel(DOCUMENT) is document  # one channel per name
        m = arm_motion(robot)
        fast = Motion(m.robot, m.joints, m.theta, m.tau * 0.5, m.support)
        document.request(4, m)
        enhanced.request(9, fast, drawn=m)  # a job id tags the enhanced channel's request
        a, b = document.wait(4, timeout_s=60), enhanced.wait(9, timeout_s=60)
        assert a.motion is m and a.drawn is m and a.version == 4
        assert b.motion is fast and b.drawn is m and b.version == 9
        assert document.result is a and enhanced.result is b  # neither replaced the other
        assert done == [THREAD_NAME, THREAD_NAME]
        # a refused request in one channel leaves the other channel's result alone
        bad = Motion("khr1-17", m.joints, m.theta, m.tau, m.support)
        enhanced.request(10, bad)
        for _ in range(400):
            if enhanced.error:
                break
            threading.Event().wait(0.05)
        assert "khr1-17" in enhanced.error and enhanced.result is b
        assert document.error == "" and document.result is a
    finally:
        service.stop()
