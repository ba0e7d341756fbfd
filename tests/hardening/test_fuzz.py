"""The fuzz suite (issue 19's must-show): the motion reader, the enhancer's settings, every
command's options and the board importers take generated hostile input with 0 tracebacks, 0
hangs, 0 outputs damaged and memory growth below 1 GB. Bounded in time here (small example
counts, deadlines); ``make bench`` (bench_fuzz) runs the same properties with many more."""

from __future__ import annotations

import contextlib
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from app.cli import build_parser, main
from engine.enhance import EnhanceSettings
from engine.errors import StudioError
from engine.formats.khr1.exchange import import_motion
from engine.formats.khr1.hth_csv import write_hth_csv
from engine.formats.khr1.rcb3 import write_rcb3
from engine.formats.native import load_motion, motion_from_dict
from engine.jobs.submission import checked_settings
from engine.robot import load_robot
from tests.hardening.fuzz import (
    MEMORY_GROWTH_MAX,
    MemoryWatch,
    fuzz_settings,
    hostile_number,
    hostile_text,
    json_values,
    no_hang,
)
from tests.hardening.helpers import ROOT, small_document, small_motion, write_document

PRECIOUS = "precious: an existing output a refused command must not touch\n"


@pytest.fixture(autouse=True)
def memory():
    """Every property: the process grows by less than 1 GB while it runs."""
    with MemoryWatch() as watch:
        yield watch
    assert watch.growth < MEMORY_GROWTH_MAX, f"grew {watch.growth / 2**20:.0f} MiB"


@pytest.fixture(scope="module")
def robots():
    """Both variants."""
    return {"khr1": load_robot("khr1"), "khr1-21": load_robot("khr1-21")}


@pytest.fixture(scope="module")
def files(tmp_path_factory, robots):
    """Inputs the generated command lines point at: good and bad files, a folder, outputs."""
    d = tmp_path_factory.mktemp("fuzz")
    write_document(d / "good.json", small_document())
    write_document(d / "good17.json", small_document("khr1"))
    write_document(d / "bad.json", small_document(interpolation_order=3.0))
    write_document(d / "s.json", {"max_iter": 1, "free_joints": ["left_knee"], "threads": 1})
    write_document(d / "badset.json", {"max_iter": "many", "settle_time": 1e9})
    write_hth_csv(small_motion("khr1"), robots["khr1"], d / "good.csv")
    write_rcb3(small_motion("khr1-21"), robots["khr1-21"], d / "good.RCB")
    (d / "dir").mkdir()
    (d / "out").mkdir()
    (d / "cwd").mkdir()
    return d


# --- the motion reader ---------------------------------------------------------------------------


def _mutate(text: str, edits: list[tuple[int, int, str]]) -> str:
    for pos, cut, insert in edits:
        p = pos % (len(text) + 1)
        text = text[:p] + insert + text[p + cut :]
    return text


edits = st.lists(
    st.tuples(st.integers(0, 10**6), st.integers(0, 8), hostile_text | hostile_number),
    min_size=1,
    max_size=6,
)


@fuzz_settings(examples=60, deadline_s=5)
@given(edits=edits)
def test_fuzz_motion_reader_text(tmp_path_factory, robots, edits):
    path = tmp_path_factory.getbasetemp() / "fuzz-motion.json"
    text = _mutate(json.dumps(small_document()), edits)
    path.write_text(text, encoding="utf-8", errors="surrogatepass")
    with no_hang():
        try:
            load_motion(path, robots["khr1-21"])  # a given robot: no reload per example
        except StudioError:
            pass


fields = st.sampled_from(
    ["format", "version", "robot", "name", "interpolation_order", "units", "joints", "meta",
     "keyframes", "tau", "support", "angles", "head_yaw"]
)  # fmt: skip


