"""The view: camera presets (front, side, top, follow), a camera that survives a reload and a
restart, the master switch of the overlays and their legend.

viser's camera is per client (browser tab). The last camera any tab moved to is kept (in memory
and, debounced, in ``<data dir>/studio/camera.json``); a tab that connects (a reload) is put
there. *Follow* keeps a tab's camera at its offset from the robot's trunk while the robot moves.
"""

from __future__ import annotations

import json
import logging
import threading
import time
from pathlib import Path

import numpy as np
import viser

from engine.errors import StudioError
from engine.fileio import write_atomic
from engine.robot import Robot
from studio.overlays import COM_COLOR, PATH_COLORS, POLYGON_COLOR, legend_html
from studio.panels.compare import ENHANCED_COLOR, ENHANCED_SIM_COLOR
from studio.panels.dynamics import GHOST_COLOR
from studio.scene import FORWARD_COLOR, ROBOT_COLOR, SUPPORT_COLOR

log = logging.getLogger(__name__)

PRESETS = ("Front", "Side", "Top", "Follow")
SAVE_DELAY_S = 0.5  # s: the camera file is written this long after the camera rests
RESTORE_S = 5.0  # s: a new tab's own first camera reports are not taken as a move meanwhile
_UP = (0.0, 0.0, 1.0)


def robot_height(robot: Robot) -> float:
    """The robot's height [m] in its home pose (lowest to highest segment origin, ≥ 0.1 m)."""
    Ts = robot.segment_poses(np.asarray(robot.joints.home))
    z = Ts[:, 2, 3]
    return float(max(z.max() - z.min(), 0.1))


def preset_pose(name: str, centre: np.ndarray, height_m: float) -> tuple[np.ndarray, np.ndarray]:
    """(camera position, look-at point) [m] of preset ``name`` for a robot of ``height_m`` whose
    trunk is at ``centre`` (3,); the robot faces +x (front: the camera on +x looking back)."""
    d = 2.6 * height_m
    look = np.array([centre[0], centre[1], 0.45 * height_m])
    offsets = {
        "Front": (d, 0.0, 0.15 * d),
        "Side": (0.0, -d, 0.15 * d),
        "Top": (0.02 * d, 0.0, 1.2 * d),  # a hair off vertical: the orbit keeps +x up on screen
        "Follow": (0.7 * d, -0.8 * d, 0.45 * d),
    }
    if name not in offsets:
        raise StudioError(f"unknown camera preset {name!r}; presets: {list(offsets)}")
    return look + np.array(offsets[name]), look


