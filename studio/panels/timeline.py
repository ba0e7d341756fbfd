"""Timeline panel: the drawn keyframes as handles on one time axis, with lanes beside them.

- *Keyframes*: a multi-slider (viser's) with one handle per drawn keyframe, numbered by its
  marks; clicking a handle selects that keyframe, dragging it retimes the keyframe (the two
  neighbouring intervals change, studio/timeline_edit.py) and selects it; one drag is one undo
  step. Keyframe 0 stays at 0 s. The selected keyframe's handle is ringed.
- The lanes (an HTML strip on the same axis, its label column as wide as a slider's): the
  support foot of each phase as a coloured band, the board program's keyframes (fresh or stale),
  the simulated fall as a marker (or "stood"), the playhead and the selected keyframe (a dark
  line across the lanes); clicking a keyframe's line (±8 px or so) selects it.

viser's multi-slider reports no click, so the page's hook (studio/browser_hooks.py) does: it
writes "k n" into the panel's hidden *Clicked keyframe* box, and the panel selects k
(``select_clicked``: a bad or stale value is ignored with a log line).

The playhead itself (scrub, play) is the Playback panel's slider just below, on the same axis.
Every time shown is of the drawn motion: 0…T [s]; the simulation's settle time past T (the robot
held at the last pose) is drawn as a grey tail, never counted in the duration.
"""

from __future__ import annotations

import html
import logging
import math
import threading

import numpy as np
import viser
from viser._messages import GuiSliderMark

from engine.motion import Motion
from studio import browser_hooks
from studio.panels import Panel, PanelContext
from studio.preview_service import DOCUMENT
from studio.session import View
from studio.timeline_edit import TAU_MIN_S, RetimeGestures, retime, select_clicked

log = logging.getLogger(__name__)

STEP_S = 0.01  # [s] the handles' resolution
SUPPORT_COLORS = {"left_foot": "#2f6fd6", "right_foot": "#e07b1a"}
OTHER_SUPPORT_COLOR = "#8a8a8a"
FALL_COLOR = "#d42020"
STOOD_COLOR = "#2e9e4f"
W = 1000.0  # the SVG's user units across the axis
# [CSS px] where a slider's track starts and how far before the panel's edge it ends (viser
# 1.1.1: a row's padding, its 7.25 em label column, the track's inset): the lanes line up with
# the handles (tests/studio/test_browser_timeline.py measures it)
TRACK_INSET_PX = (118, 10.7)
HIT_HALF_WIDTH = 12.0  # [SVG units, W across] a keyframe's clickable zone each side of its line


def axis_end(duration_s: float) -> float:
    """The axis' end [s] for a motion of ``duration_s``: the duration and some room to lengthen
    the last phase (a quarter, at least 0.5 s), rounded up to 0.1 s."""
    return math.ceil(10 * (duration_s + max(0.25 * duration_s, 0.5))) / 10


def next_axis_end(current_end: float, duration_s: float) -> float:
    """The axis' end [s] after the duration became ``duration_s``: kept while the motion fits
    and fills half of it (a drag does not rescale the axis under the mouse), else anew."""
    if duration_s > current_end - TAU_MIN_S or duration_s < 0.5 * current_end:
        return axis_end(duration_s)
    return current_end


def _x(t: float, end: float) -> float:
    return W * min(max(t / end, 0.0), 1.0)


def support_short(segment: str) -> str:
    """A band's label: left_foot → "L", right_foot → "R", others by name."""
    return {"left_foot": "L", "right_foot": "R"}.get(segment, segment.replace("_", " "))


