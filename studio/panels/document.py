"""Document panel: new, open (upload JSON), save (download JSON), undo/redo and their hotkeys."""

from __future__ import annotations

import viser

from studio.panels import Panel, PanelContext, notify
from studio.session import View


class DocumentPanel(Panel):
    """The *Document* folder: its title line and the undo/redo buttons reflect the session."""

    def __init__(self, ctx: PanelContext) -> None:
        self.title, self.undo, self.redo = _build(ctx)

    def refresh(self, view: View) -> None:
        """Reflect the document's name and the undo/redo availability."""
        m = view.motion
        text = f"**{m.name or 'untitled'}** — {m.n_phases + 1} keyframes, {m.duration:.2f} s"
        if self.title.content != text:
            self.title.content = text
        self.undo.disabled = not view.can_undo
        self.redo.disabled = not view.can_redo


def _build(
    ctx: PanelContext,
) -> tuple[viser.GuiMarkdownHandle, viser.GuiButtonHandle, viser.GuiButtonHandle]:
    """Add the document panel to the shared GUI; (title, undo, redo) handles."""
    gui, s = ctx.server.gui, ctx.session
    with gui.add_folder("Document"):
        title = gui.add_markdown("")
        upload = gui.add_upload_button("Open", mime_type="application/json", hint="a JSON motion")
        files = gui.add_button_group("File", ["New", "Save"])
        undo = gui.add_button("Undo", hint="Ctrl+Z")
        redo = gui.add_button("Redo", hint="Ctrl+Shift+Z")

    @files.on_click
    def _(event: viser.GuiEvent) -> None:
        if files.value == "New":
            ctx.run(event.client, s.new)
        else:
            _download(ctx, event.client)

    undo.on_click(lambda e: ctx.run(e.client, s.undo))
    redo.on_click(lambda e: ctx.run(e.client, s.redo))

    @upload.on_upload
    def _(event: viser.GuiEvent) -> None:
        f, epoch = upload.value, s.epoch
        ctx.run(event.client, s.open_bytes, f.content, f.name)  # a refusal: the red notice
        if s.epoch != epoch:  # the studio says a file was taken (viser's own toast is hidden)
            notify(ctx.server, event.client, "Opened", f.name, color="green")

    for label, key, modifier, command in (
        ("Undo", "Z", "cmd/ctrl", s.undo),
        ("Redo", "Z", "cmd/ctrl+shift", s.redo),
        ("Redo ", "Y", "cmd/ctrl", s.redo),
    ):
        handle = gui.add_command(label.strip(), hotkey=key, modifier=modifier)
        handle.on_trigger(lambda e, c=command: ctx.run(e.client, c))
    save_cmd = gui.add_command("Save", hotkey="S", modifier="cmd/ctrl")
    save_cmd.on_trigger(lambda e: _download(ctx, e.client))
    return title, undo, redo


def _download(ctx: PanelContext, client: viser.ClientHandle | None) -> None:
    data = ctx.session.save_bytes()
    name = (ctx.session.motion.name or "motion").replace("/", "_") + ".json"
    if client is None:
        notify(ctx.server, None, "Save", "no client to send the file to")
        return
    client.send_file_download(name, data, save_immediately=True)
