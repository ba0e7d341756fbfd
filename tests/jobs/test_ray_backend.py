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

from tests.jobs.procs import arm_motion, wait_for

ray = pytest.importorskip("ray", reason="Ray is not installed (pip install '.[cluster]')")
pytest.importorskip("engine.enhance.local", reason="the enhancer's local backend is not merged")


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


def _gradient(robot, motion, settings, backend):
    from engine.enhance.driver import make_weights
    from engine.enhance.evaluate import Budget
    from engine.enhance.gradient import fd_gradient
    from engine.enhance.problem import SimulationEvaluator
    from engine.enhance.space import build_space

    space = build_space(motion, robot.joints.lower, robot.joints.upper, settings)
    evaluate = SimulationEvaluator(robot, space, backend, make_weights(robot, settings))
    nominal = evaluate(np.zeros((1, space.n)))[0]  # keeps its states: probes start from them
    return nominal, fd_gradient(evaluate, space, nominal, Budget(None))


def test_gradient_on_a_ray_cluster_equals_the_local_one_bit_for_bit(ray_head, robot):
    from engine.enhance.local import LocalBackend

    from engine.distributed.ray_backend import RayBackend
    from engine.enhance import EnhanceSettings

    motion = arm_motion(robot)
    settings = EnhanceSettings(free_keyframes=(1,), threads=1)  # 21 angles + 2 τ: 23 probes
    local_nominal, local = _gradient(robot, motion, settings, LocalBackend(threads=1))
    backend = RayBackend.connect(ray_head, chunk_size=8)
    try:
        assert len(ray.nodes()) == 1 and ray.cluster_resources()["CPU"] == 2
        remote_nominal, remote = _gradient(robot, motion, settings, backend)
    finally:
        backend.close()
    assert remote_nominal.chi == local_nominal.chi
    assert np.array_equal(remote.grad, local.grad)
    assert np.array_equal(remote.jac, local.jac)
    assert np.any(local.grad != 0.0)
