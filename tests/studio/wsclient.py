"""A scripted viser client over a real websocket: what a hostile page or script can send.

It speaks viser's wire format (msgpack messages to the server; zstd-compressed msgpack windows
back), learns the GUI's widgets from the server's messages and sends messages the browser's
widgets would never send (out-of-range values, lying uploads).
"""

from __future__ import annotations

import asyncio
import time

import msgspec
import viser
import websockets
import zstandard
from viser import _messages

PROTOCOL = "viser-v" + viser.__version__


def decode_window(data: bytes) -> list[dict]:
    """The messages of one server→client websocket frame."""
    inner_len = int.from_bytes(data[:8], "little")
    compressed_len = int.from_bytes(data[8:16], "little")
    inner = zstandard.ZstdDecompressor().decompress(
        data[16 : 16 + compressed_len], max_output_size=inner_len
    )
    return list(msgspec.msgpack.decode(inner)["messages"])


class Client:
    """One websocket connection to a studio (use ``async with Client(url) as c``)."""

    def __init__(self, url: str, **connect_kwargs) -> None:
        self.url, self.kwargs = url, connect_kwargs
        self.widgets: dict[str, dict] = {}  # label → its creation message
        self.notifications: list[dict] = []
        self.updates: dict[str, dict] = {}  # widget uuid → its last GuiUpdateMessage's updates
        self.first_message_s: float | None = None  # seconds from connect to the first frame

    async def __aenter__(self) -> Client:
        t0 = time.perf_counter()
        self.ws = await websockets.connect(
            self.url, subprotocols=[PROTOCOL], max_size=None, open_timeout=30, **self.kwargs
        )
        await self.receive(timeout_s=30.0, until=lambda: True)
        self.first_message_s = time.perf_counter() - t0
        # viser lists a client (and runs its widgets' callbacks) after its first camera report
        await self.send(
            _messages.ViewerCameraMessage(
                (1.0, 0.0, 0.0, 0.0), (0.5, -0.5, 0.4), 1.0, 0.01, 100.0, 600, 800,
                (0.0, 0.0, 0.15), (0.0, 0.0, 1.0),
            )
        )  # fmt: skip
        return self

    async def __aexit__(self, *exc) -> None:
        await self.ws.close()

    async def receive(self, timeout_s: float, until=lambda: False) -> None:
        """Read frames until ``until()`` holds after one (or ``timeout_s`` passes)."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            try:
                data = await asyncio.wait_for(
                    self.ws.recv(), max(deadline - time.monotonic(), 0.01)
                )
            except TimeoutError:
                return
            for m in decode_window(data):
                label = (
                    m.get("props", {}).get("label") if isinstance(m.get("props"), dict) else None
                )
                if label is not None and "uuid" in m:
                    self.widgets.setdefault(label, m)
                if m.get("type") == "GuiUpdateMessage":
                    self.updates[m["uuid"]] = m["updates"]
                if m.get("type") in ("NotificationShowMessage", "NotificationUpdateMessage"):
                    self.notifications.append(m)
            if until():
                return

    async def wait_widgets(self, *labels: str, timeout_s: float = 30.0) -> None:
        """Read until every widget in ``labels`` has been created."""
        await self.receive(timeout_s, until=lambda: all(x in self.widgets for x in labels))
        missing = [x for x in labels if x not in self.widgets]
        assert not missing, f"widgets {missing} never arrived"

    async def wait_notice(self, pattern: str, timeout_s: float = 15.0) -> dict:
        """The first notification whose title or body contains ``pattern``."""

        def found():
            return next((n for n in self.notifications if pattern in _text(n)), None)

        await self.receive(timeout_s, until=lambda: found() is not None)
        notice = found()
        assert notice is not None, (
            f"no notice with {pattern!r}: {[_text(n) for n in self.notifications]}"
        )
        return notice

    async def send(self, message: _messages.Message) -> None:
        await self.ws.send(msgspec.msgpack.encode(message.as_serializable_dict()))

    async def set_value(self, label: str, value) -> None:
        """What the browser sends when a widget changes, with any value."""
        uuid = self.widgets[label]["uuid"]
        await self.send(_messages.GuiUpdateMessage(uuid, {"value": value}))

    async def start_upload(self, label: str, transfer: str, size: int, parts: int) -> None:
        """Announce an upload named ``transfer`` (its file name too) of ``size`` bytes."""
        uuid = self.widgets[label]["uuid"]
        await self.send(
            _messages.FileTransferStartUpload(
                uuid, transfer, transfer, "application/json", parts, size
            )
        )

    async def send_part(self, label: str, transfer: str, index: int, content: bytes) -> None:
        uuid = self.widgets[label]["uuid"]
        await self.send(_messages.FileTransferPart(uuid, transfer, index, content))


def _text(notification: dict) -> str:
    props = notification.get("props", {})
    return f"{props.get('title', '')} {props.get('body', '')} {notification}"
