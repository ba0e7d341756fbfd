"""The studio: one Session, its services (the one dynamics preview, the job store view), the
sidebar of panels, the scene, and the one redraw loop (inside atomic()). One process may run
several studios, one per workspace (studio/workspaces.py), each on its own viser server."""

from __future__ import annotations

import html
import json
import logging
import threading
import time
from pathlib import Path

import numpy as np
import viser

from engine.gaits.step import forward_step
from engine.kinematics import key_support, kinematic_reference
from engine.library import Library
from engine.motion import Motion, phase_of
from engine.paths import data_dir as resolve_data_dir
from engine.program import MotionDocument
from engine.robot import Robot, load_robot
from studio import browser_hooks, documents, guards, security
from studio.camera import ViewControls, studio_legend
from studio.gizmos import Gizmos
from studio.jobs_view import JobsView
from studio.overlays import PATH_PERIOD_S, Overlays
from studio.panels import PanelContext
from studio.panels.compare import ComparePanel
from studio.panels.dynamics import DynamicsPanel
from studio.panels.ik import IKPanel
from studio.panels.library import LibraryPanel
from studio.panels.playback import PlaybackPanel
from studio.preview_service import PreviewService
from studio.scene import SUPPORT_COLOR, RobotView, check_lighting, configure_lighting
from studio.session import Session
from studio.sidebar import Sidebar
from studio.workspaces import Workspaces, workspace_autosave_file

log = logging.getLogger(__name__)

APP_NAME = "gaitstudio"
PLAYBACK_FPS = 30.0
TRACK_RATE_HZ = 60.0  # playback samples the kinematic reference at this rate
PANEL_PERIOD_S = 0.1  # s: while edits stream in (a drag), the panels refresh at most this often


