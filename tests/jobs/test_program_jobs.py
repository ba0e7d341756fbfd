"""Jobs make board programs as `gaitstudio enhance` does: v2 documents in, drawn motion + program
out, warm starts from a submitted program, the same settings and χ as `enhance`."""

from __future__ import annotations

import dataclasses
import json
import threading

import numpy as np
import pytest

from app.cli import main
from engine.enhance import EnhanceSettings, enhance
from engine.enhance.program import measure_document, warm_start
from engine.enhance.refine import subdivide
from engine.formats.document import load_document, save_document
from engine.formats.native import save_motion
from engine.jobs import JobState, JobStore
from engine.jobs.job_runner import run_claimed
from engine.jobs.submission import prepare_program
from engine.program import MotionDocument, make_program, program_status
from studio.jobs_view import JobsView
from tests.app.test_one_measure import _report_row
from tests.jobs.procs import (
    LONG,
    TINY,
    all_terminal,
    arm_motion,
    gaitstudio,
    start_worker,
    wait_for,
    worker_logs,
)

MASKS = {k: v for k, v in TINY.items() if k != "max_iter"}  # 2 shoulder angles of keyframe 1


def _warm_document(robot) -> MotionDocument:
    """The arm motion with a program of 2 parts per phase whose arms swing less (so its χ is
    not the drawn motion's), its χ measured as the board plays it."""
    drawn = arm_motion(robot)
    pm = subdivide(drawn, 2)
    theta = pm.theta.copy()
    for name in ("left_shoulder_roll", "right_shoulder_roll"):
        theta[1:4, robot.joints.index(name)] *= 0.8
    pm = dataclasses.replace(pm, theta=theta)
    doc = MotionDocument(drawn, make_program(robot, drawn, pm, 2, "hth-csv", None, True, None))
    chi = measure_document(robot, doc).chi
    return doc.with_program(make_program(robot, drawn, pm, 2, "hth-csv", None, True, chi))


def _sets(values: dict) -> list[str]:
    return [a for k, v in values.items() for a in ("--set", f"{k}={json.dumps(v)}")]


def test_a_v2_job_comes_back_as_drawn_motion_plus_a_fresh_program_like_enhance(
    tmp_path, robot, capsys
):
    doc = _warm_document(robot)
    src = tmp_path / "warm.json"
    save_document(doc, src, robot)
    argv = ["--subdivide", "2", "--max-iter", "1", *_sets(MASKS)]
    out = gaitstudio(tmp_path, "jobs", "submit", str(src), *argv)
    assert out.returncode == 0 and "from its program" in out.stdout, out.stderr
    worker = start_worker(tmp_path, "--exit-when-idle")
    with JobStore.open(tmp_path) as store:
        wait_for(lambda: all_terminal(store, [1]), 240, "the job to end")
        job, history = store.get(1), store.history(1)
    worker.wait(30)
    assert job.state == JobState.SUCCEEDED, job.error + worker_logs(tmp_path)
    chi = job.result["chi_final"]
    # the warm start: iteration 0 is the submitted program's χ, not the drawn motion's
    assert abs(history[0].chi - doc.program.chi) <= 1e-9 * doc.program.chi
    assert abs(history[0].chi - measure_document(robot, MotionDocument(doc.drawn)).chi) > 1e-6

    shown = gaitstudio(tmp_path, "jobs", "show", "1")
    assert "program: 2 part(s) per phase for hth-csv, as the board plays it" in shown.stdout
    res = tmp_path / "out.json"
    written = gaitstudio(tmp_path, "jobs", "result", "1", "-o", str(res))
    assert written.returncode == 0, written.stderr
    before, after = json.loads(src.read_text()), json.loads(res.read_text())
    drawn_part = {k: v for k, v in before.items() if k != "program"}
    assert json.dumps({k: v for k, v in after.items() if k != "program"}) == json.dumps(drawn_part)
    back = load_document(res, robot)
    assert program_status(back, robot).fresh and back.program.parts == 2
    assert back.program.chi == chi and back.program.export_aware
    assert not np.allclose(back.program.motion.theta, doc.program.motion.theta)  # enhanced

    assert main(["simulate", str(res), "--json"]) == 0
    sim = json.loads(capsys.readouterr().out)
    assert (sim["simulated"], sim["stale"]) == ("program", False)
    assert abs(sim["chi"] - chi) <= 1e-9

    # the HTML report's "enhanced" row is the program as the board plays it: the job's χ
    assert (
        main(["--data-dir", str(tmp_path), "jobs", "report", "1", "-o", str(tmp_path / "r.html")])
        == 0
    )
    capsys.readouterr()

    row = _report_row((tmp_path / "r.html").read_text(encoding="utf-8"), "enhanced")
    assert abs(float(row["chi"]) - chi) <= 1e-9

    # `gaitstudio enhance` with the same settings writes the same program, the same χ
    (tmp_path / "s.json").write_text(json.dumps(MASKS))
    enh = tmp_path / "enh.json"
    assert main(["enhance", str(src), "-o", str(enh), "--settings", str(tmp_path / "s.json"),
                 "--subdivide", "2", "--max-iter", "1", "--json"]) == 0  # fmt: skip
    summary = json.loads(capsys.readouterr().out)
    assert summary["chi_initial"] == history[0].chi and summary["chi_final"] == chi
    assert np.array_equal(load_document(enh).program.motion.theta, back.program.motion.theta)


