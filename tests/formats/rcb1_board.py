"""A simulated chain of RCB-1 boards behind a pseudo-terminal, speaking the documented protocol.

Each board keeps 40 motion slots of 100 poses (speed + 12 channel values), a pose count per slot,
the current pose, the home pose and the trims (RN-CMD). It answers a frame addressed to its id
with ``[id, 0x06]`` or ``[id, data…, sum]`` and, like the real board, stays silent on a frame it
rejects (bad checksum, a field out of range, an id not on the chain): the host times out.
"""

from __future__ import annotations

import logging
import os
import select
import threading
import tty
from dataclasses import dataclass, field

from engine.errors import FormatError
from engine.formats.khr1 import rcb1_protocol as p

log = logging.getLogger(__name__)


@dataclass
class Rcb1Board:
    """One RCB-1's memory (12 channels)."""

    board_id: int
    motions: dict[tuple[int, int], tuple[int, bytes]] = field(default_factory=dict)
    counts: dict[int, int] = field(default_factory=dict)
    current: bytes = bytes([90] * 12)
    home: bytes = bytes([90] * 12)
    trim: bytes = bytes([20] * 12)  # on the wire: trim + 20
    switches: int = 0

    def handle(self, f: bytes) -> bytes | None:
        """The reply to frame ``f`` addressed to this board, or None (rejected: silence)."""
        cmd, args = f[0], f[2:-1]
        if cmd == p.SET_MOTION_POS:
            slot, pos, speed, ch = args[0], args[1], args[2], bytes(args[3:15])
            if not _valid(slot=slot, pos=pos, speed=speed, channels=list(ch)):
                return None
            self.motions[(slot, pos)] = (speed, ch)
        elif cmd == p.GET_MOTION_POS:
            if not _valid(slot=args[0], pos=args[1]):
                return None
            speed, ch = self.motions.get((args[0], args[1]), (0, bytes(12)))
            return self._data(bytes([speed]) + ch)
        elif cmd == p.SET_COUNT:
            if not _valid(slot=args[0], count=args[1]):
                return None
            self.counts[args[0]] = args[1]
        elif cmd == p.GET_COUNT:
            if not _valid(slot=args[0]):
                return None
            return self._data(bytes([self.counts.get(args[0], 0)]))
        elif cmd in (p.GET_POS, p.GET_HOME, p.GET_TRIM):
            return self._data({p.GET_POS: self.current, p.GET_HOME: self.home}.get(cmd, self.trim))
        elif cmd == p.SET_POS:
            if not _valid(speed=args[0], channels=list(args[1:13])):
                return None
            self.current = bytes(args[1:13])
        elif cmd == p.SET_HOME:
            self.home = self.current
        elif cmd == p.SET_TRIM:
            if any(t > 39 for t in args[:12]):
                return None
            self.trim = bytes(args[:12])
        elif cmd == p.SET_SW:
            self.switches = args[0]
        elif cmd == p.GET_SW:
            return self._data(bytes([self.switches]))
        elif cmd == p.PLAY_MOTION:
            return self._play(args[0])
        else:
            return None
        return bytes([self.board_id, p.ACK])

    def _play(self, slot: int) -> bytes | None:
        n = self.counts.get(slot, 0)
        if not _valid(slot=slot) or n == 0:
            return None
        self.current = self.motions.get((slot, n - 1), (0, self.current))[1]
        return bytes([self.board_id, p.ACK])

    def _data(self, payload: bytes) -> bytes:
        body = bytes([self.board_id]) + payload
        return body + bytes([p.checksum(body)])


def _valid(**fields) -> bool:
    try:
        p.check_fields(**fields)
    except FormatError:
        return False
    return True


class Rcb1Chain:
    """Daisy-chained boards on one serial line: splits the byte stream into frames, dispatches."""

    def __init__(self, board_ids=p.BOARDS) -> None:
        self.boards = {i: Rcb1Board(i) for i in board_ids}
        self._buf = bytearray()
        self.rejected = 0

    def feed(self, data: bytes) -> bytes:
        """Consume received bytes; return every reply they produce."""
        self._buf += data
        out = bytearray()
        while self._buf:
            cmd = self._buf[0]
            n = p.REQUEST_LEN.get(cmd)
            if n is None:  # not a command byte: garbage or the tail of a broken frame
                del self._buf[0]
                self.rejected += 1
                continue
            restart = next((i for i in range(1, len(self._buf)) if self._buf[i] >= 0xE8), None)
            if restart is not None and restart < n:  # a new command began inside this frame
                del self._buf[:restart]
                self.rejected += 1
                continue
            if len(self._buf) < n:
                break
            f = bytes(self._buf[:n])
            del self._buf[:n]
            reply = self._dispatch(f)
            if reply is None:
                self.rejected += 1
            else:
                out += reply
        return bytes(out)

    def _dispatch(self, f: bytes) -> bytes | None:
        if f[-1] != p.checksum(f[:-1]) or len(f) < 3 or f[0] in (p.SET_ID, p.GET_ID):
            return None
        board = self.boards.get(f[1])
        return board.handle(f) if board else None


class PtyBoard:
    """A simulated RCB-1 chain served on a pseudo-terminal by a thread; ``port`` is its path.

    Use as a context manager; the host opens ``port`` with pyserial like a USB serial adapter.
    """

    def __init__(self, chain: Rcb1Chain | None = None) -> None:
        self.chain = chain or Rcb1Chain()
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)
        tty.setraw(self._master)
        self.port = os.ttyname(self._slave)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="rcb1-board", daemon=True)

    def __enter__(self) -> PtyBoard:
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        """Stop the board thread and close the pseudo-terminal."""
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=2.0)
        for fd in (self._master, self._slave):
            try:
                os.close(fd)
            except OSError as e:  # already closed
                log.debug("closing pty fd %d: %s", fd, e)

    def _run(self) -> None:
        while not self._stop.is_set():
            ready, _, _ = select.select([self._master], [], [], 0.05)
            if not ready:
                continue
            try:
                data = os.read(self._master, 4096)
            except OSError:  # the host side closed: wait for it to reopen
                self._stop.wait(0.05)
                continue
            reply = self.chain.feed(data)
            if reply:
                os.write(self._master, reply)
