"""Pose panel: joint sliders in degrees grouped by limb, mirror, copy/paste, reset to home.

Numbers as an animator reads them: joints named in words ("Left hip pitch"), degrees to 0.1°,
and a *mirrored* display convention: a right-side joint is shown with the sign that makes a
mirrored pose read the same number on both sides (the left side's sense; the mirror's signs come
from the joint axes, engine/motion_edit.py ``MirrorMap``). The file and the session keep the
model's convention; the panel says which is shown. *Fine* narrows every slider to ±FINE_DEG
around its value (0.1° steps under the mouse), re-centred when a keyframe is selected.
"""

from __future__ import annotations

import numpy as np
import viser

from engine.motion_edit import MirrorMap
from engine.robot import Robot
from studio.panels import Panel, PanelContext
from studio.session import View

LIMBS = ("Head", "Left arm", "Right arm", "Left leg", "Right leg")
_LEG_WORDS = ("hip", "knee", "ankle")
SLIDER_STEP_DEG = 0.1
FINE_DEG = 10.0  # [deg] half-width of a slider's range in fine mode
CONVENTION = "Degrees; right side shown mirrored (files keep the model's signs)."


def limb_of(joint: str) -> str:
    """The limb group of a joint name (left_knee → "Left leg", head_yaw → "Head")."""
    side = "Left" if joint.startswith("left_") else "Right" if joint.startswith("right_") else ""
    if not side:
        return "Head"
    part = "leg" if any(w in joint for w in _LEG_WORDS) else "arm"
    return f"{side} {part}"


def joint_label(joint: str) -> str:
    """A joint's name in words: left_hip_pitch → "Left hip pitch"."""
    words = joint.replace("_", " ").strip()
    return words[:1].upper() + words[1:]


def display_signs(robot: Robot) -> np.ndarray:
    """(J,) ±1: shown angle = sign × model angle (−1 on right-side joints whose mirror flips)."""
    mirror = MirrorMap.from_robot(robot)
    return np.array(
        [mirror.sign[j] if side == "right" else 1.0 for j, side in enumerate(mirror.side)]
    )


def display_range(robot: Robot, j: int, sign: float) -> tuple[float, float]:
    """Joint j's limits as shown [deg] (rounded to 0.1°; the session clips to the true ones)."""
    a, b = sign * np.degrees(robot.joints.lower[j]), sign * np.degrees(robot.joints.upper[j])
    return round(float(min(a, b)), 1), round(float(max(a, b)), 1)


class JointPanel(Panel):
    """The *Pose* folder: a slider per joint (degrees, shown mirrored) in robot.joints order,
    mirror, clipboard, fine mode."""

    def __init__(self, ctx: PanelContext) -> None:
        self._robot = ctx.robot
        self.signs = display_signs(ctx.robot)
        self.sliders, self.fine = _build(ctx, self.signs, self._recentre)
        self._selected = ctx.session.selected

    def shown(self, view: View) -> np.ndarray:
        """The selected keyframe's angles as shown (J,) [deg, 0.1°]."""
        return np.round(self.signs * np.degrees(view.motion.theta[view.selected]), 1)

    def refresh(self, view: View) -> None:
        """Set every slider to the selected keyframe's angle (a code-made, client-less update)."""
        recentre = view.selected != self._selected
        self._selected = view.selected
        for j, (slider, value) in enumerate(zip(self.sliders, self.shown(view), strict=True)):
            value = float(value)
            if recentre or not slider.min <= value <= slider.max:
                self._range(j, value)
            if abs(slider.value - value) > 1e-9:
                slider.value = value

    def _recentre(self) -> None:
        for j, slider in enumerate(self.sliders):
            self._range(j, float(slider.value))

    def _range(self, j: int, value: float) -> None:
        """Slider j's range: the joint's limits, or ±FINE_DEG around ``value`` in fine mode."""
        lo, hi = display_range(self._robot, j, self.signs[j])
        if self.fine.value:
            lo, hi = max(lo, round(value - FINE_DEG, 1)), min(hi, round(value + FINE_DEG, 1))
        slider = self.sliders[j]
        if (slider.min, slider.max) != (lo, hi):
            slider.min, slider.max = lo, hi


def _build(ctx: PanelContext, signs: np.ndarray, recentre):
    """Add the pose panel to the shared GUI; (the sliders in robot.joints order, fine box)."""
    gui, s, joints = ctx.server.gui, ctx.session, ctx.robot.joints
    q_deg = np.round(signs * np.degrees(s.motion.theta[s.selected]), 1)
    sliders: dict[str, viser.GuiSliderHandle] = {}
    with gui.add_folder("Pose"):
        mirror = gui.add_button_group("Mirror", ["L → R", "R → L", "Swap"])
        clip = gui.add_button_group("Pose", ["Copy", "Paste", "Home"])
        fine = gui.add_checkbox(
            "Fine", False, hint=f"sliders span ±{FINE_DEG:g}° around their value (0.1° steps)"
        )
        gui.add_markdown(f"<small>{CONVENTION}</small>")
        for limb in LIMBS:
            names = [n for n in joints.names if limb_of(n) == limb]
            if not names:
                continue
            with gui.add_folder(limb, expand_by_default=limb.endswith("leg")):
                for name in names:
                    j = joints.index(name)
                    lo, hi = display_range(ctx.robot, j, signs[j])
                    sliders[name] = gui.add_slider(
                        joint_label(name),
                        lo,
                        hi,
                        SLIDER_STEP_DEG,
                        float(np.clip(q_deg[j], lo, hi)),
                        hint=f"{name}, degrees (shown mirrored)" if signs[j] < 0 else name,
                    )
    for name, slider in sliders.items():
        slider.on_update(_slider_callback(ctx, name, slider, float(signs[joints.index(name)])))
    fine.on_update(lambda e: recentre())

    @mirror.on_click
    def _(event: viser.GuiEvent) -> None:
        direction = {"L → R": "left_to_right", "R → L": "right_to_left", "Swap": "swap"}
        ctx.run(event.client, s.mirror, direction[mirror.value])

    @clip.on_click
    def _(event: viser.GuiEvent) -> None:
        command = {"Copy": s.copy_pose, "Paste": s.paste_pose, "Home": s.reset_to_home}
        ctx.run(event.client, command[clip.value])

    return [sliders[n] for n in joints.names], fine


def _slider_callback(ctx: PanelContext, name: str, slider: viser.GuiSliderHandle, sign: float):
    def callback(event: viser.GuiEvent) -> None:
        if event.client is None:  # our own echo from JointPanel.refresh
            return
        angle = float(np.radians(sign * slider.value))  # back to the model's convention
        ctx.run(event.client, ctx.session.set_joint, name, angle)

    return callback
