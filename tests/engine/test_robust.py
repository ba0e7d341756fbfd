"""Robustness checks on the real MuJoCo model: the seeded draw, the perturbed models, the
per-model measure (χ, falls, landing spread) of a short arm motion."""

from __future__ import annotations

import math

import numpy as np
import pytest

from engine.errors import ModelError, RobustError
from engine.measure import measure_model, measure_motion
from engine.robot import load_robot
from engine.robot.perturb import Perturbation, perturb_model, perturbed_robot
from engine.robot.robot import load_robot_spec
from engine.robust import RobustRanges, draw, ranges_for, robust_measure
from tests.jobs.procs import arm_motion


@pytest.fixture(scope="module")
def robot():
    return load_robot("khr1-21")


def test_the_models_are_reproducible_from_the_seed(robot):
    a, b = draw(robot, 5, seed=7), draw(robot, 5, seed=7)
    assert a == b
    assert draw(robot, 3, seed=7) == a[:3]  # common random numbers: model i is model i for any N
    assert draw(robot, 5, seed=8) != a
    r = RobustRanges()
    for p in a:
        assert r.friction[0] <= p.friction <= r.friction[1] and r.kp[0] <= p.kp <= r.kp[1]
        assert r.stall[0] <= p.stall <= r.stall[1] and 0.0 <= p.tilt_deg <= r.tilt_deg
        assert len(p.mass) == robot.mj_model.nbody - 1
        assert all(r.mass[0] <= m <= r.mass[1] for m in p.mass)
    assert len({p.friction for p in a}) == 5


def test_a_perturbation_changes_the_model_as_documented(robot):
    m0 = robot.mj_model
    mass = tuple(1.0 + 0.01 * i for i in range(m0.nbody - 1))
    p = Perturbation(friction=0.8, kp=1.1, stall=0.9, tilt_deg=2.0, tilt_dir_deg=90.0, mass=mass)
    m = perturb_model(robot, p)
    np.testing.assert_allclose(m.geom_friction[:, 0], 0.8 * m0.geom_friction[:, 0])
    np.testing.assert_allclose(m.body_mass[1:], np.array(mass) * m0.body_mass[1:])
    a = robot.mj_actuator_ids
    np.testing.assert_allclose(m.actuator_gainprm[a, 0], 1.1 * m0.actuator_gainprm[a, 0])
    np.testing.assert_allclose(m.actuator_forcerange[a], 0.9 * m0.actuator_forcerange[a])
    g = np.array(m.opt.gravity)
    tilt = math.degrees(math.acos(-g[2] / np.linalg.norm(g)))
    assert tilt == pytest.approx(2.0) and g[1] > 0 and abs(g[0]) < 1e-12  # downhill along +y
    same = perturb_model(robot, Perturbation(mass=(1.0,) * (m0.nbody - 1)))
    for key in ("body_mass", "body_inertia", "geom_friction", "actuator_gainprm", "dof_damping"):
        assert np.array_equal(getattr(same, key), getattr(m0, key)), key
    assert np.array_equal(same.opt.gravity, m0.opt.gravity)
    moved = perturbed_robot(robot, p)
    assert moved.model_id.startswith("khr1-21~") and moved.model_id != robot.model_id
    again = load_robot_spec(moved.robot_spec())  # what a distributed worker rebuilds
    assert again.model_id == moved.model_id
    assert np.array_equal(again.mj_model.body_mass, m.body_mass)
    with pytest.raises(ModelError, match="mass factors"):
        perturb_model(robot, Perturbation(mass=(1.0, 1.0)))


def test_zero_ranges_reproduce_the_nominal_measure_exactly(robot):
    m = arm_motion(robot)
    rep = robust_measure(robot, m, n=2, seed=1, ranges=RobustRanges.zero())
    nominal = measure_motion(measure_model(robot), m)
    assert rep.chi.tolist() == [nominal.chi, nominal.chi] and not rep.fell.any()
    left = rep.feet["left"]
    assert left.pos_mm[0] == pytest.approx(1000 * nominal.feet["left"].position_error, abs=1e-9)


def test_falls_are_counted_per_model(robot):
    """Floor tilts up to 40°: some models fall, some stand; each as if measured alone."""
    m = arm_motion(robot)
    ranges = RobustRanges(tilt_deg=40.0)
    rep = robust_measure(robot, m, n=6, seed=3, ranges=ranges, threads=2)
    assert 0 < rep.fell.sum() < 6
    assert rep.fall_rate == pytest.approx(rep.fell.sum() / 6)
    for i, p in enumerate(draw(robot, 6, 3, ranges)):
        alone = measure_motion(measure_model(perturbed_robot(robot, p)), m)
        assert (alone.fell, alone.chi) == (bool(rep.fell[i]), float(rep.chi[i]))
    d = rep.to_dict()
    assert d["worst"]["fell"] and d["falls"] == int(rep.fell.sum())
    assert d["feet"]["left"]["landings"] and len(d["feet"]["right"]["landings"]) == 6


def test_bad_ranges_and_counts_are_refused(robot):
    with pytest.raises(RobustError, match="friction"):
        RobustRanges(friction=(1.2, 0.8))
    with pytest.raises(RobustError, match="tilt_deg"):
        RobustRanges.from_dict({"tilt_deg": 90})
    with pytest.raises(RobustError, match="unknown robust range"):
        RobustRanges.from_dict({"gravity": [1, 2]})
    with pytest.raises(RobustError, match=r"robust must be an integer in \[1, 512\]"):
        draw(robot, 0, 1)


def test_an_overlays_fitted_uncertainty_narrows_its_range(tmp_path):
    overlay = tmp_path / "mine.toml"
    overlay.write_text(
        'base = "khr1-21"\n[servo]\nkp = { value = 10.0, uncertainty = 1.0 }\n'
        "[floor]\nfriction = { value = 0.5, uncertainty = 0.05 }\n",
        encoding="utf-8",
    )
    fitted = load_robot(overlay)
    r = ranges_for(fitted)
    assert r.kp == pytest.approx((0.9, 1.1)) and r.friction == pytest.approx((0.9, 1.1))
    assert r.stall == RobustRanges().stall and r.tilt_deg == 2.0  # the rest: the defaults
    assert all(0.9 <= p.kp <= 1.1 for p in draw(fitted, 4, seed=2))
