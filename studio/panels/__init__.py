"""GUI panels: each follows the protocol of base.py (built from one PanelContext, its callbacks
only send commands to the Session); studio/sidebar.py registers and drives them."""

from __future__ import annotations

from studio.panels.base import Panel, PanelContext, notify

__all__ = ["Panel", "PanelContext", "notify"]
