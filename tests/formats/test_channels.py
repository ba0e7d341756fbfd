"""Channel map: factory home, sign/offset, trimmed homes, both variants."""

from __future__ import annotations

import numpy as np
import pytest

from engine.errors import FormatError
from engine.formats.khr1.channels import channel_map

# khr1.md §1.2, RN-CMD KHR1FacDftHome / RN-HTH HomePos (None = unused channel)
FACTORY = [5, 0, 90, None, None, 90, 175, 180, 90, None, None, None]
FACTORY += [88, 115, 115, 90, 92, None, 92, 65, 65, 90, 88, None]


def test_factory_home_matches_the_board_list(khr1):
    cmap = channel_map(khr1)
    for c, want in enumerate(FACTORY):
        got = cmap.home_servo_deg[c]
        assert (np.isnan(got) and want is None) or got == want, f"channel {c + 1}"
    assert cmap.trim_deg == (0,) * 24


def test_khr1_21_adds_channels_4_10_18_24(khr1, khr1_21):
    extra = set(channel_map(khr1_21).channels) - set(channel_map(khr1).channels)
    assert extra == {4, 10, 18, 24}
    assert len(channel_map(khr1).channels) == 17 and len(channel_map(khr1_21).channels) == 21


def test_servo_is_offset_plus_sign_times_angle(khr1):
    cmap = channel_map(khr1)
    q = np.radians(np.linspace(-10, 10, khr1.n_joints))[None, :] + khr1.joints.home
    servo = cmap.to_servo(q)
    for j, spec in enumerate(khr1.description.joints):
        want = spec.offset_deg + spec.sign * np.degrees(q[0, j])
        assert servo[0, spec.channel - 1] == pytest.approx(want, abs=1e-9)
    assert np.isnan(servo[0, [3, 4, 9, 10, 11, 17, 23]]).all()
    np.testing.assert_allclose(cmap.from_servo(servo), q, atol=1e-12)


def test_trimmed_home_shifts_servo_values_not_model_angles(khr1, tmp_path):
    trim = [0] * 24
    trim[13], trim[20] = 7, -20  # channels 14 and 21
    (tmp_path / "home.toml").write_text(f"trim_deg = {trim}\n")
    cmap = channel_map(khr1, tmp_path / "home.toml")
    assert cmap.home_servo_deg[13] == 122 and cmap.home_servo_deg[20] == 45
    servo_home = cmap.to_servo(khr1.joints.home[None, :])
    assert servo_home[0, 13] == 122 and servo_home[0, 20] == 45
    home = list(np.nan_to_num(np.array(cmap.home_servo_deg), nan=225).astype(int))
    (tmp_path / "home2.toml").write_text(f"home_servo_deg = {[int(v) for v in home]}\n")
    assert channel_map(khr1, tmp_path / "home2.toml").trim_deg == cmap.trim_deg


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("trim_deg = [20" + ", 0" * 23 + "]", r"outside the board's trim range -20…\+19"),
        ("trim_deg = [-21" + ", 0" * 23 + "]", "outside the board's trim range"),
        ("trim_deg = [0, 0]", "24 numbers"),
        ("home_servo_deg = ['a'" + ", 0" * 23 + "]", "not a number"),
        ("home_servo_deg = [5.5" + ", 0" * 23 + "]", "not a whole degree"),
        ("colour = 3", "home_servo_deg"),
        ("trim_deg = [", "not a readable TOML"),
    ],
)
def test_bad_home_files_are_refused_with_the_channel(khr1, tmp_path, text, message):
    (tmp_path / "h.toml").write_text(text)
    with pytest.raises(FormatError, match=message):
        channel_map(khr1, tmp_path / "h.toml")


def test_trim_19_is_the_largest_accepted(khr1, tmp_path):
    (tmp_path / "h.toml").write_text("trim_deg = [19" + ", 0" * 23 + "]")
    assert channel_map(khr1, tmp_path / "h.toml").home_servo_deg[0] == 24
