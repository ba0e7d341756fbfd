"""Pose panel: joint sliders in degrees grouped by limb, mirror, copy/paste, reset to home."""

from __future__ import annotations

import numpy as np
import viser

from studio.panels import Panel, PanelContext
from studio.session import View

LIMBS = ("Head", "Left arm", "Right arm", "Left leg", "Right leg")
_LEG_WORDS = ("hip", "knee", "ankle")
SLIDER_STEP_DEG = 0.1


def limb_of(joint: str) -> str:
    """The limb group of a joint name (left_knee → "Left leg", head_yaw → "Head")."""
    side = "Left" if joint.startswith("left_") else "Right" if joint.startswith("right_") else ""
    if not side:
        return "Head"
    part = "leg" if any(w in joint for w in _LEG_WORDS) else "arm"
    return f"{side} {part}"


class JointPanel(Panel):
    """The *Pose* folder: a slider per joint (degrees) in robot.joints order, mirror, clipboard."""

    def __init__(self, ctx: PanelContext) -> None:
        self.sliders: list[viser.GuiSliderHandle] = _build(ctx)

    def refresh(self, view: View) -> None:
        """Set every slider to the selected keyframe's angle (a code-made, client-less update)."""
        q_deg = np.degrees(view.motion.theta[view.selected])
        for slider, value in zip(self.sliders, q_deg, strict=True):
            value = round(float(value), 2)
            if abs(slider.value - value) > 1e-9:
                slider.value = value


def _build(ctx: PanelContext) -> list[viser.GuiSliderHandle]:
    """Add the pose panel to the shared GUI; the sliders in robot.joints order."""
    gui, s, joints = ctx.server.gui, ctx.session, ctx.robot.joints
    q_deg = np.degrees(s.motion.theta[s.selected])
    sliders: dict[str, viser.GuiSliderHandle] = {}
    with gui.add_folder("Pose"):
        mirror = gui.add_button_group("Mirror", ["L → R", "R → L", "Swap"])
        clip = gui.add_button_group("Pose", ["Copy", "Paste", "Home"])
        for limb in LIMBS:
            names = [n for n in joints.names if limb_of(n) == limb]
            if not names:
                continue
            with gui.add_folder(limb, expand_by_default=limb.endswith("leg")):
                for name in names:
                    j = joints.index(name)
                    lo, hi = np.degrees(joints.lower[j]), np.degrees(joints.upper[j])
                    sliders[name] = gui.add_slider(
                        name,
                        float(lo),
                        float(hi),
                        SLIDER_STEP_DEG,
                        float(np.clip(q_deg[j], lo, hi)),
                    )
    for name, slider in sliders.items():
        slider.on_update(_slider_callback(ctx, name, slider))

    @mirror.on_click
    def _(event: viser.GuiEvent) -> None:
        direction = {"L → R": "left_to_right", "R → L": "right_to_left", "Swap": "swap"}
        ctx.run(event.client, s.mirror, direction[mirror.value])

    @clip.on_click
    def _(event: viser.GuiEvent) -> None:
        command = {"Copy": s.copy_pose, "Paste": s.paste_pose, "Home": s.reset_to_home}
        ctx.run(event.client, command[clip.value])

    return [sliders[n] for n in joints.names]


def _slider_callback(ctx: PanelContext, name: str, slider: viser.GuiSliderHandle):
    def callback(event: viser.GuiEvent) -> None:
        if event.client is None:  # our own echo from JointPanel.refresh
            return
        ctx.run(event.client, ctx.session.set_joint, name, float(np.radians(slider.value)))

    return callback
