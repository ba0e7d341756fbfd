"""Scene posing on a real viser server: PoseSender sends only what changed, as viser's setters."""

from __future__ import annotations

import numpy as np
import pytest
import viser

from engine.robot import load_robot
from studio import LIGHTINGS
from studio.app import start_studio
from studio.scene import PoseSender, RobotView, configure_lighting


@pytest.fixture
def server():
    s = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    yield s
    s.stop()


def _pose(angle_rad: float, x_m: float) -> np.ndarray:
    T = np.eye(4)
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    T[:2, :2] = [[c, -s], [s, c]]
    T[0, 3] = x_m
    return T


def _sent(server, monkeypatch) -> list:
    log: list = []
    queue = server.scene._queue_scene_message
    monkeypatch.setattr(server.scene, "_queue_scene_message", lambda m: (log.append(m), queue(m)))
    return log


def test_pose_sender_poses_nodes_like_the_setters_and_resends_only_changes(server, monkeypatch):
    frames = [server.scene.add_frame(f"/n{i}", show_axes=False) for i in range(3)]
    sender = PoseSender(frames)
    Ts = np.stack([_pose(0.1 * i, 0.01 * i) for i in range(3)])
    log = _sent(server, monkeypatch)
    sender.send(Ts)
    assert len(log) == 6  # a position and an orientation per node, first time
    for f, T in zip(frames, Ts, strict=True):
        np.testing.assert_allclose(f.position, T[:3, 3])
        wxyz = viser.transforms.SO3.from_matrix(T[:3, :3]).wxyz
        np.testing.assert_allclose(f.wxyz, wxyz)
    log.clear()
    Ts2 = Ts.copy()
    Ts2[1, 0, 3] += 0.002  # node 1 moves, nothing turns
    Ts2[2] = _pose(0.5, 0.02)  # node 2 turns (same position)
    sender.send(Ts2)
    assert [(type(m).__name__, m.name) for m in log] == [
        ("SetPositionMessage", "/n1"),
        ("SetOrientationMessage", "/n2"),
    ]
    np.testing.assert_allclose(frames[1].position, Ts2[1, :3, 3])
    log.clear()
    sender.send(Ts2)
    assert log == []


def test_a_skipped_node_is_left_alone_and_put_back_on_the_next_send(server, monkeypatch):
    frames = [server.scene.add_frame(f"/g{i}", show_axes=False) for i in range(2)]
    sender = PoseSender(frames)
    Ts = np.stack([_pose(0.0, 0.0), _pose(0.2, 0.05)])
    sender.send(Ts)
    frames[1].position = (0.3, 0.0, 0.0)  # a drag moved it
    log = _sent(server, monkeypatch)
    sender.send(Ts, skip=1)
    assert log == [] and frames[1].position[0] == pytest.approx(0.3)
    sender.send(Ts)
    np.testing.assert_allclose(frames[1].position, Ts[1, :3, 3])


def _world(frame_handles: list, parents: np.ndarray) -> np.ndarray:
    """World poses (n, 4, 4) [m] composed from the nested nodes' local poses as sent."""
    out = []
    for i, h in enumerate(frame_handles):
        T = np.eye(4)
        T[:3, :3] = viser.transforms.SO3(np.asarray(h.wxyz)).as_matrix()
        T[:3, 3] = h.position
        out.append(T if i == 0 else out[parents[i - 1]] @ T)
    return np.array(out)


def test_robot_view_nests_the_segments_and_sends_only_the_joints_that_turned(server, monkeypatch):
    robot = load_robot("khr1")
    view = RobotView(server, robot)
    q = np.array(robot.joints.home, dtype=float)
    trunk = _pose(0.3, 0.05)
    Ts = robot.segment_poses(q, trunk)
    view.show(Ts)
    np.testing.assert_allclose(_world(view._frames, view._parents), Ts, atol=1e-9)
    np.testing.assert_allclose(view.position(3), Ts[3, :3, 3])
    log = _sent(server, monkeypatch)
    j = robot.joints.names.index("left_knee") if "left_knee" in robot.joints.names else 5
    q[j] += 0.2
    Ts2 = robot.segment_poses(q, trunk)
    view.show(Ts2)  # one joint turned, the trunk stayed: one orientation, of that joint's child
    assert [(type(m).__name__, m.name.rsplit("/", 1)[-1]) for m in log] == [
        ("SetOrientationMessage", robot.segment_names[j + 1])
    ]
    np.testing.assert_allclose(_world(view._frames, view._parents), Ts2, atol=1e-9)


@pytest.mark.parametrize("lighting", LIGHTINGS)
def test_lighting_plain_swaps_the_environment_map_for_a_hemisphere_light(
    server, monkeypatch, lighting
):
    sent: list = []
    queue = server.scene._websock_interface.queue_message
    monkeypatch.setattr(
        server.scene._websock_interface, "queue_message", lambda m: (sent.append(m), queue(m))
    )
    lights = configure_lighting(server, lighting)
    kinds = [type(m).__name__ for m in sent]
    if lighting == "environment":  # viser's default environment map stays: nothing sent
        assert lights == [] and "EnvironmentMapMessage" not in kinds
    else:
        env = [m for m in sent if type(m).__name__ == "EnvironmentMapMessage"]
        assert len(env) == 1 and env[0].hdri_data is None  # no image to build in the browser
        assert len(lights) == 1 and "HemisphereLightMessage" in kinds


def test_an_unknown_lighting_is_refused_before_a_studio_starts(tmp_path):
    with pytest.raises(ValueError, match="lighting must be one of"):
        start_studio(port=0, demo=True, data_dir=tmp_path, lighting="disco")
    assert not (tmp_path / "autosave").exists()  # refused before anything was made
