"""Program panel: the document's board program (the enhancer's result for the board, attached by
*Accept*): what it is, whether it is fresh or STALE and why, and *Bake program into keyframes*.
Its keyframes are drawn on the timeline's own lane (studio/panels/timeline.py)."""

from __future__ import annotations

from engine.program import MotionDocument, ProgramStatus
from studio.panels import Panel, PanelContext
from studio.session import View


def program_text(doc: MotionDocument, status: ProgramStatus) -> str:
    """Markdown: the program's line, e.g. "Program: 33 keyframes for hth-csv (rcb1 profile),
    4 per drawn phase, χ 0.005, ✔ fresh" (or "⚠ STALE — why")."""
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
        return head + "✔ **fresh**"
    return head + "⚠ **STALE** — " + "; ".join(status.reasons) + " (it is not used)"


class ProgramPanel(Panel):
    """The *Board program* folder: the program's line and *Bake program into keyframes*."""

    def __init__(self, ctx: PanelContext) -> None:
        gui, s = ctx.server.gui, ctx.session
        with gui.add_folder("Board program"):
            self.program = gui.add_markdown(program_text(s.document, s.program_status()))
            self.bake = gui.add_button(
                "Bake program into keyframes",
                hint="the program's keyframes become the drawn motion (undoable)",
                disabled=s.document.program is None,
            )
        self.bake.on_click(lambda e: ctx.run(e.client, s.bake))

    def refresh(self, view: View) -> None:
        """Reflect the document's program (absent, fresh or stale) and whether it can be baked."""
        if view.document is None:
            return
        text = program_text(view.document, view.program)
        if self.program.content != text:
            self.program.content = text
        self.bake.disabled = view.document.program is None