@fuzz_settings(examples=60, deadline_s=5)
@given(changes=st.lists(st.tuples(fields, json_values), min_size=1, max_size=4))
def test_fuzz_motion_reader_fields(robots, changes):
    doc = small_document()
    for field, value in changes:
        keys = doc.get("keyframes")
        ok = isinstance(keys, list) and len(keys) > 2 and all(isinstance(k, dict) for k in keys)
        if field in ("tau", "support", "angles") and ok:
            keys[1][field] = value
        elif field == "head_yaw" and ok and isinstance(keys[2].get("angles"), dict):
            keys[2]["angles"]["head_yaw"] = value
        else:
            doc[field] = value
    with no_hang():
        try:
            name = doc.get("robot")
            motion_from_dict(doc, robots.get(name) if isinstance(name, str) else None)
        except StudioError:
            pass


# --- the enhancer's settings ---------------------------------------------------------------------


def _num(text: str):
    """A hostile number string as the JSON value it reads as (or the string itself)."""
    try:
        return json.loads(text)
    except ValueError:
        return text


setting_names = st.sampled_from(sorted(EnhanceSettings().to_dict()) + ["bogus"])


@fuzz_settings(examples=80, deadline_s=5)
@given(values=st.dictionaries(setting_names, json_values | hostile_number.map(_num), max_size=5))
def test_fuzz_enhancer_settings(robots, values):
    with no_hang():
        try:
            s = checked_settings(values, small_motion(), robots["khr1-21"])
        except StudioError:
            return
    assert 0 <= s["settle_time"] <= 10 and 1e-4 <= s["sample_dt"] <= 1
    assert s["threads"] is None or 1 <= s["threads"] <= 256


# --- every command's options, in process ---------------------------------------------------------

# Commands with their positional arguments; options come from the parser, values from the lists.
COMMANDS = {
    "models list": [],
    "models show": ["{name}"],
    "motion step": [],
    "motion show": ["{motion}"],
    "motion validate": ["{motion}"],
    "simulate": ["{motion}"],
    "enhance": ["{motion}"],
    "export": ["{motion}"],
    "import": ["{board}"],
    "jobs submit": ["{motion}"],
    "jobs list": [],
    "jobs show": ["{id}"],
    "jobs cancel": ["{id}"],
    "jobs result": ["{id}"],
    "jobs report": ["{id}"],
}
SKIP_OPTIONS = {"--wait", "--port", "-h", "--help"}  # --wait follows a job that never runs here
PATHS = ["good.json", "good17.json", "bad.json", "s.json", "badset.json", "good.csv", "good.RCB",
         "dir", "missing.json", "no/such/x.json", "out/existing.json", "out/new.json"]  # fmt: skip
NAMES = ["khr1", "khr1-21", "khr9", "hth-csv", "rcb3", "rcb1-upload", "lm", "nlcg", "queued"]


def _options(command: str) -> list[str]:

    parser = build_parser()
    for word in command.split():
        action = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
        parser = action.choices[word]
    return sorted(
        o
        for a in parser._actions
        for o in a.option_strings
        if o.startswith("--") and o not in SKIP_OPTIONS
    )


def _value(files: Path):
    return (
        st.sampled_from(PATHS).map(lambda p: str(files / p))
        | st.sampled_from(NAMES)
        | hostile_number
        | hostile_text
    )


@st.composite
def command_lines(draw, files: Path):
    command = draw(st.sampled_from(sorted(COMMANDS)))
    argv = command.split()
    motions = ["good.json", "good17.json", "bad.json", "missing.json"]
    fill = {"motion": draw(st.sampled_from(motions)),
            "board": draw(st.sampled_from(["good.csv", "good.RCB", "good.json", "dir"])),
            "name": draw(st.sampled_from(NAMES + ["../models/khr1/khr1.toml"])),
            "id": draw(st.sampled_from(["1", "0", "-1", str(2**63), "x"]))}  # fmt: skip
    for pos in COMMANDS[command]:
        key = pos.strip("{}")
        argv.append(fill[key] if key in ("name", "id") else str(files / fill[key]))
    for option in draw(st.lists(st.sampled_from(_options(command)), max_size=4)):
        argv.append(option)
        if option not in ("--json", "--best", "--quiet", "--split", "--demo", "--no-verify"):
            argv.append(draw(_value(files)))
    if command == "enhance":  # a valid one may run: keep it short
        argv += ["--max-iter", "1", "--time-limit", "5", "--threads", "1"]
    if command in ("enhance", "export", "import", "motion step", "jobs result", "jobs report"):
        if "-o" not in argv and "--output" not in argv:
            argv += [
                "-o",
                str(files / draw(st.sampled_from(["out/existing.json", "out/new.json"]))),
            ]
    return argv


