"""`gaitstudio motion walk|turn|side|mirror|reverse`: valid files; bad values exit 2 naming the
flag and keep the old file."""

from __future__ import annotations

import pytest

from app.cli import main
from engine.formats.native import load_motion


def test_walk_turn_side_mirror_reverse_write_valid_motions(tmp_path, capsys):
    walk, turn, side = tmp_path / "walk.json", tmp_path / "turn.json", tmp_path / "side.json"
    argv = ["motion", "walk", "--steps", "1", "--length", "0.03", "--width", "0.07"]
    assert main([*argv, "--foot", "right", "--phase-time", "0.6", "-o", str(walk)]) == 0
    assert main(["motion", "turn", "--angle", "-20", "-o", str(turn)]) == 0
    assert main(["motion", "side", "--length", "0.02", "--foot", "left", "-o", str(side)]) == 0
    w = load_motion(walk)
    assert w.n_phases == 9 and w.support[0] == "left_foot" and set(w.tau) == {0.6}
    assert load_motion(turn).meta["angle_deg"] == -20.0
    assert load_motion(side).meta["length_m"] == 0.02
    for edit in ("mirror", "reverse"):
        out = tmp_path / f"{edit}.json"
        assert main(["motion", edit, str(walk), "-o", str(out)]) == 0
        m = load_motion(out)
        assert m.n_phases == 9 and edit in m.name
    assert load_motion(tmp_path / "mirror.json").support[0] == "right_foot"
    assert str(walk) in capsys.readouterr().out


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["walk", "--steps", "0", "--length", "0.03"], "--steps must be"),
        (["walk", "--steps", "2", "--length", "-0.01"], "--length must be"),
        (["walk", "--steps", "2", "--length", "0.03", "--width", "nan"], "--width must be"),
        (["walk", "--steps", "2", "--length", "0.03", "--phase-time", "0"], "--phase-time must"),
        (["walk", "--steps", "x", "--length", "0.03"], "--steps: invalid int value"),
        (["turn", "--angle", "400"], "--angle must be"),
        (["turn", "--robot", "khr1", "--angle", "20"], "no hip yaw"),
        (["side", "--length", "0.5"], "--length must be"),
        (["side", "--length", "0.02", "--foot", "up"], "--foot: invalid choice"),
    ],
)
def test_bad_values_exit_2_naming_the_flag_and_keep_the_old_file(tmp_path, capsys, args, expected):
    out = tmp_path / "m.json"
    out.write_text("old content")
    assert _status(["motion", *args, "-o", str(out)]) == 2
    assert expected in capsys.readouterr().err
    assert out.read_text() == "old content"


def _status(argv: list[str]) -> int:
    """main()'s exit status, also when argparse exits itself (a value of the wrong type)."""
    try:
        return main(argv)
    except SystemExit as e:
        return int(e.code or 0)
