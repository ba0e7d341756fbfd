"""The must-shows of issue 19 for the studio, against a real `gaitstudio serve` process.

Through the real websocket, in Chromium where a page is involved: without the token the page does
not connect; a page of another origin (which the browser sends the studio's cookie from, since
ports do not separate sites) is refused; hostile documents (τ = 20,000 s, 100,000 keyframes, a
401-digit number) uploaded through the page or a script are refused with the server's memory
unchanged (±50 MB, VmRSS and VmHWM from /proc) and a second tab served within 1 s; a 75 MB upload
is cut at the limit without being buffered.
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import copy
import http.server
import json
import re
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
import viser

from engine.formats.native import motion_to_dict
from engine.gaits.step import forward_step
from engine.robot import load_robot
from tests.studio.test_browser import CHROMIUM_ARGS, page_url
from tests.studio.wsclient import Client

CHROMIUM = Path("/usr/bin/chromium")
MEMORY_SLACK_MB = 50.0


class Served:
    """A `gaitstudio serve --demo` process on a free loopback port, its log and URL."""

    def __init__(self, data_dir: Path) -> None:
        self.log_path = data_dir / "serve.log"
        # -v: the studio's INFO lines too (a refused document is logged as "refused: …")
        cmd = [sys.executable, "-m", "app", "-v", "--data-dir", str(data_dir), "serve"]
        cmd += ["--port", "0"]
        self.proc = subprocess.Popen(
            [*cmd, "--workers", "0", "--demo", "--lighting", "plain"],  # see test_browser.LIGHTING
            stdout=subprocess.DEVNULL,
            stderr=self.log_path.open("wb"),
        )
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            m = re.search(r"studio on (http://127\.0\.0\.1:(\d+)/)\?token=([\w.~-]+)", self.log())
            if m:
                self.base, self.port, self.token = m.group(1), int(m.group(2)), m.group(3)
                self.url = f"{self.base}?token={self.token}"
                return
            assert self.proc.poll() is None, self.log()
            time.sleep(0.2)
        raise AssertionError(f"no studio URL in the log:\n{self.log()}")

    def log(self) -> str:
        return self.log_path.read_text(errors="replace")

    def wait_log(self, pattern: str, timeout_s: float = 60.0) -> None:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if re.search(pattern, self.log()):
                return
            time.sleep(0.1)
        raise AssertionError(f"{pattern!r} never in the log:\n{self.log()[-3000:]}")

    def memory_mb(self) -> tuple[float, float]:
        """(VmRSS, VmHWM) of the server process [MB]."""
        status = Path(f"/proc/{self.proc.pid}/status").read_text()
        kb = {k: int(v.split()[0]) for k, v in re.findall(r"^(VmRSS|VmHWM):\s+(.+)$", status, re.M)}
        return kb["VmRSS"] / 1024, kb["VmHWM"] / 1024

    def ws_url(self) -> str:
        return f"ws://127.0.0.1:{self.port}/?token={self.token}"

    def stop(self) -> None:
        self.proc.terminate()
        self.proc.wait(30)


@pytest.fixture(scope="module")
def served(tmp_path_factory):
    s = Served(tmp_path_factory.mktemp("serve"))
    yield s
    s.stop()


def hostile_documents() -> dict[str, bytes]:
    """τ = 20,000 s; 100,000 keyframes; a 401-digit angle — each otherwise a valid document."""

    base = motion_to_dict(forward_step(load_robot("khr1-21"), 0.03, "left"))
    long_tau = copy.deepcopy(base)
    long_tau["keyframes"][1]["tau"] = 20_000.0
    many = copy.deepcopy(base)
    many["keyframes"] = [base["keyframes"][0]] + [{}] * 99_999
    huge = re.sub(r'("left_knee": )(-?[0-9.e+-]+)', r"\g<1>" + "9" * 401, json.dumps(base), count=1)
    assert "9" * 401 in huge
    return {
        "tau.json": json.dumps(long_tau).encode(),
        "many.json": json.dumps(many).encode(),
        "huge.json": huge.encode(),
    }


async def _upload(c: Client, name: str, data: bytes) -> None:
    parts = [data[i : i + 512 * 1024] for i in range(0, len(data), 512 * 1024)] or [b""]
    await c.start_upload("Open", name, len(data), len(parts))
    for i, part in enumerate(parts):
        await c.send_part("Open", name, i, part)


def _in_a_thread(coroutine):
    """Run ``coroutine`` to its end on a fresh event loop (playwright's owns this thread's)."""
    with concurrent.futures.ThreadPoolExecutor(1) as pool:
        return pool.submit(asyncio.run, coroutine).result()


async def _second_tab_first_message_s(url: str) -> float:
    async with Client(url) as c:
        return c.first_message_s


def test_hostile_documents_sent_by_a_script_are_refused_memory_unchanged(served):
    docs = hostile_documents()
    assert all(len(d) < 2_000_000 for d in docs.values())  # the budgets refuse them, not the size

    async def script():
        async with Client(served.ws_url()) as c:
            await c.wait_widgets("Open")
            rss0, hwm0 = served.memory_mb()
            for name, data in docs.items():
                await _upload(c, name, data)
                await c.wait_notice(name, timeout_s=60)
            first_s = await _second_tab_first_message_s(served.ws_url())
            await c.receive(2.0)  # anything the documents would have started has started
            return rss0, hwm0, first_s, [str(n) for n in c.notifications]

    rss0, hwm0, first_s, notices = asyncio.run(script())
    rss1, hwm1 = served.memory_mb()
    for what in ("tau 20000 s is longer", "100000 keyframes, more than", "huge.json"):
        assert any(what in n for n in notices), (what, notices)
    assert rss1 - rss0 < MEMORY_SLACK_MB and hwm1 - hwm0 < MEMORY_SLACK_MB, (rss0, rss1, hwm0, hwm1)
    assert first_s < 1.0, f"the second tab waited {first_s:.2f} s for its first message"
    assert "Traceback" not in served.log()


def chromium(tmp_path_factory):
    sync_api = pytest.importorskip("playwright.sync_api")

    with sync_api.sync_playwright() as p:
        ctx = p.chromium.launch_persistent_context(
            str(tmp_path_factory.mktemp("chromium-profile")),
            executable_path=str(CHROMIUM),
            headless=True,
            args=CHROMIUM_ARGS,
            viewport={"width": 1400, "height": 1000},
        )
        yield ctx
        ctx.close()


@pytest.fixture(scope="module")
def context(tmp_path_factory):
    yield from chromium(tmp_path_factory)


@pytest.fixture(scope="module")
def page(context, served):
    page = context.new_page()
    page.goto(page_url(served.url))
    page.get_by_text("Keyframes").first.wait_for(timeout=90_000)
    return page


@pytest.mark.browser
@pytest.mark.skipif(not CHROMIUM.exists(), reason="/usr/bin/chromium missing (`make browser`)")
def test_without_the_token_the_page_does_not_connect(context, served):
    page = context.new_page()
    try:
        response = page.goto(served.base)
        assert response.status == 403 and "token" in page.content()
        page.wait_for_timeout(1000)
        assert page.get_by_text("Keyframes").count() == 0
        served.wait_log(r"refused a connection .*: page without the studio's token")
    finally:
        page.close()


class _EvilPage(http.server.BaseHTTPRequestHandler):
    studio_port = 0

    def do_GET(self):  # noqa: N802 - http.server's name
        body = (
            "<html><body><script>"
            f"const ws = new WebSocket('ws://127.0.0.1:{self.studio_port}/', "
            f"['viser-v' + {json.dumps(_viser_version())}]);"
            "ws.onopen = () => { document.title = 'open'; };"
            "ws.onclose = (e) => { document.title = 'closed ' + e.code; };"
            "</script></body></html>"
        ).encode()
        self.send_response(200)
        self.send_header("Content-Type", "text/html")
        self.send_header("Content-Length", str(len(body)))
        self.end_headers()
        self.wfile.write(body)

    def log_message(self, *args):
        pass


def _viser_version() -> str:

    return viser.__version__


@pytest.mark.browser
@pytest.mark.skipif(not CHROMIUM.exists(), reason="/usr/bin/chromium missing (`make browser`)")
def test_a_page_of_another_origin_cannot_open_the_websocket(context, page, served):
    """The browser holds the studio's cookie (same site: only the port differs) and still the
    foreign page's websocket is refused at the handshake: its Origin is not the studio's."""
    assert any(c["name"] == f"gaitstudio-token-{served.port}" for c in context.cookies())
    _EvilPage.studio_port = served.port
    evil = http.server.ThreadingHTTPServer(("127.0.0.1", 0), _EvilPage)
    threading.Thread(target=evil.serve_forever, daemon=True).start()
    other = context.new_page()
    try:
        other.goto(f"http://127.0.0.1:{evil.server_address[1]}/evil.html")
        other.wait_for_function("document.title.startsWith('closed') || document.title == 'open'")
        assert other.title().startswith("closed")
        served.wait_log(rf"origin 'http://127\.0\.0\.1:{evil.server_address[1]}' is not allowed")
    finally:
        other.close()
        evil.shutdown()


@pytest.mark.browser
@pytest.mark.skipif(not CHROMIUM.exists(), reason="/usr/bin/chromium missing (`make browser`)")
def test_hostile_documents_uploaded_in_the_page_are_refused_memory_unchanged(page, served):
    files = page.locator("input[type=file]")
    rss0, hwm0 = served.memory_mb()
    for name, data in hostile_documents().items():
        files.set_input_files(
            files=[{"name": name, "mimeType": "application/json", "buffer": data}], timeout=90_000
        )
        served.wait_log(rf"refused: {re.escape(name)}")
    first_s = _in_a_thread(_second_tab_first_message_s(served.ws_url()))
    rss1, hwm1 = served.memory_mb()
    assert rss1 - rss0 < MEMORY_SLACK_MB and hwm1 - hwm0 < MEMORY_SLACK_MB, (rss0, rss1, hwm0, hwm1)
    assert first_s < 1.0, f"the second tab waited {first_s:.2f} s for its first message"


@pytest.mark.browser
@pytest.mark.skipif(not CHROMIUM.exists(), reason="/usr/bin/chromium missing (`make browser`)")
def test_a_75_mb_upload_is_cut_at_the_limit_without_buffering(page, served, tmp_path):
    big = tmp_path / "big.json"
    big.write_bytes(b" " * 75_000_000)
    rss0, hwm0 = served.memory_mb()
    page.locator("input[type=file]").set_input_files(big, timeout=120_000)
    served.wait_log(r"big\.json: 75000000 bytes is larger than the 2000000 allowed")
    time.sleep(5.0)  # the page goes on sending its 143 parts; the server drops each
    rss1, hwm1 = served.memory_mb()
    assert rss1 - rss0 < MEMORY_SLACK_MB and hwm1 - hwm0 < MEMORY_SLACK_MB, (rss0, rss1, hwm0, hwm1)
