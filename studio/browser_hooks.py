"""The studio's small client-side hook (viser offers no keyboard or gesture events of its own).

viser's hotkeys ignore keys typed in a text or number box, so Ctrl+Z there undid the box's text
(which the box then sent as a *new* edit: the edit that an Undo button press later put back). The
hook, installed once per page through an HTML element of the GUI:

- catches Ctrl/Cmd+Z, Ctrl/Cmd+Shift+Z and Ctrl/Cmd+Y wherever the focus is, stops the browser's
  own text undo and re-sends the key to the page, where the studio's Undo/Redo commands fire;
- ends the gesture (a slider move: releasing the mouse; a typed value: Enter or leaving the
  box) by sending the hidden *End gesture* command shortly after, so the next edit is its own step;
- hides viser's own "File uploaded successfully." toast: whether a file is taken is the studio's
  to say (a refused file shows only the red notice, an opened one a green "Opened").
"""

from __future__ import annotations

import base64
from collections.abc import Callable

import viser

END_GESTURE_KEY = ("G", "cmd/ctrl+alt+shift")  # never typed by hand; only the hook sends it
END_GESTURE_DELAY_MS = 250  # the gesture's last value reaches the server first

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
  window.addEventListener("pointerup", (e) => { if (!typing(e.target)) endGesture(); }, true);
  window.addEventListener("focusout", (e) => { if (typing(e.target)) endGesture(); }, true);
  const hideUploadToast = () => {
    for (const el of document.querySelectorAll(".mantine-Notification-root")) {
      if (el.textContent.includes("File uploaded successfully.")) el.style.display = "none";
    }
  };
  new MutationObserver(hideUploadToast).observe(document.body,
    {childList: true, subtree: true, characterData: true});
}
""".replace("DELAY", str(END_GESTURE_DELAY_MS))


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
