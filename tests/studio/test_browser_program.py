"""The board program in the studio, end-to-end in a real Chromium (issue #12's Studio must-show).

A job is launched from the browser on the paper's 3 cm step (9 drawn keyframes) and run by a
real `gaitstudio worker` process on a real job store (a tiny budget: 2 iterations, two joints of
one keyframe); *Accept* attaches its result as the board program. Then the keyframe list still
has the 9 drawn keyframes, the program is shown and fresh, *Simulate* reports the program, and the
studio's χ equals what the real `gaitstudio simulate --json` prints for the saved file (and the
autosave is the same file); an edit of a keyframe shows the program STALE.

The machine may be heavily loaded: waits are generous, no result depends on timing.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from engine.enhance.program import playing
from engine.jobs import JobState
from studio.app import autosave_file, start_studio
from studio.panels.dynamics import DynamicsPanel
from studio.panels.enhance import EnhancePanel
from studio.panels.program import ProgramPanel
from tests.jobs.procs import kill_started, start_worker
from tests.studio.test_browser import (
    CHROMIUM,
    LIGHTING,
    LOAD_MS,
    chromium_context,
    click,
    open_page,
    reveal,
    select_keyframe,
    set_slider,
    wait_until,
)
from tests.studio.test_browser_jobs import fill, launch, open_folder, shot, status_text

pytestmark = [
    pytest.mark.browser,
    pytest.mark.skipif(not CHROMIUM.exists(), reason="/usr/bin/chromium missing (`make browser`)"),
]

ROOT = Path(__file__).resolve().parents[2]
# two hip joints of keyframe 4, τ fixed: a few simulations per iteration of the 4.3 s step
JOB_FORM = {"Max iterations": "2", "Free keyframes": "4", "Free intervals": "none"}
FREE_JOINTS = "left_hip_pitch, right_hip_pitch"


@pytest.fixture(scope="module")
def data_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("data")


@pytest.fixture(scope="module")
def studio(data_dir):

    st = start_studio(port=0, demo=True, data_dir=data_dir, lighting=LIGHTING)
    yield st
    st.stop()
    kill_started()


@pytest.fixture(scope="module")
def worker(data_dir, studio):
    procs = [start_worker(data_dir)]
    yield procs
    kill_started()


@pytest.fixture(scope="module")
def context(tmp_path_factory):
    yield from chromium_context(tmp_path_factory, height=1400)


@pytest.fixture(scope="module")
def page(context, studio):
    return open_page(context, studio, lambda pg: pg.get_by_text("Dynamics").first)


def keyframe_options(page) -> int:
    """How many keyframes the browser's keyframe list offers (the dropdown opened and closed)."""
    page.locator("label", has_text=re.compile("^Keyframe$")).click()
    options = page.get_by_role("option", name=re.compile(r"^#\d+ "))
    options.first.wait_for()
    n = options.count()
    page.keyboard.press("Escape")
    return n


