"""The motion library: new, duplicate, rename, delete to the trash and restore, unique board
slots, bad names refused with nothing written, the whole set exported (all files or none) and
uploaded into a simulated RCB-1 chain."""

from __future__ import annotations

import numpy as np
import pytest

from app.cli import main
from engine import library_set
from engine.errors import LibraryError
from engine.formats.khr1.quantise import quantise_motion
from engine.formats.khr1.rcb1_serial import read_slot
from engine.library import Library
from engine.program import MotionDocument
from engine.robot import load_robot
from tests.formats.conftest import sway_motion
from tests.formats.rcb1_board import PtyBoard


@pytest.fixture(scope="module")
def khr1():
    return load_robot("khr1")


@pytest.fixture
def lib(tmp_path, khr1):
    lib = Library(tmp_path / "library")
    lib.new("sway", MotionDocument(sway_motion(khr1, 4, seed=1)), khr1)
    return lib


def _files(lib: Library) -> dict[str, bytes]:
    return {
        str(p.relative_to(lib.root)): p.read_bytes() for p in lib.root.rglob("*") if p.is_file()
    }


def test_new_duplicate_rename_delete_restore_lose_nothing(lib, khr1):
    original = lib.open("sway").drawn
    lib.duplicate("sway", "sway 2")
    lib.rename("sway 2", "Sway, slow")
    assert lib.names() == ["sway", "Sway, slow"]
    copy = lib.open("Sway, slow").drawn
    assert copy.name == "Sway, slow"
    np.testing.assert_array_equal(copy.theta, original.theta)
    lib.set_slot("Sway, slow", 7)
    trashed = lib.delete("Sway, slow")
    assert lib.names() == ["sway"] and lib.slots() == {}
    assert [t.name for t in lib.trash()] == ["Sway, slow"] and trashed.slot == 7
    assert lib.restore(trashed.id) == "Sway, slow"
    assert lib.slots() == {7: "Sway, slow"} and lib.trash() == []
    np.testing.assert_array_equal(lib.open("Sway, slow").drawn.theta, original.theta)
    entries = {e.name: e for e in lib.list(khr1)}
    assert entries["sway"].phases == 3 and entries["Sway, slow"].slot == 7


@pytest.mark.parametrize(
    ("call", "expected"),
    [
        (lambda lib, doc: lib.new("", doc), "1…80 characters"),
        (lambda lib, doc: lib.new("a/b", doc), "'/'"),
        (lambda lib, doc: lib.new(".hidden", doc), "must not start with a dot"),
        (lambda lib, doc: lib.new("x" * 81, doc), "1…80 characters"),
        (lambda lib, doc: lib.new("SWAY", doc), "'sway' exists"),
        (lambda lib, doc: lib.rename("sway", "bad\nname"), "a name cannot hold"),
        (lambda lib, doc: lib.rename("nope", "x"), "no motion named 'nope'"),
        (lambda lib, doc: lib.duplicate("sway", "sway"), "'sway' exists"),
        (lambda lib, doc: lib.set_slot("sway", 40), "0…39"),
        (lambda lib, doc: lib.set_slot("sway", True), "0…39"),
        (lambda lib, doc: lib.restore("20990101T000000Z"), "no deleted motion"),
    ],
)
def test_bad_names_and_slots_are_refused_and_nothing_changes(lib, khr1, call, expected):
    before = _files(lib)
    with pytest.raises(LibraryError, match=expected):
        call(lib, MotionDocument(sway_motion(khr1, 3, seed=2)))
    assert _files(lib) == before


def test_slots_are_unique(lib, khr1):
    lib.new("other", MotionDocument(sway_motion(khr1, 3, seed=3)), khr1)
    lib.set_slot("sway", 0)
    with pytest.raises(LibraryError, match="slot 0 is taken by 'sway'"):
        lib.set_slot("other", 0)
    lib.set_slot("sway", None)
    lib.set_slot("other", 0)
    assert lib.slots() == {0: "other"}