def strip_html(view: View, end: float, sim=None, hook: tuple[str, str] | None = None) -> str:
    """The lanes as HTML: support bands, the program lane, the simulation lane and an axis, all
    over 0…``end`` [s], the selected keyframe marked, each keyframe's line clickable
    (``data-gs-key``); ``sim`` the document's Simulated (or None); ``hook`` the page ids of the
    *Keyframes* slider and the click box (for the page's hook and the selected handle's ring)."""
    m, k_sel = view.motion, view.selected
    times = np.asarray(m.times, dtype=float)
    rows = []
    # support bands (one per phase), the selected keyframe's edge bold
    bands = []
    for i, seg in enumerate(m.support):
        x0, x1 = _x(times[i], end), _x(times[i + 1], end)
        color = SUPPORT_COLORS.get(seg, OTHER_SUPPORT_COLOR)
        bands.append(
            f'<rect x="{x0:.1f}" y="2" width="{max(x1 - x0 - 1, 1):.1f}" height="16" '
            f'fill="{color}" opacity="0.85"><title>phase {i + 1}: {html.escape(seg)}, '
            f"τ {m.tau[i]:.2f} s</title></rect>"
        )
        if x1 - x0 > 18:
            bands.append(
                f'<text x="{(x0 + x1) / 2:.1f}" y="14" font-size="12" fill="white" '
                f'text-anchor="middle">{html.escape(support_short(seg))}</text>'
            )
    rows.append(("support", "".join(bands)))
    # the board program's keyframes
    doc, status = view.document, view.program
    prog = doc.program if doc is not None else None
    if prog is None:
        lane = '<text x="4" y="14" font-size="12" fill="#888">no program</text>'
        rows.append(("program", lane))
    else:
        color = "#2e9e4f" if status.fresh else "#b0b0b0"
        ticks = "".join(
            f'<rect x="{_x(tp, end) - 1:.1f}" y="3" width="2" height="14" fill="{color}"/>'
            for tp in prog.motion.times
        )
        word = "fresh" if status.fresh else "STALE"
        note = f'<text x="{W - 4}" y="14" font-size="12" fill="#666" text-anchor="end">'
        note += f"{word}</text>"
        rows.append(("program", ticks + note))
    rows.append(("simulated", sim_lane(sim, m, end)))
    # the axis: ticks every 0.5 s (1 s past 6 s), the duration marked
    step = 0.5 if end <= 6 else 1.0
    axis = [f'<line x1="0" y1="1" x2="{W}" y2="1" stroke="#999"/>']
    for tick in np.arange(0.0, end + 1e-9, step):
        x = _x(float(tick), end)
        axis.append(f'<line x1="{x:.1f}" y1="1" x2="{x:.1f}" y2="6" stroke="#999"/>')
        anchor = "start" if tick == 0 else "end" if x > W - 20 else "middle"
        axis.append(
            f'<text x="{x:.1f}" y="17" font-size="11" fill="#777" '
            f'text-anchor="{anchor}">{tick:g}</text>'
        )
    xT = _x(m.duration, end)
    axis.append(f'<rect x="{xT - 1:.1f}" y="0" width="2" height="8" fill="#333"/>')
    rows.append((f"T = {m.duration:.2f} s", "".join(axis)))
    # keyframe guides, the selected one and the playhead across every lane
    n = len(rows)
    height = 20 * n
    guides = "".join(
        f'<line x1="{_x(tk, end):.1f}" y1="0" x2="{_x(tk, end):.1f}" y2="{height - 20}" '
        f'stroke="{"#111" if k == k_sel else "#fff"}" stroke-width="{2 if k == k_sel else 1}"/>'
        for k, tk in enumerate(times)
    )
    hits = key_hit_zones(times, end, height)
    svg_rows = "".join(
        f'<g transform="translate(0,{20 * i})">{body}</g>' for i, (_, body) in enumerate(rows)
    )
    labels = "".join(
        f'<div style="height:20px;line-height:20px">{html.escape(name)}</div>' for name, _ in rows
    )
    svg = (
        f'<svg viewBox="0 0 {W:g} {height}" preserveAspectRatio="none" '
        f'style="width:100%;height:{height}px;display:block">{svg_rows}{guides}{hits}</svg>'
    )
    left, right = TRACK_INSET_PX
    attrs, ring = "", ""
    if hook is not None:
        attrs = " " + browser_hooks.timeline_attrs(*hook)
        ring = (  # the selected keyframe's handle (viser draws the k-th one k-th)
            f'<style>[id="{html.escape(hook[0])}"] .multi-slider-thumb:nth-child({k_sel + 1} of '
            ".multi-slider-thumb){box-shadow:0 0 0 2px #fff,0 0 0 4px #111}</style>"
        )
    return (
        f'<div class="gs-timeline"{attrs} style="display:flex;align-items:flex-start;'
        f'font-size:0.8em;color:#666">{ring}'
        f'<div style="width:{left}px;flex-shrink:0;padding-left:9px;box-sizing:border-box">'
        f"{labels}</div>"
        f'<div style="flex-grow:1;margin-right:{right}px">{svg}</div></div>'
    )


