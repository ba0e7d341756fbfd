"""History panel: the labelled list of undo steps around the current point; a click goes there.

Point 0 is the state before every step of the list, point i the state after step i; the steps
after the current point are the undone ones (greyed, a click redoes up to there). Going to a
point is itself a run of undos or redos, so Undo/Redo still work after it.
"""

from __future__ import annotations

import viser

from studio.panels import Panel, PanelContext
from studio.session import View

HISTORY_ROWS = 10  # buttons shown: the points nearest the current one


def history_rows(done: tuple[str, ...], undone: tuple[str, ...], rows: int = HISTORY_ROWS):
    """The points to list: [(point, text, state)] with state "done", "now" or "undone"; at most
    ``rows``, the current point among the last of them."""
    labels = ["start", *done, *undone]
    now = len(done)
    first = max(0, min(now - rows + 3, len(labels) - rows))
    out = []
    for point in range(first, min(first + rows, len(labels))):
        state = "now" if point == now else ("done" if point < now else "undone")
        mark = "▶ " if state == "now" else ""
        out.append((point, f"{mark}{point}. {labels[point]}", state))
    return out


class HistoryPanel(Panel):
    """The *Edit history* folder: one button per listed point (its label; the current one
    marked), a click goes to that point."""

    def __init__(self, ctx: PanelContext) -> None:
        self._ctx = ctx
        self._points: list[int] = []
        gui = ctx.server.gui
        with gui.add_folder("Edit history", expand_by_default=True):
            self.summary = gui.add_markdown("")
            self.buttons = [gui.add_button(f"row {i}", visible=False) for i in range(HISTORY_ROWS)]
        for i, button in enumerate(self.buttons):
            button.on_click(lambda e, i=i: self._go(e.client, i))
        self._shown: tuple | None = None

    def _go(self, client: viser.ClientHandle | None, row: int) -> None:
        if row < len(self._points):
            self._ctx.run(client, self._ctx.session.go_to, self._points[row])

    def refresh(self, view: View) -> None:
        """List the points nearest the current one."""
        done, undone = view.history
        if self._shown == (done, undone):
            return
        self._shown = (done, undone)
        rows = history_rows(done, undone)
        self._points = [point for point, _, _ in rows]
        text = f"{len(done)} step(s) done, {len(undone)} undone — click one to go back to it"
        if self.summary.content != text:
            self.summary.content = text
        for i, button in enumerate(self.buttons):
            if i >= len(rows):
                button.visible = False
                continue
            _, label, state = rows[i]
            button.label = label
            button.color = {"now": "green", "done": None, "undone": "gray"}[state]
            button.visible = True
