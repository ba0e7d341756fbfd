"""The studio's one shared document: a MotionDocument (the drawn motion and, optionally, its
board program), the selected keyframe, undo/redo and a lock.

Every tab of a studio (a workspace: studio/workspaces.py) edits its Session. GUI callbacks (run
on viser's thread pool) only call the commands below; each command takes the lock, replaces the
immutable document with an edited copy (engine/motion_edit.py edits the drawn motion), records the
previous state for undo, then tells the listeners (the one redraw path in studio/app.py) outside
the lock. An edited drawn motion keeps its program attached, then *stale* (engine/program.py).
"""

from __future__ import annotations

import dataclasses
import logging
import threading
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from engine import motion_edit as edit
from engine.budgets import check_motion_budget
from engine.errors import MotionError
from engine.kinematics import KeyframePoser, key_support
from engine.motion import Motion
from engine.program import MotionDocument, ProgramStatus, check_fits, program_status
from engine.robot import Robot
from studio import documents, posing, validation
from studio.history import History
from studio.session_history import DocState, HistoryCommands, joint_label, same_document

log = logging.getLogger(__name__)

POSE_TARGETS = ("left_foot", "right_foot", "left_forearm", "right_forearm", "trunk")


@dataclass(frozen=True)
class View:
    """A consistent read of the session for drawing (taken under the lock)."""

    motion: Motion
    selected: int
    version: int
    Ts_world_key: np.ndarray  # (K+1, J+1, 4, 4) [m] keyframe world poses
    ik_notice: str
    can_undo: bool
    can_redo: bool
    document: MotionDocument | None = None  # the drawn motion (``motion``) and its program
    program: ProgramStatus = ProgramStatus(False, False)  # fresh, stale (and why) or absent
    history: tuple[tuple[str, ...], tuple[str, ...]] = ((), ())  # labels: done, undone
    epoch: int = 0  # counts document replacements (New, Open, Accept): overlays clear


