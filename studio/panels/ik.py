"""IK panel: posing options (CoM over support, trunk upright), gizmo visibility, the IK notice."""

from __future__ import annotations

from typing import Any

import viser

from studio.panels import Panel, PanelContext
from studio.session import View

GIZMO_CHOICES = {
    "Left foot": "left_foot",
    "Right foot": "right_foot",
    "Left hand": "left_forearm",
    "Right hand": "right_forearm",
    "Torso": "trunk",
    "All": "all",
}


class IKPanel(Panel):
    """The *IK posing* folder: posing options, gizmo visibility and the last solve's notice."""

    def __init__(self, ctx: PanelContext) -> None:
        self.notice, self.show_gizmos, self.limb = _build(ctx)

    @property
    def gizmo_target(self) -> str:
        """The limb whose gizmo is shown (a POSE_TARGETS name, or "all")."""
        return GIZMO_CHOICES.get(self.limb.value, "all")

    @property
    def gizmos_shown(self) -> bool:
        """Whether the user asks for the IK gizmos (drawn while a keyframe, not the playhead, is
        shown)."""
        return bool(self.show_gizmos.value)

    def refresh(self, view: View) -> None:
        """Show the last solve's notice (empty when the target was reached)."""
        text = f"⚠ {view.ik_notice}" if view.ik_notice else "Drag a gizmo to pose by IK."
        if self.notice.content != text:
            self.notice.content = text


def _build(ctx: PanelContext) -> tuple[Any, ...]:
    """Add the IK panel to the shared GUI; (notice, show gizmos, gizmo limb) handles."""
    gui, s = ctx.server.gui, ctx.session
    with gui.add_folder("IK posing"):
        com = gui.add_checkbox("CoM over support", s.ik_com)
        upright = gui.add_checkbox("Trunk upright", s.ik_upright)
        show = gui.add_checkbox("Show gizmos", True)
        limb = gui.add_dropdown(
            "Gizmo on", list(GIZMO_CHOICES), initial_value="Left foot",
            hint="the limb whose gizmo is shown (all: every one, which may overlap)",
        )  # fmt: skip
        notice = gui.add_markdown("")

    @com.on_update
    def _(event: viser.GuiEvent) -> None:
        s.ik_com = bool(com.value)

    @upright.on_update
    def _(event: viser.GuiEvent) -> None:
        s.ik_upright = bool(upright.value)

    show.on_update(lambda _: ctx.wake())  # a redraw shows or hides the gizmos
    limb.on_update(lambda _: ctx.wake())
    return notice, show, limb
