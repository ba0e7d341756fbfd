"""The preview service on whole documents: it plays what `gaitstudio simulate` plays (program or
drawn, as designed or as the board plays it) and measures exports as `check_export` does."""

from __future__ import annotations

import pytest

from engine.enhance.program import check_export, measure_document, playing, resample
from engine.program import MotionDocument, make_program
from engine.robot import load_robot
from studio.panels.dynamics import source_text
from studio.panels.export import chi_text, error_text
from studio.preview_service import DOCUMENT, EXPORT, PreviewService
from tests.jobs.procs import arm_motion


@pytest.fixture(scope="module")
def robot():
    return load_robot("khr1-21")


@pytest.fixture(scope="module")
def documents(robot):
    """(drawn-only, with a fresh 2-parts program, with a stale one) of the arm swing."""
    drawn = arm_motion(robot)
    dense = resample(drawn, drawn, 1, 2)
    program = make_program(robot, drawn, dense, 2, "hth-csv", None, False, None)
    edited = type(drawn)(
        drawn.robot, drawn.joints, drawn.theta * 0.9, drawn.tau, drawn.support, name="arms"
    )
    return MotionDocument(drawn), MotionDocument(drawn, program), MotionDocument(edited, program)


@pytest.fixture(scope="module")
def service(robot):
    s = PreviewService(robot, lambda: None)
    yield s
    s.stop()


def test_documents_are_simulated_as_the_cli_simulates_them(robot, documents, service):
    channel = service.channel(DOCUMENT)
    cases = [(documents[0], None, "drawn"), (documents[1], None, "program")]
    cases += [(documents[1], "hth-csv", "program"), (documents[2], None, "drawn")]
    for version, (doc, fmt, which) in enumerate(cases, start=1):
        channel.request_document(version, doc, fmt)
        r = channel.wait(version, timeout_s=300)
        assert r is not None and r.simulated == which and r.as_exported == fmt
        cli = measure_document(robot, doc, playing(robot, doc, fmt))  # what `simulate` prints
        assert r.chi == cli.chi and r.drawn is doc.drawn
        text = source_text(r)
        assert f"simulated: {which}" in text
        assert ("as the board plays it (hth-csv)" in text) == (fmt is not None)
        assert ("STALE" in text) == (doc is documents[2])
        if doc is documents[2]:
            assert r.stale == ("the drawn motion was edited after the program was made",)


def test_the_export_channel_measures_what_the_export_plays(robot, documents, service):
    channel = service.channel(EXPORT)
    doc = documents[1]
    channel.request_export(1, doc, "hth-csv")
    r = channel.wait(1, timeout_s=300)
    want = check_export(robot, doc, "hth-csv", measure=True)
    assert r.check.exported == "program" and r.document is doc
    assert r.check.chi_designed == want.chi_designed
    assert r.check.chi_as_exported == want.chi_as_exported
    text = chi_text(r)
    assert f"χ designed {want.chi_designed:.6g}, as exported {want.chi_as_exported:.6g}" in text
    ratio = want.chi_as_exported / want.chi_designed
    assert ("warning" in text) == (abs(ratio - 1) > 0.10)
    report = error_text(robot, doc, "hth-csv")
    assert "exporting the **program** motion" in report and "duration designed" in report
    stale = error_text(robot, documents[2], "hth-csv")
    assert "exporting the **drawn** motion" in stale and "stale" in stale
