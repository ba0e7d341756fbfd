"""The studio's *Board set* (issue #15): *Upload set to board* from a real `gaitstudio serve
--board-port` process, clicked over a real websocket, writes every slotted motion into the
simulated RCB-1 chain (tests/formats/rcb1_board.py); refused without a slot or a port; a port that
does not answer is reported, not raised; the set's .zip holds what `library export` writes."""

from __future__ import annotations

import asyncio
import io
import re
import subprocess
import sys
import time
import zipfile

import numpy as np
import pytest

from engine import library_set
from engine.errors import FormatError, LibraryError
from engine.formats.khr1.quantise import quantise_motion
from engine.formats.khr1.rcb1_serial import read_slot
from engine.library import Library
from engine.program import MotionDocument
from engine.robot import load_robot
from studio import documents
from studio.library_commands import LibraryCommands
from studio.library_set import SetCommands, Uploaded
from studio.session import Session
from tests.formats.conftest import sway_motion
from tests.formats.rcb1_board import PtyBoard
from tests.studio.wsclient import Client

UPLOAD = "Upload set to board"


@pytest.fixture(scope="module")
def khr1():
    return load_robot("khr1")


@pytest.fixture(scope="module")
def robot():
    return load_robot("khr1-21")


def _library(root, khr1) -> Library:
    lib = Library(root)
    lib.new("sway", MotionDocument(sway_motion(khr1, 4, seed=1)), khr1)
    lib.new("other", MotionDocument(sway_motion(khr1, 3, seed=3)), khr1)
    return lib


def test_refused_without_a_port_or_a_slot_and_a_dead_port_is_reported(tmp_path, robot, khr1):
    lib = _library(tmp_path / "library", khr1)
    commands = LibraryCommands(Session(robot, documents.new_motion(robot)), lib)
    results: list[Uploaded] = []
    with pytest.raises(LibraryError, match="--board-port"):
        SetCommands(commands, robot, None).start_upload(results.append)
    dead = SetCommands(commands, robot, str(tmp_path / "no-such-tty"))
    for refused in (lambda: dead.start_upload(results.append), lambda: dead.export_zip("rcb3")):
        with pytest.raises(LibraryError, match="no motion of the library has a board slot"):
            refused()
    with pytest.raises(LibraryError, match="unknown set format 'json'"):
        dead.export_zip("json")
    lib.set_slot("sway", 3)
    lib.set_slot("other", 12)
    dead.start_upload(results.append).join(30)
    assert not dead.uploading and len(results) == 1
    assert isinstance(results[0].error, FormatError) and results[0].slots == {}
    assert "cannot open the serial port" in results[0].text()
    z = dead.export_zip("hth-csv")  # the zip holds exactly what the CLI's export writes
    out = tmp_path / "out"
    out.mkdir()
    written = {
        p.name: p.read_bytes() for p in library_set.export_set(lib, "hth-csv", out, load_robot)
    }
    with zipfile.ZipFile(io.BytesIO(z.data)) as archive:
        assert {n: archive.read(n) for n in archive.namelist()} == written
    assert (
        list(written) == ["03 sway.csv", "12 other.csv"] and z.name == "gaitstudio-set-hth-csv.zip"
    )


def _serve(data_dir, board_port: str) -> tuple[subprocess.Popen, str]:
    """A `gaitstudio serve --board-port` process and its websocket URL (token included)."""
    cmd = [sys.executable, "-m", "app", "--data-dir", str(data_dir), "serve", "--port", "0"]
    proc = subprocess.Popen(
        [*cmd, "--workers", "0", "--board-port", board_port],
        stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True,
    )  # fmt: skip
    deadline = time.monotonic() + 90
    while time.monotonic() < deadline:
        line = proc.stderr.readline()
        if not line and proc.poll() is not None:
            break
        m = re.search(r"studio on http://127\.0\.0\.1:(\d+)/\?token=([\w.~-]+)", line)
        if m:
            return proc, f"ws://127.0.0.1:{m.group(1)}/?token={m.group(2)}"
    proc.kill()
    raise AssertionError(f"no studio URL in the log (exit {proc.poll()})")


def test_serve_board_port_uploads_the_set_into_the_board(tmp_path, khr1):
    lib = _library(tmp_path / "library", khr1)
    lib.set_slot("sway", 3)
    lib.set_slot("other", 12)
    with PtyBoard() as board:
        proc, url = _serve(tmp_path, board.port)
        try:

            async def click_upload() -> dict:
                async with Client(url) as c:
                    await c.wait_widgets(UPLOAD)
                    assert c.widgets[UPLOAD]["props"]["disabled"] is False
                    await c.set_value(UPLOAD, True)
                    return await c.wait_notice("Set uploaded", timeout_s=60)

            notice = asyncio.run(click_upload())
        finally:
            proc.terminate()
            proc.wait(10)
        back = {slot: read_slot(board.port, slot) for slot in (3, 12)}
    for slot, name in ((3, "sway"), (12, "other")):
        _, report = quantise_motion(lib.open(name).drawn, khr1, "rcb1-upload")
        n = report.poses.values.shape[0]
        assert f"slot {slot} ← {name!r} ({n} poses)" in notice["props"]["body"]
        np.testing.assert_array_equal(back[slot].values, report.poses.values)
