"""The data directory: --data-dir, then $GAITSTUDIO_DATA, then the user's data directory."""

from __future__ import annotations

import platformdirs
import pytest

from engine.errors import JobError
from engine.paths import data_dir, job_store_path


def test_explicit_directory_wins_over_environment(tmp_path, monkeypatch):
    monkeypatch.setenv("GAITSTUDIO_DATA", str(tmp_path / "env"))
    assert data_dir(tmp_path / "arg") == tmp_path / "arg"
    assert (tmp_path / "arg").is_dir()


def test_environment_used_without_explicit_directory(tmp_path, monkeypatch):
    monkeypatch.setenv("GAITSTUDIO_DATA", str(tmp_path / "env"))
    assert job_store_path(None) == tmp_path / "env" / "jobs.sqlite3"


def test_default_is_the_user_data_directory(monkeypatch):
    monkeypatch.delenv("GAITSTUDIO_DATA", raising=False)
    expected = platformdirs.user_data_dir("gaitstudio")
    assert str(data_dir(None, create=False)) == expected


def test_a_file_in_place_of_the_directory_is_refused(tmp_path):
    (tmp_path / "f").write_text("x")
    with pytest.raises(JobError, match="not a directory"):
        data_dir(tmp_path / "f")
