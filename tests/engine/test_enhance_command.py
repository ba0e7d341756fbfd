"""`gaitstudio enhance`: a real run, its JSONL log and summary, Ctrl-C saving, bad input."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from app.cli import main
from engine.formats.document import load_document
from engine.formats.native import load_motion, save_motion
from engine.motion import Motion
from engine.robot import load_robot

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """A 0.9 s arm-and-knee motion and settings freeing two joints (small problem)."""
    d = tmp_path_factory.mktemp("enhance")
    r = load_robot("khr1-21")
    names = r.joints.names
    th = np.tile(r.joints.home, (4, 1))
    th[1, names.index("left_shoulder_pitch")] += 0.8
    th[2, names.index("left_shoulder_pitch")] += 0.3
    th[1:3, names.index("left_knee")] += 0.2
    motion = Motion(r.name, names, th, [0.3, 0.3, 0.3], ("left_foot",) * 3, name="arm")
    save_motion(motion, d / "arm.json", r)
    settings = {"free_joints": ["left_shoulder_pitch", "left_knee"], "threads": 2}
    (d / "s.json").write_text(json.dumps(settings))
    return d


def test_enhance_writes_motion_log_and_summary(files, capsys):
    out, log = files / "out.json", files / "log.jsonl"
    argv = ["enhance", str(files / "arm.json"), "-o", str(out), "--settings", str(files / "s.json")]
    rc = main([*argv, "--max-iter", "2", "--log", str(log), "--method", "nlcg"])
    text = capsys.readouterr().out
    assert rc == 0
    rows = [json.loads(line) for line in log.read_text().splitlines()]
    assert [r["iteration"] for r in rows] == [0, 1, 2]
    chis = [r["chi"] for r in rows]
    assert chis[2] < chis[1] < chis[0]
    assert "iter   2" in text and "sims/s" in text
    assert f"chi: {chis[0]:.6g} -> {chis[2]:.6g}" in text
    assert "left_sole final error" in text and "right_sole final error" in text
    assert f"2 iterations, {rows[-1]['simulations']} simulations" in text
    doc = load_document(out)
    np.testing.assert_allclose(doc.drawn.theta, load_motion(files / "arm.json").theta, atol=1e-11)
    program = doc.program  # the drawn keyframes stay; the enhancement is the program beside them
    assert program.motion.theta.shape == (13, 21) and program.parts == 4  # auto: 4 per phase
    assert not np.allclose(program.motion.theta[4], doc.drawn.theta[1])
    assert "program: 4 part(s) per drawn phase, 13 keyframes" in text


def test_ctrl_c_saves_the_best_motion_so_far(files):
    out = files / "interrupted.json"
    cmd = [sys.executable, "-m", "app", "enhance", str(files / "arm.json"), "-o", str(out)]
    cmd += ["--settings", str(files / "s.json"), "--max-iter", "200"]
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, text=True, env=env)
    lines = []
    for line in proc.stdout:
        lines.append(line)
        if line.startswith("iter   1"):
            proc.send_signal(signal.SIGINT)
            break
    rest, _ = proc.communicate(timeout=120)
    text = "".join(lines) + rest
    assert proc.returncode == 130, text
    assert "cancelled: the best motion so far is returned" in text
    assert out.exists() and load_motion(out).theta.shape == (4, 21)
    last = [ln for ln in text.splitlines() if ln.startswith("iter")][-1]
    assert last.split()[3] == text.split("chi: ")[1].split()[2]  # saved χ = the last logged


def test_bad_input_is_a_clear_error_and_nothing_is_overwritten(files, capsys):
    src = files / "arm.json"
    before = src.read_bytes()
    assert main(["enhance", str(src), "-o", str(src)]) == 2
    assert "would overwrite the input motion" in capsys.readouterr().err
    assert src.read_bytes() == before
    assert main(["enhance", str(src), "-o", str(files / "x.json"), "--max-iter", "-1"]) == 2
    assert "max_iter must be an integer >= 0, got -1" in capsys.readouterr().err
    assert not (files / "x.json").exists()


def test_subdivide_flag_refines_the_motion_first(files, capsys):
    out = files / "refined.json"
    argv = ["enhance", str(files / "arm.json"), "-o", str(out), "--settings", str(files / "s.json")]
    assert main([*argv, "--max-iter", "1", "--subdivide", "2", "--quiet"]) == 0
    capsys.readouterr()
    refined = load_document(out).program.motion
    assert refined.theta.shape == (7, 21) and len(refined.tau) == 6  # 3 intervals → 6
    authored = load_motion(files / "arm.json")
    np.testing.assert_array_equal(refined.theta[[0, -1]], authored.theta[[0, -1]])  # ends fixed
    assert main([*argv, "-o", str(files / "bad.json"), "--subdivide", "0"]) == 2
    assert "subdivide" in capsys.readouterr().err and not (files / "bad.json").exists()
