"""Undo/redo history of document states: one labelled step per gesture (a drag, a slider move, a
typed value), and a jump to any point of the history list.

A *gesture* is a run of edits with the same ``group`` key (e.g. ``("drag", "left_foot", 7)``):
they coalesce into one step until the group is closed (``break_group``: the end of a drag, the
release of a slider, Enter or leaving a number box), another group's edit arrives, or an undo or
redo happens. A group given ``held=True`` (a drag with explicit start and end) never times out;
any other group also closes after ``COALESCE_S`` without an edit (in case its end was not
seen).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Generic, TypeVar

S = TypeVar("S")

# s: an unheld group's edits closer together than this form one step. Its gesture's end (the
# page hook: release, Enter, leaving the box) normally closes it much sooner; the window only
# covers a lost end, and is long because a loaded server may take many seconds between two updates.
COALESCE_S = 30.0


@dataclass
class _Step(Generic[S]):
    state: S  # the undo stack: the state before the step; the redo stack: the state after it
    label: str
    group: object = None
    stamp: float = 0.0
    held: bool = False


class History(Generic[S]):
    """Past and undone states; ``record`` is called with the state *before* an edit."""

    def __init__(self, limit: int = 500) -> None:
        self._undo: list[_Step[S]] = []
        self._redo: list[_Step[S]] = []
        self._limit = limit

    def record(
        self,
        before: S,
        label: str = "edit",
        group: object = None,
        now: float | None = None,
        held: bool = False,
    ) -> None:
        """Remember ``before`` as the state before a step labelled ``label``; an edit of the open
        ``group`` joins the last step (its label becomes ``label``)."""
        now = time.monotonic() if now is None else now
        last = self._undo[-1] if self._undo else None
        self._redo.clear()
        if group is not None and last is not None and last.group == group:
            if last.held or now - last.stamp < COALESCE_S:
                last.stamp, last.label = now, label
                return
        self._undo.append(_Step(before, label, group, now, held))
        del self._undo[: -self._limit]

    def undo(self, current: S) -> S | None:
        """The state to restore (``current`` goes to the redo stack), or None."""
        if not self._undo:
            return None
        step = self._undo.pop()
        self._redo.append(_Step(current, step.label))
        self.break_group()  # an edit after an undo never joins the step below it
        return step.state

    def redo(self, current: S) -> S | None:
        """The state to restore from the redo stack, or None."""
        if not self._redo:
            return None
        step = self._redo.pop()
        self._undo.append(_Step(current, step.label))
        return step.state

    def go_to(self, current: S, point: int) -> S | None:
        """The state after the first ``point`` steps of the list (0: before every step), undoing
        or redoing as many steps as it takes; None if that is the current point."""
        point = max(0, min(int(point), len(self._undo) + len(self._redo)))
        state = None
        while len(self._undo) > point:
            state = current = self.undo(current)
        while len(self._undo) < point:
            state = current = self.redo(current)
        return state

    def break_group(self, held: bool = True) -> None:
        """End the current gesture: the next edit is its own step. ``held=False`` leaves a held
        group open (the page's mouse-up may come before a drag's last update arrives)."""
        if self._undo and (held or not self._undo[-1].held):
            self._undo[-1].group = None

    def clear(self) -> None:
        """Forget everything."""
        self._undo.clear()
        self._redo.clear()

    @property
    def labels(self) -> tuple[list[str], list[str]]:
        """(the steps done, oldest first; the steps undone, the next to redo first)."""
        return [s.label for s in self._undo], [s.label for s in reversed(self._redo)]

    @property
    def can_undo(self) -> bool:
        """Whether there is a step to undo."""
        return bool(self._undo)

    @property
    def can_redo(self) -> bool:
        """Whether there is a step to redo."""
        return bool(self._redo)
