"""The studio's physics panels end-to-end in a real Chromium: dynamics preview, enhancer jobs run
by real `gaitstudio worker` processes on a real job store, live χ, reload, cancel, accept, export,
report, and a worker SIGKILLed under a browser-launched job.

The motion is short (2 phases, 0.5 s: both arms swung out and back) and the enhancer budgets tiny
(6–8 iterations of ~1 s), so the whole file runs in a minute or two.
"""

from __future__ import annotations

import re
import signal
import time
from pathlib import Path

import numpy as np
import pytest

from engine.enhance.program import playing
from engine.formats.khr1 import quantise_motion
from engine.formats.khr1.exchange import import_motion
from engine.jobs import JobState
from engine.measure import measure_model, measure_motion
from engine.robot import load_robot
from studio.app import start_studio
from studio.panels.compare import ComparePanel
from studio.panels.dynamics import DynamicsPanel
from studio.panels.enhance import EnhancePanel
from studio.panels.jobs import JobsPanel
from tests.jobs.procs import arm_motion, kill_started, start_worker
from tests.studio.test_browser import (
    ARTIFACTS,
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

pytestmark = [
    pytest.mark.browser,
    pytest.mark.skipif(not CHROMIUM.exists(), reason="/usr/bin/chromium missing (`make browser`)"),
]

# keyframes 1-2 and both τ free: 44 simulations (~1 s) per iteration, so a job is caught running
# one part per phase (the default is automatic): lean jobs, and Compare's table per keyframe
JOB_FORM = {"Max iterations": "8", "Free keyframes": "1-2", "Free intervals": ""}
JOB_FORM["Parts per interval"] = "1"


@pytest.fixture(scope="module")
def data_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("data")


@pytest.fixture(scope="module")
def studio(data_dir):

    robot = load_robot("khr1-21")
    st = start_studio(port=0, motion=arm_motion(robot), data_dir=data_dir, lighting=LIGHTING)
    yield st
    st.stop()
    kill_started()


@pytest.fixture(scope="module")
def worker(data_dir, studio):
    """One real worker process (fast heartbeats: a dead one is noticed within ~2 s)."""
    procs = [start_worker(data_dir)]
    yield procs
    kill_started()


@pytest.fixture(scope="module")
def context(tmp_path_factory):
    yield from chromium_context(tmp_path_factory, height=1100)


def _wait_loaded(page) -> None:
    page.get_by_text("Dynamics").first.wait_for(timeout=LOAD_MS)
    page.get_by_role("button", name="Undo", exact=True).wait_for(timeout=LOAD_MS)  # always shown


@pytest.fixture(scope="module")
def page(context, studio):
    return open_page(context, studio, lambda pg: pg.get_by_text("Dynamics").first)


def field(page, label: str):
    """The input of the GUI control labelled ``label`` (in the label's row)."""
    lab = page.locator("label").filter(has_text=re.compile(f"^{re.escape(label)}$")).first
    reveal(page, lab)
    return lab.locator("xpath=../../..").locator("input:not([type=hidden])").first


def open_folder(page, title: str, probe: str) -> None:
    """Expand a collapsed GUI folder (its title is clicked) until ``probe`` shows."""
    probe_loc = page.locator("label").filter(has_text=re.compile(f"^{re.escape(probe)}$")).first
    reveal(page, page.get_by_text(title, exact=True).first)  # its tab
    if not probe_loc.is_visible():
        page.get_by_text(title, exact=True).first.click()
        probe_loc.wait_for(state="visible", timeout=30_000)  # a loaded 2-core machine


def fill(page, label: str, value: str) -> None:
    box = field(page, label)
    box.fill(value)
    box.press("Enter")


def launch(page, studio, form: dict[str, str]) -> int:
    """Fill the Enhance form in the browser, click *Launch job*; the new job's id."""
    open_folder(page, "Enhance", "Max iterations")
    for label, value in form.items():
        fill(page, label, value)
    enhance = studio.sidebar[EnhancePanel]
    wait_until(
        lambda: all(_same(getattr(enhance, a).value, v) for a, v in _attrs(form).items()),
        what="the form values to reach the server",
    )
    before = set(studio.jobs.ids())
    click(page, "Launch job")
    wait_until(lambda: set(studio.jobs.ids()) - before, what="a queued job")
    (job_id,) = set(studio.jobs.ids()) - before
    wait_until(lambda: studio.sidebar[JobsPanel].selected == job_id, what="the new job shown")
    return job_id


def _attrs(form: dict[str, str]) -> dict[str, str]:
    names = {"Max iterations": "max_iter", "Free keyframes": "free_keyframes"}
    names |= {"Free intervals": "free_intervals", "Stop below rel. gain": "ftol"}
    names |= {"Parts per interval": "subdivide"}
    return {names[label]: value for label, value in form.items()}


def _same(server_value, typed: str) -> bool:
    if isinstance(server_value, str):
        return server_value == typed
    return abs(float(server_value) - float(typed)) < 1e-12


def status_text(page) -> str:
    return page.locator("body").inner_text()


def chi_points(page) -> int:
    """How many χ points the shown job's status has (iterations 0…n: n + 1)."""
    m = re.search(r"iteration (\d+)/\d+ · χ", status_text(page))
    return int(m.group(1)) + 1 if m else -1


def store_chis(studio, job_id: int) -> list[float]:
    return [h.chi for h in studio.jobs.store.history(job_id)]


def plot_chis(studio) -> list[float]:
    return studio.sidebar[JobsPanel].plot_values()[1]


def shot(page, name: str) -> None:
    ARTIFACTS.mkdir(exist_ok=True)
    time.sleep(0.4)  # let the browser render the last frame
    page.screenshot(path=str(ARTIFACTS / name))
    assert (ARTIFACTS / name).stat().st_size > 10_000


def test_dynamics_preview_ghost_moves(page, studio):
    dyn = studio.sidebar[DynamicsPanel]
    click(page, "Simulate")
    wait_until(lambda: dyn.preview.result is not None and not dyn.preview.busy, timeout_s=120,
               what="the simulation's result")  # fmt: skip
    r = dyn.preview.result
    assert r is not None and r.motion is studio.session.motion and not r.fell

    again = measure_motion(measure_model(studio.robot), studio.session.motion)
    np.testing.assert_allclose(r.Ts_dyn, again.Ts_dyn, atol=1e-12)  # the engine's simulation
    assert r.chi == again.chi
    # and the page shows it (not the legend's "simulated in MuJoCo")
    page.get_by_text(f"χ {again.chi:.6g}").first.wait_for(timeout=30_000)
    page.get_by_text(f"simulated in {r.wall_s:.2f} s").first.wait_for(timeout=30_000)
    click(page, "Play")
    seen = []
    deadline = time.monotonic() + 5.0
    while time.monotonic() < deadline and len(seen) < 6:
        t = studio.playback.time_s()
        if t is not None:
            seen.append((t, dyn.ghost_position().copy()))
        time.sleep(0.1)
    shot(page, "studio-dynamics.png")
    click(page, "Pause")
    assert len({round(t, 3) for t, _ in seen}) >= 3
    # the ghost is drawn at the playhead: each drawn position is one of the simulated ones
    trunk = r.Ts_dyn[:, 0, :3, 3]
    for _, p in seen:
        assert np.min(np.linalg.norm(trunk - p, axis=1)) < 1e-6
    spread = np.ptp(np.array([p for _, p in seen]), axis=0).max()
    assert spread > 1e-4, "the ghost did not move"
    assert "Error at t" in status_text(page)


def test_auto_resimulate_follows_an_edit(page, studio):
    s, dyn = studio.session, studio.sidebar[DynamicsPanel]
    field(page, "Auto re-simulate").check()
    wait_until(lambda: dyn.auto.value, what="auto on")
    select_keyframe(page, 1)
    wait_until(lambda: s.selected == 1, what="keyframe 1")
    before = s.motion
    set_slider(page, "left_shoulder_roll", 40)
    wait_until(lambda: s.motion is not before, what="the edit")
    wait_until(lambda: dyn.preview.result.motion is s.motion, timeout_s=30, what="re-simulation")
    field(page, "Auto re-simulate").uncheck()
    wait_until(lambda: not dyn.auto.value, what="auto off")
    s.end_gesture()
    while s.motion is not before:  # back to the test motion for the jobs below
        version = s.version
        click(page, "Undo")
        wait_until(lambda v=version: s.version > v, what="undo")


def test_launched_job_streams_chi_and_reload_shows_full_history(page, studio, worker, context):
    job_id = launch(page, studio, {**JOB_FORM, "Stop below rel. gain": "0"})
    jobs = studio.jobs
    wait_until(lambda: chi_points(page) >= 3, timeout_s=90, what="three χ points in the browser")
    assert jobs.store.get(job_id).state == JobState.RUNNING  # seen while it runs
    n_running = chi_points(page)
    # reload mid-job: the new page shows the full history so far
    page.reload()
    _wait_loaded(page)
    open_folder(page, "Jobs", "Job")
    wait_until(lambda: chi_points(page) >= n_running, what="the history after the reload")
    assert page.locator(".uplot").first.is_visible()  # the χ plot, made before the reload
    page.get_by_text("χ per iteration (log)").first.scroll_into_view_if_needed()
    shot(page, "studio-jobs-running.png")
    wait_until(lambda: jobs.store.get(job_id).state.terminal, timeout_s=90, what="the job's end")
    job = jobs.store.get(job_id)
    assert job.state == JobState.SUCCEEDED, job.error
    wait_until(lambda: plot_chis(studio) == store_chis(studio, job_id), what="plot = store")
    assert len(store_chis(studio, job_id)) >= 3
    wait_until(lambda: chi_points(page) == len(store_chis(studio, job_id)), what="final count")
    assert f"job {job_id} succeeded" in status_text(page)


def test_cancel_a_second_job(page, studio, worker):
    first = studio.sidebar[JobsPanel].selected
    job_id = launch(page, studio, {**JOB_FORM, "Max iterations": "60"})
    store = studio.jobs.store
    wait_until(lambda: len(store.history(job_id)) >= 1, timeout_s=90, what="the job running")
    assert studio.sidebar[JobsPanel].selected == job_id
    click(page, "Cancel job")
    # the click reaches the server (the request is stored), then the worker stops at its next
    # batch; a loaded 2-core machine can take long for either, the assertions say which failed
    wait_until(
        lambda: (j := store.get(job_id)).cancel_requested or j.state.terminal,
        timeout_s=120,
        what="the cancel request stored",
    )
    job = store.get(job_id)
    assert job.cancel_requested, (
        f"job {job_id} {job.state} without a cancel request; shown: "
        f"{studio.sidebar[JobsPanel].selected}, refused: {'Not cancelled' in status_text(page)}"
    )
    wait_until(lambda: store.get(job_id).state.terminal, timeout_s=180, what="the job's end")
    job = store.get(job_id)
    assert job.state == JobState.CANCELLED, (job.state, job.error, len(store.history(job_id)))
    wait_until(lambda: f"job {job_id} cancelled" in status_text(page), what="cancelled shown")
    assert len(store.history(job_id)) < 60
    # show the finished first job again, from the browser's list
    page.locator("label", has_text=re.compile("^Job$")).click()
    page.get_by_role("option", name=re.compile(rf"^#{first} ")).click()
    wait_until(lambda: studio.sidebar[JobsPanel].selected == first, what="the first job shown")


def test_accept_then_export_hth_csv_matches(page, studio, tmp_path):

    s = studio.session
    job = studio.jobs.store.get(studio.sidebar[JobsPanel].selected)
    original = s.motion
    open_folder(page, "Compare & accept", "Overlay enhanced")
    page.get_by_text(re.compile(r"τ before → after")).first.wait_for(timeout=10_000)
    field(page, "Overlay enhanced").check()
    wait_until(lambda: studio.sidebar[ComparePanel].overlay_shown, what="the overlay drawn")
    click(page, "Simulate enhanced")
    page.get_by_text(re.compile("enhanced, simulated: ")).first.wait_for(timeout=60_000)
    sim = studio.sidebar[ComparePanel].preview.result
    # the program is simulated as `gaitstudio simulate` plays it (export-aware: as the board does)
    play = playing(studio.robot, studio.sidebar[ComparePanel].candidate_document()[1])
    assert sim.simulated == play.simulated == "program"
    np.testing.assert_array_equal(sim.motion.theta, play.motion.theta)
    field(page, "Overlay enhanced, simulated").check()
    wait_until(lambda: studio.sidebar[ComparePanel].sim_overlay_shown, what="the simulated overlay")
    shot(page, "studio-compare.png")
    click(page, "Accept")  # attaches the result as the board program; the drawing stays
    wait_until(lambda: s.document.program is not None, what="the accepted program")
    assert s.motion is original
    program = s.document.program.motion
    np.testing.assert_array_equal(program.theta, job.best_motion.theta)
    np.testing.assert_array_equal(program.tau, job.best_motion.tau)
    assert not np.array_equal(program.theta, original.theta)
    assert s.program_status().fresh
    accepted = s.document
    open_folder(page, "Export", "Format")
    page.get_by_text(re.compile(r"exporting the program motion")).first.wait_for(timeout=30_000)
    page.get_by_text(re.compile(r"duration designed")).first.wait_for(timeout=30_000)
    with page.expect_download() as download:
        click(page, "Download export")
    path = tmp_path / "accepted.csv"
    path.write_bytes(Path(download.value.path()).read_bytes())
    back = import_motion(path, studio.robot, "hth-csv")
    played, report = quantise_motion(program, studio.robot, "hth-csv")  # the program is exported
    np.testing.assert_allclose(back.theta, played.theta, atol=1e-9)
    np.testing.assert_allclose(back.tau, played.tau, atol=1e-9)
    keys = list(report.playback.key_pose)  # the program's keyframes among the board's poses
    assert np.max(np.abs(back.theta[keys] - program.theta)) <= np.radians(0.5) + 1e-9
    click(page, "Undo")  # accepting was one undoable step
    wait_until(lambda: s.document.program is None and s.motion is original, what="undo")
    click(page, "Redo")
    wait_until(lambda: s.document is accepted, what="redo of the accept")


def test_report_download(page, studio):
    job_id = studio.sidebar[JobsPanel].selected
    open_folder(page, "Jobs", "Job")
    with page.expect_download(timeout=60_000) as download:
        click(page, "Download report")
    text = Path(download.value.path()).read_text(encoding="utf-8")
    assert "χ per iteration" in text and "<svg" in text and "after (enhanced)" in text
    rows = re.findall(r"<tr><td>(\d+)</td>", text)
    assert [int(r) for r in rows] == [h.iteration for h in studio.jobs.store.history(job_id)]


def test_killed_worker_job_is_requeued_then_finished(page, studio, worker, data_dir):
    s = studio.session
    if s.document.program is not None:  # a job starts from the program: this one from the drawing
        click(page, "Undo")  # (the accept of the test before)
        wait_until(lambda: s.document.program is None, what="the accept undone")
    document = s.motion
    job_id = launch(page, studio, {**JOB_FORM, "Max iterations": "6"})
    store = studio.jobs.store
    try:
        wait_until(lambda: len(store.history(job_id)) >= 2, timeout_s=90, what="the job running")
    except AssertionError:
        job = store.get(job_id)
        raise AssertionError(
            f"job {job_id} not running its 2nd iteration: {job.state}, "
            f"{job.error!r}, history {len(store.history(job_id))}"
        ) from None
    victim = worker.pop()
    victim.send_signal(signal.SIGKILL)
    victim.wait()
    worker.append(start_worker(data_dir))  # the rescuer notices the stale heartbeat
    page.get_by_text(re.compile("re-queued 1×")).first.wait_for(timeout=60_000)
    wait_until(lambda: store.get(job_id).state.terminal, timeout_s=120, what="the job's end")
    job = store.get(job_id)
    assert job.state == JobState.SUCCEEDED and job.attempts == 2, job.error
    wait_until(lambda: f"job {job_id} succeeded" in status_text(page), what="succeeded shown")
    wait_until(lambda: plot_chis(studio) == store_chis(studio, job_id), what="plot = store")
    assert s.motion is document  # the document is unharmed
    page.get_by_text("χ per iteration (log)").first.scroll_into_view_if_needed()
    shot(page, "studio-jobs-requeued.png")
