"""The Ray backend on a real local Ray cluster (`ray start --head` on 127.0.0.1): a gradient
computed there equals the local one bit for bit. Skipped, with the reason, without Ray."""

from __future__ import annotations

import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest

from engine.distributed.ray_backend import RayBackend
from engine.enhance import EnhanceSettings, enhance
from engine.enhance.local_backend import LocalBackend
from engine.jobs import JobState, JobStore
from engine.jobs.codec import motion_to_json
from tests.jobs.procs import TINY, arm_motion, start_worker, wait_for, worker_logs

ray = pytest.importorskip(
    "ray", reason="Ray is not installed (pip install '.[cluster]')", exc_type=ImportError
)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def ray_head():
    """A Ray head node of our own on loopback (its own temp dir), stopped by process group."""
    temp = Path(tempfile.mkdtemp(prefix="gsray"))
    port = _free_port()
    ray_cli = Path(sys.executable).with_name("ray")
    cmd = [str(ray_cli), "start", "--head", "--block", "--node-ip-address=127.0.0.1",
           f"--port={port}", "--num-cpus=2", "--include-dashboard=false",
           "--disable-usage-stats", f"--temp-dir={temp}"]  # fmt: skip
    log = (temp / "head.log").open("wb")
    token = temp / "auth_token"  # Ray >= 2.5x authenticates every connection with a token
    token.write_text(secrets.token_hex(32))
    os.environ["RAY_AUTH_TOKEN_PATH"] = str(token)  # for this process's ray.init too
    env = {**os.environ, "RAY_USAGE_STATS_ENABLED": "0"}
    head = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env,
                            start_new_session=True)  # fmt: skip
    address = f"127.0.0.1:{port}"
    try:
        wait_for(lambda: _reachable(port) or head.poll() is not None, 90, "the Ray head")
        if head.poll() is not None:
            pytest.fail(f"ray start failed:\n{(temp / 'head.log').read_text()}")
        yield address
    finally:
        if ray.is_initialized():
            ray.shutdown()
        # The head and every process it started (GCS, raylet, Ray workers) share its new
        # session's process group; SIGTERM would drain for 30 s, SIGKILL ends them at once.
        os.killpg(head.pid, signal.SIGKILL)
        head.wait()
        os.environ.pop("RAY_AUTH_TOKEN_PATH", None)
        shutil.rmtree(temp, ignore_errors=True)


def _reachable(port: int) -> bool:
    with socket.socket() as s:
        return s.connect_ex(("127.0.0.1", port)) == 0


class Recorded:
    """Passes batches to ``backend`` and keeps every Evaluation it returned, in order."""

    def __init__(self, backend) -> None:
        self.backend = backend
        self.evaluations: list = []

    def evaluate(self, robot, batch):
        ev = self.backend.evaluate(robot, batch)
        self.evaluations.append((len(batch.motions), batch.prefix is not None, ev))
        return ev

    def record_nominal(self, robot, motion, times, sim):
        return self.backend.record_nominal(robot, motion, times, sim)


def _one_iteration(robot, backend):
    """One LM iteration of the arm motion (keyframe 1 and both τ free: 23 FD probes)."""

    settings = EnhanceSettings(max_iter=1, free_keyframes=(1,), threads=1)
    recorded = Recorded(backend)
    result = enhance(robot, arm_motion(robot), settings, backend=recorded)
    return result, recorded.evaluations


def test_gradient_on_a_ray_cluster_equals_the_local_one_bit_for_bit(ray_head, robot):

    local, local_evals = _one_iteration(robot, LocalBackend(threads=1))
    backend = RayBackend.connect(ray_head, chunk_size=8)
    try:
        assert ray.cluster_resources()["CPU"] == 2
        remote, remote_evals = _one_iteration(robot, backend)
    finally:
        backend.close()
    gradients = [e for e in local_evals if e[0] > 8 and e[1]]  # the FD probes, prefix starts
    assert gradients and gradients[0][0] == 23  # 21 angles + 2 intervals, in 3 chunks
    assert [e[:2] for e in remote_evals] == [e[:2] for e in local_evals]
    for (_, _, a), (_, _, b) in zip(local_evals, remote_evals, strict=True):
        assert np.array_equal(a.chi, b.chi) and np.array_equal(a.fell, b.fell)
        assert np.array_equal(a.residuals, b.residuals) and np.array_equal(a.steps, b.steps)
    norms = [[t.grad_norm for t in r.trace] for r in (local, remote)]  # NaN at iteration 0
    assert np.array_equal(norms[0], norms[1], equal_nan=True) and np.isfinite(norms[0][-1])
    assert np.array_equal(remote.motion.theta, local.motion.theta)
    assert remote.chi_final == local.chi_final < local.chi_initial


def test_worker_with_the_ray_backend_runs_a_job_like_a_local_one(ray_head, robot, tmp_path):

    with JobStore.open(tmp_path) as store:
        submitted = store.submit(arm_motion(robot), TINY)
        job_id = submitted.id
    worker = start_worker(tmp_path, "--backend", "ray", "--address", ray_head, "--exit-when-idle")
    assert worker.wait(180) == 0, worker_logs(tmp_path)
    # the motion as the job keeps it: a native document (angles to 1e-10°, like a motion file)
    direct = enhance(robot, submitted.motion, EnhanceSettings.from_dict(TINY))
    with JobStore.open(tmp_path) as store:
        job = store.get(job_id)
        assert job.state == JobState.SUCCEEDED, (job.error, worker_logs(tmp_path))
        assert job.result["chi_final"] == direct.chi_final
        assert job.best_motion_json == motion_to_json(direct.motion)
