"""Studio latency and playback: gizmo event → IK → pose sent; playback frames with 30 clients.

1. 200 left-foot drags (0.5 mm steps, as a gizmo streams them) through the same path as the gizmo
   callback (``Session.pose_segment``) until the redraw loop has sent the new pose
   (``Studio.wait_drawn(panels=False)``: the scene inside ``server.atomic()``, then ``flush()``;
   while edits stream in, the panels follow at most every ``PANEL_PERIOD_S`` = 0.1 s, their
   refreshes falling on some events: the p95), server-side wall time per event. Baseline in the
   same run: a slider event (``set_joint``), the same path without IK.
2. Kinematic playback: redraw-loop frames per second over 3 s with 0 and with 30 websocket clients
   connected to the same document (each drains every message the server sends).
"""

from __future__ import annotations

import asyncio
import json
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import viser
import websockets

from studio.app import start_studio

N_DRAGS = 200
N_CLIENTS = 30
PLAY_S = 3.0


def main(results_dir: Path) -> None:
    """Run both measurements and write results/bench_studio.{md,json}."""

    studio = start_studio(port=0, demo=True, data_dir=tempfile.mkdtemp(prefix="gs-bench-"))
    try:
        drag = _drag_times(studio)
        slider = _slider_times(studio)
        fps0, _ = _playback_fps(studio, 0)
        fps30, bytes30 = _playback_fps(studio, N_CLIENTS)
    finally:
        studio.stop()
    res = {
        "drag_ms_median": float(np.median(drag) * 1e3),
        "drag_ms_p95": float(np.percentile(drag, 95) * 1e3),
        "slider_ms_median": float(np.median(slider) * 1e3),
        "drag_over_slider": float(np.median(drag) / np.median(slider)),
        "playback_fps_0_clients": fps0,
        f"playback_fps_{N_CLIENTS}_clients": fps30,
        "fps_ratio_30_over_0": fps30 / fps0 if fps0 else float("nan"),
        "bytes_per_client_per_s": bytes30,
    }
    lines = ["| measure | value |", "|---|---|"] + [f"| {k} | {v:.3g} |" for k, v in res.items()]
    text = "\n".join(lines)
    print(text)
    (results_dir / "bench_studio.md").write_text(__doc__ + "\n" + text + "\n")
    (results_dir / "bench_studio.json").write_text(json.dumps(res, indent=1))


def _drag_times(studio) -> np.ndarray:
    s = studio.session
    s.select(2)
    T0 = s.segment_pose("left_foot")
    out = []
    for i in range(N_DRAGS):
        T = T0.copy()
        T[0, 3] += 0.0005 * (i % 40)  # out 2 cm and back, like a drag
        t = time.perf_counter()
        s.pose_segment("left_foot", T, group=("bench",))
        studio.wait_drawn(s.version, panels=False)
        out.append(time.perf_counter() - t)
    s.end_gesture()
    return np.array(out)


def _slider_times(studio) -> np.ndarray:
    s = studio.session
    out = []
    for i in range(N_DRAGS):
        t = time.perf_counter()
        s.set_joint("left_elbow", 0.01 * (i % 50))
        studio.wait_drawn(s.version, panels=False)
        out.append(time.perf_counter() - t)
    return np.array(out)


def _playback_fps(studio, n_clients: int) -> tuple[float, float]:
    """Frames drawn per second while playing, and bytes each client received per second."""
    received = [0] * n_clients
    stop = threading.Event()
    ready = threading.Barrier(2)
    token = studio.server.gaitstudio_guard.access.token
    url = f"ws://127.0.0.1:{studio.server.get_port()}/?token={token}"

    async def client(i: int) -> None:

        async with websockets.connect(url, subprotocols=["viser-v" + _viser_version()]) as ws:
            while not stop.is_set():
                try:
                    msg = await asyncio.wait_for(ws.recv(), 0.2)
                except TimeoutError:
                    continue
                received[i] += len(msg)

    async def clients() -> None:
        tasks = [asyncio.create_task(client(i)) for i in range(n_clients)]
        await asyncio.sleep(1.0)  # let them connect and receive the initial scene
        ready.wait()
        await asyncio.gather(*tasks)

    thread = threading.Thread(target=lambda: asyncio.run(clients()), daemon=True)
    thread.start()
    ready.wait()
    start_bytes = sum(received)
    frames0 = studio.frames_drawn
    studio.playback.toggle()
    time.sleep(PLAY_S)
    studio.playback.toggle()
    fps = (studio.frames_drawn - frames0) / PLAY_S
    per_client = (sum(received) - start_bytes) / PLAY_S / max(n_clients, 1)
    stop.set()
    thread.join(5.0)
    return fps, per_client


def _viser_version() -> str:

    return viser.__version__
