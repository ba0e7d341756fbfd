"""A job submitted with `--set` / `--robot-file` is enhanced on that model by the worker."""

from __future__ import annotations

import dataclasses
import json

import numpy as np

from app.cli import main
from engine.distributed.ray_backend import evaluate_chunk
from engine.enhance import EnhanceSettings, enhance
from engine.enhance.local_backend import LocalBackend
from engine.formats.native import save_motion
from engine.jobs import JobState, JobStore, Worker, WorkerSettings
from engine.robot import cached_robot, load_robot
from engine.robot.overrides import overrides_from_sets
from tests.jobs.procs import TINY, arm_motion


def _submit(capsys, tmp_path, motion_file, *extra) -> int:
    settings = tmp_path / "tiny.json"
    settings.write_text(json.dumps(TINY))
    argv = ["--data-dir", str(tmp_path), "jobs", "submit", str(motion_file), "--settings",
            str(settings), "--json", *extra]  # fmt: skip
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)["id"]


def test_the_worker_enhances_on_the_model_the_job_was_submitted_for(tmp_path, capsys, robot):
    motion_file = tmp_path / "arms.json"
    save_motion(arm_motion(robot), motion_file)
    overlay = tmp_path / "mine.toml"
    overlay.write_text('base = "khr1-21"\n[servo]\nkp = { value = 8.0, uncertainty = 1.0 }\n')
    plain = _submit(capsys, tmp_path, motion_file)
    changed = _submit(capsys, tmp_path, motion_file, "--robot-file", str(overlay), "--set",
                      "servo.backlash_deg=1.5", "--set", "threads=1")  # fmt: skip
    with JobStore.open(tmp_path) as store:
        spec = store.get(changed).settings["robot_model"]
        assert "robot_model" not in store.get(plain).settings
    assert spec["base"] == "khr1-21" and spec["set"] == ["servo.backlash_deg=1.5"]
    assert "kp = { value = 8.0" in spec["overlay"]
    store_path = JobStore.open(tmp_path).path
    Worker(store_path, WorkerSettings(exit_when_idle=True, heartbeat_interval=0.2)).run()
    with JobStore.open(tmp_path) as store:
        a, b = store.get(plain), store.get(changed)
        assert a.state == JobState.SUCCEEDED and b.state == JobState.SUCCEEDED
        chi_plain, chi_changed = store.history(plain)[0].chi, store.history(changed)[0].chi
    assert chi_changed != chi_plain  # iteration 0: the same motion on another model
    built = cached_robot("khr1-21", spec)
    assert built.model_id == spec["model_id"] != "khr1-21"
    assert built.description.option("servo.kp").value == 8.0


def test_bad_model_values_are_refused_before_queueing(tmp_path, capsys, robot):
    motion_file = tmp_path / "arms.json"
    save_motion(arm_motion(robot), motion_file)
    argv = ["--data-dir", str(tmp_path), "jobs", "submit", str(motion_file), "--set",
            "floor.friction=9"]  # fmt: skip
    assert main(argv) == 2
    assert "floor.friction=9: 9 is outside the physical range" in capsys.readouterr().err
    with JobStore.open(tmp_path) as store:
        assert store.list() == []


def test_a_ray_task_rebuilds_the_overridden_model_from_its_spec(robot):

    changed = load_robot("khr1-21", overrides=overrides_from_sets(["servo.backlash_deg=1.0"]))
    batches = []

    class Keep(LocalBackend):
        def evaluate(self, robot, batch):
            batches.append(batch)
            return super().evaluate(robot, batch)

    settings = EnhanceSettings(max_iter=1, free_keyframes=(1,), threads=1)
    enhance(changed, arm_motion(changed), settings, backend=Keep(threads=1))
    batch = max(batches, key=lambda b: len(b.motions))
    template = dataclasses.replace(batch, motions=())
    here = LocalBackend(threads=1).evaluate(changed, batch)
    there = evaluate_chunk(changed.robot_spec(), template, tuple(batch.motions))
    assert np.array_equal(here.chi, there.chi) and np.array_equal(here.residuals, there.residuals)
    whole = dataclasses.replace(template, prefix=None)  # the nominal's states fit one model only
    plain = evaluate_chunk("khr1-21", whole, tuple(batch.motions))
    again = evaluate_chunk(changed.robot_spec(), whole, tuple(batch.motions))
    np.testing.assert_allclose(again.chi, there.chi, rtol=0, atol=1e-9)
    assert np.all(plain.chi != there.chi)
