"""The studio's small client-side hook (viser offers no keyboard or gesture events of its own).

viser's hotkeys ignore keys typed in a text or number box, so Ctrl+Z there undid the box's text
(which the box then sent as a *new* edit: the edit that an Undo button press later put back). The
hook, installed once per page through an HTML element of the GUI:

- catches Ctrl/Cmd+Z, Ctrl/Cmd+Shift+Z and Ctrl/Cmd+Y wherever the focus is, stops the browser's
  own text undo and re-sends the key to the page, where the studio's Undo/Redo commands fire;
- ends the gesture (a slider move: releasing the mouse; a typed value: Enter or leaving the
  box) by sending the hidden *End gesture* command shortly after, so the next edit is its own step;
- hides viser's own "File uploaded successfully." toast: whether a file is taken is the studio's
  to say (a refused file shows only the red notice, an opened one a green "Opened");
- reports a click on a keyframe (viser's multi-slider sends nothing for a handle pressed and
  released without moving): a press and release within CLICK_PX on the k-th handle of the
  timeline's *Keyframes* slider, or on an element of the timeline strip marked
  ``data-gs-key="k"``, writes "k n" (n a per-page counter, so a repeated click is a new value)
  into the timeline's hidden text box, whose update viser sends like any other; the server
  parses and checks it (studio/timeline_edit.py ``select_clicked``: a bad value is ignored). The
  strip's root element names the two widgets (:func:`timeline_attrs`); the hook hides the box's
  row. A press that moves farther is a drag: the multi-slider's own retime (which selects the
  dragged keyframe too), not a click.
"""

from __future__ import annotations

import base64
import html
from collections.abc import Callable

import viser

END_GESTURE_KEY = ("G", "cmd/ctrl+alt+shift")  # never typed by hand; only the hook sends it
END_GESTURE_DELAY_MS = 250  # the gesture's last value reaches the server first
CLICK_PX = 4  # [CSS px] a press released farther from where it began is a drag, not a click
KEY_CLICK_LABEL = "Clicked keyframe"  # the hidden text box the hook writes "k n" into

