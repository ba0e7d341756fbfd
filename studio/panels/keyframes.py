"""Keyframe panel: the keyframe list (select), insert/duplicate/delete/move, τ and support."""

from __future__ import annotations

import viser

from engine.motion import Motion
from studio.panels import Panel, PanelContext
from studio.session import View

FEET_FIRST = ("left_foot", "right_foot")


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
        self.keys, self.tau, self.support, self.timeline = _build(ctx)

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


def _build(
    ctx: PanelContext,
) -> tuple[
    viser.GuiDropdownHandle, viser.GuiNumberHandle, viser.GuiDropdownHandle, viser.GuiMarkdownHandle
]:
    """Add the keyframe panel to the shared GUI; (keys, tau, support, timeline) handles."""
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

    return keys, tau, support, timeline


def _timeline(motion: Motion, selected: int) -> str:
    """A one-line timeline: keyframes as dots (the selected one bold), phases as τ and support."""
    parts = []
    for k in range(motion.n_phases + 1):
        parts.append(f"**[{k}]**" if k == selected else f"[{k}]")
        if k < motion.n_phases:
            foot = motion.support[k].replace("_foot", "").replace("left", "L").replace("right", "R")
            parts.append(f"—{motion.tau[k]:.2f}s {foot}—")
    return " ".join(parts)
