"""`gaitstudio jobs`: submit enhancer runs to the job store, list, show, watch, cancel, fetch."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

from app.commands import help_of
from app.inputs import SQLITE_INT_MAX, check_writable, int_in, robot_by_name, sqlite_int, utf8_text
from app.output import print_json, print_settings, print_table
from app.robot_options import (
    add_program_options,
    add_robot_options,
    export_aware_of,
    other_sets,
    robot_from_args,
)
from engine.errors import EnhanceError, JobError
from engine.formats import strict_json
from engine.formats.document import save_document
from engine.jobs import EventFeed, Job, JobState, JobStore
from engine.jobs.events import TERMINAL_KINDS
from engine.jobs.schema import init_store
from engine.jobs.submission import load_checked_document, prepare_program
from engine.paths import job_store_path
from engine.reporting import write_job_report


def data_dir_parent() -> argparse.ArgumentParser:
    """A parent parser so ``--data-dir`` also works after the subcommand."""
    p = argparse.ArgumentParser(add_help=False)
    p.add_argument(
        "--data-dir",
        type=utf8_text,
        default=argparse.SUPPRESS,
        help="data directory (job store); see gaitstudio -h",
    )
    return p


def register(sub: argparse._SubParsersAction) -> None:
    """Add `jobs` and its subcommands to the command line."""
    p = sub.add_parser("jobs", help=help_of("jobs"))
    common = data_dir_parent()
    jsub = p.add_subparsers(dest="jobs_command", metavar="ACTION")
    jsub.required = True

    s = jsub.add_parser(
        "submit",
        parents=[common],
        help="queue the making of a board program of a motion file (as `enhance` makes it)",
    )
    s.add_argument("motion", type=Path, help="motion file (native format, version 1 or 2)")
    s.add_argument("--robot", help="robot variant the motion must be for (default: its own)")
    s.add_argument("--method", choices=["lm", "nlcg"], help="enhancer method")
    s.add_argument("--max-iter", type=int, help="iteration budget")
    s.add_argument("--time-limit", type=float, help="time budget [s]")
    s.add_argument("--settings", type=Path, help="JSON file of enhancer settings")
    s.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="one enhancer setting (VALUE is JSON, else a string); repeatable",
    )
    s.add_argument(
        "--subdivide",
        type=int_in(1, 1000),
        default=None,
        help="program parts per drawn phase (default: as `enhance`, as many as help and fit)",
    )
    add_program_options(s, None)  # None: as `enhance` (hth-csv), after --settings
    add_robot_options(s)
    s.add_argument("--name", type=utf8_text, default="", help="job name (default: the motion's)")
    s.add_argument("--priority", type=sqlite_int, default=0, help="higher runs first")
    s.add_argument("--max-attempts", type=int_in(1, 1000), default=3, help="tries before it fails")
    s.add_argument("--wait", action="store_true", help="follow the job until it ends")
    s.add_argument("--json", action="store_true", help="print the new job as JSON")
    s.set_defaults(func=cmd_submit)

    ls = jsub.add_parser("list", parents=[common], help="list jobs, newest first")
    ls.add_argument("--state", action="append", choices=[str(x) for x in JobState])
    ls.add_argument("--limit", type=int_in(1, SQLITE_INT_MAX), default=50)
    ls.add_argument("--json", action="store_true")
    ls.set_defaults(func=cmd_list)

    sh = jsub.add_parser("show", parents=[common], help="a job's settings, χ history and result")
    sh.add_argument("id", type=sqlite_int)
    sh.add_argument("--json", action="store_true")
    sh.set_defaults(func=cmd_show)

    w = jsub.add_parser("watch", parents=[common], help="follow a job's χ live until it ends")
    w.add_argument("id", type=sqlite_int)
    w.add_argument("--json", action="store_true", help="one JSON event per line")
    w.set_defaults(func=cmd_watch)

    c = jsub.add_parser("cancel", parents=[common], help="cancel queued or running jobs")
    c.add_argument("ids", type=sqlite_int, nargs="+")
    c.add_argument("--json", action="store_true")
    c.set_defaults(func=cmd_cancel)

    r = jsub.add_parser(
        "result", parents=[common], help="write the drawn motion with the job's board program"
    )
    r.add_argument("id", type=sqlite_int)
    r.add_argument("-o", "--output", type=Path, required=True, help="motion file to write")
    r.add_argument("--best", action="store_true", help="accept the best so far if unfinished")
    r.set_defaults(func=cmd_result)

    i = jsub.add_parser(
        "init",
        parents=[common],
        help="create the job store, or replace an unusable one (moved aside, never deleted)",
    )
    i.set_defaults(func=cmd_init)

    # the self-contained HTML report of a job (engine/reporting)
    rp = jsub.add_parser("report", parents=[common], help="write a job's HTML report")
    rp.add_argument("id", type=sqlite_int)
    rp.add_argument("-o", "--output", type=Path, required=True, help="HTML file to write")
    rp.set_defaults(func=cmd_report)


def _store(args: argparse.Namespace) -> JobStore:
    return JobStore.open(args.data_dir)


def _settings_from_args(args: argparse.Namespace) -> dict[str, Any]:
    values: dict[str, Any] = {}
    if args.settings:
        try:
            text = args.settings.read_text(encoding="utf-8")
        except OSError as e:
            raise EnhanceError(f"{args.settings}: cannot read settings: {e.strerror}") from e
        except UnicodeDecodeError as e:
            raise EnhanceError(f"{args.settings}: not UTF-8 text: {e}") from e
        data = strict_json.loads(text, str(args.settings), EnhanceError)
        if not isinstance(data, dict):
            raise EnhanceError(f"{args.settings}: settings must be a JSON object")
        values.update(data)
    for item in other_sets(args):
        key, sep, raw = item.partition("=")
        if not sep or not key:
            raise EnhanceError(f"--set {item!r}: expected KEY=VALUE")
        try:
            values[key] = strict_json.loads(raw, f"--set {key}", EnhanceError)
        except EnhanceError:
            values[key] = utf8_or_refuse(raw, f"--set {key}")
    for key in ("method", "max_iter", "time_limit", "robust", "robust_seed"):
        if getattr(args, key, None) is not None:
            values[key] = getattr(args, key)
    return values


def utf8_or_refuse(text: str, where: str) -> str:
    """``text`` if UTF-8 can hold it, else an EnhanceError naming ``where``."""
    try:
        return utf8_text(text)
    except argparse.ArgumentTypeError as e:
        raise EnhanceError(f"{where}: {e}") from None


def cmd_submit(args: argparse.Namespace) -> int:
    """Check the motion, robot and settings; queue the job only if all are valid."""

    if not args.motion.is_file():
        raise JobError(f"{args.motion}: motion file not found")
    if args.robot is not None:
        robot_by_name(args.robot)  # a registered name: workers load robots by name
    doc = load_checked_document(args.motion, args.robot)
    motion = doc.drawn
    robot = robot_from_args(args, motion, only_model_names=True)
    board = {"board_format": args.board_format, "profile": args.profile}
    board |= {
        "parts": args.subdivide,
        "export_aware": None if export_aware_of(args, robot) else False,
    }
    doc, settings = prepare_program(doc, _settings_from_args(args), robot, **board)
    with _store(args) as store:
        job = store.submit(
            doc,
            settings,
            name=args.name or motion.name or args.motion.stem,
            priority=args.priority,
            max_attempts=args.max_attempts,
        )
        if args.json:
            print_json(job.summary(), sys.stdout)
        else:
            warm = ", from its program" if doc.program is not None else ""
            print(
                f"job {job.id} queued ({robot.model_id}, {job.settings.get('method')}, "
                f"{_program_line(job)}{warm})"
            )
        if args.wait:
            return _follow(store, job.id, as_json=False, quiet=args.json)
    return 0


def cmd_list(args: argparse.Namespace) -> int:
    """Print the jobs as a table or JSON."""
    with _store(args) as store:
        jobs = store.list(args.state, args.limit)
        if args.json:
            print_json([j.summary() for j in jobs], sys.stdout)
            return 0
        rows = [_row(j) for j in jobs]
    print_table(
        ["id", "name", "robot", "state", "tries", "best χ", "worker", "age"], rows, sys.stdout
    )
    return 0


def _row(j: Job) -> list[Any]:
    age = _duration(time.time() - j.created_at)
    chi = "" if j.best_chi is None else f"{j.best_chi:.5g}"
    return [
        j.id,
        j.name,
        j.robot,
        str(j.state),
        f"{j.attempts}/{j.max_attempts}",
        chi,
        j.worker or "",
        age,
    ]


def _duration(seconds: float) -> str:
    if seconds < 120:
        return f"{seconds:.0f}s"
    if seconds < 7200:
        return f"{seconds / 60:.0f}m"
    return f"{seconds / 3600:.1f}h"


def cmd_show(args: argparse.Namespace) -> int:
    """Print one job: its state, settings, χ history and result."""
    with _store(args) as store:
        job = store.get(args.id)
        history = store.history(args.id)
    if args.json:
        data = {**job.summary(), "program": job.program_summary()}
        print_json({**data, "history": [h.to_dict() for h in history]}, sys.stdout)
        return 0
    print(f"job {job.id} {job.name!r}: {job.state}, attempt {job.attempts}/{job.max_attempts}")
    print(f"  robot {job.robot}")
    print_settings(job.settings)
    print(f"  program: {_program_line(job)}, χ {_g(job.program_summary()['chi'])}")
    if job.error:
        print(f"  reason: {job.error}")
    if job.result:
        r = job.result
        print(
            f"  result: {r['status']}: χ {_g(r['chi_initial'])} -> {_g(r['chi_final'])} "
            f"in {r['iterations']} iterations, {r['simulations']} simulations"
        )
    if history:
        rows = [
            [
                h.iteration,
                h.attempt,
                _g(h.chi),
                _g(h.grad_norm, 3),
                _g(h.step, 3),
                h.simulations,
                f"{h.wall_time:.1f}",
                "yes" if h.fell else "",
            ]
            for h in history
        ]
        heads = ["iter", "try", "χ", "|∇χ|", "step", "sims", "time [s]", "fell"]
        print_table(heads, rows, sys.stdout)
    return 0


def _program_line(job: Job) -> str:
    p = job.program_summary()
    how = "as the board plays it" if p["export_aware"] else "keyframes as they are"
    prof = f" ({p['profile']} profile)" if p["profile"] else ""
    return f"{p['parts']} part(s) per phase for {p['board_format']}{prof}, {how}"


def _g(x: float | None, digits: int = 6) -> str:
    return "-" if x is None else f"{x:.{digits}g}"


def cmd_watch(args: argparse.Namespace) -> int:
    """Follow a job's events until it ends, printing χ as it falls."""
    with _store(args) as store:
        return _follow(store, args.id, as_json=args.json)


