"""IK gizmos on both feet, both hands and the torso: a drag sends pose_segment to the Session.

The gizmos are sized to the robot (``GIZMO_SCALE`` of its height) and only the selected limb's
is shown (or all of them, spread apart by their size), so they do not stack on a small robot.
"""

from __future__ import annotations

import logging
from collections.abc import Callable

import numpy as np
import viser

from engine.errors import StudioError
from studio.camera import robot_height
from studio.panels import notify
from studio.scene import PoseSender
from studio.session import POSE_TARGETS, Session, View

log = logging.getLogger(__name__)
GIZMO_SCALE = 0.18  # of the robot's height: 0.05 m on a 27 cm KHR-1
ALL = "all"


class Gizmos:
    """One transform control per posable segment, kept on the selected keyframe's pose."""

    def __init__(
        self, server: viser.ViserServer, session: Session, on_release: Callable[[], None]
    ) -> None:
        self._server = server
        self._session = session
        self._on_release = on_release
        self._dragging: str | None = None
        self.scale = GIZMO_SCALE * robot_height(session.robot)  # [m]
        self._gesture = 0
        self.handles: dict[str, viser.TransformControlsHandle] = {}
        names = session.robot.segment_names  # an imported robot may lack some (forearms)
        self._targets = [n for n in POSE_TARGETS if n in names]
        for name in self._targets:
            h = server.scene.add_transform_controls(
                f"/gizmo/{name}", scale=self.scale, depth_test=False, opacity=0.8
            )
            h.on_update(self._callback(name))
            self.handles[name] = h
        self._segments = [session.robot.segment_index(n) for n in self._targets]
        self._poses = PoseSender(list(self.handles.values()))
        self._Ts: np.ndarray | None = None  # the gizmos' segment poses (n, 4, 4) [m], last shown

    @property
    def dragging(self) -> str | None:
        """The segment whose gizmo is being dragged, if any."""
        return self._dragging

    def set_visible(self, visible: bool, target: str = ALL) -> None:
        """Show the ``target`` limb's gizmo (``ALL``: every one) or none (``visible`` False: while
        the playhead, not a keyframe, is drawn)."""
        appeared = False
        for name, h in self.handles.items():
            shown = visible and target in (ALL, name)
            if h.visible != shown:
                h.visible = shown
                appeared |= shown
        if appeared and self._Ts is not None:  # a hidden gizmo was not kept on its segment
            self._send(self._Ts)

    def show(self, view: View) -> None:
        """Put every shown gizmo (except the one being dragged) on its segment in the selected
        key; a hidden one is put there when it is shown."""
        self._Ts = view.Ts_world_key[view.selected][self._segments]
        self._send(self._Ts)

    def _send(self, Ts: np.ndarray) -> None:
        skip = [i for i, n in enumerate(self._targets) if n == self._dragging]
        skip += [i for i, h in enumerate(self.handles.values()) if not h.visible]
        self._poses.send(Ts, skip)

    def _callback(self, name: str):
        async def callback(event: viser.TransformControlsEvent) -> None:
            if event.client is None:
                return
            if event.phase == "start":
                self._dragging, self._gesture = name, self._gesture + 1
                return
            T = np.eye(4)
            T[:3, :3] = viser.transforms.SO3(np.asarray(event.target.wxyz)).as_matrix()
            T[:3, 3] = event.target.position
            try:
                group = ("drag", name, self._gesture)  # one drag: one undo step, however long
                self._session.pose_segment(name, T, group=group, held=True)
            except StudioError as e:
                notify(self._server, event.client, "IK", str(e), color="red")
            if event.phase == "end":
                self._dragging = None
                self._session.end_gesture()
                notice = self._session.view().ik_notice  # e.g. stopped for CoM over support
                if notice:
                    notify(self._server, event.client, "IK stopped short", notice, color="yellow")
                self._on_release()

        return callback
