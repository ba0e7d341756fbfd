"""Dynamics panel and ghost: simulate the document, draw the simulated robot over the reference.

*Simulate* plays what ``gaitstudio simulate`` plays: the board program when it is present and
fresh, else the drawn motion (the status says which: "simulated: program" / "drawn", and why a
stale program was not used); *As the board plays it* simulates what the export would play.
χ is always against the drawn motion.

The ghost (translucent) is the MuJoCo simulation, the solid robot the kinematic reference; the
feet's simulated paths are drawn beside the reference ones; a fall is marked on the timeline's
*simulated* lane (studio/panels/timeline.py) and in the scene; the per-segment error at the
playhead is listed. *Check robustness* plays it on N perturbed models (fall rate, each
foot's landing spread on the floor: studio/robustness.py).
"""

from __future__ import annotations

import numpy as np

from studio.overlays import OVERLAY_ROOT, PATH_COLORS
from studio.panels import Panel, PanelContext
from studio.preview import DEBOUNCE_S, Simulated
from studio.preview_service import DOCUMENT
from studio.robustness import RobustnessView
from studio.scene import RobotView
from studio.session import View

GHOST_COLOR = (255, 140, 0)  # orange: far in hue from the navy robot and its green support foot
GHOST_OPACITY = 0.5
FALL_COLOR = (220, 30, 30)
_NO_LINE = np.zeros((1, 2, 3), dtype=np.float32)


def model_line(robot) -> str:
    """The model the studio simulates, for its Dynamics panel: ``model: khr1-21 (table)`` or
    ``model: khr1-21 + overlay NAME (sha 1a2b3c4d5e6f) + servo.kp=10.0``."""
    if robot.overlay is None and not robot.sets:
        return f"model: {robot.name} (table)"
    parts = [robot.name]
    if robot.overlay is not None:
        parts.append(f"overlay {robot.overlay.path.stem} (sha {robot.overlay.sha256[:12]})")
    parts += [f"{o.name}={o.value}" for o in robot.sets]
    return "model: " + " + ".join(parts)


