"""Compare panel: the shown job's enhanced motion against the document, overlaid, and accept.

The enhanced motion's kinematic reference is drawn as a faint violet robot at the playhead
over the solid document; *Simulate enhanced* simulates the job's program as ``gaitstudio
simulate`` does (an export-aware program as its board plays it; with *Enhanced as the board
plays it*, exactly what its export plays), against the job's drawn motion; a table lists per
keyframe the largest angle change and τ before → after;
*Accept* attaches the job's result as the document's board program (the drawn keyframes are not
changed; one undoable step), *Accept as new document* replaces the document by the job's drawn
motion with the program attached (also undoable).
"""

from __future__ import annotations

import logging

import numpy as np

from engine.enhance.enhance_settings import EnhanceSettings
from engine.enhance.program import attach_result
from engine.errors import StudioError
from engine.jobs.submission import ROBOT_MODEL_KEY
from engine.kinematics import kinematic_reference
from engine.motion import Motion
from engine.program import MotionDocument
from studio.overlays import OVERLAY_ROOT
from studio.panels import Panel, PanelContext, notify
from studio.preview_service import DOCUMENT, ENHANCED
from studio.scene import RobotView
from studio.session import View

log = logging.getLogger(__name__)

ENHANCED_COLOR = (170, 80, 255)  # violet, faint: the document stays readable under it
ENHANCED_SIM_COLOR = (120, 40, 160)
TRACK_HZ = 60.0


def change_table(robot, before: Motion, after: Motion) -> str:
    """Markdown: per keyframe the largest |Δθ| [deg] (which joint) and τ before → after [s]."""
    if before.theta.shape != after.theta.shape:
        return f"*keyframe counts differ: {before.n_phases + 1} vs {after.n_phases + 1}*"
    d = np.degrees(after.theta - before.theta)
    rows = ["| key | max Δθ (deg) | joint | τ before → after (s) |", "|---|---|---|---|"]
    for k in range(before.n_phases + 1):
        j = int(np.argmax(np.abs(d[k])))
        tau = "" if k == 0 else f"{before.tau[k - 1]:.3f} → {after.tau[k - 1]:.3f}"
        joint = robot.joints.names[j] if d[k, j] != 0 else "—"
        rows.append(f"| {k} | {d[k, j]:+.2f} | {joint} | {tau} |")
    return "\n".join(rows)