# 12 command lines in `make test` (~40 s on 2 cores); bench_fuzz (`make bench`) runs 20x as many
@fuzz_settings(examples=12, deadline_s=60)
@given(data=st.data())
def test_fuzz_every_command_in_process(files, capsys, data):
    argv = data.draw(command_lines(files))
    existing = files / "out" / "existing.json"
    existing.write_text(PRECIOUS)
    with no_hang(), contextlib.chdir(files / "cwd"):  # relative paths land in the test's folder
        try:
            rc = main(["--data-dir", str(files / "data"), *argv])
        except SystemExit as e:  # argparse: usage errors exit 2, --help 0
            rc = e.code
    out, err = capsys.readouterr()
    assert rc in (0, 1, 2), (argv, rc, err)
    assert "Traceback" not in err and "error: unexpected " not in err, (argv, err)
    if rc != 0:
        assert existing.read_text() == PRECIOUS, argv  # a refused command damaged no output
        assert err.strip(), argv  # and said why


# Commands that run until stopped (serve, worker, jobs watch), touch hardware (upload) or run the
# benchmarks: their options are fuzzed through the parser (its value types refuse bad ones).
PARSE_ONLY = {
    "serve": [],
    "worker": [],
    "jobs watch": ["{id}"],
    "upload": ["{motion}"],
    "bench": [],
}


@fuzz_settings(examples=40, deadline_s=10)
@given(data=st.data())
def test_fuzz_long_running_commands_options(files, capsys, data):

    command = data.draw(st.sampled_from(sorted(PARSE_ONLY)))
    argv = command.split() + [str(files / "good.json") for _ in PARSE_ONLY[command]]
    options = _options(command) or ["--no-such-option"]
    for option in data.draw(st.lists(st.sampled_from(options), max_size=4)):
        argv.append(option)
        if option not in ("--json", "--demo", "--no-verify", "--exit-when-idle"):
            argv.append(data.draw(_value(files)))
    try:
        build_parser().parse_args(argv)
    except SystemExit as e:
        assert e.code in (0, 2), argv
    assert "Traceback" not in capsys.readouterr().err


# --- a few real processes ---------------------------------------------------------------------


@fuzz_settings(examples=2, deadline_s=120)
@given(data=st.data())
def test_fuzz_commands_as_real_processes(files, data):
    argv = data.draw(command_lines(files))
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    cmd = [sys.executable, "-m", "app", "--data-dir", str(files / "data"), *argv]
    raw = [
        os.fsencode(a) if "\udcff" not in a else a.encode("utf-8", "surrogateescape") for a in cmd
    ]
    out = subprocess.run(
        raw, env=env, cwd=files / "cwd", capture_output=True, timeout=110, check=False
    )
    assert out.returncode in (0, 1, 2), (argv, out.stderr[-2000:])
    assert b"Traceback" not in out.stderr, (argv, out.stderr)
    assert b"error: unexpected " not in out.stderr, (argv, out.stderr)


# --- the board importers ---------------------------------------------------------------------


@fuzz_settings(examples=60, deadline_s=5)
@given(
    fmt=st.sampled_from(["good.csv", "good.RCB"]),
    edits=edits,
    robot=st.sampled_from(["khr1", "khr1-21"]),
)
def test_fuzz_board_importers(files, robots, fmt, edits, robot):
    src = files / fmt
    encoding = "ascii" if fmt.endswith(".csv") else "shift_jis"
    text = _mutate(src.read_bytes().decode(encoding), edits)
    path = files / f"fuzzed{src.suffix}"
    path.write_bytes(text.encode("utf-8", "surrogatepass") if encoding == "ascii" else
                     text.encode(encoding, "replace"))  # fmt: skip
    with no_hang():
        try:
            motion = import_motion(path, robots[robot])
        except StudioError:
            return
    assert motion.n_joints == robots[robot].n_joints
