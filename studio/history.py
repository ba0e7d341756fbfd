"""Undo/redo history of document states, with coalescing of continuous edits (drags, sliders)."""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Generic, TypeVar

S = TypeVar("S")

COALESCE_S = 1.5  # s: edits of one group closer together than this form one undo step


@dataclass(frozen=True)
class Gesture:
    """An undo group for one gesture the GUI cannot see end (a timeline handle's drag): its
    edits form one undo step however slowly they arrive; ``serial`` tells gestures apart."""

    kind: str
    serial: int


@dataclass
class _Entry(Generic[S]):
    state: S
    group: object
    stamp: float


class History(Generic[S]):
    """Past and undone states; ``record`` is called with the state *before* an edit."""

    def __init__(self, limit: int = 500) -> None:
        self._undo: list[_Entry[S]] = []
        self._redo: list[S] = []
        self._limit = limit

    def record(self, before: S, group: object = None, now: float | None = None) -> None:
        """Remember ``before``; a same-``group`` edit soon after joins the last step."""
        now = time.monotonic() if now is None else now
        last = self._undo[-1] if self._undo else None
        self._redo.clear()
        if group is not None and last is not None and last.group == group:
            if now - last.stamp < COALESCE_S or isinstance(group, Gesture):
                last.stamp = now
                return
        self._undo.append(_Entry(before, group, now))
        del self._undo[: -self._limit]

    def undo(self, current: S) -> S | None:
        """The state to restore (``current`` goes to the redo stack), or None."""
        if not self._undo:
            return None
        self._redo.append(current)
        return self._undo.pop().state

    def redo(self, current: S) -> S | None:
        """The state to restore from the redo stack, or None."""
        if not self._redo:
            return None
        self._undo.append(_Entry(current, None, time.monotonic()))
        return self._redo.pop()

    def break_group(self) -> None:
        """End the current coalescing group (e.g. at the end of a drag)."""
        if self._undo:
            self._undo[-1].group = None

    def clear(self) -> None:
        """Forget everything (a new or opened document)."""
        self._undo.clear()
        self._redo.clear()

    @property
    def can_undo(self) -> bool:
        """Whether there is a step to undo."""
        return bool(self._undo)

    @property
    def can_redo(self) -> bool:
        """Whether there is a step to redo."""
        return bool(self._redo)
