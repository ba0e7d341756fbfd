"""`gaitstudio calibrate` sim to sim: trials made on a hidden model give back its values."""

from __future__ import annotations

import json

import numpy as np
import pytest

from app.cli import main
from engine.calibrate.bench import BenchLog, replay
from engine.calibrate.fit import profile_interval
from engine.calibrate.trials import predict, read_trials, write_trials
from engine.dynamics import DynamicModel
from engine.errors import CalibrationError
from engine.formats.native import save_motion
from engine.gaits import forward_step
from engine.robot import load_description, load_robot
from engine.robot.overrides import apply_overrides, overrides_from_sets
from engine.robot.registry import MODELS_DIR, shipped_overlays

TRUE = ["servo.kp=10.5", "servo.backlash_deg=1.0"]  # kp × 0.7 and 1° of gear play
STEPS = [(0.03, "left"), (0.03, "right"), (0.04, "left"), (0.025, "right")]  # the last: held out


@pytest.fixture(scope="module")
def measured(tmp_path_factory):
    """Trials CSV of the first three steps on the hidden model (±1 mm, ±0.5° noise, 2 each)."""
    d = tmp_path_factory.mktemp("trials")
    base = load_robot("khr1-21")
    motions = []
    for length, foot in STEPS:
        m = forward_step(base, length, foot)
        save_motion(m, d / f"step{round(length * 1000)}{foot}.json", base)
        motions.append(m)
    truth, fell = predict(DynamicModel(load_robot("khr1-21", overrides=overrides_from_sets(TRUE))),
                          motions)  # fmt: skip
    rng = np.random.default_rng(3)
    rows = []
    for k, ((length, foot), out) in enumerate(zip(STEPS[:3], truth[:3], strict=True)):
        for trial in ("a", "b"):
            noise = np.array([1.0, 1.0, 0.5] * 2) * rng.standard_normal(6)
            rows.append((f"step{round(length * 1000)}{foot}.json", trial, out + noise, fell[k]))
    (d / "trials.csv").write_text(write_trials(d / "trials.csv", rows))
    return d, motions, truth


def test_calibrate_recovers_the_hidden_values_and_predicts_a_held_out_step(measured, capsys):
    d, motions, truth = measured
    overlay, report = d / "fit.toml", d / "fit.html"
    argv = ["calibrate", "--trials", str(d / "trials.csv"), "--fit", "servo.kp",
            "--set", "servo.backlash_deg=1.0", "-o", str(overlay), "--report", str(report),
            "--json", "--max-evals", "6"]  # fmt: skip
    assert main(argv) == 0
    doc = json.loads(capsys.readouterr().out)
    kp = doc["estimates"]["servo.kp"]
    assert kp["value"] == pytest.approx(10.5, rel=0.20) and kp["identifiable"]
    lo, hi = kp["interval"]  # the profile's 1σ interval holds the estimate, and the truth
    assert lo <= kp["value"] <= hi and kp["sigma"] >= 0.5 * (hi - lo) - 1e-9
    assert lo - kp["sigma"] <= 10.5 <= hi + kp["sigma"]
    assert doc["rms_mm"] < 2.0 and doc["rms_deg"] < 1.0
    fitted = load_robot(overlay)  # the overlay loads as a model
    assert fitted.description.option("servo.kp").value == pytest.approx(kp["value"], rel=1e-5)
    assert fitted.description.option("servo.backlash_deg").value == 1.0
    held, _ = predict(DynamicModel(fitted), [motions[3]])
    err = held[0] - truth[3]
    assert np.abs(err[[0, 1, 3, 4]]).max() < 2.0 and np.abs(err[[2, 5]]).max() < 1.0
    assert "Calibration of khr1-21" in report.read_text()


def test_the_profile_interval_is_wide_where_the_cost_is_flat():

    grid = np.linspace(8.0, 25.0, 5)
    flat = np.array([10.2, 10.0, 10.1, 10.3, 10.4])  # χ² hardly moves: kp is not pinned down
    assert profile_interval(grid, flat, 12.0, 10.0, 1.0) == (8.0, 25.0)
    sharp = (grid - 12.0) ** 2 * 4.0 + 10.0  # χ² rises 1 at ±0.5 about 12
    lo, hi = profile_interval(grid, sharp, 12.0, 10.0, 1.0)
    assert 8.0 < lo < 12.0 < hi < 16.25  # linear between the estimate and its outside neighbours
    assert profile_interval(grid, sharp, 12.0, 10.0, 1.0) == pytest.approx(
        (12.0 - 4.0 / 64.0, 12.25 + 4.25 * 0.75 / 80.75)  # χ² 74 at 8, 10.25 at 12.25, 91
    )


