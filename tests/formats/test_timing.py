"""Timing profiles: durations per code, nearest code, replaceable tables."""

from __future__ import annotations

import numpy as np
import pytest

from engine.errors import FormatError
from engine.formats.khr1.timing import load_profile

RN_HTH_S_PER_DEG = [0.0028, 0.0030, 0.0032, 0.0034, 0.0036, 0.0038, 0.0086, 0.0178]


def test_rcb1_duration_is_largest_move_times_seconds_per_degree():
    prof = load_profile("rcb1")
    assert prof.codes == tuple(range(8))
    for code, rate in enumerate(RN_HTH_S_PER_DEG):
        assert prof.duration(code, 40.0) == pytest.approx(40.0 * rate)
        assert prof.duration(code, 3.0) == pytest.approx(10.0 * rate)  # 10° minimum move


def test_rcb3_rate_is_interpolated_between_the_measured_samples():
    prof = load_profile("rcb3")
    assert prof.duration(1, 27.51) == pytest.approx(0.1)  # 275.1 °/s
    v20 = 234.4 + (226.0 - 234.4) * (20 - 10) / (25 - 10)
    assert prof.duration(20, 30.0) == pytest.approx(30.0 / v20)
    d = prof.durations(30.0)
    assert np.all(np.diff(d) > 0), "a bigger RCB-3 code is slower"


def test_rcb4_is_frames_times_period():
    prof = load_profile("rcb4")
    assert prof.duration(20, 99.0) == pytest.approx(20 * 0.015)
    assert prof.nearest(0.1, 0.0) == (7, pytest.approx(0.105))


def test_nearest_code_minimises_the_timing_error():
    prof = load_profile("rcb1")
    for tau in np.linspace(0.01, 1.0, 37):
        code, d = prof.nearest(tau, 25.0)
        assert abs(d - tau) == pytest.approx(np.min(np.abs(prof.durations(25.0) - tau)))
        assert d == pytest.approx(prof.duration(code, 25.0))


def test_interval_round_trip_tau_to_code_and_back():
    prof = load_profile("rcb3")
    tau, move = np.array([0.01, 0.3, 1.2, 9.0]), np.array([12.0, 40.0, 30.0, 5.0])
    codes, played = prof.quantise(tau, move)
    assert codes[0] == 1 and codes[-1] == 255  # clamped to the fastest / slowest code
    assert [prof.duration(c, m) for c, m in zip(codes, move, strict=True)] == list(played)
    assert prof.quantise(played, move)[0] == codes  # a played interval maps to its own code


def test_fixed_profile_only_plays_its_levels():
    prof = load_profile("rcb1-wait")
    assert prof.nearest(0.5, 80.0) == (5, pytest.approx(0.52))
    with pytest.raises(FormatError, match="not playable"):
        prof.duration(0, 10.0)


def test_a_user_profile_replaces_the_table(tmp_path):
    p = tmp_path / "mine.toml"
    p.write_text(
        'board = "rcb1"\nkind = "rate"\ncodes = [0, 1]\ns_per_deg = [0.001, 0.002]\n'
        "min_move_deg = 0\nstart_code = 1\n"
    )
    prof = load_profile(p)
    assert prof.name == "mine" and prof.duration(1, 50.0) == pytest.approx(0.1)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ('board = "rcb9"\nkind = "rate"', "board"),
        ('board = "rcb1"\nkind = "warp"', "kind"),
        (
            'board = "rcb1"\nkind = "rate"\ncodes = [0, 1]\ns_per_deg = [0.1]\nstart_code = 0',
            "same length",
        ),
        ('board = "rcb1"\nkind = "rate"\ncodes = [0]\ns_per_deg = [-1.0]\nstart_code = 0', "> 0"),
        (
            'board = "rcb1"\nkind = "rate"\ncodes = [0]\ns_per_deg = [1.0]\nstart_code = 3',
            "start_code",
        ),
        ('board = "rcb1"\nkind = "rate"\ncodes = ["x"]', "not an integer"),
        ("board = ", "not a readable TOML"),
    ],
)
def test_bad_profiles_are_refused(tmp_path, text, message):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    with pytest.raises(FormatError, match=message):
        load_profile(p)


def test_unknown_profile_lists_the_shipped_ones():
    with pytest.raises(FormatError, match="rcb1-wait"):
        load_profile("rcb2")
