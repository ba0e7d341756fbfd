"""The studio's whole-set commands of the library (docs/library.md): *Export set* and *Upload set to
board*, over the studio's :class:`studio.library_commands.LibraryCommands`.

*Export set* exports every slotted motion as ``gaitstudio library export`` writes them
(``engine.library_set.export_set_bytes``: the same file names and bytes) and bundles them into one
.zip built in memory, never on disk. *Upload set to board* sends them over the serial port the
studio was started with (``gaitstudio serve --board-port PORT``): a browser never names a port (a
page is a client like any other, docs/security.md). The upload runs on its own thread, one at a
time; the GUI callback that starts it returns at once and the result comes back through a callback.
"""

from __future__ import annotations

import io
import logging
import threading
import zipfile
from collections.abc import Callable
from dataclasses import dataclass

from engine.errors import LibraryError, StudioError
from engine.formats.khr1.exchange import FORMATS
from engine.library_set import SetExport, export_set_bytes, set_slots, upload_set
from engine.robot import Robot, load_robot
from studio.library_commands import LibraryCommands

log = logging.getLogger(__name__)

SET_FORMATS = FORMATS  # what `gaitstudio library export -f` accepts: hth-csv, rcb1-upload, rcb3
NO_PORT_HINT = "start the studio with --board-port to upload"
ZIP_TIME = (1980, 1, 1, 0, 0, 0)  # every entry's timestamp: the same set zips to the same bytes


@dataclass(frozen=True)
class SetZip:
    """An exported set as one download: the .zip's file ``name``, its bytes, and the export."""

    name: str
    data: bytes
    export: SetExport


@dataclass(frozen=True)
class Uploaded:
    """The result of an upload of the set: slot → (motion name, poses sent), or the ``error``."""

    slots: dict[int, tuple[str, int]]
    error: StudioError | None = None

    def text(self) -> str:
        """One line for a notice: the slots and poses sent, or why nothing (or not all) was."""
        if self.error is not None:
            return f"upload failed: {self.error}"
        sent = ", ".join(f"slot {s} ← {n!r} ({k} poses)" for s, (n, k) in self.slots.items())
        return f"uploaded {len(self.slots)} motion(s): {sent}"


def zip_files(files: dict[str, bytes]) -> bytes:
    """A deflated .zip of ``files`` (entry name → content, in the given order), built in memory."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        for name, data in files.items():
            z.writestr(zipfile.ZipInfo(name, ZIP_TIME), data, zipfile.ZIP_DEFLATED)
    return buf.getvalue()


class SetCommands:
    """Export and upload of the library's set; ``robot`` is the studio's model (its motions are
    exported with it, other robots' with their shipped model); ``board_port`` comes from the
    command line only (None: uploads are refused)."""

    def __init__(
        self, commands: LibraryCommands, robot: Robot, board_port: str | None = None
    ) -> None:
        self.commands, self.robot, self.board_port = commands, robot, board_port
        self._uploading = threading.Lock()  # held by the running upload's thread

    @property
    def uploading(self) -> bool:
        """Whether an upload of the set is running."""
        return self._uploading.locked()

    def export_zip(self, fmt: str) -> SetZip:
        """Every slotted motion exported in ``fmt`` (the edited one saved back first), zipped."""
        if fmt not in SET_FORMATS:
            raise LibraryError(
                f"unknown set format {str(fmt)[:40]!r}; formats: {list(SET_FORMATS)}"
            )
        self.commands.save_back()
        exported = export_set_bytes(self.commands.library, fmt, self._robots())
        return SetZip(f"gaitstudio-set-{fmt}.zip", zip_files(exported.files), exported)

    def start_upload(self, done: Callable[[Uploaded], None]) -> threading.Thread:
        """Start uploading the set to the board on a thread; ``done(result)`` is called from it.
        Refused at once (LibraryError) without a board port, without a slotted motion, or while
        another upload runs."""
        if self.board_port is None:
            raise LibraryError(f"no board port: {NO_PORT_HINT} (a browser cannot choose one)")
        slots = set_slots(self.commands.library)
        if not self._uploading.acquire(blocking=False):
            raise LibraryError("an upload of the set is already running; wait for its notice")
        try:
            self.commands.save_back()
        except BaseException:
            self._uploading.release()
            raise
        port = self.board_port

        def work() -> None:
            try:
                sent = upload_set(self.commands.library, port, self._robots())
                result = Uploaded({s: (slots.get(s, "?"), n) for s, n in sent.items()})
            except StudioError as e:
                log.info("upload of the set to %s failed: %s", port, e)
                result = Uploaded({}, e)
            except Exception as e:  # keep the studio alive; the traceback goes to the log
                log.exception("upload of the set to %s failed", port)
                result = Uploaded({}, StudioError(f"{type(e).__name__}: {e}"))
            finally:
                self._uploading.release()
            done(result)

        thread = threading.Thread(target=work, name="studio-upload-set", daemon=True)
        try:
            thread.start()
        except BaseException:  # no thread (e.g. out of threads): the next press may try again
            self._uploading.release()
            raise
        return thread

    def _robots(self) -> Callable[[str], Robot]:
        """Robot name → model: the studio's own for its name, else the shipped one (loaded once)."""
        loaded = {self.robot.name: self.robot}

        def robot_of(name: str) -> Robot:
            if name not in loaded:
                loaded[name] = load_robot(name)
            return loaded[name]

        return robot_of
