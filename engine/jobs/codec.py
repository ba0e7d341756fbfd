"""How the job store keeps values: motions as native-format documents, the rest as JSON.

One motion encoding for the whole product: a stored motion is the document of
``engine/formats/native.py`` (``motion_to_dict``, read back with ``motion_from_dict``), so what a
job keeps is what ``save_motion`` writes (its ``meta`` and any later part of the format included)
and a job's result file is that same document.
"""

from __future__ import annotations

import json
from typing import Any

from engine.enhance.result import EnhanceResult
from engine.enhance.state import OptimiserState
from engine.errors import JobError, StudioError
from engine.formats.document import document_from_dict, document_to_dict
from engine.formats.native import motion_from_dict, motion_to_dict
from engine.motion import Motion
from engine.program import MotionDocument
from engine.robot import cached_robot


def motion_to_json(motion: Motion) -> str:
    """Motion → JSON text of its native-format document (degrees, seconds)."""
    return json.dumps(motion_to_dict(motion), allow_nan=False, ensure_ascii=False)


def document_to_json(doc: MotionDocument) -> str:
    """MotionDocument → JSON text of its native version 2 document (the drawn motion, then its
    program if any); a drawn-only document is exactly :func:`motion_to_json`'s text."""

    return json.dumps(document_to_dict(doc), allow_nan=False, ensure_ascii=False)


def document_from_json(text: str, what: str = "stored motion") -> MotionDocument:
    """JSON text written by :func:`document_to_json` (or :func:`motion_to_json`) → the drawn
    motion and its program; JobError saying why not."""

    try:
        data = json.loads(text)
        robot = cached_robot(data["robot"]) if isinstance(data, dict) else None
        return document_from_dict(data, robot, source=what)
    except (KeyError, TypeError, ValueError, RecursionError) as e:
        raise JobError(f"job store: {what} is unreadable: {type(e).__name__}: {e}") from e
    except StudioError as e:
        reason = str(e).removeprefix(f"{what}: ")
        raise JobError(f"job store: {what} is unreadable: {reason}") from e


def motion_from_json(text: str, what: str = "stored motion") -> Motion:
    """JSON text written by :func:`motion_to_json` → Motion; JobError saying why not."""
    try:
        data = json.loads(text)
        robot = cached_robot(data["robot"]) if isinstance(data, dict) else None
        return motion_from_dict(data, robot, source=what)
    except (KeyError, TypeError, ValueError, RecursionError) as e:
        raise JobError(f"job store: {what} is unreadable: {type(e).__name__}: {e}") from e
    except StudioError as e:
        reason = str(e).removeprefix(f"{what}: ")
        raise JobError(f"job store: {what} is unreadable: {reason}") from e


def result_to_dict(result: EnhanceResult, attempt: int) -> dict[str, Any]:
    """A job's result: the enhancer's own summary (EnhanceResult.to_dict() without the trace,
    which the job keeps as its history) and the attempt that ended the job."""
    summary = result.to_dict()
    del summary["trace"]
    return {**summary, "attempt": int(attempt)}


def state_to_json(state: OptimiserState) -> str:
    """The optimiser's state → JSON text (exact)."""
    return json.dumps(state.to_dict(), allow_nan=False)


def state_from_json(text: str) -> OptimiserState:
    """JSON text written by :func:`state_to_json` → OptimiserState; JobError if unreadable."""
    try:
        return OptimiserState.from_dict(json.loads(text))
    except (TypeError, ValueError, RecursionError, StudioError) as e:
        raise JobError(f"job store: the optimiser checkpoint is unreadable: {e}") from e


def json_object(text: str | None, what: str) -> dict[str, Any] | None:
    """A stored JSON object (None stays None); JobError naming ``what`` if it is not one."""
    if text is None:
        return None
    try:
        value = json.loads(text)
    except (TypeError, ValueError, RecursionError) as e:
        raise JobError(f"{what} is not JSON ({type(e).__name__}: {e})") from e
    if not isinstance(value, dict):
        raise JobError(f"{what} is not a JSON object (got {type(value).__name__})")
    return value


def event_data(text: Any) -> dict[str, Any]:
    """An event's data; an unreadable one is reported as such instead of failing the reader."""
    try:
        data = json.loads(text)
    except (TypeError, ValueError, RecursionError) as e:
        return {"unreadable": f"{type(e).__name__}: {e}"}
    return data if isinstance(data, dict) else {"unreadable": f"not an object: {data!r:.80}"}