def _follow(store: JobStore, job_id: int, *, as_json: bool, quiet: bool = False) -> int:
    job = store.get(job_id)
    budget = int(job.settings.get("max_iter") or 0)
    feed = EventFeed(store, job_id)
    for event in feed.follow():
        if as_json:
            print(json.dumps(event.to_dict()), flush=True)
        elif not quiet:
            _print_event(event.kind, event.data, budget)
    job = store.get(job_id)
    if not as_json and not quiet:
        print(f"job {job.id} {job.state}" + (f": {job.error}" if job.error else ""))
    return 0 if job.state == JobState.SUCCEEDED else 1


def _print_event(kind: str, data: dict[str, Any], budget: int) -> None:
    if kind == "iteration":
        i, width = data["iteration"], 30
        filled = min(width, round(width * i / budget)) if budget else 0
        bar = "#" * filled + "." * (width - filled)
        fell = "  (fell)" if data["fell"] else ""
        print(
            f"[{bar}] {i:>4}/{budget}  χ {_g(data['chi'])}  |∇χ| {_g(data['grad_norm'], 3)}"
            f"  {data['wall_time']:.1f} s{fell}",
            flush=True,
        )
    elif kind not in TERMINAL_KINDS:
        detail = ", ".join(f"{k} {v}" for k, v in data.items() if v not in (None, ""))
        print(f"{kind}" + (f": {detail}" if detail else ""), flush=True)


