"""IK gizmos on both feet, both hands and the torso: a drag sends pose_segment to the Session."""

from __future__ import annotations

import logging
from collections.abc import Callable

import numpy as np
import viser

from engine.errors import StudioError
from studio.panels import notify
from studio.scene import PoseSender
from studio.session import POSE_TARGETS, Session, View

log = logging.getLogger(__name__)
GIZMO_SCALE = 0.06


class Gizmos:
    """One transform control per posable segment, kept on the selected keyframe's pose."""

    def __init__(
        self, server: viser.ViserServer, session: Session, on_release: Callable[[], None]
    ) -> None:
        self._server = server
        self._session = session
        self._on_release = on_release
        self._dragging: str | None = None
        self.scale = GIZMO_SCALE
        self._gesture = 0
        self.handles: dict[str, viser.TransformControlsHandle] = {}
        names = session.robot.segment_names  # an imported robot may lack some (forearms)
        self._targets = [n for n in POSE_TARGETS if n in names]
        for name in self._targets:
            h = server.scene.add_transform_controls(
                f"/gizmo/{name}", scale=GIZMO_SCALE, depth_test=False, opacity=0.8
            )
            h.on_update(self._callback(name))
            self.handles[name] = h
        self._segments = [session.robot.segment_index(n) for n in self._targets]
        self._poses = PoseSender(list(self.handles.values()))

    @property
    def dragging(self) -> str | None:
        """The segment whose gizmo is being dragged, if any."""
        return self._dragging

    def set_visible(self, visible: bool) -> None:
        """Show or hide every gizmo (hidden while the playhead, not a keyframe, is drawn)."""
        for h in self.handles.values():
            if h.visible != visible:
                h.visible = visible

    def show(self, view: View) -> None:
        """Put every gizmo (except the one being dragged) on its segment in the selected key."""
        Ts = view.Ts_world_key[view.selected][self._segments]
        skip = self._targets.index(self._dragging) if self._dragging in self._targets else None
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
                self._session.pose_segment(name, T, group=("drag", name, self._gesture))
            except StudioError as e:
                notify(self._server, event.client, "IK", str(e), color="red")
            if event.phase == "end":
                self._dragging = None
                self._session.end_gesture()
                self._on_release()

        return callback
