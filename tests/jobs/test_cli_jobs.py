"""`gaitstudio jobs`: submit checks everything before queueing; JSON and table output."""

from __future__ import annotations

import json

import pytest

from app.cli import main
from engine.formats.native import motion_to_dict, save_motion
from engine.jobs import JobState, JobStore
from tests.jobs.procs import TINY, arm_motion


@pytest.fixture
def motion_file(tmp_path, robot):
    path = tmp_path / "arms.json"
    save_motion(arm_motion(robot), path)
    return path


def _run(capsys, data_dir, *argv):
    rc = main(["--data-dir", str(data_dir), *argv])
    out, err = capsys.readouterr()
    return rc, out, err


def _queue(data_dir):
    with JobStore.open(data_dir) as s:
        return s.list()


def test_submit_json_prints_the_new_id_and_show_has_state_attempts_history(
    tmp_path, capsys, motion_file
):
    rc, out, _ = _run(capsys, tmp_path, "jobs", "submit", str(motion_file), "--max-iter", "2",
                      "--set", "free_keyframes=[1]", "--json")  # fmt: skip
    assert rc == 0
    job_id = json.loads(out)["id"]
    rc, out, _ = _run(capsys, tmp_path, "jobs", "show", str(job_id), "--json")
    shown = json.loads(out)
    assert rc == 0 and shown["state"] == "queued" and shown["attempts"] == 0
    assert shown["history"] == []
    assert shown["settings"]["max_iter"] == 2 and shown["settings"]["free_keyframes"] == [1]
    assert shown["settings"]["method"] == "lm"  # defaults filled in and stored with the job


def test_data_dir_may_follow_the_subcommand(tmp_path, capsys, motion_file):
    assert main(["jobs", "submit", str(motion_file), "--data-dir", str(tmp_path)]) == 0
    capsys.readouterr()
    assert len(_queue(tmp_path)) == 1


@pytest.mark.parametrize(
    ("argv", "reason"),
    [
        (["--max-iter", "-1"], "max_iter must be an integer >= 0"),
        (["--time-limit", "0"], "time_limit must be a finite number > 0"),
        (["--set", "free_keyframes=[99]"], "free_keyframes [99] out of range"),
        (["--set", "no_such_setting=1"], "unknown enhancer setting"),
        (["--set", "tau_min=0.5", "--set", "tau_max=0.1"], "tau_max (0.1) must exceed"),
        (["--robot", "khr9-99"], "unknown robot 'khr9-99'"),
    ],
)
def test_impossible_settings_or_robot_are_refused_before_queueing(
    tmp_path, capsys, motion_file, argv, reason
):
    rc, out, err = _run(capsys, tmp_path, "jobs", "submit", str(motion_file), *argv)
    assert rc == 2 and reason in err and out == ""
    assert _queue(tmp_path) == []


def test_missing_motion_file_is_refused(tmp_path, capsys):
    rc, _, err = _run(capsys, tmp_path, "jobs", "submit", str(tmp_path / "nope.json"))
    assert rc == 2 and "nope.json: motion file not found" in err
    assert _queue(tmp_path) == []


def _write_doc(tmp_path, doc) -> str:
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(doc) if not isinstance(doc, str) else doc)
    return str(path)


def test_invalid_motion_is_refused_with_keyframe_and_joint(tmp_path, capsys, robot):
    doc = motion_to_dict(arm_motion(robot))
    doc["keyframes"][1]["angles"]["left_knee"] = 170.0  # far outside [-95, 0] degrees
    rc, _, err = _run(capsys, tmp_path, "jobs", "submit", _write_doc(tmp_path, doc))
    assert rc == 2 and "left_knee" in err and "bad.json" in err
    assert _queue(tmp_path) == []


def test_malformed_motion_file_is_refused(tmp_path, capsys):
    rc, _, err = _run(capsys, tmp_path, "jobs", "submit", _write_doc(tmp_path, "{not json"))
    assert rc == 2 and "not valid JSON" in err
    assert _queue(tmp_path) == []


def test_motion_for_an_unknown_robot_is_refused(tmp_path, capsys, robot):
    doc = motion_to_dict(arm_motion(robot))
    doc["robot"] = "khr9-99"
    rc, _, err = _run(capsys, tmp_path, "jobs", "submit", _write_doc(tmp_path, doc))
    assert rc == 2 and "unknown robot 'khr9-99'" in err
    assert _queue(tmp_path) == []


def test_list_and_cancel_through_the_command_line(tmp_path, capsys, robot):
    with JobStore.open(tmp_path) as s:
        a = s.submit(arm_motion(robot), TINY, name="first")
        s.submit(arm_motion(robot), TINY, name="second")
    rc, out, _ = _run(capsys, tmp_path, "jobs", "list")
    assert rc == 0 and "first" in out and "second" in out and "queued" in out
    rc, out, _ = _run(capsys, tmp_path, "jobs", "cancel", str(a.id))
    assert rc == 0 and f"job {a.id}: cancelled" in out
    rc, out, _ = _run(capsys, tmp_path, "jobs", "list", "--state", "cancelled", "--json")
    assert [j["id"] for j in json.loads(out)] == [a.id]
    rc, _, err = _run(capsys, tmp_path, "jobs", "cancel", str(a.id))
    assert rc == 2 and "already cancelled" in err
    assert _run(capsys, tmp_path, "jobs", "show", "999")[0] == 2


def test_result_of_an_unfinished_job_is_refused(tmp_path, capsys, robot):
    with JobStore.open(tmp_path) as s:
        job = s.submit(arm_motion(robot), TINY)
    out_file = tmp_path / "out.json"
    rc, _, err = _run(capsys, tmp_path, "jobs", "result", str(job.id), "-o", str(out_file))
    assert rc == 2 and "not succeeded" in err and not out_file.exists()
    rc, _, err = _run(capsys, tmp_path, "jobs", "result", str(job.id), "-o", str(out_file),
                      "--best")  # fmt: skip
    assert rc == 2 and "no motion yet" in err
    assert JobState(_queue(tmp_path)[0].state) == JobState.QUEUED
