"""`gaitstudio worker`: run queued enhancer jobs from the job store until stopped."""

from __future__ import annotations

import argparse
import logging
import signal
import sys
import threading

from app.commands import help_of
from app.commands.jobs import data_dir_parent
from app.inputs import SQLITE_INT_MAX, int_in, seconds, utf8_text
from engine.budgets import THREADS_MAX
from engine.distributed.ray_backend import RayBackend
from engine.jobs import Worker, WorkerSettings
from engine.paths import job_store_path

log = logging.getLogger(__name__)


def register(sub: argparse._SubParsersAction) -> None:
    """Add `worker` to the command line."""

    p = sub.add_parser(
        "worker",
        parents=[data_dir_parent()],
        help=help_of("worker"),
    )
    p.add_argument(
        "--concurrency", type=int_in(1, THREADS_MAX), default=1, help="jobs run at once (default 1)"
    )
    p.add_argument(
        "--heartbeat", type=seconds, help="heartbeat interval [s] ($GAITSTUDIO_HEARTBEAT)"
    )
    p.add_argument(
        "--stale-after",
        type=seconds,
        help="re-queue running jobs silent this long [s] ($GAITSTUDIO_STALE_AFTER)",
    )
    p.add_argument("--poll", type=seconds, help="idle poll interval [s] ($GAITSTUDIO_POLL)")
    p.add_argument("--max-jobs", type=int_in(1, SQLITE_INT_MAX), help="exit after this many jobs")
    p.add_argument("--exit-when-idle", action="store_true", help="exit once the queue is empty")
    p.add_argument(
        "--backend",
        choices=["local", "ray"],
        default="local",
        help="where gradient simulations run (default: here)",
    )
    p.add_argument("--address", help="Ray cluster address for --backend ray (default: auto)")
    p.add_argument("--name", type=utf8_text, help="worker name in the store (default host:pid)")
    p.set_defaults(func=cmd_worker)


def make_backend(kind: str, address: str | None):
    """The simulation backend for ``--backend`` (None: the enhancer's local default)."""
    if kind == "local":
        return None

    return RayBackend.connect(address)


def cmd_worker(args: argparse.Namespace) -> int:
    """Run the worker until SIGTERM/SIGINT (or idle/max-jobs)."""

    settings = WorkerSettings.from_env(
        concurrency=args.concurrency,
        heartbeat_interval=args.heartbeat,
        stale_after=args.stale_after,
        poll_interval=args.poll,
        max_jobs=args.max_jobs,
        exit_when_idle=args.exit_when_idle or None,
    )
    worker = Worker(
        job_store_path(args.data_dir),
        settings,
        backend=make_backend(args.backend, args.address),
        name=args.name,
    )

    def on_signal(signum: int, _frame: object) -> None:
        name = signal.Signals(signum).name
        log.info("worker %s: %s, handing running jobs back", worker.name, name)
        worker.stop()

    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, on_signal)
        signal.signal(signal.SIGINT, on_signal)
    n = worker.run()
    if worker.failures:
        for why in worker.failures:
            log.error("worker %s failed: %s", worker.name, why)
        print(f"gaitstudio worker: failed: {'; '.join(worker.failures)}", file=sys.stderr)
        return 1
    log.info("worker %s: exiting after %d job(s)", worker.name, n)
    return 0