_SCRIPT = r"""
if (!window.__gaitstudioHooks) {
  window.__gaitstudioHooks = true;
  const typing = (t) => t instanceof HTMLElement &&
    (t.tagName === "INPUT" || t.tagName === "TEXTAREA" || t.isContentEditable);
  const send = (key, ctrl, shift, alt) => document.documentElement.dispatchEvent(
    new KeyboardEvent("keydown", {key: key, code: "Key" + key.toUpperCase(), ctrlKey: ctrl,
      shiftKey: shift, altKey: alt, bubbles: true}));
  let pending = null;
  const endGesture = () => {
    clearTimeout(pending);
    pending = setTimeout(() => send("g", true, true, true), DELAY);
  };
  window.addEventListener("keydown", (e) => {
    const k = (e.key || "").toLowerCase();
    if ((e.ctrlKey || e.metaKey) && !e.altKey && (k === "z" || k === "y") && typing(e.target)) {
      e.preventDefault();
      e.stopPropagation();
      send(k, true, e.shiftKey, false);
    } else if (k === "enter" && typing(e.target)) {
      endGesture();
    } else if (typing(e.target)) {
      clearTimeout(pending);  // still typing: the same gesture
    }
  }, true);
  // a click on a keyframe: the timeline's hidden box gets "k n" (see the module's docstring)
  const timeline = () => document.querySelector(".gs-timeline[data-gs-keys][data-gs-click]");
  const clickBox = () => {  // [its row, its input] or null
    const t = timeline();
    let row = t && document.querySelector(`label[for="${CSS.escape(t.dataset.gsClick)}"]`);
    while (row && !row.querySelector("input")) row = row.parentElement;
    return row && row.parentElement ? [row.parentElement, row.querySelector("input")] : null;
  };
  const keyAt = (target) => {  // the keyframe index an element stands for, or -1
    if (!(target instanceof Element)) return -1;
    const mark = target.closest("[data-gs-key]");
    if (mark) return /^\d{1,6}$/.test(mark.dataset.gsKey) ? Number(mark.dataset.gsKey) : -1;
    const thumb = target.closest(".multi-slider-thumb"), t = timeline();
    const slider = thumb && t && thumb.closest(".multi-slider");
    if (!slider || slider.id !== t.dataset.gsKeys) return -1;
    return Array.from(slider.querySelectorAll(".multi-slider-thumb")).indexOf(thumb);
  };
  let press = null, clicks = Math.floor(Math.random() * 1e9);
  const sendKey = (k) => {
    const box = clickBox();
    if (!box) return;
    const setValue = Object.getOwnPropertyDescriptor(HTMLInputElement.prototype, "value").set;
    setValue.call(box[1], `${k} ${++clicks}`);  // past React's own value, as typing would
    box[1].dispatchEvent(new Event("input", {bubbles: true}));
  };
  window.addEventListener("pointerdown", (e) => {
    const k = keyAt(e.target);
    press = k >= 0 ? {k: k, x: e.clientX, y: e.clientY} : null;
  }, true);
  window.addEventListener("pointerup", (e) => {
    if (press && Math.hypot(e.clientX - press.x, e.clientY - press.y) <= CLICK_PX) {
      sendKey(press.k);
    }
    press = null;
    if (!typing(e.target)) endGesture();
  }, true);
  window.addEventListener("focusout", (e) => { if (typing(e.target)) endGesture(); }, true);
  const hideUploadToast = () => {
    for (const el of document.querySelectorAll(".mantine-Notification-root")) {
      if (el.textContent.includes("File uploaded successfully.")) el.style.display = "none";
    }
  };
  const hideClickBox = () => {
    const box = clickBox();
    if (box && box[0].style.display !== "none") box[0].style.display = "none";
  };
  hideClickBox();
  new MutationObserver(() => { hideUploadToast(); hideClickBox(); }).observe(document.body,
    {childList: true, subtree: true, characterData: true});
}
""".replace("DELAY", str(END_GESTURE_DELAY_MS)).replace("CLICK_PX", str(CLICK_PX))


def hook_html() -> str:
    """The HTML element whose load error runs the hook (viser sets HTML as innerHTML, where a
    <script> would not run)."""
    code = base64.b64encode(_SCRIPT.encode()).decode()
    return f'<img src="data:," alt="" style="display:none" onerror="eval(atob(\'{code}\'))">'


def install(server: viser.ViserServer, end_gesture: Callable[[], None]) -> viser.GuiHtmlHandle:
    """Add the hook to every page of ``server``; its *End gesture* command calls
    ``end_gesture()``."""
    key, modifier = END_GESTURE_KEY
    command = server.gui.add_command("End gesture", hotkey=key, modifier=modifier)
    command.on_trigger(lambda _: end_gesture())
    return server.gui.add_html(hook_html(), order=1e6)


def add_key_clicks(gui: viser.GuiApi) -> viser.GuiTextHandle:
    """The hidden text box (in ``gui``'s current container) into which the hook writes a clicked
    keyframe as "k n"; its ``on_update`` receives every click (the hook hides its row)."""
    return gui.add_text(KEY_CLICK_LABEL, "")


def timeline_attrs(keys_id: str, clicks_id: str) -> str:
    """The attributes of the timeline strip's root element that tell the hook which
    multi-slider's handles are keyframes (``keys_id``) and which text box takes a click."""
    return f'data-gs-keys="{html.escape(keys_id)}" data-gs-click="{html.escape(clicks_id)}"'


def widget_id(handle) -> str:
    """A widget's id in the page (viser 1.1.1: the ``id`` of a slider, the ``for`` of a label)."""
    return str(handle._impl.uuid)
