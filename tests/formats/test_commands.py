"""The commands: export (with the timing report), import, upload to a pty board, simulate."""

from __future__ import annotations

import json

import numpy as np
import pytest

from app.cli import main
from engine.formats.khr1 import quantise_motion
from engine.formats.khr1.rcb1_serial import read_slot
from engine.formats.native import load_motion, save_motion
from engine.gaits.step import forward_step
from tests.formats.conftest import sway_motion, two_pose_motion
from tests.formats.rcb1_board import PtyBoard


@pytest.fixture(scope="module")
def step_file(tmp_path_factory, khr1_21):
    """The paper's 3 cm forward step (khr1-21) as a native file."""
    path = tmp_path_factory.mktemp("step") / "step.json"
    save_motion(forward_step(khr1_21, 0.03, "left"), path, khr1_21)
    return path


def test_export_step_prints_the_timing_error_per_keyframe(step_file, tmp_path, capsys):
    out = tmp_path / "step.csv"
    assert main(["export", str(step_file), "--format", "hth-csv", "-o", str(out)]) == 0
    text = capsys.readouterr().out
    lines = [ln for ln in text.splitlines() if ln.strip()[:1].isdigit()]
    assert len(lines) == 8  # one row per keyframe 1…8
    assert "worst timing error" in text and f"wrote {out}" in text
    poses = out.read_text().count("\n") - 1  # header, then one line per pose
    assert 9 < poses <= 100  # the 9 keyframes, slow ones as sub-poses (RCB-1: 100 at most)
    assert "duration 4.300 s -> 4.3" in text  # played as designed, not in 3.1 s


@pytest.mark.parametrize(
    ("fmt", "suffix"), [("hth-csv", ".csv"), ("rcb3", ".RCB"), ("rcb1-upload", ".rcb1")]
)
def test_export_then_import_gives_the_quantised_motion(
    step_file, tmp_path, capsys, khr1_21, fmt, suffix
):
    out, back = tmp_path / f"s{suffix}", tmp_path / "back.json"
    assert main(["export", str(step_file), "-f", fmt, "-o", str(out), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["format"] == fmt and len(report["keyframes"]) == 8
    assert main(["import", str(out), "--robot", "khr1-21", "-o", str(back)]) == 0
    played, _ = quantise_motion(load_motion(step_file), khr1_21, fmt)
    m = load_motion(back)
    np.testing.assert_allclose(m.theta, played.theta, atol=1e-9)
    np.testing.assert_allclose(m.tau, played.tau, atol=1e-9)
    assert m.support == played.support  # the lifted foot tells the support


def test_failed_export_leaves_the_existing_file_and_says_why(khr1, tmp_path, capsys):
    src, out = tmp_path / "long.json", tmp_path / "long.csv"
    save_motion(sway_motion(khr1, 120), src, khr1)
    out.write_text("precious")
    assert main(["export", str(src), "-f", "hth-csv", "-o", str(out)]) == 2
    assert "at most 100" in capsys.readouterr().err
    assert out.read_text() == "precious"
    assert main(["export", str(src), "-f", "hth-csv", "-o", str(out), "--split"]) == 0
    assert (tmp_path / "long_2.csv").is_file() and out.read_text() == "precious"


def test_bad_import_is_an_error_not_a_traceback(tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text("header\n1,2,3\n")
    assert main(["import", str(bad), "-o", str(tmp_path / "m.json")]) == 2
    assert "line 2: 3 fields, expected 27" in capsys.readouterr().err
    assert not (tmp_path / "m.json").exists()


def test_upload_command_writes_the_slot_of_a_simulated_board(khr1, tmp_path, capsys):
    src = tmp_path / "m.json"
    motion = sway_motion(khr1, 5, seed=8)
    save_motion(motion, src, khr1)
    with PtyBoard() as board:
        assert main(["upload", str(src), "--port", board.port, "--slot", "12"]) == 0
        back = read_slot(board.port, 12)
    assert "read back identical" in capsys.readouterr().out
    _, report = quantise_motion(motion, khr1, "rcb1-upload")
    np.testing.assert_array_equal(back.values, report.poses.values)
    assert back.codes == report.poses.codes


def test_simulate_as_exported_plays_the_quantised_motion(khr1, tmp_path, capsys):
    src = tmp_path / "two.json"
    save_motion(two_pose_motion(khr1, 0.15), src, khr1)
    assert main(["simulate", str(src), "--as-exported", "hth-csv", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    played, _ = quantise_motion(load_motion(src), khr1, "hth-csv")
    assert report["as_exported"]["keyframes"][0]["tau_played_s"] == pytest.approx(played.duration)
    assert report["duration"] == pytest.approx(played.duration)


@pytest.mark.parametrize("fmt", ["hth-csv", "rcb1-upload"])
def test_upload_takes_an_exported_file_too(khr1, tmp_path, capsys, fmt):
    src, out = tmp_path / "m.json", tmp_path / ("m.csv" if fmt == "hth-csv" else "m.rcb1")
    motion = sway_motion(khr1, 4, seed=9)
    save_motion(motion, src, khr1)
    assert main(["export", str(src), "-f", fmt, "-o", str(out)]) == 0
    with PtyBoard() as board:
        assert main(["upload", str(out), "--port", board.port, "--slot", "0"]) == 0
        back = read_slot(board.port, 0)
    _, report = quantise_motion(motion, khr1, "rcb1-upload")
    np.testing.assert_array_equal(back.values, report.poses.values)


def test_import_detects_the_format_from_the_content(khr1, tmp_path, capsys):
    src = tmp_path / "m.json"
    save_motion(sway_motion(khr1, 3), src, khr1)
    for fmt in ("hth-csv", "rcb3", "rcb1-upload"):
        out = tmp_path / f"noext_{fmt}"
        assert main(["export", str(src), "-f", fmt, "-o", str(out)]) == 0
        assert main(["import", str(out), "-o", str(tmp_path / f"{fmt}.json")]) == 0
        assert load_motion(tmp_path / f"{fmt}.json").meta["board"] == (
            "rcb3" if fmt == "rcb3" else "rcb1"
        )
