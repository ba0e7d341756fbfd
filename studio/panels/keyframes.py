"""Keyframe panel: the keyframe list (select, previous/next), insert/duplicate/delete/move, and
the τ and support of the phase ending at the selected keyframe. The keyframes on a time axis are
the timeline's (studio/panels/timeline.py); the board program is the Program panel's."""

from __future__ import annotations

from typing import Any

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
        self.keys, self.tau, self.support = _build(ctx)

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


def _build(ctx: PanelContext) -> tuple[Any, ...]:
    """Add the keyframe panel to the shared GUI; (keys, tau, support) handles."""
    gui, s = ctx.server.gui, ctx.session
    labels = key_labels(s.motion)
    segments = list(FEET_FIRST) + [n for n in ctx.robot.segment_names if n not in FEET_FIRST]
    with gui.add_folder("Keyframes"):
        keys = gui.add_dropdown("Keyframe", labels, initial_value=labels[0])
        edit = gui.add_button_group("Edit", ["Insert after", "Duplicate", "Delete"])
        order = gui.add_button_group("Move", ["Earlier", "Later"])
        tau = gui.add_number(
            "τ to here (s)", 0.5, min=0.01, max=10.0, step=0.01,
            hint="the interval of the phase ending at this keyframe (drag its timeline handle)",
        )  # fmt: skip
        support = gui.add_dropdown(
            "Support", segments, initial_value=segments[0], hint="the foot held in that phase"
        )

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

    return keys, tau, support
