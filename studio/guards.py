"""Server-side checks of what a client sends through viser: widget values and file uploads.

viser applies a client's ``GuiUpdateMessage`` as sent (any property, any value: the widget's
min/max/options are only enforced in the browser) and buffers every upload part of any announced
size until the last arrives. Both handlers are registered by ``server.gui`` (a ``GuiApi``) on the
websocket server's ``_incoming_handlers``; :func:`install` wraps exactly those two (and the upload
start) and raises if it cannot find them (a viser upgrade that moved them fails loudly, and
tests/studio/test_security_uploads.py with it).
"""

from __future__ import annotations

import asyncio
import logging
import math
import time
from collections.abc import Callable

import viser
from viser import _messages

from engine.errors import StudioError

log = logging.getLogger(__name__)

MAX_TEXT_CHARS = 4096  # the longest text a field accepts [characters]
MAX_ABS_NUMBER = 1e9  # an unbounded number field's bound [its unit]
MAX_PART_BYTES = 512 * 1024  # viser's client sends 512 KiB parts [bytes]
MAX_TRANSFERS_PER_CLIENT = 2  # uploads one tab may have in flight
UPLOAD_IDLE_TIMEOUT_S = 10.0  # an upload with no part for this long is dropped [s]
SWEEP_PERIOD_S = 0.5


class GuardError(StudioError):
    """viser's handlers could not be wrapped: the studio refuses to run unguarded."""


def check_value(handle, updates: dict) -> str | None:
    """Why a client's update of ``handle`` is refused (None: it is within the widget's limits)."""
    if not isinstance(updates, dict) or set(updates) != {"value"}:
        return f"only a widget's value may be set, not {sorted(map(str, updates))[:5]}"
    v = updates["value"]
    if getattr(handle, "disabled", False):
        return "the widget is disabled"
    if isinstance(handle, viser.GuiButtonHandle):
        return None if v is True else "a button can only be pressed"
    if isinstance(handle, viser.GuiCheckboxHandle):
        return None if isinstance(v, bool) else "a checkbox is true or false"
    if isinstance(handle, viser.GuiTextHandle):
        if not isinstance(v, str):
            return "a text field takes text"
        return None if len(v) <= MAX_TEXT_CHARS else f"longer than {MAX_TEXT_CHARS} characters"
    if isinstance(handle, (viser.GuiDropdownHandle, viser.GuiButtonGroupHandle)):
        return None if isinstance(v, str) and v in handle.options else "not one of the options"
    if isinstance(handle, (viser.GuiNumberHandle, viser.GuiSliderHandle)):
        return _number(v, handle.min, handle.max)
    if isinstance(handle, viser.GuiMultiSliderHandle):
        return _numbers(v, len(handle.value), handle.min, handle.max)
    if isinstance(handle, (viser.GuiVector2Handle, viser.GuiVector3Handle)):
        return _numbers(v, len(handle.value), handle.min, handle.max)
    if isinstance(handle, (viser.GuiRgbHandle, viser.GuiRgbaHandle)):
        return _numbers(v, len(handle.value), 0, 255, integer=True)
    return f"a {type(handle).__name__} is not set by clients"


def _number(v, lo, hi, integer: bool = False) -> str | None:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return f"{v!r:.40} is not a number"
    try:
        x = float(v)
    except OverflowError:
        return "the number is too large"
    if not math.isfinite(x) or abs(x) > MAX_ABS_NUMBER:
        return f"{x} is not a finite number within ±{MAX_ABS_NUMBER:g}"
    if integer and x != int(x):
        return f"{x} is not a whole number"
    lo = -MAX_ABS_NUMBER if lo is None else lo
    hi = MAX_ABS_NUMBER if hi is None else hi
    slack = 1e-9 * (1.0 + max(abs(lo), abs(hi)))
    if not lo - slack <= x <= hi + slack:
        return f"{x:g} is outside the widget's range [{lo:g}, {hi:g}]"
    return None


def _numbers(v, n: int, lo, hi, integer: bool = False) -> str | None:
    if not isinstance(v, (list, tuple)) or len(v) != n:
        return f"expected {n} numbers"
    for i, x in enumerate(v):
        a = lo[i] if isinstance(lo, (list, tuple)) else lo
        b = hi[i] if isinstance(hi, (list, tuple)) else hi
        reason = _number(x, a, b, integer)
        if reason:
            return f"component {i}: {reason}"
    return None


