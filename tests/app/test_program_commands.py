"""enhance → simulate → export of a board program, and the drawn 3 cm step as the board plays it."""

from __future__ import annotations

import json

import numpy as np
import pytest

from app.cli import main
from engine.formats.document import load_document
from engine.formats.native import save_motion
from engine.gaits import forward_step
from engine.motion import Motion
from engine.program import drawn_hash
from engine.robot import load_robot

SETTINGS = {"free_joints": ["left_shoulder_pitch", "left_knee"], "threads": 2}


@pytest.fixture(scope="module")
def robot():
    return load_robot("khr1-21")


@pytest.fixture(scope="module")
def enhanced(tmp_path_factory, robot):
    """An arm-and-knee motion, enhanced into a program (1 iteration, 2 free joints)."""
    d = tmp_path_factory.mktemp("program")
    names = robot.joints.names
    th = np.tile(robot.joints.home, (4, 1))
    th[1, names.index("left_shoulder_pitch")] += 0.8
    th[2, names.index("left_shoulder_pitch")] += 0.3
    th[1:3, names.index("left_knee")] += 0.2
    save_motion(Motion(robot.name, names, th, [0.3, 0.3, 0.3], ("left_foot",) * 3), d / "a.json")
    (d / "s.json").write_text(json.dumps(SETTINGS))
    return d


def _json(capsys, *argv: str) -> dict:
    assert main(list(argv)) == 0
    return json.loads(capsys.readouterr().out)


def test_simulate_of_enhance_output_reports_the_enhancers_chi(enhanced, capsys):
    src, out = enhanced / "a.json", enhanced / "p.json"
    summary = _json(
        capsys, "enhance", str(src), "-o", str(out), "--settings", str(enhanced / "s.json"),
        "--max-iter", "1", "--json",
    )  # fmt: skip
    doc = load_document(out)
    assert drawn_hash(doc.drawn) == drawn_hash(load_document(src).drawn)  # drawing untouched
    p = doc.program
    assert (p.parts, p.motion.n_phases, p.export_aware) == (4, 12, True)
    assert summary["program"]["chi"] == p.chi == summary["chi_final"]
    sim = _json(capsys, "simulate", str(out), "--json")
    assert (sim["simulated"], sim["stale"]) == ("program", False)
    assert abs(sim["chi"] - summary["chi_final"]) <= 1e-9
    assert abs(summary["after"]["chi"] - summary["chi_final"]) <= 1e-9
    drawn_only = _json(capsys, "simulate", str(src), "--json")
    assert drawn_only["simulated"] == "drawn" and drawn_only["chi"] == summary["before"]["chi"]


def test_a_programs_export_plays_what_the_enhancer_measured(enhanced, capsys):
    out = enhanced / "p.json"
    if not out.exists():
        pytest.skip("needs the enhanced program of the test above")
    exp = _json(
        capsys, "export", str(out), "--format", "hth-csv", "-o", str(enhanced / "p.csv"), "--json"
    )
    assert exp["exported"] == "program" and not exp["stale"]
    chi = load_document(out).program.chi
    assert abs(exp["chi_as_exported"] - chi) <= 0.10 * chi  # exactly what was optimised
    assert abs(exp["duration_played_s"] - 0.9) <= 0.02 * 0.9


def test_a_stale_program_is_reported_and_not_used(enhanced, capsys):
    out = enhanced / "p.json"
    if not out.exists():
        pytest.skip("needs the enhanced program of the test above")
    data = json.loads(out.read_text())
    data["keyframes"][1]["angles"]["left_knee"] += 2.0
    edited = enhanced / "edited.json"
    edited.write_text(json.dumps(data))
    sim = _json(capsys, "simulate", str(edited), "--json")
    assert (sim["simulated"], sim["stale"]) == ("drawn", True)
    assert "drawn motion was edited" in sim["stale_reasons"][0]
    assert main(["export", str(edited), "--format", "hth-csv", "-o", str(enhanced / "e.csv")]) == 0
    io = capsys.readouterr()
    assert "warning: the board program is stale" in io.err and "the drawn motion" in io.out


@pytest.fixture(scope="module")
def step_export(tmp_path_factory, robot):
    """`export --json` of the drawn-only 3 cm step (hth-csv, RCB-1 profile)."""
    d = tmp_path_factory.mktemp("step")
    save_motion(forward_step(robot, 0.03, "left"), d / "step.json", robot)
    argv = ["export", str(d / "step.json"), "--format", "hth-csv", "-o", str(d / "s.csv")]
    return argv + ["--json"]


def test_the_drawn_step_exported_plays_its_designed_duration(step_export, capsys):
    exp = _json(capsys, *step_export)
    assert exp["duration_designed_s"] == pytest.approx(4.30)
    assert abs(exp["duration_played_s"] - 4.30) <= 0.02 * 4.30  # was 3.05–3.09 s
    assert exp["keyframes_not_close"] == [] and exp["warnings"] == []
    for k in exp["keyframes"]:
        assert abs(k["time_error_s"]) <= min(k["quantum_s"], 0.001) + 1e-9  # codes summed exactly
    assert exp["poses"] <= 100 and exp["exported"] == "drawn"
    assert exp["chi_designed"] == pytest.approx(0.02553, rel=1e-3)
    assert exp["chi_as_exported"] < 0.05  # was 0.33 with the designed timing lost


def test_the_drawn_step_exported_keeps_chi_within_25_percent(step_export, capsys):
    exp = _json(capsys, *step_export)
    assert exp["chi_as_exported"] <= 1.25 * exp["chi_designed"]
