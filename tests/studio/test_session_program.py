"""The Session's board program without a browser: accept, undo, bake, staleness, save/open.

The programs are made from the drawn 3 cm step by the engine (``make_program`` of a resampled
copy, two parts per drawn phase): no physics is needed to attach, stale or bake one.
"""

from __future__ import annotations

import json
import time

import numpy as np
import pytest

from engine.enhance.program import resample
from engine.errors import MotionError
from engine.gaits.step import forward_step
from engine.program import MotionDocument, make_program
from engine.robot import load_robot
from studio import documents
from studio.panels.program import program_text
from studio.session import Session


@pytest.fixture(scope="module")
def robot():
    return load_robot("khr1-21")


@pytest.fixture(scope="module")
def drawn(robot):
    return forward_step(robot, 0.03, "left")


@pytest.fixture(scope="module")
def result(robot, drawn):
    """A job's result: the drawn motion with a two-parts-per-phase program attached."""
    dense = resample(drawn, drawn, 1, 2)
    theta = dense.theta.copy()
    theta[3, 2] += 0.01  # the program differs from a plain resampling (as an enhancer's does)
    dense = type(dense)(
        dense.robot, dense.joints, theta, dense.tau, dense.support, dense.order, dense.name
    )
    program = make_program(robot, drawn, dense, 2, "hth-csv", None, True, 0.0123, {"max_iter": 3})
    return MotionDocument(drawn, program)


@pytest.fixture
def session(robot, drawn, tmp_path):
    return Session(robot, drawn, autosave=documents.Autosaver(tmp_path / "autosave.json"))


def test_accept_attaches_the_program_and_keeps_the_drawn_keyframes(session, result, drawn):
    session.accept_program(result)
    assert session.motion is drawn  # the drawn keyframes are not changed
    assert session.document.program is result.program
    assert session.motion.n_phases + 1 == 9
    status = session.program_status()
    assert status.present and status.fresh and not status.stale
    v = session.view()
    assert v.document is session.document and v.program.fresh
    text = program_text(v.document, v.program)
    assert "Program: 17 keyframes for hth-csv (rcb1 profile" in text and "fresh" in text


def test_one_undo_restores_the_previous_document_with_its_program(session, result, robot):
    session.accept_program(result)
    with_program = session.document
    session.undo()
    assert session.document.program is None and session.motion is result.drawn
    session.redo()
    assert session.document is with_program
    # a second accept over an edited drawing: one undo gives back the edited, programmed doc
    session.select(2)
    session.set_joint("left_knee", -0.8)
    edited = session.document
    assert edited.program is with_program.program and session.program_status().stale
    session.accept_program(MotionDocument(edited.drawn, result.program))
    session.undo()
    assert session.document is edited


def test_an_edit_of_the_drawn_motion_stales_the_program_and_says_why(session, result):
    session.accept_program(result)
    session.select(4)
    session.set_joint("right_knee", -0.6)
    status = session.program_status()
    assert status.stale and not status.fresh
    assert status.reasons == ("the drawn motion was edited after the program was made",)
    text = program_text(session.document, status)
    assert "STALE" in text and "the drawn motion was edited" in text
    session.undo()  # back to the drawing it was made from: fresh again
    assert session.program_status().fresh


def test_bake_makes_the_program_the_drawn_motion_undoably(session, result):
    session.accept_program(result)
    before = session.document
    session.bake()
    np.testing.assert_array_equal(session.motion.theta, result.program.motion.theta)
    np.testing.assert_array_equal(session.motion.tau, result.program.motion.tau)
    assert session.motion.n_phases + 1 == 17 and session.document.program is None
    assert session.motion.name == result.drawn.name
    session.undo()
    assert session.document is before
    session.undo()
    with pytest.raises(MotionError, match="no board program"):
        session.bake()


def test_a_program_that_does_not_fit_is_refused_and_nothing_changes(session, result):
    session.select(2)
    session.delete()  # 8 keyframes now: a 9-keyframe drawing's program does not fit
    before, version = session.document, session.version
    with pytest.raises(MotionError, match="do not fit"):
        session.accept_program(result)
    assert session.document is before and session.version == version
    with pytest.raises(MotionError, match="no board program"):
        session.accept_program(MotionDocument(result.drawn))


def test_save_open_and_autosave_keep_the_program(session, result, robot, tmp_path):
    session.accept_program(result)
    data = session.save_bytes()
    assert json.loads(data)["program"]["parts"] == 2
    session.new()
    assert session.document.program is None
    session.open_bytes(data, "saved.json")
    assert session.program_status().fresh
    np.testing.assert_allclose(
        session.document.program.motion.theta, result.program.motion.theta, atol=1e-9
    )
    assert session.save_bytes() == data  # byte-stable
    session.flush_autosave()
    path = tmp_path / "autosave.json"
    deadline = time.monotonic() + 5
    while not path.exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    back = documents.load_autosave(path, robot)
    assert back is not None and back.program is not None
    assert back.program.drawn_hash == result.program.drawn_hash


def test_a_job_launched_from_the_studio_starts_from_the_documents_program(robot, drawn, result,
                                                                          tmp_path):  # fmt: skip
    """As `gaitstudio enhance` of a file with a program: the job stores the program as its warm
    start (e.g. a robust run after a nominal one)."""
    from studio.app import start_studio  # noqa: PLC0415 - a real studio, only for this test
    from studio.panels.enhance import EnhancePanel  # noqa: PLC0415

    st = start_studio(port=0, motion=drawn, data_dir=tmp_path)
    try:
        st.session.accept_program(result)
        panel = st.sidebar[EnhancePanel]
        panel.robust.value = 2
        job_id = panel.launch_job()
        assert job_id is not None
        job = panel._jobs.store.get(job_id)
        np.testing.assert_allclose(job.motion.theta, st.session.motion.theta, atol=1e-12)
        program = job.program  # the warm start
        assert program is not None
        np.testing.assert_allclose(program.motion.theta, result.program.motion.theta, atol=1e-12)
        assert job.settings["robust"] == 2
    finally:
        st.stop()
