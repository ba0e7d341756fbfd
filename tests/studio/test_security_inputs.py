"""Every value a client sends is checked on the server, through a real websocket client.

The client bypasses the widgets (tests/studio/wsclient.py sends raw viser messages): values
outside a widget's range, NaN, inf, wrong types and properties other than the value are refused
with a notice and change nothing; uploads announced or sent beyond the limit are cut and their
buffered parts dropped; a half-sent upload is dropped after the idle timeout.
"""

from __future__ import annotations

import asyncio
import math
import time

import pytest
from viser import _messages

from studio.app import start_studio
from studio.panels.enhance import EnhancePanel
from tests.studio.wsclient import Client


@pytest.fixture(scope="module")
def studio(tmp_path_factory):

    st = start_studio(port=0, demo=True, data_dir=tmp_path_factory.mktemp("data"))
    yield st
    st.stop()


def ws_url(studio) -> str:
    token = studio.server.gaitstudio_guard.access.token
    return f"ws://127.0.0.1:{studio.server.get_port()}/?token={token}"


def run(studio, script):
    async def main():
        async with Client(ws_url(studio)) as c:
            await c.wait_widgets("Max iterations", "Open", "Method", "τ to here (s)")
            return await script(c)

    return asyncio.run(main())


def test_max_iter_beyond_the_widgets_500_is_refused(studio):
    field = studio.sidebar[EnhancePanel].max_iter

    async def script(c):
        await c.set_value("Max iterations", 100_000)
        await c.wait_notice("Max iterations")
        uuid = c.widgets["Max iterations"]["uuid"]
        await c.receive(5.0, until=lambda: c.updates.get(uuid) == {"value": 20})
        assert c.updates.get(uuid) == {"value": 20}  # the tab's widget is put back
        await c.set_value("Max iterations", 300)  # within the widget's range: accepted
        await c.receive(1.0)

    n = len(studio.guards.refused)
    run(studio, script)
    assert field.value == 300
    assert "outside the widget's range [0, 500]" in studio.guards.refused[n]
    field.value = 20


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf, 1e308, "0.5", [0.5], True])
def test_non_numbers_and_huge_numbers_are_refused(studio, value):
    s = studio.session
    before, version = s.motion, s.version

    async def script(c):
        await c.set_value("τ to here (s)", value)
        await c.wait_notice("Value refused")

    run(studio, script)
    assert s.motion is before and s.version == version


def test_an_option_not_offered_and_other_properties_are_refused(studio):
    method = studio.sidebar[EnhancePanel].method

    async def script(c):
        await c.set_value("Method", "rm -rf")
        await c.wait_notice("not one of the options")
        uuid = c.widgets["Max iterations"]["uuid"]

        await c.send(_messages.GuiUpdateMessage(uuid, {"max": 1e9}))
        await c.wait_notice("only a widget's value")

    run(studio, script)
    assert method.value == "lm" and studio.sidebar[EnhancePanel].max_iter.max == 500


def _rss_kb() -> int:
    with open("/proc/self/status") as f:
        return next(int(line.split()[1]) for line in f if line.startswith("VmRSS:"))


def test_an_upload_announced_beyond_the_limit_is_refused_and_its_parts_dropped(studio):
    g = studio.guards

    async def script(c):
        rss0 = _rss_kb()
        await c.start_upload("Open", "big", 75_000_000, 144)
        await c.wait_notice("larger than the 2000000 allowed")
        for i in range(144):  # 75 MB of parts anyway, as the browser sends them
            await c.send_part("Open", "big", i, b"x" * 512 * 1024 if i < 143 else b"x" * 1000)
        await c.receive(2.0)
        return (_rss_kb() - rss0) / 1024

    grown_mb = run(studio, script)
    assert not g._states and grown_mb < 50, f"{grown_mb:.0f} MB kept"


def test_an_upload_sending_more_than_it_announced_is_cut(studio):
    g = studio.guards

    async def script(c):
        await c.start_upload("Open", "liar", 1000, 1)
        await c.send_part("Open", "liar", 0, b"y" * 600_000)
        await c.wait_notice("more bytes than the 1000 announced")

    run(studio, script)
    assert "liar" not in g._states


def test_a_half_sent_upload_times_out_and_is_dropped(studio):
    g = studio.guards
    g.idle_timeout_s = 1.0
    try:

        async def script(c):
            await c.start_upload("Open", "half", 1_500_000, 3)
            await c.send_part("Open", "half", 0, b"z" * 512 * 1024)
            await c.receive(0.3)
            assert "half" in g._states  # buffered while it is alive
            t0 = time.monotonic()
            await c.wait_notice("no data for 1 s")
            return time.monotonic() - t0

        waited = run(studio, script)
    finally:
        g.idle_timeout_s = 10.0
    assert "half" not in g._states and waited < 5.0


def test_free_keyframes_beyond_the_motion_are_refused_before_expansion(studio):
    jobs_before = len(studio.jobs.store.list())
    K = studio.session.motion.n_phases

    async def script(c):
        await c.wait_widgets("Free keyframes", "Launch job")
        await c.set_value("Free keyframes", "1-5000000")
        await c.receive(0.5)
        t0 = time.perf_counter()
        await c.set_value("Launch job", True)
        notice = await c.wait_notice("beyond the motion's last index")
        await c.set_value("Free keyframes", "")
        await c.receive(0.5)
        return notice, time.perf_counter() - t0

    notice, took_s = run(studio, script)
    assert f"5000000 is beyond the motion's last index {K}" in str(notice) and took_s < 5
    assert len(studio.jobs.store.list()) == jobs_before


def test_a_keyframe_click_from_a_client_selects_only_a_keyframe_the_motion_has(studio):
    s = studio.session
    K = s.motion.n_phases
    s.select(0)

    async def script(c):
        await c.wait_widgets("Clicked keyframe")
        for value in (f"{K + 1} 1", "2; drop", "-2 2"):  # what a page could send: ignored
            await c.set_value("Clicked keyframe", value)
        await c.receive(0.5)
        assert s.selected == 0
        await c.set_value("Clicked keyframe", "2 3")  # what the page's hook sends
        await c.receive(3.0, until=lambda: s.selected == 2)

    run(studio, script)
    assert s.selected == 2