def cli_simulate(path: Path) -> dict:
    """`gaitstudio simulate PATH --json`, the real CLI in a subprocess."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    out = subprocess.run(
        [sys.executable, "-m", "app", "simulate", str(path), "--json"],
        capture_output=True, text=True, env=env, cwd=ROOT, timeout=600, check=False,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def test_job_accept_program_simulate_matches_cli_then_edit_stales(
    page, studio, worker, data_dir, tmp_path
):
    s = studio.session
    drawn = s.motion
    assert drawn.n_phases + 1 == 9 and s.document.program is None
    # launch a tiny job from the browser; the worker process runs it
    open_folder(page, "Enhance", "Max iterations")
    fill(page, "Free joints", FREE_JOINTS)
    enhance = studio.sidebar[EnhancePanel]
    wait_until(lambda: enhance.joints.value == FREE_JOINTS, timeout_s=60, what="free joints")
    # one part per drawn phase (the default is automatic, 4 here): a lean job, 9 program keyframes
    job_id = launch(page, studio, {**JOB_FORM, "Parts per interval": "1"})
    store = studio.jobs.store
    wait_until(lambda: store.get(job_id).state.terminal, timeout_s=600, what="the job's end")
    job = store.get(job_id)
    assert job.state == JobState.SUCCEEDED, job.error
    wait_until(
        lambda: f"job {job_id} succeeded" in status_text(page), timeout_s=60, what="succeeded"
    )

    # accept: the program is attached, the drawn keyframes stay
    open_folder(page, "Compare & accept", "Overlay enhanced")
    click(page, "Accept")
    wait_until(lambda: s.document.program is not None, timeout_s=60, what="the accepted program")
    program = s.document.program
    assert s.motion is drawn  # the drawn keyframes are not changed
    np.testing.assert_array_equal(program.motion.theta, job.best_motion.theta)
    assert program.chi == pytest.approx(job.best_chi, rel=1e-12)
    assert s.program_status().fresh
    program_line = page.get_by_text(re.compile(r"^Program: ")).first  # in the Export tab
    reveal(page, program_line)
    page.get_by_text(re.compile(r"Program: 9 keyframes for hth-csv")).first.wait_for()
    wait_until(lambda: "fresh" in studio.sidebar[ProgramPanel].program.content, what="fresh")
    # export-aware (the Enhance form's default, as the CLI's)
    aware = r"Program: 9 keyframes for hth-csv \(rcb1 profile, as the board plays it\).*fresh"
    assert re.search(aware, status_text(page))
    assert keyframe_options(page) == 9  # the keyframe list: the 9 drawn keyframes

    # simulate: the program is what is simulated, and the browser says so
    dyn = studio.sidebar[DynamicsPanel]
    click(page, "Simulate")
    page.get_by_text(re.compile("simulated: program")).first.wait_for()
    wait_until(lambda: dyn.preview.result is not None, what="the simulation")
    r = dyn.preview.result
    assert r.simulated == "program" and r.drawn is drawn
    # the program as its board plays it (export-aware), as `gaitstudio simulate` plays it
    np.testing.assert_array_equal(r.motion.theta, playing(studio.robot, s.document).motion.theta)
    wait_until(lambda: f"χ {r.chi:.6g}" in status_text(page), timeout_s=60, what="χ shown")

    # save from the browser; the real CLI simulates the saved file: the same χ, the program
    page.get_by_role("button", name="Save", exact=True).scroll_into_view_if_needed()
    with page.expect_download(timeout=LOAD_MS) as download:
        click(page, "Save")
    saved = tmp_path / "saved.json"
    saved.write_bytes(Path(download.value.path()).read_bytes())
    assert json.loads(saved.read_text())["program"]["parts"] == program.parts
    cli = cli_simulate(saved)
    assert cli["simulated"] == "program" and cli["stale"] is False
    assert cli["chi"] == pytest.approx(r.chi, rel=1e-9, abs=1e-12)
    s.flush_autosave()
    autosave = autosave_file(data_dir, studio.robot.name)
    wait_until(autosave.is_file, what="the autosave")
    assert autosave.read_bytes() == saved.read_bytes()  # the autosave is the same document
    page.get_by_text(re.compile("simulated: program")).first.scroll_into_view_if_needed()
    shot(page, "studio-program-fresh.png")

    # edit a drawn keyframe: the program shows STALE (and why), Simulate falls back to drawn
    select_keyframe(page, 3)
    wait_until(lambda: s.selected == 3, timeout_s=60, what="keyframe 3")
    set_slider(page, "left_knee", -40)
    wait_until(lambda: s.motion is not drawn, timeout_s=60, what="the edit")
    assert s.document.program is program and s.program_status().stale
    reveal(page, program_line)
    page.get_by_text(re.compile(r"STALE — the drawn motion was edited")).first.wait_for()
    click(page, "Simulate")
    page.get_by_text(re.compile("simulated: drawn")).first.wait_for()
    assert "the program is STALE" in status_text(page)
    page.get_by_text(re.compile("simulated: drawn")).first.scroll_into_view_if_needed()
    shot(page, "studio-program-stale.png")
