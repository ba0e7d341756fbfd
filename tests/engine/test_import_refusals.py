"""`gaitstudio models import` refuses what the table cannot hold, naming what is missing; the CLI
imports, lists and shows an imported robot and exits 2 on a refusal, writing nothing."""

from __future__ import annotations

import json
import os
import re

import pytest

from app.cli import main
from engine.robot.importer import ImportModelError, import_robot
from engine.robot.registry import MODELS_DIR

STRIDER = MODELS_DIR / "examples" / "strider.xml"


def biped(
    root: str = '<freejoint name="root"/>',
    right_leg: bool = True,
    knee: str = 'type="hinge" axis="0 1 0" range="0 2"',
    extra: str = "",
    actuators: tuple[str, ...] | None = None,
    act: str = 'kp="5"',
) -> str:
    """A small MJCF biped (hip pitch and knee per leg) with the given variations."""
    legs = []
    for s, y in (("l", 0.04), ("r", -0.04))[: 2 if right_leg else 1]:
        legs.append(
            f'<body name="{s}_thigh" pos="0 {y} -0.02"><joint name="{s}_hip" axis="0 1 0" '
            f'range="-1 1"/><geom type="capsule" fromto="0 0 0 0 0 -0.1" size="0.02"/>'
            f'<body name="{s}_foot" pos="0 0 -0.1"><joint name="{s}_knee" {knee}/>'
            f'<geom type="box" size="0.05 0.03 0.005" pos="0 0 -0.1"/></body></body>'
        )
    names = [f"{s}_{j}" for s in "lr"[: 2 if right_leg else 1] for j in ("hip", "knee")]
    acts = "".join(f'<position joint="{n}" {act}/>' for n in (actuators or names))
    return (
        '<mujoco><worldbody><body name="torso" pos="0 0 0.3">'
        f'{root}<geom type="box" size="0.05 0.06 0.06" pos="0 0 0.06"/>{"".join(legs)}'
        f"</body></worldbody>{extra}<actuator>{acts}</actuator></mujoco>"
    )


@pytest.fixture
def data(tmp_path, monkeypatch):
    d = tmp_path / "data"
    monkeypatch.setenv("GAITSTUDIO_DATA", str(d))
    return d


def _refused(tmp_path, text: str, suffix: str = ".xml", **kw) -> str:
    path = tmp_path / f"robot{suffix}"
    path.write_text(text)
    with pytest.raises(ImportModelError) as e:
        import_robot(path, "bot", **kw)
    assert str(path) in str(e.value)
    assert not (tmp_path / "data" / "robots" / "bot").exists()  # nothing written
    return str(e.value)


@pytest.mark.parametrize(
    ("what", "kw", "message"),
    [
        ("no floating base", {"root": ""}, r"no floating base: the root body 'torso' is fixed"),
        ("one foot", {"right_leg": False}, r"not two feet: no foot on the right side"),
        ("a slide", {"knee": 'type="slide" axis="0 0 1" range="0 0.1"'}, r"'l_knee'.*slide joint"),
        (
            "unlimited",
            {"knee": 'type="hinge" axis="0 1 0" limited="false"'},
            r"'l_knee'.*no limits",
        ),
        ("passive", {"actuators": ("l_hip", "r_hip", "l_knee")}, r"'r_knee'.*has no actuator"),
        (
            "coupled",
            {"extra": '<equality><joint joint1="l_knee" joint2="r_knee"/></equality>'},
            r"'l_knee': an <equality> ties it to r_knee",
        ),
        ("too strong", {"act": 'kp="5" forcerange="-80 80"'}, r"cannot drive.*stall_torque = 80"),
    ],
)
def test_refusals_name_what_is_missing(tmp_path, data, what, kw, message):
    assert re.search(message, _refused(tmp_path, biped(**kw))), what


def test_broken_files_are_refused(tmp_path, data):
    assert "MuJoCo could not load it" in _refused(tmp_path, "<mujoco><worldbody>")
    mesh = biped(extra='<asset><mesh name="m" file="missing.stl"/></asset>')
    assert "missing.stl" in _refused(tmp_path, mesh)
    assert "not well-formed XML" in _refused(tmp_path, "<robot><link", suffix=".urdf")
    urdf = (
        '<robot name="r"><link name="base"><visual><geometry><mesh filename="package://r/'
        'gone.stl"/></geometry></visual></link></robot>'
    )
    assert "mesh 'package://r/gone.stl' not found" in _refused(tmp_path, urdf, suffix=".urdf")
    fixed = '<robot name="r"><link name="world"/><link name="base"/><joint name="w" type="fixed">'
    fixed += '<parent link="world"/><child link="base"/></joint></robot>'
    assert "no floating base" in _refused(tmp_path, fixed, suffix=".urdf")
    assert "expected an MJCF (.xml) or a URDF" in _refused(tmp_path, "x", suffix=".sdf")


def test_named_soles_and_trunk_are_checked(tmp_path, data):
    src = biped()
    assert "--sole-left 'nose': no body" in _refused(tmp_path, src, sole_left="nose")
    assert "--sole-left 'r_foot' lies on the right" in _refused(tmp_path, src, sole_left="r_foot")
    assert "--trunk 'l_thigh': it moves" in _refused(tmp_path, src, trunk="l_thigh")


def test_cli_imports_lists_and_refuses(tmp_path, data, capsys):
    assert main(["models", "import", str(STRIDER), "--name", "strider", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["name"] == "strider" and "left_knee" in out["joints"]
    assert main(["models", "list", "--json"]) == 0
    rows = {r["name"]: r for r in json.loads(capsys.readouterr().out)}
    assert rows["strider"]["source"] == "imported" and not rows["strider"]["board_formats"]
    assert rows["khr1-21"]["source"] == "shipped" and rows["khr1-21"]["board_formats"]
    assert main(["models", "show", "strider", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["joints"][0]["name"] == "left_hip_yaw"
    before = (data / "robots" / "strider" / "strider.toml").read_bytes()
    assert main(["models", "import", str(STRIDER), "--name", "strider"]) == 2
    assert "exists already (--force replaces it)" in capsys.readouterr().err
    assert main(["models", "import", str(STRIDER), "--name", "khr1"]) == 2
    assert "is a shipped robot" in capsys.readouterr().err
    assert (data / "robots" / "strider" / "strider.toml").read_bytes() == before
    assert main(["serve", "--robot", "nosuch"]) == 2  # serve knows the imported robots too
    assert "'strider'" in capsys.readouterr().err
    other = tmp_path / "other"  # --data-dir: imported there, found there, env left as it was
    assert main(["--data-dir", str(other), "models", "import", str(STRIDER), "--name", "s2"]) == 0
    capsys.readouterr()
    assert main(["--data-dir", str(other), "models", "list", "--json"]) == 0
    names = [r["name"] for r in json.loads(capsys.readouterr().out)]
    assert "s2" in names and "strider" not in names
    assert os.environ["GAITSTUDIO_DATA"] == str(data)
