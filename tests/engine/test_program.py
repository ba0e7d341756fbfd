"""The drawn motion and its board program: native v2, staleness, and the loader's refusals."""

from __future__ import annotations

import copy
import dataclasses
import json

import numpy as np
import pytest

from engine.enhance.enhance_settings import EnhanceSettings
from engine.enhance.program import attach_result, auto_parts, program_settings, resample, warm_start
from engine.enhance.refine import subdivide
from engine.errors import FormatError, MotionError
from engine.formats.document import (
    document_from_dict,
    document_to_dict,
    load_document,
    save_document,
)
from engine.formats.native import motion_schema, motion_to_dict
from engine.gaits import forward_step
from engine.jobs.codec import motion_from_json, motion_to_json
from engine.program import MotionDocument, drawn_hash, make_program, program_status
from engine.robot import load_robot


@pytest.fixture(scope="module")
def robot():
    return load_robot("khr1-21")


@pytest.fixture(scope="module")
def doc(robot):
    """The 3 cm step with a 2-part program whose keyframes lean a little off the drawing."""
    drawn = forward_step(robot, 0.03, "left")
    refined = subdivide(drawn, 2)
    theta = refined.theta.copy()
    theta[3, robot.joints.index("left_knee")] -= np.radians(1.25)
    prog = dataclasses.replace(refined, theta=theta, tau=refined.tau * 1.01)
    program = make_program(robot, drawn, prog, 2, "hth-csv", None, True, 0.0123, {"max_iter": 3})
    return MotionDocument(drawn, program)


def test_a_version_1_file_loads_as_drawn_only_and_saves_as_version_2(tmp_path, robot, doc):
    v1 = motion_to_dict(doc.drawn) | {"version": 1}
    (tmp_path / "v1.json").write_text(json.dumps(v1))
    loaded = load_document(tmp_path / "v1.json")
    assert loaded.program is None and drawn_hash(loaded.drawn) == drawn_hash(doc.drawn)
    save_document(loaded, tmp_path / "v2.json", robot)
    data = json.loads((tmp_path / "v2.json").read_text())
    assert data["version"] == 2 and "program" not in data
    assert drawn_hash(load_document(tmp_path / "v2.json").drawn) == drawn_hash(doc.drawn)


def test_version_2_save_load_save_is_byte_stable_and_keeps_the_program(tmp_path, robot, doc):
    path = tmp_path / "p.json"
    save_document(doc, path, robot)
    first = path.read_bytes()
    back = load_document(path)
    assert drawn_hash(back.drawn) == drawn_hash(doc.drawn)
    assert drawn_hash(back.program.motion) == drawn_hash(doc.program.motion)
    assert dataclasses.replace(back.program, motion=doc.program.motion) == doc.program
    np.testing.assert_allclose(back.program.motion.theta, doc.program.motion.theta, atol=1e-11)
    save_document(back, path, robot)
    assert path.read_bytes() == first
    assert program_status(back, robot).fresh  # the hashes survive the round trip


def test_saved_documents_match_the_schema(robot, doc):
    jsonschema = pytest.importorskip("jsonschema")
    schema = motion_schema()
    jsonschema.validate(document_to_dict(doc), schema)
    jsonschema.validate(document_to_dict(doc.with_program(None)), schema)


def test_an_edited_drawn_motion_makes_the_program_stale(robot, doc):
    assert program_status(doc, robot).fresh
    theta = doc.drawn.theta.copy()
    theta[4, 0] += np.radians(0.5)
    edited = MotionDocument(dataclasses.replace(doc.drawn, theta=theta), doc.program)
    status = program_status(edited, robot)
    assert status.stale and "drawn motion was edited" in status.reasons[0]
    renamed = MotionDocument(dataclasses.replace(doc.drawn, name="other"), doc.program)
    assert program_status(renamed, robot).fresh  # a new name is not a new drawing
    assert drawn_hash(doc.drawn) != drawn_hash(edited.drawn)


def test_a_changed_robot_model_makes_the_program_stale(robot, doc):
    mj = copy.deepcopy(robot.mj_model)
    mj.actuator_gainprm[:, 0] *= 0.9  # e.g. calibrated servo gains
    calibrated = dataclasses.replace(robot, mj_model=mj)
    assert calibrated.model_hash != robot.model_hash
    assert load_robot("khr1-21").model_hash == robot.model_hash  # identity, not the object
    status = program_status(doc, calibrated)
    assert status.stale and "robot model" in status.reasons[0]


