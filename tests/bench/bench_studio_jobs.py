"""GUI responsiveness while two enhancer jobs run (goal: a slider edit round trip < 100 ms).

Two measures of a slider edit round trip, each in two conditions:

- browser: in a real Chromium with two tabs on one studio, a value typed into a joint slider's
  number box in tab A, timed until tab B's box shows it (A → websocket → callback → Session edit
  → redraw → websocket → B), ``N_EDITS`` edits. On a machine with software WebGL and more
  runnable processes than cores this is dominated by Chromium's own scheduling (the load
  average is reported);
- server: the slider's command (``Session.set_joint``) until the redraw loop has sent the new
  state (``Studio.wait_drawn``), ``N_SERVER`` edits: what the studio process itself adds.

Conditions:

- baseline: no jobs running;
- loaded: two jobs running at once in two real `gaitstudio worker` processes (the demo step,
  keyframe 1 and every τ free, no early stop), i.e. both cores busy with MuJoCo rollouts.

The ratio loaded / baseline (medians) is reported with the medians and 95th percentiles [ms].
"""

from __future__ import annotations

import json
import logging
import os
import re
import tempfile
import time
from pathlib import Path

import numpy as np
from playwright.sync_api import sync_playwright

from engine.jobs import JobState
from studio.app import start_studio
from tests.jobs.procs import kill_started, start_worker
from tests.studio.test_browser import CHROMIUM_ARGS

log = logging.getLogger(__name__)

N_EDITS = 15
N_SERVER = 100
JOINT = "left_knee"  # [deg] -95…0; its folder is open by default
LOAD = {"max_iter": 500, "time_limit": 300.0, "free_keyframes": [1], "gtol": 0.0, "ftol": 0.0}
CHROMIUM = Path("/usr/bin/chromium")
AWAKE = [  # tab B is a background tab: without these its timers run at 1 Hz
    "--disable-background-timer-throttling",
    "--disable-renderer-backgrounding",
    "--disable-backgrounding-occluded-windows",
]


def main(results_dir: Path) -> None:
    """Measure both conditions and write results/bench_studio_jobs.{md,json}."""

    data = Path(tempfile.mkdtemp(prefix="gs-bench-jobs-"))
    studio = start_studio(port=0, demo=True, data_dir=data)
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS + AWAKE)
            a, b = (_open(browser, studio) for _ in range(2))
            studio.session.select(1)
            _box(a, JOINT).wait_for(state="visible", timeout=30_000)
            base, base_srv = _round_trips(a, b, 10.0), _server_edits(studio)
            jobs = [studio.jobs.submit(studio.session.motion, LOAD) for _ in range(2)]
            for _ in range(2):
                start_worker(data)
            store = studio.jobs.store
            deadline = time.monotonic() + 120
            while not all(store.get(j.id).state == JobState.RUNNING for j in jobs):
                if time.monotonic() > deadline:
                    raise RuntimeError("the two jobs did not start")
                time.sleep(0.2)
            loaded, loaded_srv = _round_trips(a, b, 20.0), _server_edits(studio)
            still = [str(store.get(j.id).state) for j in jobs]
            for j in jobs:
                store.cancel(j.id)
            browser.close()
    finally:
        studio.stop()
        kill_started()
    res = {
        "baseline_ms_median": float(np.median(base) * 1e3),
        "baseline_ms_p95": float(np.percentile(base, 95) * 1e3),
        "two_jobs_ms_median": float(np.median(loaded) * 1e3),
        "two_jobs_ms_p95": float(np.percentile(loaded, 95) * 1e3),
        "two_jobs_over_baseline": float(np.median(loaded) / np.median(base)),
        "server_baseline_ms_median": float(np.median(base_srv) * 1e3),
        "server_two_jobs_ms_median": float(np.median(loaded_srv) * 1e3),
        "server_two_jobs_ms_p95": float(np.percentile(loaded_srv, 95) * 1e3),
        "server_two_jobs_over_baseline": float(np.median(loaded_srv) / np.median(base_srv)),
        "load_average_1min": os.getloadavg()[0],
        "cpus": os.cpu_count(),
        "goal_ms": 100.0,
    }
    lines = ["| measure | value |", "|---|---|"] + [f"| {k} | {v:.3g} |" for k, v in res.items()]
    lines.append(f"| jobs' state at the end of the loaded edits | {', '.join(still)} |")
    text = "\n".join(lines)
    print(text)
    (results_dir / "bench_studio_jobs.md").write_text(__doc__ + "\n" + text + "\n")
    (results_dir / "bench_studio_jobs.json").write_text(json.dumps({**res, "states": still}))


def _open(browser, studio):
    page = browser.new_page(viewport={"width": 1400, "height": 1000})
    page.goto(studio.url)
    page.get_by_text("Keyframes").first.wait_for(timeout=60_000)
    return page


def _box(page, label: str):
    lab = page.locator("label").filter(has_text=re.compile(f"^{re.escape(label)}$")).first
    return lab.locator("xpath=../../..").locator("input:not([type=hidden])").first


def _round_trips(a, b, offset_deg: float) -> np.ndarray:
    """Seconds from typing a value into tab A's box (sent as it is typed) until tab B shows it."""
    box_a = _box(a, JOINT)
    box_b_id = _box(b, JOINT).get_attribute("id")
    out = []
    for i in range(N_EDITS):
        value = f"{-(offset_deg + 0.5 * (i % 20)):g}"
        t = time.perf_counter()
        box_a.fill(value)
        b.wait_for_function(
            "([id, v]) => { const e = document.getElementById(id);"
            " return e && parseFloat(e.value) === parseFloat(v); }",
            arg=[box_b_id, value],
            polling=2,
            timeout=30_000,
        )
        out.append(time.perf_counter() - t)
        box_a.press("Enter")
    return np.array(out)


def _server_edits(studio) -> np.ndarray:
    """Seconds from a slider's command (``Session.set_joint``, as its callback calls it) until
    the redraw loop has sent the new state (``Studio.wait_drawn``), ``N_SERVER`` times."""
    s = studio.session
    out = []
    for i in range(N_SERVER):
        t = time.perf_counter()
        s.set_joint("left_elbow", 0.01 * (i % 50))
        studio.wait_drawn(s.version)
        out.append(time.perf_counter() - t)
    return np.array(out)