def test_bad_trials_are_refused_naming_file_line_and_field(measured, tmp_path):
    d, _, _ = measured
    text = (d / "trials.csv").read_text().splitlines()
    bad = d / "bad.csv"
    bad.write_text("\n".join([text[0], text[1].replace(",0\n", ",2").rsplit(",", 1)[0] + ",2"]))
    with pytest.raises(CalibrationError, match=r"bad\.csv:2: fell: must be 0 or 1"):
        read_trials(bad)
    bad.write_text("motion,trial,x\n")
    with pytest.raises(
        CalibrationError, match=r"bad\.csv:1: header must be motion,trial,left_x_mm"
    ):
        read_trials(bad)
    bad.write_text(text[0] + "\nnope.json,a,1,2,3,4,5,6,0\n")
    with pytest.raises(CalibrationError, match=r"bad\.csv:2: motion: file .*nope\.json not found"):
        read_trials(bad)
    bad.write_text(text[0] + "\n" + text[1].replace(text[1].split(",")[3], "abc", 1) + "\n")
    with pytest.raises(CalibrationError, match=r"bad\.csv:2: left_y_mm: not a number"):
        read_trials(bad)


def test_calibrate_from_a_servo_bench_log_recovers_the_hidden_servo(tmp_path, capsys):

    base = load_description(MODELS_DIR / "khr1" / "khr1.toml", "khr1-21")
    hidden = {"servo.kp": 10.5, "servo.backlash_deg": 1.0, "servo.frictionloss": 0.02}
    desc = apply_overrides(base, overrides_from_sets([f"{k}={v}" for k, v in hidden.items()]))
    t = np.arange(0.0, 4.0, 0.01)
    cmd = np.select([t < 1, t < 2, t < 3], [0.0, 40.0, -30.0], 10.0)
    angle = replay(desc, BenchLog(tmp_path, 0.1, 0.1, t, cmd, np.zeros_like(t)))
    angle += 0.2 * np.random.default_rng(5).standard_normal(t.size)  # ±0.2° read-back noise
    log = tmp_path / "bench.csv"
    rows = "\n".join(f"{a:.3f},{c:.2f},{m:.3f}" for a, c, m in zip(t, cmd, angle, strict=True))
    log.write_text(
        f"# pendulum mass_kg=0.1 length_m=0.1\ntime_s,commanded_deg,measured_deg\n{rows}\n"
    )
    out = tmp_path / "servo.toml"
    assert main(["calibrate", "--bench", str(log), "-o", str(out), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)["bench"]
    for name, value in hidden.items():
        assert doc["estimates"][name]["value"] == pytest.approx(value, rel=0.20), name
    assert doc["rms_deg"] < 0.3
    fitted = load_robot(out).description
    assert fitted.option("servo.backlash_deg").value == pytest.approx(
        doc["estimates"]["servo.backlash_deg"]["value"], rel=1e-5
    )
    bad = tmp_path / "bad.csv"
    bad.write_text(log.read_text().replace("mass_kg=0.1", "mass_kg=heavy"))
    assert main(["calibrate", "--bench", str(bad), "-o", str(out)]) == 2
    assert "bad.csv:1: pendulum" in capsys.readouterr().err
    bad.write_text(log.read_text().replace("\n0.010,", "\n0.010,x", 1))
    assert main(["calibrate", "--bench", str(bad), "-o", str(out)]) == 2
    assert "bad.csv:4: commanded_deg: not a number" in capsys.readouterr().err


def test_the_paper_dymola_overlay_turns_the_drawn_right_step_right():
    """Issue #13 item 4: under the shipped overlay the 3 cm right-foot step turns right by about
    the paper's 7–11° (measured −9.8°), where the table's model hardly turns (−0.2°)."""

    robot = load_robot(shipped_overlays()["paper-dymola"])
    assert robot.description.foot["contact"].value == "point"
    out, fell = predict(DynamicModel(robot), [forward_step(robot, 0.03, "right")])
    assert not fell[0]
    assert -12.0 <= out[0, 5] <= -6.0 and -12.0 <= out[0, 2] <= -6.0  # both soles: right turn
