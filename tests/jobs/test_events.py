"""The event stream: a cursor, waiting without re-reading the table, background subscription."""

from __future__ import annotations

import threading
import time

from engine.jobs import EventFeed, JobStore, subscribe


def test_poll_returns_each_event_once_in_order(store, home_motion):
    a = store.submit(home_motion, {})
    b = store.submit(home_motion, {})
    feed = EventFeed(store)
    first = feed.poll()
    assert [(e.job_id, e.kind) for e in first] == [(a.id, "submitted"), (b.id, "submitted")]
    assert feed.poll() == []
    store.cancel(a.id)
    assert [e.kind for e in feed.poll()] == ["cancelled"]


def test_job_feed_sees_only_its_job(store, home_motion):
    a = store.submit(home_motion, {})
    store.submit(home_motion, {})
    assert {e.job_id for e in EventFeed(store, job_id=a.id).poll()} == {a.id}


def test_cursor_resumes_where_a_reader_stopped(store, home_motion):
    store.submit(home_motion, {})
    cursor = EventFeed(store).poll()[-1].id
    job = store.submit(home_motion, {})
    assert [e.job_id for e in EventFeed(store, cursor=cursor).poll()] == [job.id]
    assert store.last_event_id() == cursor + 1


def test_wait_wakes_on_another_connections_commit(tmp_path, home_motion):
    with JobStore.open(tmp_path) as reader:
        feed = EventFeed(reader)

        def write_later() -> None:
            time.sleep(0.2)
            with JobStore.open(tmp_path) as writer:
                writer.submit(home_motion, {})

        t = threading.Thread(target=write_later)
        t.start()
        events = feed.wait(timeout=5.0)
        t.join()
        assert [e.kind for e in events] == ["submitted"]


def test_idle_wait_does_not_requery_the_events_table(tmp_path, home_motion):
    with JobStore.open(tmp_path) as reader:
        reader.submit(home_motion, {})
        feed = EventFeed(reader)
        feed.poll()
        statements: list[str] = []
        reader._conn.set_trace_callback(statements.append)
        assert feed.wait(timeout=0.5) == []
        reader._conn.set_trace_callback(None)
    reads = [s for s in statements if "FROM events" in s]
    checks = [s for s in statements if "data_version" in s]
    assert len(reads) <= 1 and len(checks) >= 5


def test_subscription_delivers_events_to_the_callback(tmp_path, home_motion):
    got: list[str] = []
    done = threading.Event()

    def on_event(event) -> None:
        got.append(event.kind)
        if event.kind == "cancelled":
            done.set()

    sub = subscribe(tmp_path, on_event)
    with JobStore.open(tmp_path) as s:
        job = s.submit(home_motion, {})
        s.cancel(job.id)
    assert done.wait(5.0)
    sub.stop()
    assert got == ["submitted", "cancelled"] and not sub.alive