class DynamicsPanel(Panel):
    """The *Dynamics* folder, the ghost robot and its overlays; the document is simulated on the
    studio's preview service (its ``document`` channel)."""

    def __init__(self, ctx: PanelContext) -> None:
        self._ctx = ctx
        self.preview = ctx.preview.channel(DOCUMENT)
        gui, scene = ctx.server.gui, ctx.server.scene
        with gui.add_folder("Dynamics"):
            self.model = gui.add_markdown(model_line(ctx.robot))  # read-only: what is simulated
            self.simulate = gui.add_button("Simulate", hint="simulate the motion in MuJoCo")
            self.auto = gui.add_checkbox("Auto re-simulate", False)
            self.as_board = gui.add_checkbox(
                "As the board plays it", False, hint="simulate what the export plays (hth-csv)"
            )
            self.show_ghost = gui.add_checkbox("Show ghost", True)
            self.status = gui.add_markdown("*not simulated yet*")
            self.errors = gui.add_markdown("")
            self.robustness = RobustnessView(ctx)  # Check robustness (studio/robustness.py)
        self._ghost_root = scene.add_frame(f"{OVERLAY_ROOT}/ghost", show_axes=False)
        self.ghost = RobotView(
            ctx.server, ctx.robot, root=f"{OVERLAY_ROOT}/ghost", color=GHOST_COLOR,
            opacity=GHOST_OPACITY,
        )  # fmt: skip
        self._paths = {
            foot: scene.add_line_segments(
                f"{OVERLAY_ROOT}/sim_path_{foot}",
                _NO_LINE,
                tuple(c // 2 for c in color),
                thickness=0.002,
            )
            for foot, color in PATH_COLORS.items()
        }
        self._fall = scene.add_icosphere(f"{OVERLAY_ROOT}/fall", radius=0.012, color=FALL_COLOR)
        self._fall.visible = False
        self._ghost_root.visible = False
        self._drawn_result: Simulated | None = None
        self._last_document = ctx.session.document
        self._simulated_document = None  # the document of the last request
        self._cleared: Simulated | None = None  # a result of a replaced document: not drawn
        self.simulate.on_click(lambda e: self.run())
        self.show_ghost.on_update(lambda e: ctx.wake())

    def board_format(self, view: View | None = None) -> str | None:
        """The export format simulated (the program's board, else hth-csv), None: as designed."""
        if not self.as_board.value:
            return None
        doc = (view or self._ctx.session.view()).document
        program = None if doc is None else doc.program
        return program.board_format if program is not None else "hth-csv"

    def run(self) -> None:
        """Simulate what the session's document plays now (in the background)."""
        v = self._ctx.session.view()  # one consistent (version, document)
        self.status.content = "*simulating…*"
        self._request(v, 0.0)

    def _request(self, v: View, delay_s: float) -> None:
        doc = v.document
        assert doc is not None
        self._simulated_document = doc
        self.preview.request_document(v.version, doc, self.board_format(v), delay_s)

    def refresh(self, view: View) -> None:
        """After an edit (not a selection), re-simulate once edits rest, if auto is on."""
        if view.document is self._last_document:
            return
        self._last_document = view.document
        if self.auto.value:
            self._request(view, DEBOUNCE_S)

    def draw(self, t: float, view: View) -> None:
        """Pose the ghost at time t [s] and refresh the panel for the latest simulation."""
        self.robustness.draw(view)
        r = self.preview.result
        if r is None or r is self._cleared:
            if self.preview.error:
                self.status.content = f"**refused:** {self.preview.error}"
            return
        if r is not self._drawn_result:
            self._drawn_result = r
            self._show_result(r)
        stale = r.drawn is not view.motion or self._simulated_document is not view.document
        note = " — *edited since*" if stale else ""
        text = _status_text(r) + note
        if self.status.content != text and not self.preview.busy:
            self.status.content = text
        self._ghost_root.visible = bool(self.show_ghost.value)
        self.ghost.show(r.Ts_dyn[r.index_at(t)])
        self.errors.content = _error_table(self._ctx.robot.segment_names, r.segment_error(t), t)

    def _show_result(self, r: Simulated) -> None:
        robot = self._ctx.robot
        for foot, handle in self._paths.items():
            p = r.Ts_dyn[:, robot.segment_index(foot), :3, 3]
            handle.points = np.stack([p[:-1], p[1:]], axis=1).astype(np.float32)
        if r.fell:
            i = r.index_at(r.fall_time)
            self._fall.position = r.Ts_dyn[i, 0, :3, 3]
        self._fall.visible = r.fell

    def clear(self) -> None:
        """The document was replaced (New, Open, Accept): hide the ghost, its paths and the fall
        marker until the next simulation."""
        self._cleared = self.preview.result
        self._ghost_root.visible = self._fall.visible = False
        for handle in self._paths.values():
            handle.points = _NO_LINE
        self._drawn_result = None
        if self._cleared is not None:
            self.status.content = "*not simulated yet* (the document was replaced)"

    def ghost_position(self) -> np.ndarray:
        """The ghost trunk's drawn position (3,) [m] (for tests and the report)."""
        return self.ghost.position(0)


def source_text(r: Simulated) -> str:
    """Markdown: which of the document was simulated (program or drawn, as exported or not)."""
    text = f"simulated: {r.simulated}"
    if r.as_exported:
        text += f", as the board plays it ({r.as_exported})"
    if r.stale:
        text += f" — **the program is STALE** ({'; '.join(r.stale)}), not used"
    return text


def _status_text(r: Simulated) -> str:
    """Markdown: what was simulated, the engine's measure (χ, feet, fall) and the wall time."""
    if r.fell:
        what = f"**fell at {r.fall_time:.2f} s** ({r.fall_reason})"
    else:
        what = "**stood** to the end"
    measure = r.measurement.summary(fall=False)
    return f"{source_text(r)}  \n{what}; {measure}; simulated in {r.wall_s:.2f} s"


def _error_table(names, err_m: np.ndarray, t: float) -> str:
    order = np.argsort(err_m)[::-1][:5]
    rows = "\n".join(f"| {names[i]} | {1000 * err_m[i]:.1f} |" for i in order)
    return f"Error at t = {t:.2f} s (largest)\n\n| segment | mm |\n|---|---|\n{rows}"
