"""The Session's history commands (undo, redo, go to a point of the history list, gestures) and
the labels of its edits; studio/session.py mixes them in."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from engine.errors import MotionError
from engine.motion import Motion
from engine.program import MotionDocument


@dataclass(frozen=True)
class DocState:
    """What undo restores: the document (drawn motion and program) and the selected keyframe."""

    document: MotionDocument
    selected: int

    @property
    def motion(self) -> Motion:
        """The drawn motion."""
        return self.document.drawn


class HistoryCommands:
    """Undo/redo over the Session's states (needs ``_lock``, ``_history``, ``_restore``)."""

    def undo(self) -> None:
        """Restore the state before the last step."""
        self._restore(self._history.undo)

    def redo(self) -> None:
        """Re-apply the last undone step."""
        self._restore(self._history.redo)

    def go_to(self, point: int) -> None:
        """Go to point ``point`` of the history list (0: before every step; the number of steps
        done and undone: after the last), as that many undos or redos (each still undoable)."""
        if isinstance(point, bool) or not isinstance(point, (int, np.integer)):
            raise MotionError(f"a history point is a whole number, got {point!r:.40}")
        self._restore(lambda current: self._history.go_to(current, int(point)))

    def end_gesture(self, held: bool = True) -> None:
        """Close the current gesture (drag, slider move, typed value): the next edit is its own
        undo step; ``held=False`` (the page's end of a gesture) leaves a held drag open."""
        with self._lock:
            self._history.break_group(held)

    def history(self) -> tuple[list[str], list[str]]:
        """The history list: (labels of the steps done, oldest first; of the steps undone, the
        next redo first)."""
        with self._lock:
            return self._history.labels


def same_document(a: MotionDocument, b: MotionDocument) -> bool:
    """Whether two documents are equal (an edit that changes nothing is no undo step)."""
    return a is b or (a.program is b.program and same_motion(a.drawn, b.drawn))


def same_motion(a: Motion, b: Motion) -> bool:
    """Whether two motions are equal in every field that is saved."""
    return a is b or (
        (a.robot, a.joints, a.support, a.order, a.name)
        == (b.robot, b.joints, b.support, b.order, b.name)
        and np.array_equal(a.theta, b.theta)
        and np.array_equal(a.tau, b.tau)
    )


def joint_label(name: str, angle_rad: float) -> str:
    """The history label of a joint edit, e.g. "left knee −30.0°"."""
    return f"{name.replace('_', ' ')} {np.degrees(angle_rad):.1f}°"
