"""Enhancer runs as jobs: the SQLite job store, workers, the event stream, local workers."""

from engine.jobs.events import EventFeed, Subscription, subscribe
from engine.jobs.records import Claim, IterationRecord, Job, JobEvent, JobState
from engine.jobs.store import JobStore
from engine.jobs.worker import Worker, WorkerSettings

__all__ = [
    "Claim",
    "EventFeed",
    "IterationRecord",
    "Job",
    "JobEvent",
    "JobState",
    "JobStore",
    "Subscription",
    "Worker",
    "WorkerSettings",
    "subscribe",
]
