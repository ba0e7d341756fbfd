"""The studio's job view follows the real store through its events; the enhance form; the
HTML report and `gaitstudio jobs report`; export bytes; accepting a result."""

from __future__ import annotations

import json
import math
import re
import threading

import numpy as np
import pytest

from app.cli import main
from engine.enhance.program import auto_parts
from engine.errors import EnhanceError, MotionError
from engine.formats.khr1 import quantise_motion
from engine.formats.khr1.exchange import import_motion
from engine.jobs import JobState
from engine.jobs.submission import prepare, prepare_program
from engine.robot import load_robot
from studio import documents
from studio.jobs_view import HistoryPoint, JobsView, history_point
from studio.panels.enhance import free_joints, parse_indices, settings_from_form
from studio.panels.export import error_text, export_bytes
from studio.session import Session
from tests.jobs.procs import TINY, arm_motion, kill_started, start_worker

FORM = {
    "method": "lm",
    "max_iter": 2,
    "time_limit": 0.0,
    "free_keyframes": "1",
    "limb": "all",
    "joints": "left_shoulder_roll, right_shoulder_roll",
    "free_intervals": "none",
    "feet_weight": 2.0,
    "head_weight": 0.5,
    "export_aware": False,
    "ftol": 1e-4,
}


@pytest.fixture(scope="module")
def robot():
    return load_robot("khr1-21")


@pytest.fixture(scope="module")
def finished_job(tmp_path_factory, robot):
    """A data dir whose job 1 (TINY, from the form) was run by a real worker; the view that
    watched it run and the (job id, the rows the view got through events)."""
    data = tmp_path_factory.mktemp("data")
    changes: list[int] = []
    done = threading.Event()
    view = JobsView(data, lambda job_id: (changes.append(job_id), done.set()))
    job = view.submit(arm_motion(robot), settings_from_form(robot, FORM))
    worker = start_worker(data, "--exit-when-idle")
    try:
        assert worker.wait(120) == 0
        for _ in range(200):
            rec = view.record(job.id)
            if rec.job.state.terminal:
                break
            done.wait(0.1)
            done.clear()
        yield data, view, job.id, changes
    finally:
        view.close()
        kill_started()


def test_form_values_become_enhancer_settings(robot):
    s = settings_from_form(robot, FORM)
    assert s["free_keyframes"] == [1] and s["free_intervals"] == []
    assert s["free_joints"] == ["left_shoulder_roll", "right_shoulder_roll"]
    assert s["weights"]["groups"] == {"feet": [2.0, 0.2], "head": [0.5, 0.05]}
    assert s["time_limit"] is None and s["ftol"] == 1e-4
    _, full = prepare(arm_motion(robot), s)  # what a job stores: valid as is
    assert full["max_iter"] == 2
    aware = settings_from_form(robot, {**FORM, "export_aware": True})
    assert aware["export_format"] == "hth-csv" and aware["fd_step_theta"] >= np.radians(1.0)
    # parts: 0 (the form's default) or no field is automatic, as `gaitstudio enhance` chooses
    auto = settings_from_form(robot, {**FORM, "subdivide": 0, "free_keyframes": ""})
    assert s["subdivide"] == auto["subdivide"] == 1
    assert prepare_program(arm_motion(robot), auto)[1]["subdivide"] == auto_parts(2)
    refined = settings_from_form(robot, {**FORM, "subdivide": 3, "free_keyframes": ""})
    assert prepare(arm_motion(robot), refined)[1]["subdivide"] == 3
    with pytest.raises(EnhanceError, match="subdivide"):
        settings_from_form(robot, {**FORM, "subdivide": -1})


def test_the_robust_fields_become_a_robust_enhancement(robot):
    nominal = settings_from_form(robot, FORM)  # a form without the fields: the nominal model
    assert nominal["robust"] == 0 and nominal["robust_lambda"] == 0.0
    form = {**FORM, "robust": 3, "robust_seed": 7, "robust_lambda": 0.5}
    s = settings_from_form(robot, form)
    assert (s["robust"], s["robust_seed"], s["robust_lambda"]) == (3, 7, 0.5)
    _, full = prepare(arm_motion(robot), s)  # what a job stores: valid as is
    assert (full["robust"], full["robust_seed"], full["robust_lambda"]) == (3, 7, 0.5)
    for field, bad in (("robust", 513), ("robust", 1.5), ("robust_seed", -1),
                       ("robust_lambda", math.inf)):  # fmt: skip
        with pytest.raises(EnhanceError, match=field):
            settings_from_form(robot, {**form, field: bad})