class CameraControl:
    """The *View* folder's camera presets and the camera kept across reloads."""

    def __init__(self, server: viser.ViserServer, robot: Robot, path: Path | None) -> None:
        self._server, self._path = server, path
        self.height = robot_height(robot)
        self._lock = threading.Lock()
        self.saved: dict | None = _load(path)
        self._following: dict[int, np.ndarray] = {}  # client id → trunk position followed
        self._restoring: dict[int, float] = {}
        self._timer: threading.Timer | None = None
        self._trunk = np.zeros(3)
        self.buttons = server.gui.add_button_group("Camera", list(PRESETS))
        self.buttons.on_click(lambda e: e.client and self.apply(e.client, self.buttons.value))
        server.on_client_connect(self._connect)

    def apply(self, client: viser.ClientHandle, name: str) -> None:
        """Put ``client``'s camera on preset ``name`` (Follow: and keep it following)."""
        position, look = preset_pose(name, self._trunk, self.height)
        if name == "Follow":
            self._following[client.client_id] = self._trunk.copy()
        else:
            self._following.pop(client.client_id, None)
        _set(client, position, look, _UP)

    def follow(self, trunk: np.ndarray) -> None:
        """The robot's trunk is drawn at ``trunk`` (3,) [m]: move the following cameras with it."""
        self._trunk = np.asarray(trunk, dtype=float).copy()
        clients = self._server.get_clients()
        for cid, last in list(self._following.items()):
            client = clients.get(cid)
            if client is None:
                self._following.pop(cid, None)
                continue
            shift = self._trunk - last
            if np.abs(shift).max() < 1e-4:
                continue
            self._following[cid] = self._trunk.copy()
            cam = client.camera
            _set(client, cam.position + shift, cam.look_at + shift, None)

    def _connect(self, client: viser.ClientHandle) -> None:
        if self.saved is not None:
            self._restoring[client.client_id] = 0.0  # at the tab's first camera report
        client.camera.on_update(lambda cam: self._moved(client, cam))

    def _moved(self, client: viser.ClientHandle, cam: viser.CameraHandle) -> None:
        state = {
            "position": [float(v) for v in cam.position],
            "look_at": [float(v) for v in cam.look_at],
            "up": [float(v) for v in cam.up_direction],
        }
        started = self._restoring.get(client.client_id)
        if started == 0.0 and self.saved is not None:  # the tab's own default camera: restore
            self._restoring[client.client_id] = time.monotonic()
            s = self.saved
            _set(client, np.array(s["position"]), np.array(s["look_at"]), tuple(s["up"]))
            return
        if started is not None:
            at_saved = self.saved is not None and np.allclose(
                state["position"], self.saved["position"], atol=1e-3
            )
            if not at_saved and time.monotonic() - started < RESTORE_S:
                return  # still the tab's default camera, before the restored one arrived
            self._restoring.pop(client.client_id, None)
        with self._lock:
            self.saved = state
            if self._timer is not None:
                self._timer.cancel()
            self._timer = threading.Timer(SAVE_DELAY_S, self._write)
            self._timer.daemon = True
            self._timer.start()

    def _write(self) -> None:
        with self._lock:
            state = self.saved
        if self._path is None or state is None:
            return
        try:
            self._path.parent.mkdir(parents=True, exist_ok=True)
            write_atomic(self._path, json.dumps(state).encode(), StudioError)
        except (OSError, StudioError) as e:
            log.warning("camera not saved: %s", e)


def _set(client: viser.ClientHandle, position, look_at, up) -> None:
    with client.atomic():
        client.camera.position = tuple(float(v) for v in position)
        client.camera.look_at = tuple(float(v) for v in look_at)
        if up is not None:
            client.camera.up_direction = up


def _load(path: Path | None) -> dict | None:
    """The saved camera, or None (no file, or one that is not a camera: logged)."""
    if path is None or not path.exists():
        return None
    try:
        state = json.loads(path.read_text())
        for key in ("position", "look_at", "up"):
            if len(state[key]) != 3 or not np.all(np.isfinite(state[key])):
                raise ValueError(f"{key}: not 3 finite numbers")
        return state
    except (OSError, ValueError, KeyError, TypeError) as e:
        log.warning("%s: ignored (%s)", path, e)
        return None


class ViewControls:
    """The *View* folder: camera presets, the one switch of every overlay, the colour legend."""

    def __init__(self, server: viser.ViserServer, robot: Robot, data_dir: Path | None,
                 legend: str, wake) -> None:  # fmt: skip
        path = None if data_dir is None else Path(data_dir) / "studio" / "camera.json"
        with server.gui.add_folder("View"):
            self.camera = CameraControl(server, robot, path)
            self.show_overlays = server.gui.add_checkbox(
                "Show overlays", True, hint="every overlay below at once (ghost, enhanced, CoM…)"
            )
            self.legend = server.gui.add_html(legend)
        self.show_overlays.on_update(lambda _: wake())

    @property
    def overlays_shown(self) -> bool:
        """Whether the overlays are switched on."""
        return bool(self.show_overlays.value)


def studio_legend() -> str:
    """The studio's legend: the robot, its support foot and every overlay, with their colours."""
    return legend_html(
        (
            ("robot", ROBOT_COLOR, "the document (kinematic reference)"),
            ("support", SUPPORT_COLOR, "the supporting foot"),
            ("forward", FORWARD_COLOR, "the way the robot faces"),
            ("ghost", GHOST_COLOR, "simulated in MuJoCo"),
            ("enhanced", ENHANCED_COLOR, "the shown job's motion"),
            ("enhanced, sim.", ENHANCED_SIM_COLOR, "the shown job's motion simulated"),
            ("CoM", COM_COLOR, "centre of mass and its floor point"),
            ("support polygon", POLYGON_COLOR, "the support sole"),
            ("left / right path", PATH_COLORS["left_foot"], "feet paths (simulated: darker)"),
        )
    )