def test_the_whole_set_exports_together_and_uploads_into_its_slots(lib, khr1, tmp_path):
    lib.new("other", MotionDocument(sway_motion(khr1, 3, seed=3)), khr1)
    with pytest.raises(LibraryError, match="no motion of the library has a board slot"):
        library_set.export_set(lib, "hth-csv", tmp_path, load_robot)
    lib.set_slot("sway", 3)
    lib.set_slot("other", 12)
    out = tmp_path / "out"
    out.mkdir()
    files = library_set.export_set(lib, "rcb1-upload", out, load_robot)
    assert sorted(p.name for p in files) == ["03 sway.rcb1", "12 other.rcb1"]
    with pytest.raises(LibraryError, match="does not exist"):
        library_set.export_set(lib, "hth-csv", tmp_path / "missing", load_robot)
    with PtyBoard() as board:
        done = library_set.upload_set(lib, board.port, load_robot)
        back = {slot: read_slot(board.port, slot) for slot in (3, 12)}
    for slot, name in ((3, "sway"), (12, "other")):
        _, report = quantise_motion(lib.open(name).drawn, khr1, "rcb1-upload")
        assert done[slot] == report.poses.values.shape[0]
        np.testing.assert_array_equal(back[slot].values, report.poses.values)


def test_library_command(tmp_path, capsys):
    d = ["--data-dir", str(tmp_path)]
    assert main([*d, "library", "new", "wave", "--robot", "khr1"]) == 0
    assert main([*d, "library", "duplicate", "wave", "wave 2"]) == 0
    assert main([*d, "library", "rename", "wave 2", "bow"]) == 0
    assert main([*d, "library", "slot", "bow", "5"]) == 0
    assert main([*d, "library", "slot", "wave", "5"]) == 2
    assert "slot 5 is taken by 'bow'" in capsys.readouterr().err
    assert main([*d, "library", "delete", "bow"]) == 0
    trash_id = capsys.readouterr().out.split("restore ")[-1].strip()
    assert main([*d, "library", "restore", trash_id]) == 0
    out = tmp_path / "board"
    out.mkdir()
    assert main([*d, "library", "export", "-f", "hth-csv", "-o", str(out)]) == 0
    assert [p.name for p in out.iterdir()] == ["05 bow.csv"]
    assert main([*d, "library", "get", "bow", "-o", str(tmp_path / "bow.json")]) == 0
    assert main([*d, "library", "add", str(tmp_path / "bow.json")]) == 2  # the name is taken
    assert main([*d, "library", "add", str(tmp_path / "bow.json"), "--name", "bow 2"]) == 0
    capsys.readouterr()
    assert main([*d, "library", "list"]) == 0
    text = capsys.readouterr().out
    assert "3 motion(s)" in text and "bow 2" in text and "wave" in text


def test_the_set_is_bounded_by_its_slots_and_its_size(lib, khr1, monkeypatch):
    index = lib.root / "index.json"
    lib.new("other", MotionDocument(sway_motion(khr1, 3, seed=3)), khr1)
    lib.set_slot("sway", 3)
    text = index.read_text()
    for bad, expected in (('"sway": 40', "slot numbers 0…39"), ('"sway": 3, "other": 3', "same")):
        index.write_text(text.replace('"sway": 3', bad))
        with pytest.raises(LibraryError, match=expected):
            library_set.export_set_bytes(lib, "hth-csv", load_robot)
    index.write_text(text)
    exported = library_set.export_set_bytes(lib, "hth-csv", load_robot)
    assert list(exported.files) == ["03 sway.csv"] and exported.slots == {3: "sway"}
    monkeypatch.setattr(library_set, "MAX_SET_BYTES", len(exported.files["03 sway.csv"]) - 1)
    with pytest.raises(LibraryError, match="exceed .* at slot 3 \\('sway'\\)"):
        library_set.export_set_bytes(lib, "hth-csv", load_robot)
