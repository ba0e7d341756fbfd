"""Spreading each gradient's simulations over a Ray cluster (optional: ``pip install .[cluster]``).

The batch is cut into chunks of ``chunk_size`` simulations; each chunk is one Ray task that runs
the enhancer's own local backend (MuJoCo's batched rollout) on whatever node Ray picks, with the
robot loaded and its model compiled once per Ray worker process (Ray reuses them, so once per
node and core). Every simulation is independent and deterministic, so with the same gaitstudio
and MuJoCo installed on every node the outcomes equal a local run bit for bit.

Start a cluster with Ray's own commands (see docs/jobs.md), then
``gaitstudio worker --backend ray --address HEAD:6379``.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from typing import Any

from engine.errors import SimulationError

log = logging.getLogger(__name__)

DEFAULT_CHUNK = 24  # simulations per task: tens, so Ray's per-task overhead (~ms) stays small

_ROBOTS: dict[str, Any] = {}  # per Ray worker process: robot name -> loaded robot


def _import_ray():
    try:
        import ray
    except ImportError as e:
        raise SimulationError(
            "the Ray backend needs Ray: pip install '.[cluster]' (on every node)"
        ) from e
    return ray


def simulate_chunk(robot_name: str, requests: Sequence[Any], weights: Any) -> list[Any]:
    """Simulate one chunk locally with the robot cached in this process (runs on a Ray node)."""
    from engine.enhance.local import LocalBackend
    from engine.robot import load_robot

    robot = _ROBOTS.get(robot_name)
    if robot is None:
        robot = _ROBOTS[robot_name] = load_robot(robot_name)
    return LocalBackend(threads=1).simulate(robot, list(requests), weights)


class RayBackend:
    """A simulation backend (engine.enhance.backend.Backend) running batches on a Ray cluster."""

    def __init__(self, ray_module: Any, chunk_size: int = DEFAULT_CHUNK) -> None:
        if chunk_size < 1:
            raise SimulationError(f"chunk_size must be at least 1, got {chunk_size}")
        self._ray = ray_module
        self.chunk_size = int(chunk_size)
        self._task = ray_module.remote(num_cpus=1)(simulate_chunk)

    @classmethod
    def connect(cls, address: str | None = None, chunk_size: int = DEFAULT_CHUNK) -> RayBackend:
        """Join the Ray cluster at ``address`` (None: $RAY_ADDRESS or a running local one)."""
        ray = _import_ray()
        if not ray.is_initialized():
            try:
                ray.init(address=address or "auto", log_to_driver=False)
            except ConnectionError as e:
                raise SimulationError(
                    f"no Ray cluster at {address or 'auto'}: start one with `ray start --head` "
                    f"({e})"
                ) from e
        nodes = [n for n in ray.nodes() if n.get("Alive")]
        cpus = ray.cluster_resources().get("CPU", 0)
        log.info("ray backend: %d node(s), %.0f CPU(s), %d sims/task", len(nodes), cpus, chunk_size)
        return cls(ray, chunk_size)

    def simulate(self, robot: Any, requests: Sequence[Any], weights: Any) -> list[Any]:
        """One outcome per request, in order, computed in chunks on the cluster's nodes."""
        requests = list(requests)
        if not requests:
            return []
        entry = getattr(robot, "entry", None)
        name = getattr(entry, "name", None) or robot.name
        weights_ref = self._ray.put(weights)
        n = self.chunk_size
        refs = [
            self._task.remote(name, requests[i : i + n], weights_ref)
            for i in range(0, len(requests), n)
        ]
        out: list[Any] = []
        for chunk in self._ray.get(refs):
            out.extend(chunk)
        return out

    def close(self) -> None:
        """Leave the cluster (the cluster itself keeps running)."""
        if self._ray.is_initialized():
            self._ray.shutdown()