def test_another_board_or_profile_makes_the_program_stale(robot, doc):
    assert program_status(doc, robot, "rcb1-upload").fresh  # the same RCB-1 board
    assert "not rcb3" in program_status(doc, robot, "rcb3").reasons[0]
    assert "rcb1-wait" in program_status(doc, robot, "hth-csv", "rcb1-wait").reasons[0]


def _edit(doc, fn):
    data = copy.deepcopy(document_to_dict(doc))
    fn(data["program"])
    return data


@pytest.mark.parametrize(
    ("edit", "error", "message"),
    [
        (lambda p: p.update(robot="khr1"), MotionError, "program: made for robot 'khr1'"),
        (lambda p: p["keyframes"][2]["angles"].pop("left_knee"), FormatError, "left_knee"),
        (lambda p: p["keyframes"].pop(), MotionError, "do not fit 8 drawn phases × 2 parts"),
        (lambda p: p.update(parts=3), MotionError, "16 phases do not fit"),
        (lambda p: p["keyframes"][1].update(support="left_foot"), MotionError, "phase 1 has"),
        (lambda p: p["keyframes"][1].update(tau=-0.1), MotionError, "tau"),
        (lambda p: p.update(profile="rcb3"), MotionError, "profile 'rcb3' is for the rcb3"),
        (lambda p: p.update(board_format="vsq"), MotionError, "unknown board format"),
        (lambda p: p.pop("model_hash"), FormatError, "missing field"),
        (lambda p: p.update(extra=1), FormatError, "unknown field"),
    ],
)
def test_the_loader_refuses_a_program_that_does_not_fit(robot, doc, edit, error, message):
    with pytest.raises(error, match=message) as info:
        document_from_dict(_edit(doc, edit), robot, source="s.json")
    assert str(info.value).startswith("s.json: program")


def test_parts_fit_the_board_and_export_aware_settings_use_whole_degrees():
    assert auto_parts(8) == 4 and auto_parts(30) == 3 and auto_parts(120) == 1
    s = program_settings(EnhanceSettings(), 8)
    assert (s.subdivide, s.export_aware, s.export_format) == (4, True, "hth-csv")
    assert s.fd_step_theta == pytest.approx(np.radians(1.0))
    assert program_settings(EnhanceSettings(), 8, export_aware=False).fd_step_theta == 2e-3


def test_a_program_warm_starts_the_next_enhancement_even_at_other_parts(doc):
    assert warm_start(doc, 2) is doc.program.motion
    four = warm_start(doc, 4)
    assert four.n_phases == 32 and four.support == tuple(
        s for s in doc.drawn.support for _ in "1234"
    )
    back = resample(four, doc.drawn, 4, 2)
    np.testing.assert_allclose(back.theta, doc.program.motion.theta, atol=1e-12)
    np.testing.assert_allclose(back.tau, doc.program.motion.tau, atol=1e-12)


def test_a_job_carries_the_drawn_motion_and_its_result_comes_back_as_the_program(robot, doc):

    sent = motion_from_json(motion_to_json(doc.drawn))  # what the job store keeps of the input
    assert drawn_hash(sent) == drawn_hash(doc.drawn)
    settings = EnhanceSettings(subdivide=2, export_aware=True, fd_step_theta=np.radians(1))
    best = motion_from_json(motion_to_json(doc.program.motion))  # the job's best motion
    back = attach_result(robot, sent, best, settings, 0.0123)
    assert drawn_hash(back.drawn) == drawn_hash(doc.drawn)  # the drawing intact
    assert back.program.parts == 2 and back.program.chi == 0.0123
    assert program_status(back, robot, "hth-csv").fresh


def test_baking_makes_the_program_the_drawn_motion(doc):
    baked = doc.baked()
    assert baked.program is None and baked.drawn.n_phases == 16
    np.testing.assert_array_equal(baked.drawn.theta, doc.program.motion.theta)
    with pytest.raises(MotionError, match="no board program"):
        baked.baked()