class Session(HistoryCommands):
    """The shared document and its edit commands (thread-safe)."""

    def __init__(
        self,
        robot: Robot,
        motion: Motion | MotionDocument,
        autosave: documents.Autosaver | None = None,
    ) -> None:
        self.robot = robot
        self.mirror_map = edit.MirrorMap.from_robot(robot)
        self.ik_com = True
        self.ik_upright = True
        self._lock = threading.RLock()
        doc = motion if isinstance(motion, MotionDocument) else MotionDocument(motion)
        documents.check_for_robot(doc.drawn, robot)
        self._state = DocState(doc, 0)
        self._history: History[DocState] = History()
        self._version = 0
        self.epoch = 0  # counts New / Open / Accept (the studio clears its overlays)
        self._poses_cache: tuple[int, np.ndarray] | None = None
        self._status_cache: tuple[int, ProgramStatus] | None = None
        self._poser = KeyframePoser(robot)
        self._clipboard: np.ndarray | None = None
        self._ik_notice = ""
        self._solver = None
        self._listeners: list[Callable[[], None]] = []
        self._autosave = autosave

    # --- reading ---------------------------------------------------------------------------------

    @property
    def motion(self) -> Motion:
        """The current drawn motion (immutable)."""
        return self._state.motion

    @property
    def document(self) -> MotionDocument:
        """The current document: the drawn motion and its board program (immutable)."""
        return self._state.document

    def program_status(self) -> ProgramStatus:
        """The program's status for the studio's robot: absent, fresh or stale (and why)."""
        with self._lock:
            if self._status_cache is None or self._status_cache[0] != self._version:
                self._status_cache = (self._version, program_status(self.document, self.robot))
            return self._status_cache[1]

    @property
    def selected(self) -> int:
        """The selected keyframe index k (0…K)."""
        return self._state.selected

    @property
    def version(self) -> int:
        """Counts changes; a view older than this is stale."""
        return self._version

    def view(self) -> View:
        """A consistent snapshot for drawing."""
        with self._lock:
            return View(
                self._state.motion,
                self._state.selected,
                self._version,
                self.keyframe_poses(),
                self._ik_notice,
                self._history.can_undo,
                self._history.can_redo,
                self._state.document,
                self.program_status(),
                tuple(map(tuple, self._history.labels)),
                self.epoch,
            )

    def keyframe_poses(self) -> np.ndarray:
        """World poses (K+1, J+1, 4, 4) [m] of every keyframe of the current motion (cached)."""
        with self._lock:
            if self._poses_cache is None or self._poses_cache[0] != self._version:
                Ts = self._poser.poses(self._state.motion)
                self._poses_cache = (self._version, Ts)
            return self._poses_cache[1]

    def segment_pose(self, segment: str, k: int | None = None) -> np.ndarray:
        """T_world_segment (4, 4) [m] of ``segment`` in keyframe k (default: the selected one)."""
        k = self.selected if k is None else k
        return self.keyframe_poses()[k, self.robot.segment_index(segment)].copy()

    def subscribe(self, listener: Callable[[], None]) -> None:
        """Call ``listener()`` after every change (from the thread that made it)."""
        self._listeners.append(listener)

    # --- keyframe list ---------------------------------------------------------------------------

    def select(self, k: int) -> None:
        """Select keyframe k (not an undo step)."""
        with self._lock:
            k = validation.key_index(k, "keyframe", self.motion.n_phases)
            if k == self.selected:
                return
            self._state = dataclasses.replace(self._state, selected=k)
            self._ik_notice = ""
            self._version += 1
        self._notify()

    def insert_after(self) -> None:
        """Insert a keyframe after the selected one and select it."""
        k = self.selected
        self._commit(lambda m: edit.insert_after(m, k), k + 1, label=f"insert after #{k}")

    def duplicate(self) -> None:
        """Duplicate the selected keyframe and select the copy."""
        k = self.selected
        self._commit(lambda m: edit.duplicate(m, k), k + 1, label=f"duplicate #{k}")

    def delete(self) -> None:
        """Delete the selected keyframe."""
        k = self.selected
        self._commit(lambda m: edit.delete(m, k), max(k - 1, 0), label=f"delete #{k}")

    def move(self, offset: int) -> None:
        """Move the selected keyframe ``offset`` places (−1 earlier, +1 later)."""
        if not isinstance(offset, int) or isinstance(offset, bool):
            raise MotionError(f"a move is a whole number of places, got {offset!r:.40}")
        k = self.selected
        to = int(np.clip(k + offset, 0, self.motion.n_phases))
        self._commit(lambda m: edit.move(m, k, to), to, label=f"move #{k} to #{to}")

    def set_tau(self, phase: int, tau_s: float) -> None:
        """Set the interval τ [s] of phase ``phase`` (0…K−1); τ within the τ field's range."""
        phase = validation.key_index(phase, "phase", self.motion.n_phases - 1)
        tau_s = validation.tau(tau_s)
        label = f"τ of phase {phase} {tau_s:.3f} s"
        self._commit(lambda m: edit.set_tau(m, phase, tau_s), group=("tau", phase), label=label)

    def set_support(self, phase: int, segment: str) -> None:
        """Set the support segment of phase ``phase``."""
        names = self.robot.segment_names
        if segment not in names:
            raise MotionError(f"unknown support segment {str(segment)[:40]!r}; segments: {names}")
        label = f"support of phase {phase}: {segment}"
        self._commit(lambda m: edit.set_support(m, phase, segment, names), label=label)

    # --- pose edits ------------------------------------------------------------------------------

    def set_joint(self, name: str, angle_rad: float) -> None:
        """Set one joint of the selected keyframe to ``angle_rad`` [rad], clipped to its limits."""
        if name not in self.robot.joints.names:
            raise MotionError(f"unknown joint {str(name)[:40]!r}")
        j = self.robot.joints.index(name)
        lo, hi = self.robot.joints.lower[j], self.robot.joints.upper[j]
        if isinstance(angle_rad, bool) or not isinstance(angle_rad, (int, float, np.number)):
            raise MotionError(f"{name}: an angle is a number [rad], got {angle_rad!r:.40}")
        if not np.isfinite(angle_rad):
            raise MotionError(f"{name}: angle must be finite, got {angle_rad}")
        value = float(np.clip(angle_rad, lo, hi))
        k = self.selected
        change, label = (lambda m: edit.set_angles(m, k, {name: value})), joint_label(name, value)
        self._commit(change, group=("joint", k, name), label=label)

    def set_pose(self, q: np.ndarray, label: str = "set pose") -> None:
        """Replace the selected keyframe's angles with q (J,) [rad] (inside the joint limits)."""
        q = validation.pose(q, len(self.robot.joints.names))
        k = self.selected
        limits = (self.robot.joints.lower, self.robot.joints.upper)
        self._commit(lambda m: edit.set_pose(m, k, q, limits), label=f"{label} #{k}")

    def mirror(self, direction: edit.MirrorDirection) -> None:
        """Mirror the selected pose: left_to_right, right_to_left or swap."""
        k = self.selected
        label = f"mirror #{k} {direction.replace('_', ' ')}"
        self._commit(lambda m: edit.mirror(m, k, self.mirror_map, direction), label=label)

    def copy_pose(self) -> None:
        """Copy the selected keyframe's pose to the (shared) clipboard."""
        with self._lock:
            self._clipboard = np.array(self.motion.theta[self.selected])

    def paste_pose(self) -> None:
        """Paste the clipboard's pose into the selected keyframe."""
        if self._clipboard is None:
            raise MotionError("nothing copied yet: copy a pose first")
        self.set_pose(self._clipboard, "paste pose")

    def reset_to_home(self) -> None:
        """Set the selected keyframe to the robot's home pose."""
        k = self.selected
        home = self.robot.joints.home
        self._commit(lambda m: edit.reset_to_home(m, k, home), label=f"home pose #{k}")

    def pose_segment(
        self, segment: str, T_world_target: np.ndarray, group: object = None, held: bool = False
    ):
        """Move ``segment`` of the selected keyframe toward T_world_target (4, 4) [m] by IK.

        The phase's support foot is held; an unreachable target stops at the nearest pose found and
        sets ``ik_notice``. ``group``/``held``: the drag gesture this solve is part of (one undo
        step). Returns the solver's IKResult.
        """

        if segment not in POSE_TARGETS:
            raise MotionError(f"{str(segment)[:40]!r} is not posed by IK; targets: {POSE_TARGETS}")
        T_world_target = validation.target(T_world_target)
        with self._lock:
            k = self.selected
            support = key_support(self.motion, k)
            if segment == support:
                raise MotionError(
                    f"{segment} supports keyframe {k} and is held; to move it, change the "
                    "phase's support or pose a keyframe where the other foot supports"
                )
            Ts = self.keyframe_poses()[k]
            if self._solver is None:
                self._solver = posing.make_solver(self.robot)
            result = posing.solve(
                self._solver, self.robot, self.motion.theta[k], Ts, support, segment,
                T_world_target, com=self.ik_com, upright=self.ik_upright,
            )  # fmt: skip
            self._ik_notice = "" if result.reached else result.message
            label = f"IK {segment.replace('_', ' ')} #{k}"
            group = group or ("ik", k, segment)
            self._commit(lambda m: edit.set_pose(m, k, result.q), None, group, label, held)
            return result

    def edit_motion(
        self, change: Callable[[Motion], Motion], selected=None, group=None, label="edit"
    ):
        """Commit a pure edit of the drawn motion as one labelled undo step (``group``: gesture)."""
        self._commit(change, selected, group, label)

    # --- history and documents -------------------------------------------------------------------

    def open_bytes(self, data: bytes, name: str = "") -> None:
        """Open a native JSON document; bad input raises FormatError and changes nothing."""
        doc = documents.parse_document(data, self.robot, name)
        self._commit_document(lambda d: doc, 0, label=f"open {name or 'document'}", replace=True)

    def new(self) -> None:
        """Start a new document: two home keyframes, one 0.5 s phase on the left foot (undoable)."""
        new = MotionDocument(documents.new_motion(self.robot))
        self._commit_document(lambda d: new, 0, label="new document", replace=True)

    def accept(self, motion: Motion, as_new_document: bool = False) -> None:
        """Adopt an enhanced ``motion``: an undoable edit, or a new document (renamed, also
        undoable) when ``as_new_document``; refused (MotionError) if it is for another robot."""
        motion = documents.check_for_robot(motion, self.robot)
        if as_new_document:
            name = f"{motion.name or 'motion'} (enhanced)"
            motion = dataclasses.replace(motion, name=name)
            self._commit(lambda m: motion, 0, label="accept as new document", replace=True)
            return
        self._commit(lambda m: motion, label="accept enhanced", replace=True)

    def accept_program(self, doc: MotionDocument, as_new_document: bool = False) -> None:
        """Attach ``doc``'s board program (a job's result) to the document; the drawn keyframes
        are not changed. One undo step restores the previous document, its program included.
        ``as_new_document``: ``doc`` (its drawn motion and program) replaces the document.
        Refused (MotionError) if there is no program or it does not fit the drawn motion."""
        program = doc.program
        if program is None:
            raise MotionError("accept: the result has no board program")
        documents.check_for_robot(program.motion, self.robot)
        if as_new_document:
            drawn = documents.check_for_robot(doc.drawn, self.robot)
            check_fits(program, drawn)
            new = MotionDocument(drawn, program)
            self._commit_document(lambda d: new, 0, label="accept as new document", replace=True)
            return

        def attach(d: MotionDocument) -> MotionDocument:
            check_fits(program, d.drawn)  # names what does not fit (keyframes, supports)
            return d.with_program(program)

        self._commit_document(attach, label="accept program", replace=True)

    def bake(self) -> None:
        """*Bake program into keyframes*: the program's keyframes become the drawn motion (and
        the document has no program any more); one undoable step."""
        self._commit_document(lambda d: d.baked(), label="bake program")

    def detach_program(self) -> None:
        """Remove the board program, keeping the drawn motion (undoable)."""
        if self.document.program is None:
            raise MotionError("this document has no board program")
        self._commit_document(lambda d: d.with_program(None), label="detach program")

    def save_bytes(self) -> bytes:
        """The current document (drawn motion and program) as native JSON bytes."""
        return documents.dump(self.document)

    def flush_autosave(self) -> None:
        """Write a pending autosave now (at shutdown)."""
        if self._autosave is not None:
            self._autosave.flush()

    # --- internals -------------------------------------------------------------------------------

    def _commit(self, change: Callable[[Motion], Motion], selected=None, group=None, label="edit",
                held=False, replace=False):  # fmt: skip
        """An edit of the drawn motion (the program stays attached, stale if it changed)."""
        doc = lambda d: MotionDocument(change(d.drawn), d.program)  # noqa: E731
        self._commit_document(doc, selected, group, label, held, replace)

    def _commit_document(
        self,
        change: Callable[[MotionDocument], MotionDocument],
        selected: int | None = None,
        group=None,
        label: str = "edit",
        held: bool = False,
        replace: bool = False,
    ) -> None:
        """Apply ``change`` as one undo step ``label`` (or part of gesture ``group``; ``held``:
        it has an explicit end); ``replace``: a new document (the overlays clear). A gesture's
        edit that changes nothing is no step."""
        with self._lock:
            before = self._state
            doc = change(before.document)
            motion = doc.drawn
            check_motion_budget(motion, self.robot)  # τ, duration, keyframes (engine/budgets.py)
            sel = before.selected if selected is None else selected
            sel = int(np.clip(sel, 0, motion.n_phases))
            if group is not None and same_document(doc, before.document):
                return  # a slider's echo, a drag that moved nothing: no step
            self._history.record(before, label, group, held=held)
            self.epoch += int(replace)
            self._state = DocState(doc, sel)
            self._version += 1
            if self._autosave is not None:
                self._autosave.request(doc)
        self._notify()

    def _restore(self, pop: Callable[[DocState], DocState | None]) -> None:
        with self._lock:
            state = pop(self._state)
            if state is None:
                return
            self._state = state
            self._ik_notice = ""
            self._version += 1
            if self._autosave is not None:
                self._autosave.request(state.document)
        self._notify()

    def _notify(self) -> None:
        for listener in list(self._listeners):
            listener()