def _submitted_settings(capsys, tmp_path, src, *argv: str) -> dict:
    assert main(["--data-dir", str(tmp_path), "jobs", "submit", str(src), *argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)["settings"]


@pytest.mark.parametrize(
    ("argv", "want"),
    [
        ([], {"subdivide": 4, "export_aware": True, "export_format": "hth-csv"}),
        (["--set", "subdivide=3"], {"subdivide": 3}),
        (["--subdivide", "2", "--set", "subdivide=3"], {"subdivide": 2}),
        (["--no-export-aware"], {"export_aware": False, "fd_step_theta": 2e-3}),
        (["--set", "export_aware=false"], {"export_aware": False}),
        (["--format", "rcb3", "--set", "export_format=rcb1-upload"], {"export_format": "rcb3"}),
        (["--profile", "rcb1"], {"export_profile": "rcb1", "export_aware": True}),
    ],
)
def test_submit_uses_enhances_program_defaults_with_flags_over_settings(
    tmp_path, capsys, robot, argv, want
):
    src = tmp_path / "arms.json"
    save_motion(arm_motion(robot), src)
    settings = _submitted_settings(capsys, tmp_path, src, *argv)
    assert {k: settings[k] for k in want} == want
    if settings["export_aware"]:
        assert settings["fd_step_theta"] >= np.radians(1.0) - 1e-12  # whole degrees


@pytest.mark.parametrize(
    "argv", [["--profile", "nope"], ["--set", "export_format=nope"], ["--set", "export_aware=1"]]
)
def test_submit_refuses_an_unknown_board_or_profile_before_queueing(tmp_path, capsys, robot, argv):
    src = tmp_path / "arms.json"
    save_motion(arm_motion(robot), src)
    rc = main(["--data-dir", str(tmp_path), "jobs", "submit", str(src), *argv])
    err = capsys.readouterr().err
    assert rc == 2 and ("nope" in err or "export_aware" in err), err
    with JobStore.open(tmp_path) as s:
        assert s.list() == []


class _StopAfter(threading.Event):
    """A worker shutdown that is 'set' once the job has stored ``n`` history rows."""

    def __init__(self, store: JobStore, job_id: int, n: int) -> None:
        super().__init__()
        self.store, self.job_id, self.n = store, job_id, n

    def is_set(self) -> bool:
        return len(self.store.history(self.job_id)) >= self.n


def test_a_warm_started_job_resumes_exactly_from_its_checkpoint(store, robot):

    doc = _warm_document(robot)
    values = {**LONG, "max_iter": 3}  # keyframe 1 and τ free: it descends every iteration
    doc, full = prepare_program(doc, values, robot, parts=2)
    job = store.submit(doc, full)
    job, claim = store.claim("first")
    stop = _StopAfter(store, job.id, 2)  # iterations 0, 1 stored, then the worker shuts down
    assert run_claimed(store, job, claim, heartbeat_interval=1.0, shutdown=stop) is None
    assert store.get(job.id).state == JobState.QUEUED and store.get(job.id).checkpoint
    job, claim = store.claim("second")
    assert run_claimed(store, job, claim, heartbeat_interval=1.0) == JobState.SUCCEEDED
    settings = EnhanceSettings.from_dict(full)
    stored = MotionDocument(job.motion, job.program)  # as the job keeps them (degrees, 1e-10)
    direct = enhance(robot, stored.drawn, settings, start=warm_start(stored, 2))
    assert direct.iterations == 3
    done, history = store.get(job.id), store.history(job.id)
    assert [h.iteration for h in history] == list(range(direct.iterations + 1))
    resumed = [e.data for e in store.events(job_id=job.id) if e.kind == "resumed"]
    assert [d["iteration"] for d in resumed] == [1]  # the second run went on from iteration 1
    assert [h.chi for h in history] == [t.chi for t in direct.trace]  # bit for bit
    assert done.result["chi_final"] == direct.chi_final
    best = done.best_motion  # stored in degrees to 1e-10
    assert np.allclose(best.theta, direct.motion.theta, rtol=0, atol=1e-11)
    assert history[0].chi == direct.chi_initial


def test_the_studios_submit_queues_a_program_job_warm_started_from_the_document(tmp_path, robot):

    view = JobsView(tmp_path)
    try:
        doc = _warm_document(robot)
        job = view.submit(doc, {**MASKS, "max_iter": 1})  # the studio form's subdivide absent
        assert job.program is not None and job.program.parts == 2  # the warm start, kept
        assert np.allclose(job.program.motion.theta, doc.program.motion.theta, atol=1e-11)
        s = job.settings
        assert (s["subdivide"], s["export_aware"], s["export_format"]) == (4, True, "hth-csv")
        two = view.submit(doc.drawn, {**MASKS, "subdivide": 1}, parts=2, export_aware=False)
        assert two.program is None and two.settings["subdivide"] == 2
        assert two.settings["export_aware"] is False
    finally:
        view.close()