class ComparePanel(Panel):
    """The *Compare & accept* folder and the enhanced overlay robot: the shown job's motion, its
    simulation (the preview service's ``enhanced`` channel) beside the document's."""

    def __init__(self, ctx: PanelContext) -> None:
        self._ctx, self._jobs = ctx, ctx.jobs
        self.preview = ctx.preview.channel(ENHANCED)  # the enhanced motion, simulated
        self._document = ctx.preview.channel(DOCUMENT)  # the document's (Dynamics panel)
        gui = ctx.server.gui
        with gui.add_folder("Compare & accept"):
            self.overlay = gui.add_checkbox("Overlay enhanced", False)
            self.overlay_sim = gui.add_checkbox("Overlay enhanced, simulated", False)
            self.simulate = gui.add_button(
                "Simulate enhanced", hint="simulate the shown job's program", disabled=True
            )
            self.as_board = gui.add_checkbox(
                "Enhanced as the board plays it", False, hint="simulate what its export plays"
            )
            self.sim_status = gui.add_markdown("")
            self.table = gui.add_markdown("*no enhanced motion yet*")
            self.accept = gui.add_button(
                "Accept", hint="attach the job's result as the board program", disabled=True
            )
            self.accept_new = gui.add_button(
                "Accept as new document", hint="open the job's motion with its program",
                disabled=True,
            )  # fmt: skip
        root, sim_root = f"{OVERLAY_ROOT}/enhanced", f"{OVERLAY_ROOT}/enhanced_sim"
        self._root = ctx.server.scene.add_frame(root, show_axes=False)
        self.robot_view = RobotView(
            ctx.server, ctx.robot, root=root, color=ENHANCED_COLOR, opacity=0.3
        )
        self._sim_root = ctx.server.scene.add_frame(sim_root, show_axes=False)
        self.sim_view = RobotView(
            ctx.server, ctx.robot, root=sim_root, color=ENHANCED_SIM_COLOR, opacity=0.3
        )
        self._root.visible = self._sim_root.visible = False
        self.simulate.on_click(lambda e: self.simulate_candidate())
        for box in (self.overlay, self.overlay_sim):
            box.on_update(lambda e: ctx.wake())
        self._parsed: tuple[str, Motion] | None = None
        self._track: tuple[Motion, np.ndarray] | None = None
        self._shown: tuple[Motion, Motion] | None = None
        self._sim_for: tuple[int, Motion] | None = None  # (job id, its motion) last simulated
        self.accept.on_click(lambda e: self.accept_selected(e.client, False))
        self.accept_new.on_click(lambda e: self.accept_selected(e.client, True))

    @property
    def overlay_shown(self) -> bool:
        """Whether the enhanced motion's reference is drawn over the document."""
        return bool(self._root.visible)

    @property
    def sim_overlay_shown(self) -> bool:
        """Whether the enhanced motion's simulation is drawn over the document."""
        return bool(self._sim_root.visible)

    def clear(self) -> None:
        """The document was replaced (New, Open, Accept): both enhanced overlays off."""
        self.overlay.value = self.overlay_sim.value = False
        self._root.visible = self._sim_root.visible = False

    def candidate(self) -> tuple[int, Motion] | None:
        """(job id, motion) of the shown job's finished result or best motion so far."""
        job_id = self._jobs.selected
        rec = None if job_id is None else self._jobs.record(job_id)
        if rec is None or rec.job.best_motion_json is None:
            return None
        if self._parsed is None or self._parsed[0] is not rec.job.best_motion_json:
            self._parsed = (rec.job.best_motion_json, rec.job.best_motion)
        return job_id, self._parsed[1]

    def candidate_document(self) -> tuple[int, MotionDocument] | None:
        """(job id, the job's drawn motion with its result attached as the board program)."""

        cand = self.candidate()
        rec = None if cand is None else self._jobs.record(cand[0])
        if cand is None or rec is None:
            return None
        job = rec.job
        values = {k: v for k, v in job.settings.items() if k != ROBOT_MODEL_KEY}
        settings = EnhanceSettings.from_dict(values)
        doc = attach_result(self._ctx.robot, job.motion, cand[1], settings, job.best_chi)
        return cand[0], doc

    def simulate_candidate(self) -> bool:
        """Simulate the shown job's program (as its board plays it where asked) against the
        job's drawn motion, in the background (False if there is none)."""
        cand, doc = self.candidate(), self.candidate_document()
        if cand is None or doc is None or doc[1].program is None:
            return False
        fmt = doc[1].program.board_format if self.as_board.value else None
        self.sim_status.content = "*simulating the enhanced program…*"
        self._sim_for = cand
        self.preview.request_document(cand[0], doc[1], fmt)
        return True

    def sim_text(self, original) -> str:
        """Markdown: the enhanced simulation beside the document's (``original``: Simulated),
        both measured against the document as drawn (the engine's measure)."""
        r = self.preview.result
        if r is None:
            return ""
        how = "as the board plays it" if r.motion.meta.get("as_exported") else "as designed"
        text = f"enhanced, simulated: {r.measurement.summary()} ({r.simulated}, {how})"
        if original is not None and original.drawn == r.drawn:
            text += f"  \nas drawn, simulated: {original.measurement.summary()}"
        return text

    def accept_selected(self, client=None, as_new: bool = False) -> bool:
        """Attach the shown job's result as the document's board program (the drawn keyframes
        stay); False (with a notice) if there is none or it does not fit."""
        try:
            cand = self.candidate_document()
            if cand is None:
                notify(self._ctx.server, client, "Nothing to accept", "no enhanced motion yet")
                return False
            self._ctx.session.accept_program(cand[1], as_new_document=as_new)
        except StudioError as e:
            notify(self._ctx.server, client, "Not accepted", str(e), color="red")
            return False
        n = cand[1].program.motion.n_phases + 1 if cand[1].program else 0
        notify(self._ctx.server, client, "Accepted", f"job {cand[0]}: a program of {n} keyframes")
        return True

    def draw(self, t: float, view: View) -> None:
        """Refresh the table when the candidate changes; pose the overlays at t [s]."""
        document = view.motion
        original = self._document.result  # the document's simulation, if it is current
        if original is not None and original.drawn is not document:
            original = None
        cand = self.candidate()
        for button in (self.simulate, self.accept, self.accept_new):
            if button.disabled != (cand is None):  # nothing to act on: disabled
                button.disabled = cand is None
        if cand is None:
            self._root.visible = self._sim_root.visible = False
            return
        r = self.preview.result
        sim_ok = r is not None and self._sim_for is not None and self._sim_for[1] is cand[1]
        sim_ok = sim_ok and r is not None and r.version == cand[0]
        self._sim_root.visible = bool(self.overlay_sim.value) and sim_ok
        if sim_ok:
            if self.overlay_sim.value:
                self.sim_view.show(r.Ts_dyn[r.index_at(t)])
            text = self.sim_text(original)
            if self.sim_status.content != text:
                self.sim_status.content = text
        if self._shown is None or self._shown[0] is not cand[1] or self._shown[1] is not document:
            self._shown = (cand[1], document)
            self.table.content = change_table(self._ctx.robot, document, cand[1])
        if self._track is None or self._track[0] is not cand[1]:
            motion = cand[1]
            grid = np.arange(0.0, motion.duration + 0.5 / TRACK_HZ, 1.0 / TRACK_HZ)
            self._track = (
                motion,
                kinematic_reference(self._ctx.robot, motion, grid).Ts_world_segment,
            )
        self._root.visible = bool(self.overlay.value)
        if self.overlay.value:
            track = self._track[1]
            self.robot_view.show(track[int(np.clip(round(t * TRACK_HZ), 0, len(track) - 1))])