class ClientGuards:
    """The wrapped handlers of one ``viser.ViserServer``; ``refused`` counts what was refused."""

    def __init__(self, server: viser.ViserServer, max_upload_bytes: int) -> None:
        self.server, self.gui = server, server.gui
        self.max_upload_bytes = max_upload_bytes
        self.idle_timeout_s = UPLOAD_IDLE_TIMEOUT_S
        self.refused: list[str] = []
        self._last_seen: dict[str, float] = {}  # transfer uuid → time.monotonic() of its last part
        self._states = self.gui._current_file_upload_states  # viser's buffers, by transfer uuid

    def _refuse(self, client_id: int, title: str, reason: str) -> None:
        self.refused.append(reason)
        log.warning("refused from client %s: %s: %s", client_id, title, reason)
        client = self.server.get_clients().get(client_id)
        if client is not None:
            client.add_notification(title, reason, color="red", auto_close_seconds=8.0)

    # --- widget values ---------------------------------------------------------------------------

    def gui_update(self, inner: Callable):
        async def guarded(client_id, message: _messages.GuiUpdateMessage) -> None:
            handle = self.gui._gui_input_handle_from_uuid.get(message.uuid)
            if handle is not None:
                reason = check_value(handle, message.updates)
                if reason is not None:
                    label = getattr(handle, "label", "") or type(handle).__name__
                    self._refuse(client_id, "Value refused", f"{label}: {reason}")
                    self._restore(client_id, message.uuid, handle)
                    return
            await inner(client_id, message)

        return guarded

    def _restore(self, client_id: int, uuid: str, handle) -> None:
        """Put the server's value back in the refused client's widget (it shows what it sent)."""
        client = self.server.get_clients().get(client_id)
        conn = getattr(client, "_websock_connection", None)
        if conn is not None and hasattr(handle, "value"):
            conn.queue_message(_messages.GuiUpdateMessage(uuid, {"value": handle.value}))

    # --- uploads ---------------------------------------------------------------------------------

    def upload_start(self, inner: Callable):
        def guarded(client_id, message: _messages.FileTransferStartUpload) -> None:
            self.sweep()
            size, parts, name = message.size_bytes, message.part_count, str(message.filename)[:80]
            mine = [s for s in self._states.values() if s["client_id"] == client_id]
            reason = None
            if not isinstance(size, int) or size > self.max_upload_bytes or size < 0:
                reason = f"{name}: {size} bytes is larger than the {self.max_upload_bytes} allowed"
            elif not isinstance(parts, int) or not (
                math.ceil(size / MAX_PART_BYTES) <= parts <= max(1, math.ceil(size / 1024))
            ):
                reason = f"{name}: {parts} parts for {size} bytes"
            elif len(mine) >= MAX_TRANSFERS_PER_CLIENT:
                reason = f"{name}: {len(mine)} uploads of this tab are still in flight"
            if reason is not None:
                self._refuse(client_id, "Upload refused", reason)
                return
            self._last_seen[message.transfer_uuid] = time.monotonic()
            inner(client_id, message)

        return guarded

    def upload_part(self, inner: Callable):
        def guarded(client_id, message: _messages.FileTransferPart) -> None:
            state = self._states.get(message.transfer_uuid)
            if state is None or state["client_id"] != client_id:
                return  # a refused, dropped or foreign transfer: nothing is kept
            size = len(message.content) if isinstance(message.content, bytes) else -1
            if (
                size < 0
                or size > MAX_PART_BYTES
                or (state["transferred_bytes"] + size > state["total_bytes"])
            ):
                self._drop(message.transfer_uuid)
                self._refuse(
                    client_id,
                    "Upload refused",
                    f"{state['filename'][:80]}: more bytes than the {state['total_bytes']} "
                    "announced",
                )
                return
            self._last_seen[message.transfer_uuid] = time.monotonic()
            inner(client_id, message)

        return guarded

    def _drop(self, transfer_uuid: str) -> None:
        self._states.pop(transfer_uuid, None)
        self._last_seen.pop(transfer_uuid, None)

    def sweep(self) -> None:
        """Drop uploads idle for over ``idle_timeout_s`` (their buffered parts go with them)."""
        now = time.monotonic()
        for uuid, seen in list(self._last_seen.items()):
            state = self._states.get(uuid)
            if state is None:
                self._last_seen.pop(uuid, None)
            elif now - seen > self.idle_timeout_s:
                self._drop(uuid)
                self._refuse(
                    state["client_id"],
                    "Upload dropped",
                    f"{state['filename'][:80]}: no data for {self.idle_timeout_s:g} s "
                    f"({state['transferred_bytes']} of {state['total_bytes']} bytes came)",
                )

    def _sweep_forever(self, loop: asyncio.AbstractEventLoop) -> None:
        try:
            self.sweep()
        finally:
            if not loop.is_closed():
                loop.call_later(SWEEP_PERIOD_S, self._sweep_forever, loop)


def install(server: viser.ViserServer, max_upload_bytes: int) -> ClientGuards:
    """Wrap ``server.gui``'s update and upload handlers with :class:`ClientGuards`' checks."""
    guards = ClientGuards(server, max_upload_bytes)
    ws = server._websock_server
    wrappers = {
        _messages.GuiUpdateMessage: ("_handle_gui_updates", guards.gui_update),
        _messages.FileTransferStartUpload: ("_handle_file_transfer_start", guards.upload_start),
        _messages.FileTransferPart: ("_handle_file_transfer_part", guards.upload_part),
    }
    for message_cls, (name, wrap) in wrappers.items():
        handlers = ws._incoming_handlers.get(message_cls, [])
        hits = [
            i
            for i, cb in enumerate(handlers)
            if getattr(cb, "__self__", None) is server.gui and cb.__name__ == name
        ]
        if len(hits) != 1:
            raise GuardError(
                f"viser {viser.__version__}: GuiApi.{name} is not registered for "
                f"{message_cls.__name__} as expected: the studio cannot check client input "
                "(studio/guards.py)"
            )
        handlers[hits[0]] = wrap(handlers[hits[0]])
    loop = ws._background_event_loop
    loop.call_soon_threadsafe(guards._sweep_forever, loop)
    return guards
