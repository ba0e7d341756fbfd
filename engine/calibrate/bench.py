"""Servo bench logs: one servo driving a pendulum, replayed in MuJoCo and fitted (as BAM does).

CSV (docs/calibration.md)::

    # pendulum mass_kg=0.10 length_m=0.10
    time_s,commanded_deg,measured_deg
    0.000,0.0,0.1
    …

Angle 0 = the pendulum hanging down, the servo's axis horizontal. The log is replayed in
``engine.robot.rig.servo_rig`` (the robot's own servo law, play hinge and dead band) with the
commanded angle held between samples; the residuals are simulated − measured angle at the
log's times, in units of ``sigma_deg``. Fitting uses the same bounded least squares as the
trials (``engine.calibrate.fit``). Every error names the file, the line and the field.
"""

from __future__ import annotations

import csv
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

from engine.errors import CalibrationError
from engine.robot import load_description
from engine.robot.options import OPTIONS, Override
from engine.robot.overrides import apply_overrides
from engine.robot.registry import find_model
from engine.robot.rig import rig_angle, rollout_rig, servo_rig

BENCH_HEADER = ["time_s", "commanded_deg", "measured_deg"]
BENCH_FIT = ("servo.kp", "servo.frictionloss", "servo.backlash_deg")


@dataclass(frozen=True)
class BenchLog:
    """A bench log: pendulum mass [kg] and length [m]; times (N,) [s]; angles (N,) [deg]."""

    path: Path
    mass: float
    length: float
    times: np.ndarray
    commanded: np.ndarray
    measured: np.ndarray


def read_bench(path: str | Path) -> BenchLog:
    """The bench log at ``path`` (CalibrationError names file, line and field)."""
    path = Path(path)
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError) as e:
        raise CalibrationError(f"{path}: cannot read bench log: {e}") from e
    m = re.match(r"#\s*pendulum\s+mass_kg=(\S+)\s+length_m=(\S+)\s*$", lines[0] if lines else "")
    if not m:
        raise CalibrationError(f"{path}:1: pendulum: first line must be "
                               "'# pendulum mass_kg=M length_m=L'")  # fmt: skip
    try:
        mass, length = float(m.group(1)), float(m.group(2))
    except ValueError:
        raise CalibrationError(f"{path}:1: pendulum: mass and length must be numbers") from None
    if not (0 < mass <= 5 and 0 < length <= 1):
        raise CalibrationError(f"{path}:1: pendulum: need 0 < mass_kg <= 5, 0 < length_m <= 1")
    rows = list(csv.reader(lines[1:]))
    if not rows or [c.strip() for c in rows[0]] != BENCH_HEADER:
        raise CalibrationError(f"{path}:2: header must be {','.join(BENCH_HEADER)}")
    data = []
    for n, row in enumerate(rows[1:], 3):
        if not "".join(row).strip():
            continue
        if len(row) != 3:
            raise CalibrationError(f"{path}:{n}: expected 3 fields, got {len(row)}")
        vals = []
        for key, cell in zip(BENCH_HEADER, row, strict=True):
            try:
                v = float(cell)
            except ValueError:
                raise CalibrationError(f"{path}:{n}: {key}: not a number: {cell!r}") from None
            if not math.isfinite(v):
                raise CalibrationError(f"{path}:{n}: {key}: not finite: {cell!r}")
            vals.append(v)
        if data and vals[0] <= data[-1][0]:
            raise CalibrationError(f"{path}:{n}: time_s: times must increase")
        data.append(vals)
    if len(data) < 10:
        raise CalibrationError(f"{path}: a bench log needs at least 10 samples, got {len(data)}")
    a = np.array(data)
    return BenchLog(path, mass, length, a[:, 0] - a[0, 0], a[:, 1], a[:, 2])


def replay(desc, log: BenchLog, joint: str = "left_knee") -> np.ndarray:
    """The rig's pendulum angle (N,) [deg] at the log's times under its commanded angles."""
    m = servo_rig(desc, joint, log.mass, log.length)
    dt = float(m.opt.timestep)
    nstep = int(math.ceil(log.times[-1] / dt)) + 1
    t = np.arange(nstep) * dt
    k = np.clip(np.searchsorted(log.times, t, side="right") - 1, 0, len(log.times) - 1)
    target = np.radians(log.commanded[k])
    m.qpos0[0] = np.radians(log.measured[0])  # start at rest where the log starts
    q = rollout_rig(m, np.repeat(target[None, :, None], m.nu, axis=2))
    th = np.degrees(rig_angle(m, q[0]))  # after step i: time (i + 1)·dt
    return np.interp(log.times, (np.arange(nstep) + 1) * dt, th, left=log.measured[0])


@dataclass(frozen=True)
class BenchFit:
    """Bench estimates (name → value), their ± and the fit's RMS [deg]."""

    values: dict[str, float]
    sigma: dict[str, float]
    rms_deg: float
    evaluations: int


def fit_bench(
    logs: Sequence[BenchLog],
    fit: Sequence[str] = BENCH_FIT,
    robot: str = "khr1-21",
    fixed: Sequence[Override] = (),
    sigma_deg: float = 0.2,
    max_nfev: int = 60,
) -> BenchFit:
    """Fit all-servo options ``fit`` (``servo.KEY``) so the rig replays ``logs``."""
    entry = find_model(robot)
    base = apply_overrides(load_description(entry.table, entry.name), fixed)
    for n in fit:
        if n not in OPTIONS or OPTIONS[n].group != "servo":
            raise CalibrationError(f"--fit {n}: a bench log fits all-servo options (servo.KEY)")
    spans = []
    for n in fit:
        p, o = base.option(n), OPTIONS[n]
        lo_b, hi_b = o.bounds
        spans.append(p.uncertainty or (lo_b + (1e-6 if o.lo_open else 0.0), hi_b))
    lo, hi = np.array(spans, float).T
    x0 = np.clip([float(base.option(n).value) for n in fit], lo + 0.01 * (hi - lo),
                 hi - 0.01 * (hi - lo))  # fmt: skip
    count = {"n": 0}

    def fun(x):
        count["n"] += 1
        desc = apply_overrides(
            base, [Override(n, float(v), "bench fit") for n, v in zip(fit, x, strict=True)]
        )
        return np.concatenate([(replay(desc, g) - g.measured) / sigma_deg for g in logs])

    res = least_squares(fun, x0, bounds=(lo, hi), x_scale=hi - lo, diff_step=0.02,
                        max_nfev=max_nfev, method="trf")  # fmt: skip
    dof = max(res.fun.size - len(fit), 1)
    cov = np.linalg.pinv(res.jac.T @ res.jac) * max(2 * res.cost / dof, 1.0)
    sd = np.sqrt(np.clip(np.diag(cov), 0, None))
    rms = float(np.sqrt(np.mean(np.square(res.fun)))) * sigma_deg
    return BenchFit(dict(zip(fit, map(float, res.x), strict=True)),
                    dict(zip(fit, map(float, sd), strict=True)), rms, count["n"])  # fmt: skip
