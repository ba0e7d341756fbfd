"""Who may talk to the studio: the Origin check and the Jupyter-like token, hooked into viser.

viser 1.1 runs its own websocket server (viser/infra/_infra.py: ``WebsockServer._background_worker``
calls ``websockets.asyncio.server.serve(..., process_request=viser_http_server, max_size=50 MB)``)
and has no hook for either check. The narrowest one: while *our* ``viser.ViserServer`` is being
constructed (and only then, under a lock), ``websockets.asyncio.server.serve`` is wrapped so that
the ``process_request`` viser passes (called for every HTTP request, websocket upgrades included,
before the handshake) goes through :meth:`Guard.process_request` first, and the per-message size
limit drops from 50 MB to :data:`MAX_MESSAGE_BYTES`. If a viser upgrade stops calling ``serve``
that way, :func:`start_viser` raises instead of serving an unguarded studio
(tests/studio/test_security.py fails too).

The token reaches the server three ways: ``?token=`` in the page's URL (the first page load,
which answers with an HttpOnly, SameSite=Strict cookie), the cookie (every later request and the
page's websocket: viser's client drops the query when it builds the websocket URL), or
``Authorization: token T`` / ``?token=`` for scripted websocket clients.
"""

from __future__ import annotations

import contextlib
import hmac
import http
import ipaddress
import logging
import re
import secrets
import threading
from dataclasses import dataclass, field
from http.cookies import CookieError, SimpleCookie
from urllib.parse import parse_qs, urlsplit

import viser
import websockets.asyncio.server
from websockets.datastructures import Headers
from websockets.http11 import Response

from engine.errors import StudioError

log = logging.getLogger(__name__)

MAX_MESSAGE_BYTES = 1 << 20  # one client message [bytes]: viser's client sends 512 KiB upload parts
TOKEN_RE = re.compile(r"[A-Za-z0-9._~-]{1,256}")
LOOPBACK_NAMES = ("localhost",)
WILDCARD_HOSTS = ("0.0.0.0", "::", "")


class AccessError(StudioError):
    """The studio's access settings (bind address, token, allowed origins) are refused."""


def is_loopback(host: str) -> bool:
    """True if ``host`` (a name or an address) only reaches this machine."""
    host = host.strip("[]")
    if host.lower() in LOOPBACK_NAMES:
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def new_token() -> str:
    """A fresh random token (32 URL-safe characters, 192 bits)."""
    return secrets.token_urlsafe(24)


@dataclass(frozen=True)
class Access:
    """Who may connect: ``token`` (None: no token, loopback binds only) and extra origins."""

    host: str
    token: str | None
    allowed_origins: tuple[str, ...] = field(default=())

    @classmethod
    def make(
        cls, host: str, token: str | None = None, no_token: bool = False, allow_origins=()
    ) -> Access:
        """Checked access settings: a random token unless ``token`` is given or ``no_token``."""
        if no_token and token is not None:
            raise AccessError("--token and --no-token exclude each other")
        if no_token and not is_loopback(host):
            raise AccessError(
                f"--no-token is allowed only on a loopback bind (127.0.0.1, ::1, localhost); "
                f"{host!r} is reachable from other machines: a token is required"
            )
        if token is not None and not TOKEN_RE.fullmatch(token):
            raise AccessError(
                "--token: 1 to 256 characters of A–Z, a–z, 0–9 and . _ ~ - (it goes in a URL)"
            )
        origins = tuple(_normalise_origin(o) for o in allow_origins)
        return cls(host, None if no_token else (token or new_token()), origins)

    def url(self, port: int) -> str:
        """The URL to open (with ``?token=`` when a token is required)."""
        host = "127.0.0.1" if self.host in WILDCARD_HOSTS else self.host
        host = f"[{host}]" if ":" in host else host
        return f"http://{host}:{port}/" + (f"?token={self.token}" if self.token else "")

    def cookie_name(self, port: int) -> str:
        """The token cookie's name (cookies are not per port, so the port is in the name)."""
        return f"gaitstudio-token-{port}"


def _normalise_origin(origin: str) -> str:
    parts = urlsplit(origin.strip())
    if parts.scheme not in ("http", "https") or not parts.netloc or parts.path not in ("", "/"):
        raise AccessError(
            f"--allow-origin {origin!r}: an origin is scheme://host[:port], e.g. "
            "http://studio.lan:8080"
        )
    return f"{parts.scheme}://{parts.netloc.lower()}"


