"""Running claimed jobs in-process on the real enhancer: outcomes that fail, with the reason."""

from __future__ import annotations

import json
import sqlite3

import numpy as np
import pytest

from engine.enhance import EnhanceSettings
from engine.errors import EnhanceError
from engine.jobs import JobState, JobStore, Worker, WorkerSettings
from engine.motion import Motion
from tests.jobs.procs import TINY


def _drain(tmp_path) -> None:
    store_path = JobStore.open(tmp_path).path
    Worker(store_path, WorkerSettings(exit_when_idle=True, heartbeat_interval=0.2)).run()


def test_a_motion_that_falls_from_the_start_fails_with_the_reason(tmp_path, robot):
    theta = np.tile(robot.joints.home, (3, 1))
    for name, angle in (("left_hip_pitch", 1.35), ("right_hip_pitch", -1.35)):
        theta[1:, robot.joints.index(name)] = angle  # a deep bow: the robot tips over
    bow = Motion(robot.name, robot.joints.names, theta, [0.2, 0.6], ("left_foot",) * 2)
    with JobStore.open(tmp_path) as store:
        job_id = store.submit(bow, TINY).id
    _drain(tmp_path)
    with JobStore.open(tmp_path) as store:
        job = store.get(job_id)
        assert job.state == JobState.FAILED and "falls in the initial motion" in job.error
        assert job.result["status"] == "initial_fall" and job.attempts == 1
        assert store.history(job_id)[0].fell


def test_impossible_settings_are_refused_at_submit(store, home_motion):
    bad_settings = [{"method": "simplex"}, {"max_iter": -1}, {"sample_dt": 0.0}, {"tau_max": 0.01}]
    for bad in bad_settings:
        (field,) = bad
        with pytest.raises(EnhanceError, match=field):
            store.submit(home_motion, bad)
    assert store.list() == []


def test_a_job_the_enhancer_refuses_fails_once_without_retries(tmp_path, robot, home_motion):
    with JobStore.open(tmp_path) as store:
        job_id = store.submit(home_motion, {}, max_attempts=3).id
    with sqlite3.connect(tmp_path / "jobs.sqlite3") as db:  # settings broken after the submit
        settings = {**EnhanceSettings().to_dict(), "method": "simplex"}
        db.execute("UPDATE jobs SET settings = ? WHERE id = ?", (json.dumps(settings), job_id))
    _drain(tmp_path)
    with JobStore.open(tmp_path) as store:
        job = store.get(job_id)
        assert job.state == JobState.FAILED and job.attempts == 1
        assert job.error.startswith("EnhanceError: unknown method 'simplex'")
