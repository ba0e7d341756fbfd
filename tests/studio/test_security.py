"""Who may drive the studio, through a real websocket client (the `websockets` package).

A foreign Origin is refused at the handshake; a websocket or a page request without the token is
refused; the token in the URL's query sets the cookie the page's own websocket then carries; the
hook into viser's websocket server is in place (this fails if a viser upgrade breaks it).
"""

from __future__ import annotations

import asyncio
import inspect
import urllib.error
import urllib.request

import pytest
import viser
import websockets
import websockets.asyncio.server
from viser import _messages
from viser.infra import _infra
from websockets.exceptions import InvalidStatus

from studio import security
from studio.app import start_studio
from studio.security import Access, AccessError

PROTOCOL = "viser-v" + viser.__version__


@pytest.fixture(scope="module")
def studio(tmp_path_factory):

    st = start_studio(port=0, demo=True, data_dir=tmp_path_factory.mktemp("data"))
    yield st
    st.stop()


def _port(studio) -> int:
    return studio.server.get_port()


async def _handshake(url: str, **kwargs) -> int:
    """The HTTP status of a websocket handshake (101 when it opened; it is closed again)."""
    try:
        async with websockets.connect(
            url, subprotocols=[PROTOCOL], open_timeout=10, **kwargs
        ) as ws:
            await asyncio.wait_for(ws.recv(), 10)  # the server really talks to it
            return 101
    except InvalidStatus as e:
        return e.response.status_code


def handshake(url: str, **kwargs) -> int:
    return asyncio.run(_handshake(url, **kwargs))


def test_the_hook_is_in_viser_and_counted(studio):
    """viser still starts its server through websockets' serve(); the guard saw it happen."""

    assert _infra.websockets.asyncio.server is websockets.asyncio.server
    assert "websockets.asyncio.server.serve(" in _source(_infra.WebsockServer._background_worker)
    assert "process_request=" in _source(_infra.WebsockServer._background_worker)
    guard = studio.server.gaitstudio_guard
    assert guard.installed >= 1
    assert isinstance(websockets.asyncio.server.serve, type)  # restored after the start


def _source(fn) -> str:

    return inspect.getsource(fn)


def test_a_foreign_origin_is_refused_even_with_the_token(studio):
    token = studio.server.gaitstudio_guard.access.token
    url = f"ws://127.0.0.1:{_port(studio)}/?token={token}"
    assert handshake(url, origin="http://evil.example") == 403
    assert handshake(url, origin=f"http://evil.example:{_port(studio)}") == 403
    assert handshake(url, origin="null") == 403
    # the studio's own origin and its loopback equivalents are fine
    for host in ("127.0.0.1", "localhost", "[::1]"):
        assert handshake(url, origin=f"http://{host}:{_port(studio)}") == 101


def test_without_the_token_the_websocket_and_the_page_are_refused(studio):
    port = _port(studio)
    assert handshake(f"ws://127.0.0.1:{port}/") == 403
    assert handshake(f"ws://127.0.0.1:{port}/?token=wrong") == 403
    with pytest.raises(urllib.error.HTTPError) as e:
        urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=10)
    assert e.value.code == 403 and b"token" in e.value.read()


def test_the_token_in_the_query_header_or_cookie_is_accepted(studio):
    port, token = _port(studio), studio.server.gaitstudio_guard.access.token
    assert studio.url == f"http://127.0.0.1:{port}/?token={token}"
    with urllib.request.urlopen(studio.url, timeout=10) as r:
        assert r.status == 200 and b"<html" in r.read().lower()
        cookie = r.headers["Set-Cookie"]
    assert f"gaitstudio-token-{port}={token}" in cookie
    assert "HttpOnly" in cookie and "SameSite=Strict" in cookie
    assert handshake(f"ws://127.0.0.1:{port}/?token={token}") == 101
    assert (
        handshake(f"ws://127.0.0.1:{port}/", additional_headers={"Authorization": f"token {token}"})
        == 101
    )
    cookie_header = {"Cookie": f"gaitstudio-token-{port}={token}"}
    assert handshake(f"ws://127.0.0.1:{port}/", additional_headers=cookie_header) == 101


def test_no_token_only_on_loopback_and_tokens_are_checked():
    assert Access.make("127.0.0.1", no_token=True).token is None
    assert Access.make("::1", no_token=True).token is None
    with pytest.raises(AccessError, match="loopback"):
        Access.make("0.0.0.0", no_token=True)
    with pytest.raises(AccessError, match="--token"):
        Access.make("127.0.0.1", token="has space")
    with pytest.raises(AccessError, match="--allow-origin"):
        Access.make("127.0.0.1", allow_origins=["evil.example"])
    a, b = Access.make("0.0.0.0"), Access.make("0.0.0.0")
    assert a.token and b.token and a.token != b.token and len(a.token) >= 32


def test_allowed_origins_are_configurable():
    guard = security.Guard(Access.make("127.0.0.1", allow_origins=["https://Studio.LAN:8443/"]))
    assert guard.origin_ok("https://studio.lan:8443", None, 8080)
    assert guard.origin_ok("http://localhost:8080", None, 8080)
    assert not guard.origin_ok("http://localhost:8081", None, 8080)
    assert not guard.origin_ok("https://studio.lan", None, 8080)
    lan = security.Guard(Access.make("192.168.1.5"))
    assert lan.origin_ok("http://192.168.1.5:8080", None, 8080)
    assert not lan.origin_ok("http://localhost:8080", None, 8080)


def test_the_client_input_guards_are_in_viser_handlers(studio):
    """viser still dispatches widget updates and uploads through GuiApi's handlers on the
    websocket server, and those are the guarded ones (studio/guards.py)."""

    handlers = studio.server._websock_server._incoming_handlers
    for message_cls, name in (
        (_messages.GuiUpdateMessage, "gui_update"),
        (_messages.FileTransferStartUpload, "upload_start"),
        (_messages.FileTransferPart, "upload_part"),
    ):
        qualnames = [cb.__qualname__ for cb in handlers[message_cls]]
        assert f"ClientGuards.{name}.<locals>.guarded" in qualnames, qualnames
    gui = studio.server.gui
    assert isinstance(gui._current_file_upload_states, dict)
    assert isinstance(gui._gui_input_handle_from_uuid, dict)
