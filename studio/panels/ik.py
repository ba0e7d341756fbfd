"""IK panel: posing options (CoM over support, trunk upright), gizmo visibility, the IK notice."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import viser

from studio.panels import PanelContext
from studio.session import View


@dataclass
class IKPanel:
    """Handles of the IK panel."""

    notice: viser.GuiMarkdownHandle
    show_gizmos: viser.GuiCheckboxHandle

    def show(self, view: View) -> None:
        """Show the last solve's notice (empty when the target was reached)."""
        text = f"⚠ {view.ik_notice}" if view.ik_notice else "Drag a gizmo to pose by IK."
        if self.notice.content != text:
            self.notice.content = text


def build(ctx: PanelContext, wake: Callable[[], None]) -> IKPanel:
    """Add the IK panel to the shared GUI; ``wake`` asks for a redraw (gizmo visibility)."""
    gui, s = ctx.server.gui, ctx.session
    with gui.add_folder("IK posing"):
        com = gui.add_checkbox("CoM over support", s.ik_com)
        upright = gui.add_checkbox("Trunk upright", s.ik_upright)
        show = gui.add_checkbox("Show gizmos", True)
        notice = gui.add_markdown("")

    @com.on_update
    def _(event: viser.GuiEvent) -> None:
        s.ik_com = bool(com.value)

    @upright.on_update
    def _(event: viser.GuiEvent) -> None:
        s.ik_upright = bool(upright.value)

    show.on_update(lambda _: wake())
    return IKPanel(notice, show)