def cmd_cancel(args: argparse.Namespace) -> int:
    """Cancel each job (queued: at once; running: its worker stops between gradient batches)."""
    out, status = [], 0
    with _store(args) as store:
        for job_id in args.ids:
            try:
                job = store.cancel(job_id)
            except JobError as e:
                print(f"gaitstudio jobs cancel: {e}", file=sys.stderr)
                status = 2
                continue
            out.append(job.summary())
            if not args.json:
                word = "cancelled" if job.state == JobState.CANCELLED else "cancel requested"
                print(f"job {job.id}: {word}")
    if args.json:
        print_json(out, sys.stdout)
    return status


def cmd_result(args: argparse.Namespace) -> int:
    """Write the job's drawn motion with its board program (or, with --best, the best so far)
    attached, as a version 2 document."""

    check_writable(args.output, "-o")
    with _store(args) as store:
        job = store.get(args.id)
    if job.state != JobState.SUCCEEDED and not args.best:
        why = f" ({job.error})" if job.error else ""
        raise JobError(
            f"job {job.id} is {job.state}, not succeeded{why}; --best takes the best so far"
        )
    robot = job.robot_model()
    doc = job.document(robot)  # JobError before any motion; the drawn motion as submitted
    save_document(doc, args.output, robot)  # atomic: a killed earlier write's temp is removed
    p = doc.program
    assert p is not None  # Job.document attaches one
    print(
        f"job {job.id}: wrote {args.output} (drawn motion with a program of {p.parts} part(s) "
        f"per phase for {p.board_format}, χ {_g(p.chi)})"
    )
    return 0


def cmd_init(args: argparse.Namespace) -> int:
    """Create the job store, keep a usable one, or move an unusable one aside and start anew."""

    print(init_store(job_store_path(args.data_dir)))
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    """Write the job's report (χ per iteration, feet before/after, settings) as HTML."""

    check_writable(args.output, "-o")
    with _store(args) as store:
        write_job_report(store, args.id, args.output)
    print(f"job {args.id}: wrote {args.output}")
    return 0
