"""The panel protocol: every panel module's panel is registered and built from one context, a
running studio has one preview thread, and job history reaches the panels as typed points."""

from __future__ import annotations

import ast
import importlib
import inspect
import pkgutil
import threading
from pathlib import Path

import numpy as np
import pytest

import studio.panels as panels_pkg
from engine.jobs import JobState
from engine.jobs.records import Job
from engine.robot import load_robot
from engine.robot.options import Override
from studio.app import start_studio
from studio.jobs_view import HistoryPoint, JobRecord, history_point
from studio.panels import Panel
from studio.panels.compare import ComparePanel
from studio.panels.dynamics import DynamicsPanel
from studio.panels.jobs import job_label, plot_data
from studio.preview_service import THREAD_NAME
from studio.sidebar import PANELS, Sidebar
from tests.jobs.procs import arm_motion

PANEL_DIR = Path(panels_pkg.__file__).parent
NOT_PANELS = {"__init__", "base"}  # the package and the protocol itself


def _panel_modules() -> list[str]:
    return sorted(
        m.name for m in pkgutil.iter_modules([str(PANEL_DIR)]) if m.name not in NOT_PANELS
    )


def test_every_panel_module_has_one_registered_panel():
    registered = set(PANELS)
    for name in _panel_modules():
        module = importlib.import_module(f"studio.panels.{name}")
        own = [
            c
            for _, c in inspect.getmembers(module, inspect.isclass)
            if c.__module__ == module.__name__ and issubclass(c, Panel)
        ]
        assert len(own) == 1, f"studio/panels/{name}.py defines {own}, not one Panel"
        assert own[0] in registered, f"{own[0].__name__} is not in studio.sidebar.PANELS"
    assert len(PANELS) == len(set(PANELS)) == len(_panel_modules())


def test_panels_are_built_from_the_context_alone():
    for kind in PANELS:
        params = list(inspect.signature(kind.__init__).parameters)
        assert params == ["self", "ctx"], f"{kind.__name__}({', '.join(params[1:])})"


def test_no_panel_has_an_empty_step_or_a_second_shape():
    """A panel overrides only the steps it does something in, and no module offers `build`."""
    for name in _panel_modules():
        tree = ast.parse((PANEL_DIR / f"{name}.py").read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.FunctionDef):
                assert node.name not in ("build", "show"), f"{name}.py: def {node.name}"
                body = [b for b in node.body if not _is_docstring(b)]
                assert body, f"{name}.py: {node.name} does nothing"


def _is_docstring(node: ast.stmt) -> bool:
    return isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant)


def _preview_threads() -> list[threading.Thread]:
    return [t for t in threading.enumerate() if t.name == THREAD_NAME]


@pytest.fixture(scope="module")
def running(tmp_path_factory):

    before = {t.ident for t in _preview_threads()}
    st = start_studio(
        port=0, motion=arm_motion(load_robot("khr1-21")), data_dir=tmp_path_factory.mktemp("d")
    )
    yield st, before
    st.stop()


def test_a_studio_builds_every_panel_once_and_runs_one_preview_thread(running):
    st, before = running
    assert isinstance(st.sidebar, Sidebar)
    assert [type(p) for p in st.sidebar] == list(PANELS)
    new = [t for t in _preview_threads() if t.ident not in before]
    assert len(new) == 1, f"{len(new)} preview threads"
    # the Dynamics and Compare panels subscribe to the studio's service, not their own

    document = st.sidebar[DynamicsPanel].preview
    assert document is st.preview.channel("document")
    assert st.sidebar[ComparePanel].preview is st.preview.channel("enhanced")


def test_the_document_is_simulated_on_the_shared_service_and_the_ghost_follows(running):

    st, before = running
    dyn = st.sidebar[DynamicsPanel]
    version = st.session.version
    dyn.run()
    r = dyn.preview.wait(version, timeout_s=60)
    assert r is not None and r.motion is st.session.motion
    st.request_redraw()
    deadline = threading.Event()
    for _ in range(100):  # the redraw loop poses the ghost at the selected keyframe's time
        trunk = r.Ts_dyn[r.index_at(st.session.motion.times[st.session.selected]), 0, :3, 3]
        if np.allclose(dyn.ghost_position(), trunk, atol=1e-6):
            break
        deadline.wait(0.05)
    np.testing.assert_allclose(dyn.ghost_position(), trunk, atol=1e-6)
    assert len([t for t in _preview_threads() if t.ident not in before]) == 1


def test_the_dynamics_panel_shows_which_model_is_simulated(running, tmp_path):
    """Read-only line: the table's model, or base + overlay (name, sha) + --set values."""

    st, _ = running
    assert st.sidebar[DynamicsPanel].model.content == "model: khr1-21 (table)"
    overlay = tmp_path / "my-khr1.toml"
    overlay.write_text('base = "khr1-21"\n\n[servo]\nbacklash_deg = 0.5\n')
    robot = load_robot(overlay, overrides=(Override("floor.friction", 0.5, "--set"),))
    other = start_studio(port=0, robot=robot, demo=True, data_dir=tmp_path / "d")
    try:
        line = other.sidebar[DynamicsPanel].model.content
    finally:
        other.stop()
    sha = robot.overlay.sha256[:12]
    assert line == f"model: khr1-21 + overlay my-khr1 (sha {sha}) + floor.friction=0.5"


def test_a_studio_stops_its_preview_thread(tmp_path):

    before = {t.ident for t in _preview_threads()}
    st = start_studio(port=0, demo=True, data_dir=tmp_path)
    (mine,) = [t for t in _preview_threads() if t.ident not in before]
    st.stop()
    mine.join(10)
    assert not mine.is_alive()


def _row(**overrides) -> dict:
    """An iteration as the store's events carry it (``IterationRecord.to_dict()``)."""
    row = dict(iteration=2, attempt=1, chi=0.25, grad_norm=0.5, step=0.1)
    row |= dict(simulations=44, wall_time=2.0, fell=False, at=1.7e9)
    return row | overrides


def test_history_point_is_one_typed_adapter():
    point = history_point(_row())
    assert point == HistoryPoint(2, 1, 0.25, 0.5, 44, 2.0)
    assert point.sims_per_s == 22.0
    fell = history_point(_row(chi=None, grad_norm=None, wall_time=0.0))  # a fall: χ not finite
    assert fell.chi is None and fell.grad_norm is None and fell.sims_per_s == 0.0
    with pytest.raises(AttributeError):
        point.chi = 1.0  # frozen


def test_panels_read_typed_history():

    points = [history_point(_row(iteration=i, chi=c)) for i, c in enumerate((1.0, 0.5))]
    points.append(history_point(_row(iteration=2, chi=None)))
    it, chi = plot_data(points)
    np.testing.assert_array_equal(it, [0, 1, 2])
    assert chi[:2].tolist() == [1.0, 0.5] and np.isnan(chi[2])
    fields = {f: None for f in Job.__dataclass_fields__}
    job = Job(**(fields | {"id": 3, "state": JobState.RUNNING, "best_chi": 0.5}))
    rec = JobRecord(job, points[:2])
    rec.add_iteration(history_point(_row(iteration=1, chi=0.4, attempt=2)))  # a resumed attempt
    assert [(h.iteration, h.chi, h.attempt) for h in rec.history] == [(0, 1.0, 1), (1, 0.4, 2)]
    assert job_label(rec) == "#3 running · it 1 · χ 0.5"
