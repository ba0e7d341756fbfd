"""The command line (issue 19 items 5 and 7, issue 16's CLI bullet): exit 2 and one line, never a
traceback; flags > --settings > defaults; outputs checked first; quiet pipes; the user's umask."""

from __future__ import annotations

import argparse
import json
import logging
import os
import subprocess
import sys
import time

import pytest

import app.commands.motion as motion_cmd
from app.cli import build_parser, command_named, configure_logging, main
from app.commands import COMMANDS
from app.commands.enhance import settings_from_args
from engine.jobs import JobStore
from tests.hardening.helpers import ROOT, small_document, write_document

ENV = {**os.environ, "PYTHONPATH": str(ROOT)}
ARM = {"free_joints": ["left_knee"], "threads": 1}


@pytest.fixture
def motion_file(tmp_path):
    """The small knee-bend motion as a native file."""
    return write_document(tmp_path / "small.json", small_document())


def _run(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def _parse(*argv) -> argparse.Namespace:
    return build_parser().parse_args(list(argv))


def _queued(data_dir) -> int:
    with JobStore.open(data_dir) as s:
        return len(s.list())


def test_settings_file_max_iter_not_overridden(tmp_path, motion_file, capsys):
    sfile = write_document(
        tmp_path / "s.json", {"max_iter": 2, "method": "nlcg", "time_limit": 60, **ARM}
    )
    s = settings_from_args(
        _parse("enhance", str(motion_file), "-o", "x.json", "--settings", str(sfile))
    )
    assert (s.max_iter, s.method, s.time_limit, s.free_joints) == (2, "nlcg", 60, ("left_knee",))
    flags = ("--max-iter", "5", "--method", "lm")
    s = settings_from_args(
        _parse("enhance", str(motion_file), "-o", "x", "--settings", str(sfile), *flags)
    )
    assert (s.max_iter, s.method, s.time_limit) == (5, "lm", 60)  # explicit flags win
    assert settings_from_args(_parse("enhance", str(motion_file), "-o", "x")).max_iter == 30
    # a real run: the file's budget of 1 iteration is what runs
    write_document(sfile, {"max_iter": 1, **ARM})
    out, log = tmp_path / "out.json", tmp_path / "log.jsonl"
    argv = [
        "enhance",
        str(motion_file),
        "-o",
        str(out),
        "--settings",
        str(sfile),
        "--log",
        str(log),
    ]
    rc, _, _ = _run(capsys, *argv, "--quiet")
    assert rc == 0 and out.is_file()
    iterations = [json.loads(line)["iteration"] for line in log.read_text().splitlines()]
    assert max(iterations) <= 1


def test_jobs_submit_settings_precedence(tmp_path, motion_file, capsys):
    sfile = write_document(tmp_path / "s.json", {"max_iter": 2, "method": "nlcg"})
    rc, out, _ = _run(capsys, "--data-dir", str(tmp_path), "jobs", "submit", str(motion_file),
                      "--settings", str(sfile), "--set", "max_iter=4", "--json")  # fmt: skip
    assert rc == 0
    job = json.loads(out)
    assert job["settings"]["max_iter"] == 4 and job["settings"]["method"] == "nlcg"
    rc, out, _ = _run(capsys, "--data-dir", str(tmp_path), "jobs", "submit", str(motion_file),
                      "--settings", str(sfile), "--max-iter", "3", "--json")  # fmt: skip
    assert rc == 0 and json.loads(out)["settings"]["max_iter"] == 3


@pytest.mark.parametrize(
    ("settings", "field"),
    [
        ({"max_iter": "2"}, "max_iter must be an integer"),
        ({"max_iter": 2.5}, "max_iter must be an integer"),
        ({"free_joints": 5}, "free_joints must be a list"),
        ({"free_keyframes": "abc"}, "free_keyframes must be a list"),
        ({"free_keyframes": ["a"]}, "free_keyframes must be a list of integers"),
        ({"weights": "x"}, "weights must be an object"),
        ({"fixed_duration": "yes"}, "fixed_duration must be true or false"),
        ({"method": 3}, "method must be a string"),
        ({"threads": True}, "threads must be an integer"),
        ([1, 2], "must be a JSON object"),
        ('{"max_iter": 1, "max_iter": 2}', "duplicate key 'max_iter'"),
    ],
)
def test_wrong_types_in_settings_refused_naming_the_field(
    tmp_path, motion_file, capsys, settings, field
):
    sfile = write_document(tmp_path / "s.json", settings)
    out = tmp_path / "out.json"
    rc, _, err = _run(capsys, "enhance", str(motion_file), "-o", str(out), "--settings", str(sfile))
    assert rc == 2 and field in err and "Traceback" not in err and not out.exists()
    rc, _, err = _run(capsys, "--data-dir", str(tmp_path), "jobs", "submit", str(motion_file),
                      "--settings", str(sfile))  # fmt: skip
    assert rc == 2 and field in err and _queued(tmp_path) == 0


def test_log_into_missing_folder(tmp_path, motion_file, capsys):
    out = tmp_path / "out.json"
    t0 = time.perf_counter()
    rc, _, err = _run(capsys, "enhance", str(motion_file), "-o", str(out),
                      "--log", str(tmp_path / "no" / "log.jsonl"))  # fmt: skip
    assert rc == 2 and "--log" in err and "does not exist" in err
    assert time.perf_counter() - t0 < 10 and not out.exists()


@pytest.mark.parametrize(
    "argv",
    [
        ["enhance", "{motion}", "-o", "{missing}"],
        ["motion", "step", "-o", "{missing}"],
        ["export", "{motion}", "-f", "hth-csv", "-o", "{missing}"],
        ["jobs", "result", "1", "-o", "{missing}"],
        ["jobs", "report", "1", "-o", "{missing}"],
    ],
)
def test_output_into_missing_folder_refused_at_once(tmp_path, motion_file, capsys, argv):
    missing = tmp_path / "no" / "such" / "out.file"
    argv = [a.format(motion=motion_file, missing=missing) for a in argv]
    rc, _, err = _run(capsys, "--data-dir", str(tmp_path), *argv)
    assert rc == 2 and "does not exist" in err and "Traceback" not in err


def test_priority_beyond_sqlite_integer(tmp_path, motion_file, capsys):
    base = ["--data-dir", str(tmp_path), "jobs", "submit", str(motion_file)]
    for value in (str(2**63), str(-(2**63) - 1), "9" * 5000, "１"):
        with pytest.raises(SystemExit) as e:
            main([*base, "--priority", value])
        assert e.value.code == 2
        assert "--priority" in capsys.readouterr().err
    assert _queued(tmp_path) == 0
    rc, _, _ = _run(capsys, *base, "--priority", str(2**63 - 1))
    assert rc == 0 and _queued(tmp_path) == 1


def test_non_utf8_name(tmp_path, motion_file):
    argv = [sys.executable, "-m", "app", "--data-dir", str(tmp_path), "jobs", "submit",
            str(motion_file), "--name"]  # fmt: skip
    out = subprocess.run(
        [*map(os.fsencode, argv), b"bad\xff"], env=ENV, check=False, capture_output=True
    )
    assert (
        out.returncode == 2 and b"not UTF-8 text" in out.stderr and b"Traceback" not in out.stderr
    )
    assert _queued(tmp_path) == 0


def test_settle_time_1e9_refused_at_submit_by_the_cli(tmp_path, motion_file, capsys):
    for item, reason in (
        ("settle_time=1e9", "settle_time must be in [0, 10] s"),
        ("sample_dt=1e-12", "sample_dt must be in [0.0001, 1] s"),
        ("threads=100000", "threads must be in [1, 256]"),
    ):
        rc, _, err = _run(capsys, "--data-dir", str(tmp_path), "jobs", "submit", str(motion_file),
                          "--set", item)  # fmt: skip
        assert rc == 2 and reason in err
    assert _queued(tmp_path) == 0


def test_jobs_show_prints_settings_one_per_line(tmp_path, motion_file, capsys):
    rc, out, _ = _run(capsys, "--data-dir", str(tmp_path), "jobs", "submit", str(motion_file),
                      "--max-iter", "2", "--json")  # fmt: skip
    job_id = json.loads(out)["id"]
    rc, out, _ = _run(capsys, "--data-dir", str(tmp_path), "jobs", "show", str(job_id))
    assert rc == 0
    lines = out.splitlines()
    assert "  settings:" in lines
    assert any(ln.split() == ["max_iter", "2"] for ln in lines)
    assert any(ln.split() == ["method", '"lm"'] for ln in lines)
    assert max(len(ln) for ln in lines) < 120
    rc, out, _ = _run(capsys, "--data-dir", str(tmp_path), "jobs", "show", str(job_id), "--json")
    assert json.loads(out)["settings"]["max_iter"] == 2  # --json stays for machines


def test_unexpected_error_is_one_line_and_exit_2(monkeypatch, motion_file, capsys):

    def bug(args):
        raise ZeroDivisionError("division by zero")

    monkeypatch.setattr(motion_cmd, "cmd_validate", bug)
    rc, _, err = _run(capsys, "motion", "validate", str(motion_file))
    assert rc == 2 and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert "unexpected ZeroDivisionError: division by zero (run with -v" in err
    rc, _, err = _run(capsys, "-v", "motion", "validate", str(motion_file))
    assert rc == 2 and "Traceback (most recent call last)" in err and "def bug" not in err
    assert 'raise ZeroDivisionError("division by zero")' in err


def test_closed_pipe_exits_quietly():
    cmd = f"set -o pipefail; {sys.executable} -m app models show khr1 | head -1"
    out = subprocess.run(
        ["bash", "-c", cmd], env=ENV, check=False, capture_output=True, text=True, cwd=ROOT
    )
    assert out.returncode == 0, out.stderr
    assert out.stderr == "" and out.stdout.startswith("khr1")


def test_no_info_lines_by_default_and_info_with_v(tmp_path):
    step = [sys.executable, "-m", "app", "motion", "step", "-o"]
    out = subprocess.run(
        [*step, str(tmp_path / "a.json")], env=ENV, check=False, capture_output=True, text=True
    )
    assert out.returncode == 0 and "INFO" not in out.stderr, out.stderr
    argv = [sys.executable, "-m", "app", "-v", "motion", "step", "-o", str(tmp_path / "b.json")]
    out = subprocess.run(argv, env=ENV, check=False, capture_output=True, text=True)
    assert out.returncode == 0 and "INFO engine.formats.native: saved motion" in out.stderr


def test_warnings_are_shown_without_v(capsys):

    configure_logging(0)
    assert logging.getLogger("engine.x").isEnabledFor(logging.WARNING)
    assert not logging.getLogger("engine.x").isEnabledFor(logging.INFO)
    configure_logging(1)
    assert logging.getLogger("engine.x").isEnabledFor(logging.INFO)
    configure_logging(0)


def test_files_written_with_the_users_umask(tmp_path, capsys):
    old = os.umask(0o027)
    try:
        out = tmp_path / "step.json"
        assert main(["motion", "step", "-o", str(out)]) == 0
        csv = tmp_path / "step.csv"
        assert main(["export", str(out), "-f", "hth-csv", "-o", str(csv)]) == 0
    finally:
        os.umask(old)
    capsys.readouterr()
    assert out.stat().st_mode & 0o777 == 0o640
    assert csv.stat().st_mode & 0o777 == 0o640


def test_a_refused_command_leaves_an_existing_output_unchanged(tmp_path, motion_file, capsys):
    out = tmp_path / "out.json"
    out.write_text("precious")
    bad = write_document(tmp_path / "bad.json", small_document(interpolation_order=3.0))
    for argv in (
        ["enhance", str(bad), "-o", str(out)],
        ["enhance", str(motion_file), "-o", str(out), "--max-iter", "-1"],
        ["enhance", str(motion_file), "-o", str(out), "--set-nothing"],
        ["import", str(bad), "-o", str(out)],
    ):
        try:
            rc = main(argv)
        except SystemExit as e:
            rc = e.code
        assert rc == 2
    capsys.readouterr()
    assert out.read_text() == "precious"


def test_non_utf8_data_dir_refused(tmp_path, motion_file, capsys):
    for argv in (
        ["--data-dir", "x\udcff", "jobs", "list"],
        ["jobs", "list", "--data-dir", "\udcff"],
    ):
        with pytest.raises(SystemExit) as e:
            main(argv)
        assert e.value.code == 2 and "not UTF-8 text" in capsys.readouterr().err


def _help_lines(parser: argparse.ArgumentParser) -> dict[str, str]:
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))  # noqa: SLF001
    return {a.dest: str(a.help) for a in sub._choices_actions}  # noqa: SLF001