def key_hit_zones(times: np.ndarray, end: float, height: float) -> str:
    """SVG of one transparent clickable zone per keyframe (``data-gs-key="k"``) around its line
    at ``times`` [s] over 0…``end``, ``height`` tall, halfway to its neighbours at most."""
    xs = [_x(float(t), end) for t in times]
    zones = []
    for k, x in enumerate(xs):
        lo = max(x - HIT_HALF_WIDTH, (xs[k - 1] + x) / 2 if k else 0.0)
        hi = min(x + HIT_HALF_WIDTH, (x + xs[k + 1]) / 2 if k + 1 < len(xs) else W)
        zones.append(
            f'<rect data-gs-key="{k}" x="{lo:.1f}" y="0" width="{max(hi - lo, 1.0):.1f}" '
            f'height="{height}" fill="transparent" style="cursor:pointer"><title>keyframe {k} '
            f"at {float(times[k]):.2f} s: click to select</title></rect>"
        )
    return "".join(zones)


def sim_lane(sim, m: Motion, end: float) -> str:
    """SVG of the simulation lane over 0…``end`` [s] of the drawn motion ``m``: nothing yet,
    "stood" to T, or a fall marker ✕ at the fall time; a result of an older edit is faded."""
    if sim is None:
        return '<text x="4" y="14" font-size="12" fill="#888">not simulated</text>'
    opacity = "1" if sim.drawn is m else "0.35"
    xT = _x(m.duration, end)
    settle = f'<rect x="{xT:.1f}" y="8" width="{_x(float(sim.times[-1]), end) - xT:.1f}" '
    settle += 'height="4" fill="#ccc"><title>settle: held at the last pose</title></rect>'
    if not sim.fell:
        bar = f'<rect x="0" y="8" width="{xT:.1f}" height="4" fill="{STOOD_COLOR}"/>'
        label = f'<text x="4" y="7" font-size="10" fill="{STOOD_COLOR}">stood</text>'
        return f'<g opacity="{opacity}">{bar}{settle}{label}</g>'
    xf = _x(float(sim.fall_time), end)
    bar = f'<rect x="0" y="8" width="{xf:.1f}" height="4" fill="{STOOD_COLOR}"/>'
    cross = (
        f'<path d="M{xf - 6:.1f},4 L{xf + 6:.1f},16 M{xf + 6:.1f},4 L{xf - 6:.1f},16" '
        f'stroke="{FALL_COLOR}" stroke-width="3"><title>fell at {sim.fall_time:.2f} s'
        "</title></path>"
    )
    anchor = "end" if xf > W / 2 else "start"
    dx = -10 if xf > W / 2 else 10
    label = (
        f'<text x="{xf + dx:.1f}" y="14" font-size="12" fill="{FALL_COLOR}" '
        f'text-anchor="{anchor}">fell {sim.fall_time:.2f} s</text>'
    )
    return f'<g opacity="{opacity}">{bar}{cross}{label}</g>'