def test_form_parsing_and_refusals(robot):
    assert parse_indices("", "x") is None and parse_indices("none", "x") == ()
    assert parse_indices("1, 3-5", "x") == (1, 3, 4, 5)
    with pytest.raises(EnhanceError, match="free keyframes: 'a' is not an index"):
        parse_indices("1,a", "free keyframes")
    legs = free_joints(robot, "legs", "")
    assert legs and all(any(k in n for k in ("hip", "knee", "ankle")) for n in legs)
    assert free_joints(robot, "head", "") == ("head_yaw",)
    assert free_joints(robot, "all", "") is None
    with pytest.raises(EnhanceError, match="unknown joint"):
        free_joints(robot, "all", "left_tail")
    with pytest.raises(EnhanceError):  # keyframe 7 does not exist in a 2-phase motion
        prepare(arm_motion(robot), settings_from_form(robot, {**FORM, "free_keyframes": "7"}))


def test_view_history_equals_the_store_and_a_new_view_loads_it(finished_job, robot):
    data, view, job_id, changes = finished_job
    rec = view.record(job_id)
    assert rec.job.state == JobState.SUCCEEDED, rec.job.error
    stored = view.store.history(job_id)
    assert len(stored) >= 2  # iteration 0 and at least one more (max_iter = 2)
    assert all(isinstance(h, HistoryPoint) for h in rec.history)
    assert [h.chi for h in rec.history] == [h.chi for h in stored]
    assert [h.iteration for h in rec.history] == list(range(len(stored)))
    assert [h.simulations for h in rec.history] == [h.simulations for h in stored]
    assert job_id in changes
    late = JobsView(data, lambda job_id: None)  # a tab opened later: the full history at once
    try:
        # the rows loaded from the store equal the rows the events brought
        assert late.record(job_id).history == rec.history == [history_point(h) for h in stored]
        assert late.record(job_id).job.state == JobState.SUCCEEDED
    finally:
        late.close()


def test_cli_report_writes_a_self_contained_page(finished_job, tmp_path, capsys):
    data, view, job_id, _ = finished_job
    out = tmp_path / "report.html"
    assert main(["--data-dir", str(data), "jobs", "report", str(job_id), "-o", str(out)]) == 0
    text = out.read_text(encoding="utf-8")
    assert "<script" not in text and "http" not in text.replace("http://www.w3.org/2000/svg", "")
    assert text.count("<svg") == 7  # χ, feet x/z before and after, each foot's landing spread
    rows = [int(r) for r in re.findall(r"<tr><td>(\d+)</td>", text)]
    assert rows == [h.iteration for h in view.store.history(job_id)]
    settings = re.search(r'<pre id="settings">(.*?)</pre>', text, re.S).group(1)
    assert json.loads(settings.replace("&quot;", '"')) == view.store.get(job_id).settings
    assert main(["--data-dir", str(data), "jobs", "report", "99", "-o", str(tmp_path / "x")]) == 2
    assert not (tmp_path / "x").exists()


def test_accept_is_undoable_and_as_new_document_renames(finished_job, robot):
    _, view, job_id, _ = finished_job
    best = view.record(job_id).job.best_motion
    s = Session(robot, arm_motion(robot))
    original = s.motion
    s.accept(best)
    np.testing.assert_array_equal(s.motion.theta, best.theta)
    s.undo()
    assert s.motion is original
    s.accept(best, as_new_document=True)
    assert s.motion.name.endswith("(enhanced)") and s.selected == 0
    wrong = best.__class__(best.robot, best.joints[::-1], best.theta, best.tau, best.support)
    with pytest.raises(MotionError):
        s.accept(wrong)


def test_export_bytes_parse_back_to_the_quantised_motion(robot, tmp_path):
    m = arm_motion(robot)
    path = tmp_path / "m.csv"
    path.write_bytes(export_bytes(robot, m, "hth-csv"))
    back = import_motion(path, robot, "hth-csv")
    played, report = quantise_motion(m, robot, "hth-csv")
    np.testing.assert_allclose(back.theta, played.theta, atol=1e-9)
    np.testing.assert_allclose(back.tau, played.tau, atol=1e-9)
    assert export_bytes(robot, m, "json") == documents.dump(m)
    assert export_bytes(robot, m, "rcb3").lstrip().startswith(b"[GraphicalEdit]")
    text = error_text(robot, m, "hth-csv")
    assert f"{1000 * report.max_tau_error_s:.1f} ms" in text
    assert f"{report.max_angle_error_deg:.3f}°" in text


def test_tiny_settings_match_the_job_tests(robot):
    # the form reproduces the job tests' TINY enhancement (two shoulders of keyframe 1)
    s = settings_from_form(robot, FORM)
    for key in ("method", "max_iter", "free_keyframes", "free_joints", "free_intervals"):
        assert s[key] == TINY[key]
