"""The one atomic writer: whole-or-nothing, umask, stale temporaries of a killed writer removed."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from engine.errors import FormatError
from engine.fileio import write_atomic, write_atomic_files


def test_writes_text_and_bytes_with_the_umask(tmp_path):
    old = os.umask(0o027)
    try:
        p = write_atomic(tmp_path / "a.txt", "héllo")
        q = write_atomic(tmp_path / "b.bin", b"\x00\x01")
    finally:
        os.umask(old)
    assert p.read_text(encoding="utf-8") == "héllo"
    assert q.read_bytes() == b"\x00\x01"
    assert p.stat().st_mode & 0o777 == 0o640


def test_replacing_keeps_the_mode(tmp_path):
    p = tmp_path / "a.txt"
    p.write_text("old")
    p.chmod(0o600)
    write_atomic(p, "new")
    assert p.read_text() == "new" and p.stat().st_mode & 0o777 == 0o600


def test_missing_folder_raises_the_given_error_and_writes_nothing(tmp_path):
    keep = tmp_path / "keep.txt"
    keep.write_text("saved")
    with pytest.raises(FormatError, match="does not exist"):
        write_atomic_files({keep: "new", tmp_path / "nope" / "x.txt": "y"}, FormatError)
    assert keep.read_text() == "saved"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.txt"]


def test_temporary_of_a_killed_writer_is_removed_by_the_next_write(tmp_path):
    dead = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"],
        capture_output=True,
        text=True,
        check=True,
    )
    stale = tmp_path / f".out.json.{dead.stdout.strip()}.abc123.tmp"
    stale.write_text("half")
    live = tmp_path / f".out.json.{os.getpid()}.zzz.tmp"  # a writer still running: kept
    live.write_text("busy")
    write_atomic(tmp_path / "out.json", "{}")
    assert not stale.exists() and live.exists()