class Guard:
    """Checks every HTTP request and websocket upgrade against an :class:`Access`."""

    def __init__(self, access: Access) -> None:
        self.access = access
        self.installed = 0  # how many times viser's serve() went through the hook
        self.refused = 0

    def allowed_origins(self, port: int) -> set[str]:
        """The origins a websocket may come from: the studio's own address and its loopback
        equivalents (on a loopback or wildcard bind), and the configured extra ones."""
        host = self.access.host
        hosts = {host} if host not in WILDCARD_HOSTS else set()
        if is_loopback(host) or host in WILDCARD_HOSTS:
            hosts |= {"127.0.0.1", "localhost", "[::1]"}
        out = {f"http://{h}:{port}" for h in hosts if ":" not in h or h.startswith("[")}
        out |= {f"http://[{h}]:{port}" for h in hosts if ":" in h and not h.startswith("[")}
        return out | set(self.access.allowed_origins)

    def origin_ok(self, origin: str | None, host_header: str | None, port: int) -> bool:
        """True for no Origin (not a browser), an allowed origin, or — when a token is required
        (so a rebound DNS name gains nothing) — the origin the request's Host names."""
        if origin is None:
            return True
        origin = origin.lower()
        if origin in self.allowed_origins(port):
            return True
        return bool(self.access.token and host_header and origin == f"http://{host_header}".lower())

    def token_given(self, request, port: int) -> tuple[bool, bool]:
        """(the request carries the right token, it came in the URL's query)."""
        expected = self.access.token
        if expected is None:
            return True, False
        query = parse_qs(urlsplit(request.path).query).get("token", [])
        if any(hmac.compare_digest(t.encode(), expected.encode()) for t in query[:4]):
            return True, True
        auth = request.headers.get("Authorization", "")
        if auth.lower().startswith("token ") and hmac.compare_digest(
            auth[6:].strip().encode(), expected.encode()
        ):
            return True, False
        cookie = SimpleCookie()
        with contextlib.suppress(CookieError):
            cookie.load(request.headers.get("Cookie", ""))
        morsel = cookie.get(self.access.cookie_name(port))
        ok = morsel is not None and hmac.compare_digest(morsel.value.encode(), expected.encode())
        return ok, False

    def process_request(self, inner, connection, request) -> Response | None:
        """viser's ``process_request`` behind the checks: refuse (403) or pass on."""
        port = connection.local_address[1]
        upgrade = request.headers.get("Upgrade", "").lower() == "websocket"
        origin = request.headers.get("Origin")
        if upgrade and not self.origin_ok(origin, request.headers.get("Host"), port):
            return self._refuse(connection, f"origin {origin!r} is not allowed")
        ok, from_query = self.token_given(request, port)
        if not ok:
            what = "websocket" if upgrade else "page"
            return self._refuse(
                connection,
                f"{what} without the studio's token: open the URL `gaitstudio serve` printed "
                "(…/?token=…)",
            )
        response = inner(connection, request) if inner is not None else None
        if response is not None and from_query and self.access.token is not None:
            response.headers["Set-Cookie"] = (
                f"{self.access.cookie_name(port)}={self.access.token}; Path=/; HttpOnly; "
                "SameSite=Strict"
            )
        return response

    def _refuse(self, connection, reason: str) -> Response:
        self.refused += 1
        log.warning("refused a connection from %s: %s", connection.remote_address, reason)
        body = f"gaitstudio: refused: {reason}\n".encode()
        headers = Headers(
            {"Content-Type": "text/plain; charset=utf-8", "Cache-Control": "no-store"}
        )
        headers["Content-Length"] = str(len(body))
        return Response(http.HTTPStatus.FORBIDDEN, "Forbidden", headers, body)


_HOOK_LOCK = threading.Lock()


def start_viser(access: Access, port: int, **viser_kwargs):
    """A running ``viser.ViserServer`` on ``access.host:port`` whose websocket and page are behind
    a :class:`Guard` (returned as ``server.gaitstudio_guard``); AccessError if the hook failed."""

    guard = Guard(access)
    real_serve = websockets.asyncio.server.serve

    def guarded_serve(handler, host, port_, *args, process_request=None, **kwargs):
        guard.installed += 1
        kwargs["max_size"] = min(kwargs.get("max_size") or MAX_MESSAGE_BYTES, MAX_MESSAGE_BYTES)

        def check(connection, request):
            return guard.process_request(process_request, connection, request)

        return real_serve(handler, host, port_, *args, process_request=check, **kwargs)

    with _HOOK_LOCK:
        websockets.asyncio.server.serve = guarded_serve
        try:
            server = viser.ViserServer(host=access.host, port=port, **viser_kwargs)
        finally:
            websockets.asyncio.server.serve = real_serve
    if not guard.installed:
        server.stop()
        raise AccessError(
            f"viser {viser.__version__} no longer starts its websocket server through "
            "websockets.asyncio.server.serve: the studio's origin and token checks cannot be "
            "installed (studio/security.py), so it refuses to serve"
        )
    server.gaitstudio_guard = guard
    return server
