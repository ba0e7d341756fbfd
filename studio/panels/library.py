"""Library panel: the motion library (list, open, save, new, duplicate, rename, delete and restore,
board slots), the *Board set* (export every slotted motion as one .zip, upload them to the board)
and *New from generator* (walk, turn, side step, forward step; mirror, reverse).

Callbacks only send commands to :class:`studio.library_commands.LibraryCommands` and
:class:`studio.library_set.SetCommands` (through ``PanelContext.run``: a refusal becomes a
notice); the upload runs on its own thread and reports back as a notice. The panel redraws its
list when the library changes and its title when the session does.
"""

from __future__ import annotations

import viser

from engine.errors import LibraryError, StudioError
from engine.library import Entry
from studio.library_commands import GAITS, GaitRequest, LibraryCommands
from studio.library_set import NO_PORT_HINT, SET_FORMATS, SetCommands, Uploaded
from studio.panels import Panel, PanelContext, notify
from studio.session import View
from studio.workspaces import tab_link_html

NO_MOTION = "(library empty)"
NO_SLOT = "none"
SLOTS = (NO_SLOT, *(str(s) for s in range(40)))


class LibraryPanel(Panel):
    """The *Library* folder and its *New from generator* sub-folder."""

    def __init__(self, ctx: PanelContext) -> None:
        self._ctx = ctx
        self._entries: dict[str, Entry] = {}
        self.commands = LibraryCommands(
            ctx.session, directory=ctx.data_dir, workspaces=ctx.workspaces
        )
        self.set_commands = SetCommands(self.commands, ctx.robot, ctx.board_port)
        gui = ctx.server.gui
        with gui.add_folder("Library"):
            self.status = gui.add_markdown("")
            self.motion = gui.add_dropdown("Library motion", (NO_MOTION,))
            self.name = gui.add_text("Motion name", "", hint="for Save, New, Duplicate, Rename")
            self.open = gui.add_button("Open motion", hint="edit the selected library motion")
            self.open_tab = gui.add_button("Open in new tab", hint="edit it in a tab of its own")
            self.tab_link = gui.add_html("")  # the link to the new tab (studio/workspaces.py)
            self.save = gui.add_button("Save to library", hint="save the document as the name")
            self.new = gui.add_button("New motion", hint="a new library motion of that name")
            self.duplicate = gui.add_button("Duplicate motion", hint="copy it as the name")
            self.rename = gui.add_button("Rename motion", hint="rename it to the name")
            self.delete = gui.add_button("Delete motion", hint="to the trash (Restore deleted)")
            self.restore = gui.add_button("Restore deleted", hint="the last deleted motion")
            self.slot = gui.add_dropdown("Board slot", SLOTS, hint="RCB-1 motion slot 0…39")
            self.set_slot = gui.add_button("Set slot", hint="assign the slot to the motion")
            with gui.add_folder("Board set", expand_by_default=True):
                self.set_format = gui.add_dropdown(
                    "Set format", SET_FORMATS, initial_value="hth-csv",
                    hint="the format of every file (as `gaitstudio library export -f`)",
                )  # fmt: skip
                self.export_set = gui.add_button(
                    "Export set", hint="every motion with a slot, as '<slot> <name>' in one .zip"
                )
                port = ctx.board_port
                self.upload_set = gui.add_button(
                    "Upload set to board", disabled=port is None,
                    hint=NO_PORT_HINT if port is None else f"every motion with a slot, over {port}",
                )  # fmt: skip
                self.set_status = gui.add_markdown("" if port else f"*Upload: {NO_PORT_HINT}*")
            with gui.add_folder("New from generator", expand_by_default=True):
                self.gait = gui.add_dropdown("Gait", GAITS, initial_value="walk")
                self.steps = gui.add_number("Steps", 4, min=1, max=20, step=1)
                self.length = gui.add_number("Length (cm)", 3.0, min=0.0, max=10.0, step=0.5)
                self.width = gui.add_number(
                    "Width (cm)", 0.0, min=0.0, max=20.0, step=0.5, hint="0: as at home"
                )
                self.angle = gui.add_number("Angle (°)", 30.0, min=-180.0, max=180.0, step=5.0,
                                            hint="turn, counter-clockwise positive")  # fmt: skip
                self.foot = gui.add_dropdown("Foot", ("left", "right"), initial_value="left")
                self.phase_time = gui.add_number(
                    "Phase time (s)", 0.0, min=0.0, max=5.0, step=0.1, hint="0: the defaults"
                )
                self.generate = gui.add_button("Generate", hint="replace the document (undoable)")
                self.mirror = gui.add_button("Mirror motion", hint="whole motion left ↔ right")
                self.reverse = gui.add_button("Reverse motion", hint="whole motion backwards")
        self._connect()
        self.commands.subscribe(self._list_changed)
        self._list_changed()

    def refresh(self, view: View) -> None:
        """The status line: which library motion is being edited."""
        self._status()

    # --- callbacks -------------------------------------------------------------------------------

    def _connect(self) -> None:
        c, run = self.commands, self._ctx.run

        def act(command):  # the arguments are read inside run: a refusal becomes a notice
            return lambda e: run(e.client, command)

        self.open.on_click(act(lambda: c.open(self._selected())))
        self.save.on_click(act(lambda: c.save_as(self._typed())))
        self.new.on_click(act(lambda: c.new(self._typed())))
        self.duplicate.on_click(act(lambda: c.duplicate(self._selected(), self._typed())))
        self.rename.on_click(act(lambda: c.rename(self._selected(), self._typed())))
        self.delete.on_click(lambda e: self._delete(e.client))
        self.open_tab.on_click(lambda e: self._open_in_new_tab(e.client))
        self.restore.on_click(act(c.restore_last))
        self.set_slot.on_click(act(self._assign_slot))
        self.generate.on_click(act(lambda: c.generate(self._request())))
        self.mirror.on_click(act(c.mirror))
        self.reverse.on_click(act(c.reverse))
        self.motion.on_update(lambda e: self._show_slot())
        self.export_set.on_click(lambda e: self._export_set(e.client))
        self.upload_set.on_click(lambda e: self._upload_set(e.client))

    def _selected(self) -> str:
        if self.motion.value == NO_MOTION:
            raise LibraryError("the library is empty: save a motion to it first")
        return self.motion.value

    def _typed(self) -> str:
        return self.name.value.strip()

    def _delete(self, client: viser.ClientHandle | None) -> None:
        def delete() -> None:
            entry = self.commands.delete(self._selected())
            notify(self._ctx.server, client, "Deleted",
                   f"{entry.name!r} is in the trash: Restore deleted brings it back")  # fmt: skip

        self._ctx.run(client, delete)

    def _export_set(self, client: viser.ClientHandle | None) -> None:
        def export() -> None:
            z = self.set_commands.export_zip(str(self.set_format.value))
            if client is not None:
                client.send_file_download(z.name, z.data, save_immediately=True)
            text = f"{z.name}: {len(z.export.files)} file(s) of {len(z.export.slots)} motion(s)"
            self.set_status.content = text
            notify(self._ctx.server, client, "Set exported", text)
            if z.export.warnings:
                notify(self._ctx.server, client, "Export warnings",
                       "\n".join(z.export.warnings), color="yellow")  # fmt: skip

        self._ctx.run(client, export)

    def _upload_set(self, client: viser.ClientHandle | None) -> None:
        def done(result: Uploaded) -> None:  # from the upload's thread
            self.upload_set.disabled = False
            self.set_status.content = result.text()
            if result.error is None:
                notify(self._ctx.server, client, "Set uploaded", result.text())
            else:
                notify(self._ctx.server, client, "Not uploaded", result.text(), color="red")

        def start() -> None:
            self.upload_set.disabled = True  # before the thread starts: done() enables it again
            self.set_status.content = f"uploading the set over {self.set_commands.board_port}…"
            try:
                self.set_commands.start_upload(done)
            except StudioError:
                self.upload_set.disabled, self.set_status.content = False, ""
                raise

        self._ctx.run(client, start)

    def _open_in_new_tab(self, client: viser.ClientHandle | None) -> None:
        def open_tab() -> None:
            name = self._selected()
            url, started = self.commands.open_in_new_tab(name)
            self.tab_link.content = tab_link_html(name, url)
            where = "a new tab" if started else "the tab already editing it"
            notify(self._ctx.server, client, "Open in new tab",
                   f"{name!r} is in {where}: follow the link below the button")  # fmt: skip

        self._ctx.run(client, open_tab)

    def _assign_slot(self) -> None:
        value = self.slot.value
        self.commands.set_slot(self._selected(), None if value == NO_SLOT else int(value))

    def _request(self) -> GaitRequest:
        width = float(self.width.value)
        phase = float(self.phase_time.value)
        return GaitRequest(
            gait=self.gait.value,
            steps=int(self.steps.value),
            length=float(self.length.value) / 100.0,
            width=width / 100.0 if width > 0 else None,
            angle_deg=float(self.angle.value),
            foot=self.foot.value,
            phase_time=phase if phase > 0 else None,
        )

    # --- drawing ---------------------------------------------------------------------------------

    def _list_changed(self) -> None:
        entries = self.commands.entries()
        names = tuple(e.name for e in entries) or (NO_MOTION,)
        keep = self.motion.value
        if tuple(self.motion.options) != names:
            self.motion.options = names
        if keep in names:
            self.motion.value = keep
        elif self.commands.current in names:
            self.motion.value = self.commands.current
        self._entries = {e.name: e for e in entries}
        self._show_slot()
        self._status()

    def _show_slot(self) -> None:
        entry = self._entries.get(self.motion.value)
        value = NO_SLOT if entry is None or entry.slot is None else str(entry.slot)
        if self.slot.value != value:
            self.slot.value = value

    def _status(self) -> None:
        c = self.commands
        entries = self._entries
        slots = sum(1 for e in entries.values() if e.slot is not None)
        editing = f"editing **{c.current}**" if c.current else "document not in the library"
        text = f"{editing} · {len(entries)} motion(s), {slots} with a board slot"
        if self.status.content != text:
            self.status.content = text