def key_marks(times: np.ndarray) -> tuple[GuiSliderMark, ...]:
    """One mark per keyframe at its time [s], labelled with its index."""
    return tuple(GuiSliderMark(value=float(t), label=str(k)) for k, t in enumerate(times))


class TimelinePanel(Panel):
    """The keyframe handles and the lanes (support, program, fall) on the drawn time axis."""

    def __init__(self, ctx: PanelContext) -> None:
        self._ctx = ctx
        self._sim = ctx.preview.channel(DOCUMENT)
        gui, m = ctx.server.gui, ctx.session.motion
        self.end = axis_end(m.duration)
        self.strip = gui.add_html("")
        self.keys = gui.add_multi_slider(
            "Keyframes",
            0.0,
            self.end,
            STEP_S,
            tuple(_rounded(m.times)),
            min_range=TAU_MIN_S,
            marks=key_marks(m.times),
            hint="click a handle to select that keyframe; drag it to retime the keyframe (its "
            "neighbouring τ change); 0 stays",
        )
        self.clicks = browser_hooks.add_key_clicks(gui)  # hidden by the page's hook
        self._hook = (browser_hooks.widget_id(self.keys), browser_hooks.widget_id(self.clicks))
        self._gestures = RetimeGestures()
        self._lock = threading.Lock()
        self._sent = tuple(_rounded(m.times))  # the handles' positions as last sent [s]
        self._shown: tuple | None = None
        self.keys.on_update(self._moved)
        self.clicks.on_update(self._clicked)

    def _clicked(self, event: viser.GuiEvent) -> None:
        """A click on a keyframe's handle or line (the page's hook): select it."""
        if event.client is not None:
            select_clicked(self._ctx.session, self.clicks.value)

    def _moved(self, event: viser.GuiEvent) -> None:
        if event.client is None:  # our own echo (refresh)
            return
        with self._lock:  # viser's thread pool: one handle update at a time
            self._apply(event)

    def _apply(self, event: viser.GuiEvent) -> None:
        s = self._ctx.session
        sent = np.asarray(self._sent, dtype=float)
        new = np.asarray(self.keys.value, dtype=float)
        if new.shape != sent.shape:
            self.keys.value = self._sent  # a stale page: put its handles back
            return
        k = int(np.argmax(np.abs(new - sent)))
        if abs(new[k] - sent[k]) < 0.5 * STEP_S:
            return
        if k == 0:
            self.keys.value = self._sent  # the start stays at 0 s: put the handle back
            return
        version = s.version
        group = self._gestures.group(s, k)
        self._ctx.run(event.client, retime, s, k, float(new[k]), group)
        if s.version == version:  # refused: the handle goes back
            self.keys.value = self._sent
        else:
            self._gestures.done(s, k)

    def refresh(self, view: View) -> None:
        """Put the handles at the keyframes' times (the axis grows or shrinks with the motion)."""
        m = view.motion
        end = next_axis_end(self.end, m.duration)
        values = self._sent = tuple(_rounded(m.times))
        if end != self.end:
            self.end = end
            self.keys.max = end
        if tuple(self.keys.value) != values:
            self.keys.value = values
        marks = key_marks(m.times)
        if self.keys._marks != marks:
            self.keys._marks = marks

    def draw(self, t: float, view: View) -> None:
        """Redraw the lanes when the motion, selection, program, simulation or playhead moved."""
        sim = self._sim.result
        m, prog = view.motion, view.document.program
        key = (  # what the lanes show (a pose edit changes none of it; the playhead is a slider)
            m.tau.tobytes(), tuple(m.support), view.selected, self.end, view.program.fresh,
            sim is not None and sim.drawn is m,
        )  # fmt: skip
        shown = self._shown
        if shown is not None and shown[0] == key and shown[1] is prog and shown[2] is sim:
            return
        self._shown = (key, prog, sim)  # the objects held: compared by identity
        self.strip.content = strip_html(view, self.end, sim, self._hook)


def _rounded(times) -> list[float]:
    return [round(float(t), 2) for t in times]
