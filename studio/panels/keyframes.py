"""Keyframe panel: the keyframe list (select), insert/duplicate/delete/move, τ and support, and
the board program's own lane beside the drawn keyframes (its status: fresh, or STALE and why) with
*Bake program into keyframes*."""

from __future__ import annotations

from typing import Any

import viser

from engine.motion import Motion
from engine.program import MotionDocument, ProgramStatus
from studio.panels import Panel, PanelContext
from studio.session import View

FEET_FIRST = ("left_foot", "right_foot")
LANE_CELLS = 30  # fits the sidebar in a code font


def program_text(doc: MotionDocument, status: ProgramStatus) -> str:
    """Markdown: the program's line and lane, e.g. "Program: 33 keyframes for hth-csv (rcb1
    profile), …, χ 0.005, fresh" over two strips on one time axis (│ a drawn keyframe, │ a
    program keyframe)."""
    p = doc.program
    if p is None:
        return "Program: *none* (launch a job and *Accept* it to make one)"
    chi = "χ —" if p.chi is None else f"χ {p.chi:.6g}"
    aware = ", as the board plays it" if p.export_aware else ""
    head = (
        f"Program: {p.motion.n_phases + 1} keyframes for {p.board_format} ({p.profile} "
        f"profile{aware}), {p.parts} per drawn phase, {chi}, "
    )
    if status.fresh:
        head += "✔ **fresh**"
    else:
        head += "⚠ **STALE** — " + "; ".join(status.reasons) + " (it is not used)"
    lanes = f"`{_lane(doc.drawn.times, doc.drawn.duration)}` drawn  \n"
    return f"{head}  \n{lanes}`{_lane(p.motion.times, doc.drawn.duration)}` program"


def _lane(times, duration_s: float) -> str:
    """A strip of LANE_CELLS cells over 0…duration [s]: │ where a keyframe falls."""
    cells = ["─"] * LANE_CELLS
    for t in times:
        cells[min(int(t / (duration_s or 1.0) * (LANE_CELLS - 1) + 0.5), LANE_CELLS - 1)] = "│"
    return "".join(cells)


def key_labels(motion: Motion) -> list[str]:
    """One label per keyframe, start and end marked: "#2  t=0.80 s  right_foot"."""
    K = motion.n_phases
    labels = []
    for k, t in enumerate(motion.times):
        mark = "start" if k == 0 else ("end · " if k == K else "") + motion.support[k - 1]
        labels.append(f"#{k}  t={t:.2f} s  {mark}")
    return labels


class KeyframePanel(Panel):
    """The *Keyframes* folder: the keyframe list, its edits, the selected phase's τ and support."""

    def __init__(self, ctx: PanelContext) -> None:
        self.keys, self.tau, self.support, self.timeline, self.program, self.bake = _build(ctx)

    def refresh(self, view: View) -> None:
        """Reflect the keyframe list, the selection and the selected phase's τ and support."""
        m, k = view.motion, view.selected
        labels = key_labels(m)
        if tuple(self.keys.options) != tuple(labels):
            self.keys.options = labels
        if self.keys.value != labels[k]:
            self.keys.value = labels[k]
        phase = max(k - 1, 0)
        self.tau.disabled = self.support.disabled = k == 0
        if self.tau.value != round(float(m.tau[phase]), 3):
            self.tau.value = round(float(m.tau[phase]), 3)
        if self.support.value != m.support[phase]:
            self.support.value = m.support[phase]
        self.timeline.content = _timeline(m, k)
        if view.document is not None:
            text = program_text(view.document, view.program)
            if self.program.content != text:
                self.program.content = text
            self.bake.disabled = view.document.program is None


def _build(ctx: PanelContext) -> tuple[Any, ...]:
    """Add the keyframe panel to the shared GUI; (keys, tau, support, timeline, program, bake)
    handles."""
    gui, s = ctx.server.gui, ctx.session
    labels = key_labels(s.motion)
    segments = list(FEET_FIRST) + [n for n in ctx.robot.segment_names if n not in FEET_FIRST]
    with gui.add_folder("Keyframes"):
        keys = gui.add_dropdown("Keyframe", labels, initial_value=labels[0])
        timeline = gui.add_markdown("")
        edit = gui.add_button_group("Edit", ["Insert after", "Duplicate", "Delete"])
        order = gui.add_button_group("Move", ["Earlier", "Later"])
        tau = gui.add_number("τ to here (s)", 0.5, min=0.01, max=10.0, step=0.01)
        support = gui.add_dropdown("Support", segments, initial_value=segments[0])
        program = gui.add_markdown(program_text(s.document, s.program_status()))
        bake = gui.add_button(
            "Bake program into keyframes", hint="the program becomes the drawn motion (undoable)"
        )
    bake.disabled = s.document.program is None
    bake.on_click(lambda e: ctx.run(e.client, s.bake))

    @keys.on_update
    def _(event: viser.GuiEvent) -> None:
        if event.client is None:
            return
        names = key_labels(s.motion)
        if keys.value in names:
            ctx.run(event.client, s.select, names.index(keys.value))

    @edit.on_click
    def _(event: viser.GuiEvent) -> None:
        command = {"Insert after": s.insert_after, "Duplicate": s.duplicate, "Delete": s.delete}
        ctx.run(event.client, command[edit.value])

    @order.on_click
    def _(event: viser.GuiEvent) -> None:
        ctx.run(event.client, s.move, -1 if order.value == "Earlier" else 1)

    @tau.on_update
    def _(event: viser.GuiEvent) -> None:
        if event.client is not None and s.selected > 0:
            ctx.run(event.client, s.set_tau, s.selected - 1, float(tau.value))

    @support.on_update
    def _(event: viser.GuiEvent) -> None:
        if event.client is not None and s.selected > 0:
            ctx.run(event.client, s.set_support, s.selected - 1, support.value)

    return keys, tau, support, timeline, program, bake


def _timeline(motion: Motion, selected: int) -> str:
    """A one-line timeline: keyframes as dots (the selected one bold), phases as τ and support."""
    parts = []
    for k in range(motion.n_phases + 1):
        parts.append(f"**[{k}]**" if k == selected else f"[{k}]")
        if k < motion.n_phases:
            foot = motion.support[k].replace("_foot", "").replace("left", "L").replace("right", "R")
            parts.append(f"—{motion.tau[k]:.2f}s {foot}—")
    return " ".join(parts)
