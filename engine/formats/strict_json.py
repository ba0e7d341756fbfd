"""A strict JSON reader for the files users give gaitstudio (motions, settings).

Python's ``json`` accepts what these files must not hold, or fails with the wrong exception:
duplicate keys (the last one silently wins), numbers of thousands of digits (``OverflowError``
or, past Python's int-string conversion limit, ``ValueError``), nesting deep enough for a
``RecursionError``, and lone surrogates (``"\\ud800"``) that no UTF-8 file can hold and that
fail only when the result is written. :func:`loads` refuses each of them with the error class
given (a StudioError subclass), naming the source, and :func:`check_text` finds lone surrogates
in any decoded document (e.g. one from the studio).
"""

from __future__ import annotations

import json
import re
from typing import Any

from engine.errors import FormatError, StudioError

MAX_DEPTH = 32  # nesting of arrays/objects; a motion document needs 4
MAX_NUMBER_CHARS = 64  # characters of one number token; a float64 needs at most 24
_TOKENS = re.compile(r'"(?:[^"\\]|\\.)*"|[\[\]{}]', re.DOTALL)


def loads(text: str, source: str, error: type[StudioError] = FormatError) -> Any:
    """Parse ``text`` as JSON, refusing duplicate keys, huge numbers, deep nesting, surrogates."""
    depth = nesting_depth(text)
    if depth > MAX_DEPTH:
        raise error(f"{source}: JSON nested {depth} levels deep; at most {MAX_DEPTH} are allowed")

    def pairs(items: list[tuple[str, Any]]) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for key, value in items:
            if key in out:
                raise error(f"{source}: duplicate key {_show(key)} in one JSON object")
            out[key] = value
        return out

    def number(kind: type):
        def parse(token: str):
            if len(token) > MAX_NUMBER_CHARS:
                raise error(
                    f"{source}: a number of {len(token)} characters ({token[:12]}…); "
                    f"at most {MAX_NUMBER_CHARS} are allowed"
                )
            return kind(token)

        return parse

    try:
        data = json.loads(
            text, object_pairs_hook=pairs, parse_int=number(int), parse_float=number(float)
        )
    except json.JSONDecodeError as e:
        raise error(
            f"{source}: not valid JSON: {e.msg} at line {e.lineno}, column {e.colno}"
        ) from None
    except (RecursionError, ValueError, OverflowError) as e:  # belt and braces
        raise error(f"{source}: not readable JSON: {type(e).__name__}: {str(e)[:100]}") from None
    check_text(data, source, error)
    return data


def nesting_depth(text: str) -> int:
    """The deepest nesting of arrays and objects in JSON ``text`` (brackets in strings ignored)."""
    depth = deepest = 0
    for m in _TOKENS.finditer(text):
        c = m.group()
        if c in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif c in "]}":
            depth -= 1
    return deepest


def check_text(obj: Any, source: str, error: type[StudioError] = FormatError) -> None:
    """Refuse any string (key or value) in ``obj`` that UTF-8 cannot encode (lone surrogates)."""
    stack: list[tuple[Any, str, int]] = [(obj, "", 0)]
    while stack:
        value, where, depth = stack.pop()
        if depth > MAX_DEPTH:
            raise error(f"{source}: nested more than {MAX_DEPTH} levels deep at {where or 'top'}")
        if isinstance(value, str):
            _encodable(value, source, where, error)
        elif isinstance(value, dict):
            for k, v in value.items():
                name = f"{where}.{_safe(k)}" if where else _safe(k)
                if isinstance(k, str):
                    _encodable(k, source, f"key {name}", error)
                stack.append((v, name, depth + 1))
        elif isinstance(value, list | tuple):
            stack.extend((v, f"{where}[{i}]", depth + 1) for i, v in enumerate(value))


def _encodable(text: str, source: str, where: str, error: type[StudioError]) -> None:
    try:
        text.encode("utf-8")
    except UnicodeEncodeError as e:
        raise error(
            f"{source}: {where or 'text'}: character {e.start} ({ascii(text[e.start])}) is a "
            "lone surrogate, not text (it cannot be written as UTF-8)"
        ) from None


def _show(key: str) -> str:
    return ascii(key[:40])


def _safe(key: Any) -> str:
    """``key`` as printable text (lone surrogates as \\udXXX escapes), at most 40 characters."""
    return str(key)[:40].encode("utf-8", "backslashreplace").decode("utf-8")