class Studio:
    """A running studio: ``server`` (viser), ``session`` (the shared document), the services the
    panels share (``preview``: one background simulation thread; ``jobs``: the job store view)
    and the ``sidebar`` of panels."""

    def __init__(
        self,
        server: viser.ViserServer,
        robot: Robot,
        session: Session,
        data_dir=None,
        board_port: str | None = None,
        workspaces: Workspaces | None = None,
        lighting: str = "environment",
    ) -> None:
        self.server, self.robot, self.session = server, robot, session
        configure_lighting(server, lighting)
        self.workspaces = workspaces  # the process's studios (None: this one alone)
        self.autosave_path: Path | None = None  # where its session autosaves (start_studio)
        self._dirty = threading.Event()
        self._drawn = threading.Condition()
        self._drawn_version = -1  # the session version the scene shows
        self._panels_version = -1  # … and the one the panels show (throttled while edits stream)
        self._panels_time = -np.inf  # time.monotonic() of the panels' last refresh [s]
        self.frames_drawn = 0
        self._track: tuple[int, np.ndarray] | None = None  # (version, (N, J+1, 4, 4) [m])
        self._stop = False
        self.url = f"http://127.0.0.1:{server.get_port()}/"  # start_studio sets it, token included
        server.scene.add_grid("/floor", width=1.0, height=1.0, cell_size=0.05)
        self.robot_view = RobotView(server, robot, forward_arrow=True)
        self.overlays = Overlays(server, robot)
        self._gizmos_stale = False
        self.gizmos = Gizmos(server, session, self._gizmo_released)
        server.initial_camera.position = (0.45, -0.55, 0.35)
        server.initial_camera.look_at = (0.0, 0.0, 0.08)  # the robot above the timeline
        self.preview = PreviewService(robot, self.request_redraw)
        self.jobs = JobsView(data_dir)
        self.jobs.robot = robot  # jobs carry the studio's model (overlay, --set values)
        self._title_shown: str | None = None
        self._title = server.gui.add_html("")  # sets the browser tab's title (see page_title)
        ctx = PanelContext(
            server, session, robot, self.request_redraw, self.preview, self.jobs, data_dir,
            board_port, workspaces,
        )  # fmt: skip
        self.sidebar = Sidebar(ctx)
        browser_hooks.install(
            server, lambda: session.end_gesture(held=False)
        )  # Ctrl+Z anywhere, gesture ends
        self.view = ViewControls(
            server, robot, resolve_data_dir(data_dir), studio_legend(), self.request_redraw
        )
        self._epoch = session.epoch
        self.ik, self.playback = self.sidebar[IKPanel], self.sidebar[PlaybackPanel]
        self.library_commands = self.sidebar[LibraryPanel].commands
        session.subscribe(self.request_redraw)
        self.draw()
        self._thread = threading.Thread(target=self._loop, name="studio-redraw", daemon=True)
        self._thread.start()

    def request_redraw(self) -> None:
        """Mark the scene and GUI stale; the redraw loop draws the latest state soon."""
        self._dirty.set()

    def _gizmo_released(self) -> None:
        """A drag ended: put its gizmo back on the achieved pose even if nothing changed."""
        self._gizmos_stale = True
        self._dirty.set()

    def wait_drawn(
        self, version: int | None = None, timeout_s: float = 5.0, panels: bool = True
    ) -> bool:
        """Block until the session's ``version`` (default: the current one) has been drawn: the
        scene, and the panels too unless ``panels`` is False (they follow within PANEL_PERIOD_S
        while edits stream in)."""
        version = self.session.version if version is None else version

        def drawn() -> bool:
            return self._drawn_version >= version and (
                not panels or self._panels_version >= version
            )

        with self._drawn:
            return self._drawn.wait_for(drawn, timeout_s)

    def _panels_wait_s(self, version: int) -> float | None:
        """Seconds until the panels may show ``version`` (0: now); None when they show it."""
        if self._panels_version == version:
            return None
        return max(self._panels_time + PANEL_PERIOD_S - time.monotonic(), 0.0)

    def draw(self) -> None:
        """The one redraw path: GUI and scene from one consistent view, grouped atomically."""
        v = self.session.view()
        with self.server.atomic():
            if v.epoch != self._epoch:  # New, Open, Accept: the old overlays go
                self._epoch = v.epoch
                self.sidebar[DynamicsPanel].clear()
                self.sidebar[ComparePanel].clear()
            self.overlays.root.visible = self.view.overlays_shown
            if v.version != self._drawn_version or self._gizmos_stale:
                self._gizmos_stale = False
                self.gizmos.show(v)
            refreshed = self._panels_wait_s(v.version) == 0.0
            if refreshed:  # the first edit after a rest at once, then at most every period
                self.sidebar.refresh(v)
                self._show_title(page_title(v.motion.name))
                self._panels_time = time.monotonic()
            self.overlays.show_paths(v.motion, v.version)  # throttled while a drag streams edits
            t = self.playback.time_s()
            if t is None:
                Ts, support = v.Ts_world_key[v.selected], key_support(v.motion, v.selected)
            else:
                Ts, support = self._pose_at(v, t)
                self.playback.show_time(t)
            self.gizmos.set_visible(self.ik.gizmos_shown and t is None, self.ik.gizmo_target)
            self.sidebar.draw(v.motion.times[v.selected] if t is None else t, v)
            self.robot_view.show(Ts)
            self.view.camera.follow(Ts[0, :3, 3])
            self.robot_view.highlight((support,), SUPPORT_COLOR)
            self.overlays.show(Ts, support)
        self.server.flush()
        with self._drawn:
            self.frames_drawn += 1
            self._drawn_version = v.version
            self._panels_version = v.version if refreshed else self._panels_version
            self._drawn.notify_all()

    def _show_title(self, title: str) -> None:
        """Name the page ``title``: the main panel's title bar and the browser tab's title."""
        if title == self._title_shown:
            return
        self._title_shown = title
        self.server.gui.set_panel_label(title)
        self._title.content = title_html(title)

    def _pose_at(self, v, t: float) -> tuple[np.ndarray, str]:
        """The reference pose (J+1, 4, 4) [m] nearest time t [s] (sampled once per version)."""
        if self._track is None or self._track[0] != v.version:
            grid = np.arange(0.0, v.motion.duration + 0.5 / TRACK_RATE_HZ, 1.0 / TRACK_RATE_HZ)
            self._track = (
                v.version,
                kinematic_reference(self.robot, v.motion, grid).Ts_world_segment,
            )
        track = self._track[1]
        i = int(np.clip(round(t * TRACK_RATE_HZ), 0, len(track) - 1))
        return track[i], v.motion.support[int(phase_of(v.motion, np.array([t]))[0])]

    def stop(self) -> None:
        """Stop the redraw loop, the panels, the services and the server (the main studio: every
        other workspace first)."""
        if self.workspaces is not None and self.workspaces.main is self:
            self.workspaces.stop_all()
        self._stop = True
        self._dirty.set()
        self.sidebar.stop()
        self.preview.stop()
        self.jobs.close()
        self.server.stop()

    def _loop(self) -> None:
        next_frame = time.monotonic()
        while not self._stop:
            if self.playback.playing:
                next_frame = max(next_frame + 1.0 / PLAYBACK_FPS, time.monotonic() - 0.1)
                timeout = max(next_frame - time.monotonic(), 0.0)
            elif (wait := self._panels_wait_s(self._drawn_version)) is not None:
                timeout = wait  # the panels follow the last edit of a stream
            elif self.overlays.paths_stale(self._drawn_version) or self.sidebar.stale():
                timeout = PATH_PERIOD_S  # draw the throttled paths and report once a drag rests
            else:
                timeout = None
            self._dirty.wait(timeout)
            self._dirty.clear()
            if self._stop:
                return
            try:
                self.draw()
            except Exception:  # keep the studio alive; the traceback goes to the log
                log.exception("redraw failed")


