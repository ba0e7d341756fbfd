"""One measure everywhere: the same motion gives the same χ and foot errors (to 1e-12) from
`gaitstudio simulate`, the enhancer's summary (`enhance --json`), a job's iteration 0 (a real
worker process on a real store), the studio's Dynamics panel and the HTML job report."""

from __future__ import annotations

import html
import json
import re
import subprocess
import sys

import pytest

from engine.formats.native import load_motion, save_motion
from engine.jobs import JobStore
from engine.measure import FootMeasure, measure_model, measure_motion
from engine.robot import load_robot
from studio.app import start_studio
from studio.panels.dynamics import DynamicsPanel
from tests.jobs.procs import FAST_ENV, arm_motion, gaitstudio, kill_started, start_worker, wait_for

# one enhancer iteration on two shoulder angles of keyframe 1 (three simulations a gradient),
# on the measure's default grid and weights
SETTINGS = {
    "method": "lm",
    "max_iter": 1,
    "free_keyframes": [1],
    "free_joints": ["left_shoulder_roll", "right_shoulder_roll"],
    "free_intervals": [],
    "threads": 1,
}
TOL = 1e-12


def _cli(*args: str, timeout: float = 120) -> subprocess.Popen:
    """Start `python -m app ARGS` (stdout captured as text)."""
    env = {**__import__("os").environ, **FAST_ENV}
    cmd = [sys.executable, "-m", "app", *args]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)


def _done(proc: subprocess.Popen, timeout: float = 120) -> str:
    out, err = proc.communicate(timeout=timeout)
    assert proc.returncode == 0, err
    return out


def _feet_of_json(obj: dict) -> dict[str, dict[str, float]]:
    """Foot errors from `simulate --json`'s start/reference/simulated poses."""
    return {
        side: FootMeasure(tuple(f["start"]), tuple(f["reference"]), tuple(f["simulated"])).errors()
        for side, f in obj["feet"].items()
    }


def _report_row(text: str, motion: str) -> dict[str, float]:
    """The data-values of one row of the report's measure table."""
    row = re.search(rf'<tr data-motion="{motion}">(.*?)</tr>', text, re.S).group(1)
    cells = re.findall(r'data-key="([^"]+)" data-value="([^"]+)"', row)
    return {k: html.unescape(v) for k, v in cells}


def _same(a: dict[str, dict[str, float]], b: dict[str, dict[str, float]], what: str) -> None:
    assert a.keys() == b.keys() == {"left", "right"}, what
    for side in a:
        for key in ("position_m", "yaw_deg", "dx", "dy", "dz"):
            assert a[side][key] == pytest.approx(b[side][key], abs=TOL), (what, side, key)


def test_simulate_enhance_job_studio_and_report_show_one_measure(tmp_path):
    robot = load_robot("khr1-21")
    path, settings = tmp_path / "arms.json", tmp_path / "settings.json"
    save_motion(arm_motion(robot), path, robot)
    settings.write_text(json.dumps(SETTINGS))
    data = tmp_path / "data"
    data.mkdir()
    sets = [a for k, v in SETTINGS.items() for a in ("--set", f"{k}={json.dumps(v)}")]
    submitted = gaitstudio(data, "jobs", "submit", str(path), *sets, "--no-export-aware", "--json")
    assert submitted.returncode == 0, submitted.stderr
    job_id = int(json.loads(submitted.stdout)["id"])
    worker = start_worker(data, "--exit-when-idle")
    simulate = _cli("simulate", str(path), "--json")
    out = str(tmp_path / "enhanced.json")
    # keyframes as they are (not as exported): its iteration 0 is then the drawn motion itself
    enhance = _cli("enhance", str(path), "-o", out, "--settings", str(settings), "--max-iter", "1",
                   "--no-export-aware", "--json")  # fmt: skip
    try:
        # the studio's Dynamics panel, in this process (no browser): Simulate, then its text
        studio = start_studio(port=0, motion=load_motion(path), data_dir=tmp_path / "studio")
        try:
            dyn = studio.sidebar[DynamicsPanel]
            dyn.run()
            shown = dyn.preview.wait(studio.session.version, timeout_s=120)
            assert shown is not None and not shown.fell
            wait_for(lambda: "simulated in" in dyn.status.content, 30, "the panel's measure")
            panel_text = dyn.status.content
        finally:
            studio.stop()
        cli = json.loads(_done(simulate))
        summary = json.loads(_done(enhance))
        assert worker.wait(120) == 0
    finally:
        kill_started()
        for proc in (simulate, enhance):
            if proc.poll() is None:
                proc.kill()
    with JobStore.open(data) as store:
        job = store.get(job_id)
        assert str(job.state) == "succeeded", job.error
        iteration0 = store.history(job_id)[0]
    assert iteration0.iteration == 0
    report_file = tmp_path / "report.html"
    assert gaitstudio(data, "jobs", "report", str(job_id), "-o", str(report_file)).returncode == 0
    text = report_file.read_text(encoding="utf-8")
    drawn, enhanced = _report_row(text, "drawn"), _report_row(text, "enhanced")

    # the engine's own measure of the file's motion: the number every view must show
    engine = measure_motion(measure_model(robot), load_motion(path))
    chi = engine.chi
    assert cli["chi"] == pytest.approx(chi, abs=TOL)  # gaitstudio simulate
    assert summary["before"]["chi"] == pytest.approx(chi, abs=TOL)  # the enhancer's summary
    assert summary["chi_initial"] == pytest.approx(chi, abs=TOL)  # … and its own iteration 0
    assert iteration0.chi == pytest.approx(chi, abs=TOL)  # a job's iteration 0
    assert shown.chi == pytest.approx(chi, abs=TOL)  # the studio's Dynamics panel
    assert f"χ {chi:.6g}" in panel_text  # … as it shows it
    assert float(drawn["chi"]) == pytest.approx(chi, abs=TOL)  # the HTML report
    feet = engine.errors()
    _same(_feet_of_json(cli), feet, "simulate")
    _same(summary["before"]["errors"], feet, "enhance summary")
    _same(_feet_of_json(summary["before"]), feet, "enhance summary poses")
    _same(shown.measurement.errors(), feet, "studio")
    report_feet = {
        side: {key: float(drawn[f"{side}.{key}"]) for key in ("position_m", "yaw_deg", "dx")}
        for side in ("left", "right")
    }
    for side, errors in report_feet.items():
        for key, value in errors.items():
            assert value == pytest.approx(feet[side][key], abs=TOL), ("report", side, key)
    # and the enhanced motion, measured against the drawn one, is the enhancer's final χ
    assert summary["after"]["chi"] == pytest.approx(summary["chi_final"], abs=TOL)
    assert float(enhanced["chi"]) == pytest.approx(job.result["chi_final"], abs=TOL)