def test_a_command_line_registers_only_the_command_it_names_with_the_same_help_lines():
    full = _help_lines(build_parser())
    assert full == {name: text for name, (_, text) in COMMANDS.items()}  # one table, every module
    assert _help_lines(build_parser(["--help"])) == full
    assert command_named(["-vv", "--data-dir", "enhance", "jobs", "list"]) == "jobs"
    assert command_named(["--data-dir=x", "-v", "simulate", "m.json"]) == "simulate"
    assert command_named(["--help"]) is None and command_named(["nonsense"]) is None
    parser = build_parser(["simulate", "m.json"])  # the named command is registered in full
    assert parser.parse_args(["simulate", "m.json", "--json"]).json is True


def test_help_lists_every_command_without_loading_mujoco_or_pinocchio():
    code = (
        "import sys\nfrom app.cli import main\ntry:\n    main(['--help'])\nexcept SystemExit:\n"
        "    pass\nprint(sorted(m for m in ('mujoco', 'pinocchio', 'placo') if m in sys.modules))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], env=ENV, cwd=ROOT, capture_output=True, text=True, check=True
    ).stdout
    assert out.strip().splitlines()[-1] == "[]"
    assert all(f"    {name}" in out for name in COMMANDS)
    rc = subprocess.run(
        [sys.executable, "-m", "app", "nonsense"], env=ENV, cwd=ROOT, capture_output=True,
        text=True, check=False,
    )  # fmt: skip
    assert rc.returncode == 2 and "invalid choice: 'nonsense'" in rc.stderr
