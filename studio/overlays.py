"""Scene overlays: CoM and its floor projection, the support polygon, the feet's reference paths."""

from __future__ import annotations

import time

import numpy as np
import viser

from engine.kinematics import com_world, kinematic_reference
from engine.motion import Motion
from engine.robot import Robot
from studio.scene import set_node_pose

FEET = ("left_foot", "right_foot")
COM_COLOR = (230, 60, 40)
POLYGON_COLOR = (40, 170, 80)
PATH_COLORS = {"left_foot": (40, 110, 230), "right_foot": (230, 150, 30)}
PATH_RATE_HZ = 25.0
_NEXT_CORNER = np.array([1, 2, 3, 0])  # each sole corner's successor (_sole_corners: 4)
PATH_PERIOD_S = 0.25  # s: during a drag the feet paths refresh at most this often
_NO_LINE = np.zeros((1, 2, 3), dtype=np.float32)
OVERLAY_ROOT = "/overlays"  # every overlay (analysis, ghost, enhanced) is a node under it


class Overlays:
    """The analysis drawings over the robot; ``show`` redraws them for one posed keyframe."""

    def __init__(self, server: viser.ViserServer, robot: Robot) -> None:
        self._robot = robot
        scene = server.scene
        self.root = scene.add_frame(OVERLAY_ROOT, show_axes=False)  # hides every overlay at once
        self._com = scene.add_icosphere(f"{OVERLAY_ROOT}/com", radius=0.008, color=COM_COLOR)
        self._com_floor = scene.add_icosphere(
            f"{OVERLAY_ROOT}/com_floor", radius=0.005, color=COM_COLOR, opacity=0.6
        )
        self._com_line = scene.add_line_segments(
            f"{OVERLAY_ROOT}/com_drop", _NO_LINE, COM_COLOR, thickness=0.001
        )
        self._polygon = scene.add_line_segments(
            f"{OVERLAY_ROOT}/support_polygon", _NO_LINE, POLYGON_COLOR, thickness=0.002
        )
        self._paths = {
            foot: scene.add_line_segments(
                f"{OVERLAY_ROOT}/path_{foot}", _NO_LINE, c, thickness=0.0015
            )
            for foot, c in PATH_COLORS.items()
        }
        self._paths_version = -1
        self._paths_time = 0.0
        self._soles = _sole_corners(robot)
        self._polygon_points: np.ndarray | None = None  # as last sent (n, 2, 3) [m]

    def show(self, Ts_world_segment: np.ndarray, support: str) -> None:
        """Draw CoM, projection and the support polygon for one pose (J+1, 4, 4) [m]."""
        c = com_world(self._robot, Ts_world_segment)
        floor = np.array([c[0], c[1], 0.0])
        set_node_pose(self._com, "position", c)  # a drag streams these: viser's fast path
        set_node_pose(self._com_floor, "position", floor)
        self._com_line.points = np.array([[c, floor]], dtype=np.float32)
        corners = self._soles.get(support)
        if corners is None:
            points = _NO_LINE
        else:
            T = Ts_world_segment[self._robot.segment_index(support)]
            p = corners @ T[:3, :3].T + T[:3, 3]
            points = np.stack([p, p[_NEXT_CORNER]], axis=1).astype(np.float32)
        if self._polygon_points is None or not np.array_equal(points, self._polygon_points):
            self._polygon.points = self._polygon_points = points  # the held support: unchanged

    def show_paths(self, motion: Motion, version: int) -> None:
        """Draw the feet's reference paths of ``motion`` (recomputed when ``version`` changes)."""
        if not self.paths_stale(version) or time.monotonic() - self._paths_time < PATH_PERIOD_S:
            return
        self._paths_version, self._paths_time = version, time.monotonic()
        n = max(int(motion.duration * PATH_RATE_HZ), 2) + 1
        Ts = kinematic_reference(
            self._robot, motion, np.linspace(0.0, motion.duration, n)
        ).Ts_world_segment
        for foot, handle in self._paths.items():
            if foot not in self._soles:
                continue
            i = self._robot.segment_index(foot)
            centre = self._soles[foot].mean(axis=0)
            p = np.einsum("nij,j->ni", Ts[:, i, :3, :3], centre) + Ts[:, i, :3, 3]
            handle.points = np.stack([p[:-1], p[1:]], axis=1).astype(np.float32)

    def paths_stale(self, version: int) -> bool:
        """Whether the drawn paths are of an older version than ``version``."""
        return version != self._paths_version


def _sole_corners(robot: Robot) -> dict[str, np.ndarray]:
    """The four sole corners (4, 3) [m] in each foot's frame, from the foot's collision box."""
    return {
        seg.name: np.array(seg.own_box.bottom_corners())
        for seg in robot.description.segments
        if seg.name in FEET
    }


def legend_html(entries: tuple[tuple[str, tuple[int, int, int], str], ...]) -> str:
    """A colour legend: one swatch and name per (name, colour, what it is) entry."""
    rows = "".join(
        f'<div style="display:flex;gap:6px;align-items:center;font-size:0.8em">'
        f'<span style="display:inline-block;width:12px;height:12px;border-radius:2px;'
        f'background:rgb{tuple(color)}"></span><b>{name}</b>&nbsp;{what}</div>'
        for name, color, what in entries
    )
    return f'<div class="gaitstudio-legend">{rows}</div>'
