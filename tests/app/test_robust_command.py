"""`gaitstudio simulate FILE --robust N [--seed S] [--json]` as a real process."""

from __future__ import annotations

import json

import pytest

from app.cli import main
from engine.formats.document import load_document
from engine.formats.native import save_motion
from engine.robot import load_robot
from tests.jobs.procs import arm_motion, gaitstudio


@pytest.fixture(scope="module")
def motion_file(tmp_path_factory):
    robot = load_robot("khr1-21")
    path = tmp_path_factory.mktemp("robust") / "arms.json"
    save_motion(arm_motion(robot), path, robot)
    return path


def test_simulate_robust_json_keys_and_the_seed(motion_file, tmp_path, capsys):
    run = gaitstudio(tmp_path, "simulate", str(motion_file), "--robust", "3", "--seed", "5",
                     "--json")  # fmt: skip
    assert run.returncode == 0, run.stderr
    out = json.loads(run.stdout)
    assert {"chi", "fell", "feet", "model_id"} <= set(out)  # the nominal measure stays
    rob = out["robust"]
    assert rob["n"] == 3 and rob["seed"] == 5 and 0.0 <= rob["fall_rate"] <= 1.0
    assert rob["chi_median"] > 0 and rob["chi_p90"] >= rob["chi_median"]
    for side in ("left", "right"):
        foot = rob["feet"][side]
        assert foot["pos_mm_p90"] >= foot["pos_mm_median"] >= 0 and foot["yaw_deg_p90"] >= 0
        assert len(foot["landings"]) == 3
    assert set(rob["worst"]["parameters"]) >= {"friction", "kp", "stall", "tilt_deg"}
    human = gaitstudio(tmp_path, "simulate", str(motion_file), "--robust", "3", "--seed", "5")
    assert human.returncode == 0, human.stderr
    assert "robustness: 3 perturbed models (seed 5" in human.stdout
    assert f"chi median {rob['chi_median']:.6g}" in human.stdout  # the same draw, same numbers
    assert main(["simulate", str(motion_file), "--robust", "0"]) == 2
    assert "--robust must be an integer in [1, 512]" in capsys.readouterr().err


def test_enhance_and_jobs_submit_take_robust(motion_file, tmp_path, capsys):
    """`enhance --robust 2` runs on two models and records it; `jobs submit` carries it."""
    small = {"max_iter": 1, "free_keyframes": [1], "free_intervals": [], "threads": 2,
             "free_joints": ["left_shoulder_roll", "right_shoulder_roll"]}  # fmt: skip
    settings = tmp_path / "small.json"
    settings.write_text(json.dumps(small))
    out = tmp_path / "out.json"
    args = ["--settings", str(settings), "--subdivide", "1", "--no-export-aware"]
    code = main(["enhance", str(motion_file), "-o", str(out), *args, "--robust", "2",
                 "--robust-seed", "4", "--json"])  # fmt: skip
    summary = json.loads(capsys.readouterr().out)
    assert code == 0 and summary["simulations"] % 2 == 0 and summary["simulations"] >= 6
    program = load_document(out).program
    assert program.settings["robust"] == 2 and program.settings["robust_seed"] == 4
    data = tmp_path / "store"
    code = main(["--data-dir", str(data), "jobs", "submit", str(motion_file), *args,
                 "--robust", "3", "--json"])  # fmt: skip
    job = json.loads(capsys.readouterr().out)
    assert code == 0 and job["settings"]["robust"] == 3 and job["settings"]["robust_seed"] == 0
    page = tmp_path / "report.html"
    assert main(["--data-dir", str(data), "jobs", "report", str(job["id"]), "-o", str(page)]) == 0
    text = page.read_text(encoding="utf-8")
    figure = text[text.index('<div class="landing"') :]
    assert "16 perturbed models (seed 1001)" in figure  # at least the job's N, fresh models
    for side in ("left", "right"):
        panel = figure[figure.index(f'data-foot="{side}"') :].split("</svg>")[0]
        assert panel.count('class="model"') == 16 and 'class="p90"' in panel
        assert 'class="drawn"' in panel
