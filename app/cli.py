"""`gaitstudio`: one command, one subcommand per module in app/commands/."""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import sys
import traceback
from collections.abc import Sequence

from app.commands import COMMANDS
from app.inputs import utf8_text
from engine.errors import StudioError
from engine.paths import ENV_VAR

log = logging.getLogger("gaitstudio")


def build_parser(argv: Sequence[str] | None = None) -> argparse.ArgumentParser:
    """The argument parser: every command in full, or with ``argv`` only the command it names
    (the others by name and help line, their modules not imported: ``--help`` stays fast)."""
    parser = argparse.ArgumentParser(
        prog="gaitstudio",
        description="Author, simulate, enhance and export keyframe gaits for humanoid robots.",
    )
    parser.add_argument("-v", "--verbose", action="count", default=0, help="more log output")
    parser.add_argument(
        "--data-dir",
        type=utf8_text,
        default=None,  # engine.paths.data_dir resolves $GAITSTUDIO_DATA, then the user's
        help="data directory (job store, autosaves); default $GAITSTUDIO_DATA, else the user's",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    wanted = None if argv is None else command_named(argv)
    for name, (module, text) in COMMANDS.items():
        if argv is None or name == wanted:
            importlib.import_module(f"app.commands.{module}").register(sub)
        else:
            sub.add_parser(name, help=text)
    return parser


def command_named(argv: Sequence[str]) -> str | None:
    """The command ``argv`` names (its first word after the global options), else None."""
    words = iter(argv)
    for word in words:
        if word == "--data-dir":
            next(words, None)
        elif not word.startswith("-"):
            return word if word in COMMANDS else None
    return None


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the process exit status.

    Errors in what the user gave (StudioError) and unexpected ones end with exit 2 and one line
    on stderr; ``-v`` adds the traceback of an unexpected error (a bug). A closed stdout (``|
    head``) ends quietly with 0. Logging: warnings always, INFO with ``-v``, DEBUG with ``-vv``.
    """
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(argv)
    args = parser.parse_args(argv)
    configure_logging(args.verbose)
    previous = os.environ.get(ENV_VAR)
    if getattr(args, "data_dir", None):  # imported robots (<data dir>/robots) are found there,
        os.environ[ENV_VAR] = args.data_dir  # also by the workers this command starts
    command = getattr(args, "command", "?")
    try:
        status = int(args.func(args) or 0)
        sys.stdout.flush()  # a closed pipe shows here, not at interpreter exit
        return status
    except BrokenPipeError:
        _silence_stdout()
        return 0
    except StudioError as e:
        _error(f"gaitstudio {command}: error: {e}")
        return 2
    except KeyboardInterrupt:
        _error(f"gaitstudio {command}: interrupted")
        return 130
    except RecursionError as e:  # e.g. a structure too deep for a library
        return _unexpected(command, e, args.verbose)
    except Exception as e:  # noqa: BLE001 - the one place every unexpected error ends
        return _unexpected(command, e, args.verbose)
    finally:  # main() called in process (tests) leaves the environment as it was
        if previous is None:
            os.environ.pop(ENV_VAR, None)
        else:
            os.environ[ENV_VAR] = previous


def configure_logging(verbose: int) -> None:
    """Warnings always; INFO with -v, DEBUG with -vv (the root logger, stderr)."""
    level = logging.WARNING if not verbose else logging.INFO if verbose == 1 else logging.DEBUG
    root = logging.getLogger()
    if not root.handlers:
        logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s")
    root.setLevel(level)


def _unexpected(command: str, e: BaseException, verbose: int) -> int:
    """Exit 2 with one line naming the error; the traceback only with -v."""
    if verbose:
        traceback.print_exception(type(e), e, e.__traceback__, file=sys.stderr)
    text = str(e).splitlines()[0][:300] if str(e) else ""
    _error(
        f"gaitstudio {command}: error: unexpected {type(e).__name__}"
        + (f": {text}" if text else "")
        + ("" if verbose else " (run with -v for the traceback)")
    )
    return 2


def _error(line: str) -> None:
    """One line on stderr, whatever the text holds (lone surrogates are escaped)."""
    try:
        sys.stderr.write(line.encode("utf-8", "backslashreplace").decode("utf-8") + "\n")
        sys.stderr.flush()
    except (OSError, ValueError):
        pass


def _silence_stdout() -> None:
    """After EPIPE on stdout: point it at /dev/null so the exit flush cannot fail again."""
    try:
        fd = sys.stdout.fileno()
    except (OSError, ValueError, AttributeError):
        return  # not a real file (captured output): nothing to flush at exit
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, fd)
    os.close(devnull)


if __name__ == "__main__":
    sys.exit(main())
