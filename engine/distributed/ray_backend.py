"""Spreading each gradient's simulations over a Ray cluster (optional: ``pip install .[cluster]``).

The batch is cut into chunks of ``chunk_size`` simulations; each chunk is one Ray task that runs
the enhancer's own local backend (MuJoCo's batched rollout, one thread) on whatever node Ray
picks, with the robot loaded and its dynamic model compiled once per Ray worker process (Ray
reuses them, so once per node and core). Every simulation is independent and deterministic, so
with the same gaitstudio and MuJoCo on every node the outcomes equal a local run bit for bit.

Start a cluster with Ray's own commands (see docs/jobs.md), then
``gaitstudio worker --backend ray --address HEAD:6379``.
"""

from __future__ import annotations

import dataclasses
import logging
from typing import Any

from engine.enhance.backend import concat_evaluations
from engine.enhance.local_backend import LocalBackend
from engine.errors import SimulationError
from engine.robot import load_robot, load_robot_spec

log = logging.getLogger(__name__)

DEFAULT_CHUNK = 24  # simulations per task: tens, so Ray's per-task overhead (~ms) stays small

_CACHE: dict[str, Any] = {}  # per Ray worker process: robot name -> (robot, LocalBackend)


def _import_ray():
    try:
        import ray  # noqa: PLC0415 - optional dependency (the cluster extra): a clear error if absent
    except ImportError as e:
        raise SimulationError(
            "the Ray backend needs Ray: pip install '.[cluster]' (on every node)"
        ) from e
    return ray


def evaluate_chunk(robot_name: str | dict, template: Any, motions: tuple) -> Any:
    """Evaluate one chunk with this process's cached robot and local backend (on a Ray node).

    ``template`` is the batch without its motions (reference, weights, settings, prefix): put in
    the object store once per batch and shared by every chunk's task. ``robot_name``: a variant
    name, or a ``Robot.robot_spec()`` dict for a model with an overlay or --set values.
    """

    key = robot_name if isinstance(robot_name, str) else str(robot_name.get("model_id"))
    cached = _CACHE.get(key)
    if cached is None:
        robot = (load_robot(robot_name) if isinstance(robot_name, str)
                 else load_robot_spec(robot_name))  # fmt: skip
        cached = _CACHE[key] = (robot, LocalBackend(threads=1))
    robot, local = cached  # the backend caches the compiled dynamic model per settings
    return local.evaluate(robot, dataclasses.replace(template, motions=tuple(motions)))


class RayBackend:
    """A simulation backend (engine.enhance.backend.Backend) running batches on a Ray cluster.

    ``evaluate`` cuts the batch into chunks of ``chunk_size`` motions, one Ray task each, and
    joins the parts in order; ``record_nominal`` (one simulation per iteration, whose saved
    states stay with the enhancer) runs on this machine.
    """

    def __init__(self, ray_module: Any, chunk_size: int = DEFAULT_CHUNK) -> None:
        if chunk_size < 1:
            raise SimulationError(f"chunk_size must be at least 1, got {chunk_size}")

        self._ray = ray_module
        self.chunk_size = int(chunk_size)
        self._task = ray_module.remote(num_cpus=1)(evaluate_chunk)
        self._local = LocalBackend()

    @classmethod
    def connect(cls, address: str | None = None, chunk_size: int = DEFAULT_CHUNK) -> RayBackend:
        """Join the Ray cluster at ``address`` (None: $RAY_ADDRESS or a running local one)."""
        ray = _import_ray()
        if not ray.is_initialized():
            try:
                ray.init(address=address or "auto", log_to_driver=False)
            except (ConnectionError, RuntimeError) as e:
                raise SimulationError(
                    f"no Ray cluster at {address or 'auto'}: start one with `ray start --head` "
                    f"and give this machine its auth token ({e})"
                ) from e
        nodes = [n for n in ray.nodes() if n.get("Alive")]
        cpus = ray.cluster_resources().get("CPU", 0)
        log.info("ray backend: %d node(s), %.0f CPU(s), %d sims/task", len(nodes), cpus, chunk_size)
        return cls(ray, chunk_size)

    def evaluate(self, robot: Any, batch: Any) -> Any:
        """χ, falls and residuals of each motion of ``batch``, in order, computed on the cluster."""

        name = getattr(getattr(robot, "entry", None), "name", None) or robot.name
        if getattr(robot, "model_id", name) != name:  # an overlay or --set values: send the spec
            name = robot.robot_spec()
        template = self._ray.put(dataclasses.replace(batch, motions=()))
        n = self.chunk_size
        motions = tuple(batch.motions)
        refs = [
            self._task.remote(name, template, motions[i : i + n]) for i in range(0, len(motions), n)
        ]
        return concat_evaluations(self._ray.get(refs))

    def record_nominal(self, robot: Any, motion: Any, times: Any, sim: Any) -> Any:
        """Simulate ``motion`` once here, keeping its states (see Backend.record_nominal)."""
        return self._local.record_nominal(robot, motion, times, sim)

    def close(self) -> None:
        """Leave the cluster (the cluster itself keeps running)."""
        if self._ray.is_initialized():
            self._ray.shutdown()
