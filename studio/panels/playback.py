"""Playback panel: play / pause, the playhead (drag to scrub) and speed of the kinematic
reference. It sits in the timeline under the keyframe handles, on the same axis (0 to the
timeline's end [s]) and track (a one-handle multi-slider, as the keyframes' handles); the
playhead stops at the motion's end."""

from __future__ import annotations

import threading
import time

import viser

from studio.panels import Panel, PanelContext
from studio.panels.timeline import axis_end, next_axis_end
from studio.session import View

SPEEDS = ("0.25×", "0.5×", "1×", "2×")


class PlaybackPanel(Panel):
    """The playhead: ``time_s()`` is where the robot is drawn, None when a keyframe is shown."""

    def __init__(self, ctx: PanelContext) -> None:
        gui = ctx.server.gui
        self._wake = ctx.wake
        self._lock = threading.Lock()
        self._playing = False
        self._scrubbed: float | None = None
        self._t0_wall = 0.0
        self._t0 = 0.0
        self._duration = ctx.session.motion.duration
        self._end = axis_end(self._duration)
        self.time = gui.add_multi_slider(  # one handle: the keyframe handles' track geometry
            "Playhead (s)", 0.0, self._end, 0.01, (0.0,), marks=(), hint="drag to scrub"
        )
        self.play = gui.add_button("Play", hint="play from the playhead")
        with gui.add_folder("Playback options", expand_by_default=False):
            self.speed = gui.add_dropdown("Speed", SPEEDS, initial_value="1×")
            self.loop = gui.add_checkbox("Loop", True)
        self.play.on_click(lambda e: self.toggle())

        @self.time.on_update
        def _(event: viser.GuiEvent) -> None:
            if event.client is None:
                return
            with self._lock:
                self._playing = False
                self._scrubbed = min(float(self.time.value[0]), self._duration)
            self._wake()

    @property
    def playing(self) -> bool:
        """Whether the playhead is running."""
        return self._playing

    def toggle(self) -> None:
        """Play from the playhead (or the start), or pause where it is."""
        with self._lock:
            if self._playing:
                self._scrubbed = self._now()
                self._playing = False
            else:
                start = self._scrubbed or 0.0
                self._t0, self._t0_wall = (0.0 if start >= self._duration else start), time.time()
                self._playing = True
        self._wake()

    def time_s(self) -> float | None:
        """The playhead time [s] to draw, or None to draw the selected keyframe."""
        with self._lock:
            return self._now() if self._playing else self._scrubbed

    def refresh(self, view: View) -> None:
        """Adopt a new motion's duration; an edit or selection returns to keyframe display."""
        with self._lock:
            if abs(view.motion.duration - self._duration) > 1e-12:
                self._duration = view.motion.duration
                end = next_axis_end(self._end, self._duration)
                if end != self._end:
                    self._end = self.time.max = end
            if not self._playing:
                self._scrubbed = None

    def draw(self, t: float, view: View) -> None:
        """While a keyframe is shown, the playhead rests at its time ``t`` [s]."""
        if self.time_s() is None:
            self.show_time(t)

    def show_time(self, t: float) -> None:
        """Move the time slider (a code-made update) and the button label."""
        self.time.value = (round(min(t, self._duration), 2),)
        label = "Pause" if self._playing else "Play"
        if self.play.label != label:
            self.play.label = label

    def _now(self) -> float:
        if not self._playing:
            return self._scrubbed or 0.0
        rate = float(self.speed.value.rstrip("×"))
        t = self._t0 + rate * (time.time() - self._t0_wall)
        if t >= self._duration:
            if self.loop.value and self._duration > 0:
                return t % self._duration
            self._playing = False
            self._scrubbed = self._duration
            return self._duration
        return t
