"""*Check robustness* in the Dynamics panel: the document on N perturbed models, in the scene.

The button asks the studio's preview service (its ``robust`` channel, the one background
thread) to play what the document plays on N models drawn from the model's uncertainty ranges
(``engine.robust``, as ``gaitstudio simulate --robust N``); the callback only sends the request.
The result shows as the fall rate and χ spread in the panel, and on the floor, beside each
foot's drawn landing (a small black marker): a point per model where that foot landed (red
where the model fell) and the p90 ellipse of those points.
"""

from __future__ import annotations

import math

import numpy as np

from engine.robust import ROBUST_MAX
from studio.overlays import PATH_COLORS
from studio.panels.base import PanelContext
from studio.preview_service import ROBUST, Checked
from studio.session import View

DEFAULT_MODELS = 12
FLOOR_Z = 0.0015  # [m] just above the floor, so the marks are not hidden in it
FELL_COLOR = (220, 30, 30)
ELLIPSE_SEGMENTS = 48
_NO_LINE = np.zeros((1, 2, 3), dtype=np.float32)
_NO_POINTS = np.zeros((1, 3), dtype=np.float32)


class RobustnessView:
    """The *Robust models* field, the *Check robustness* button, its status and floor marks."""

    def __init__(self, ctx: PanelContext) -> None:
        self._ctx = ctx
        self.channel = ctx.preview.channel(ROBUST)
        gui, scene = ctx.server.gui, ctx.server.scene
        self.models = gui.add_number(
            "Robust models", DEFAULT_MODELS, min=1, max=ROBUST_MAX, step=1,
            hint="perturbed models a robustness check plays the motion on",
        )  # fmt: skip
        self.check = gui.add_button(
            "Check robustness",
            hint="play what the document plays on N perturbed models (friction, masses, "
            "servos, floor tilt: docs/robot-model.md): fall rate and landing spread",
        )
        self.status = gui.add_markdown("")
        self._points, self._ellipses, self._drawn = {}, {}, {}
        for foot, color in PATH_COLORS.items():
            side = foot.removesuffix("_foot")
            self._points[side] = scene.add_point_cloud(
                f"/overlay/robust_{side}_landings", _NO_POINTS, color, point_size=0.004,
                point_shape="circle", visible=False,
            )  # fmt: skip
            self._ellipses[side] = scene.add_line_segments(
                f"/overlay/robust_{side}_p90", _NO_LINE, color, thickness=0.0015, visible=False
            )
            self._drawn[side] = scene.add_icosphere(
                f"/overlay/robust_{side}_drawn", radius=0.003, color=(0, 0, 0), visible=False
            )
        self._shown: Checked | None = None
        self.check.on_click(lambda e: self.run())

    def run(self) -> None:
        """Ask for a robustness check of the session's document now (in the background)."""
        v = self._ctx.session.view()
        if v.document is None:
            return
        n = int(min(max(int(self.models.value), 1), ROBUST_MAX))
        self.status.content = f"*checking on {n} perturbed models…*"
        self.channel.request_robust(v.version, v.document, n)

    def draw(self, view: View) -> None:
        """Show the latest finished check (once), and a refusal if the last one failed."""
        r = self.channel.result
        if r is None or r is self._shown:
            if self.channel.error and not self.channel.busy:
                self.status.content = f"**robustness check refused:** {self.channel.error}"
            return
        self._shown = r
        self.status.content = status_text(r) + (
            " — *edited since*" if r.document is not view.document else ""
        )
        for side, foot in r.report.feet.items():
            xy = np.asarray(foot.landings)
            pts = np.column_stack([xy, np.full(len(xy), FLOOR_Z)]).astype(np.float32)
            base = np.array(PATH_COLORS[f"{side}_foot"], dtype=np.uint8)
            colors = np.tile(base, (len(xy), 1))
            colors[np.asarray(r.report.fell)] = FELL_COLOR
            cloud = self._points[side]
            cloud.points, cloud.colors, cloud.visible = pts, colors, True
            line = self._ellipses[side]
            line.points, line.visible = ellipse_segments(*foot.ellipse), True
            marker = self._drawn[side]
            marker.position = (*foot.reference, FLOOR_Z)
            marker.visible = True


def status_text(r: Checked) -> str:
    """Markdown: the fall rate, χ median / p90 and each foot's landing p90 of a check."""
    d = r.report.to_dict()
    feet = "; ".join(
        f"{side} foot landing p90 {f['pos_mm_p90']:.2f} mm" for side, f in d["feet"].items()
    )
    return (
        f"robustness ({r.simulated}, {d['n']} models): **fall rate {100 * d['fall_rate']:.0f} %** "
        f"({d['falls']} of {d['n']}); χ median {d['chi_median']:.4g}, p90 {d['chi_p90']:.4g}; "
        f"{feet}; checked in {r.wall_s:.1f} s"
    )


def ellipse_segments(
    centre: tuple[float, float], axes: tuple[float, float], angle_deg: float
) -> np.ndarray:
    """The p90 ellipse as line segments (S, 2, 3) [m] on the floor."""
    t = np.linspace(0.0, 2.0 * math.pi, ELLIPSE_SEGMENTS + 1)
    th = math.radians(angle_deg)
    u, v = np.array([math.cos(th), math.sin(th)]), np.array([-math.sin(th), math.cos(th)])
    xy = np.asarray(centre) + axes[0] * np.cos(t)[:, None] * u + axes[1] * np.sin(t)[:, None] * v
    p = np.column_stack([xy, np.full(len(t), FLOOR_Z)])
    return np.stack([p[:-1], p[1:]], axis=1).astype(np.float32)