def page_title(motion_name: str) -> str:
    """The page's title: "gaitstudio — <motion name>" ("untitled" without a name)."""
    return f"{APP_NAME} — {motion_name or 'untitled'}"


def title_html(title: str) -> str:
    """HTML that sets the browser tab's title to ``title`` once rendered (viser's page keeps its
    own <title>; a 1-pixel image's load handler renames the document, the name escaped as a JS
    string inside an HTML attribute)."""
    script = html.escape(f"document.title={json.dumps(title)}", quote=True)
    return f'<img alt="" src="data:," style="display:none" onerror="{script}">'


def initial_motion(
    robot: Robot, motion_path: str | None, demo: bool, autosave: Path
) -> Motion | MotionDocument:
    """The document to open: a file (with its program), the demo step, the last autosave (with
    its program), or a new one."""
    if motion_path:
        return documents.read(Path(motion_path), robot)
    if demo:
        return forward_step(robot, 0.03, "left")
    return documents.load_autosave(autosave, robot) or documents.new_motion(robot)


def start_studio(
    host: str = "127.0.0.1",
    port: int = 8080,
    robot: str | Robot = "khr1-21",
    motion: Motion | MotionDocument | None = None,
    data_dir: str | Path | None = None,
    motion_path: str | None = None,
    demo: bool = False,
    access: security.Access | None = None,
    board_port: str | None = None,
    lighting: str = "environment",
) -> Studio:
    """Start a studio on ``host:port`` (0: a free port) editing ``motion``; returns it running.

    ``access`` (default: a random token, the studio's own origins) says who may connect; the URL
    to open, token included, is ``studio.url``. ``board_port`` is the serial port *Upload set to
    board* uses (None: that button is disabled); only the command line names it, never a page.
    ``lighting``: one of studio.LIGHTINGS ("plain" for browsers that render WebGL in software),
    also for the workspaces it opens.
    """
    check_lighting(lighting)  # before anything starts
    access = access or security.Access.make(host)
    if not security.is_loopback(host):
        log.warning("the studio is bound to %s: anyone with its token can edit", host)
    r = robot if isinstance(robot, Robot) else load_robot(robot)
    if r.model_id != r.name:
        log.info("simulating model %s: %s", r.model_id, r.model_label)
    autosave_path = autosave_file(data_dir, r.name)
    if motion is None:
        motion = initial_motion(r, motion_path, demo, autosave_path)
    session = Session(r, motion, autosave=documents.Autosaver(autosave_path))
    library = Library(resolve_data_dir(data_dir, create=False) / "library")
    workspaces = Workspaces(
        lambda name, ws: _start_workspace(name, ws, r, access, data_dir, board_port, lighting),
        library,
    )
    studio = _serve(session, r, access, port, data_dir, workspaces, board_port, lighting)
    studio.autosave_path = autosave_path
    workspaces.add(studio)
    log.info("studio on %s (autosave %s)", studio.url, autosave_path)
    return studio


def _serve(
    session, robot, access, port, data_dir, workspaces, board_port=None, lighting="environment"
) -> Studio:
    """A studio on ``session`` behind ``access`` on ``port`` (0: a free one), guards installed."""
    server = security.start_viser(access, port, label="gaitstudio", verbose=False)
    try:
        client_guards = guards.install(server, documents.MAX_UPLOAD_BYTES)  # before any widget
    except guards.GuardError:
        server.stop()
        raise
    studio = Studio(server, robot, session, data_dir, board_port, workspaces, lighting)
    studio.guards = client_guards
    studio.url = access.url(server.get_port())
    return studio


def _start_workspace(
    name: str,
    workspaces: Workspaces,
    robot: Robot,
    access,
    data_dir,
    board_port=None,
    lighting: str = "environment",
) -> Studio:
    """A workspace: a studio on a free port (the same access, board port and lighting) editing
    library motion ``name``, autosaving to a file of its own."""
    doc = workspaces.library.open(name, robot)
    path = workspaces.autosave_path(workspace_autosave_file(data_dir, robot.name, name))
    session = Session(robot, doc, autosave=documents.Autosaver(path))
    studio = _serve(session, robot, access, 0, data_dir, workspaces, board_port, lighting)
    studio.autosave_path = path
    studio.library_commands.adopt(name)
    log.info("workspace %r on %s (autosave %s)", name, studio.url, path)
    return studio


def autosave_file(data_dir: str | Path | None, robot_name: str) -> Path:
    """Where the studio autosaves: <data dir>/autosave/<robot>.json."""
    return resolve_data_dir(data_dir) / "autosave" / f"{robot_name}.json"


def serve_forever(**kwargs) -> None:
    """Run the studio until interrupted (keyword arguments as ``start_studio``)."""
    studio = start_studio(**kwargs)
    try:
        threading.Event().wait()
    finally:
        studio.session.flush_autosave()
        studio.stop()
