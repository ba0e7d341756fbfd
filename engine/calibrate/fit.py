"""Fit model options to whole-robot trials by least squares over the batched engine.

Residuals: for each trial that did not fall, (predicted − measured) of the six outcome numbers,
divided by the measuring accuracy (``sigma_mm`` for x/y, ``sigma_deg`` for yaw); a predicted fall
that was not measured (or the reverse) adds ``FALL_PENALTY``. Every evaluation simulates all the
trials' motions in one batched call on the model with the candidate values set over the base
(``--set`` semantics). Continuous options are fitted within their uncertainty span (the table's;
the physical range where the table gives none) by SciPy's bounded trust-region least squares
with finite differences, started from the best point of a coarse grid over the spans (for up
to three options); a choice option (``foot.contact``) is fitted by trying each choice.
The estimate's ± is the larger of the linearised standard deviation (Jacobian, scaled by the
fit's residual variance) and the half-width of the profile interval: the cost evaluated at
``profile_points`` values across each option's span (the others at their estimates), the 1σ
interval being where χ² stays within the residual variance of its minimum (widened to the
neighbouring grid points, where the boundary lies). The linearised ± alone understates a value
the trials hardly pin down (the simulated outcome is not smooth in the values). An option is
reported as not identifiable when its interval covers more than half of its span.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from engine.calibrate.trials import Trial, predict
from engine.dynamics import DynamicModel, SimSettings
from engine.errors import CalibrationError
from engine.formats.native import load_motion
from engine.robot import load_robot
from engine.robot.options import OPTIONS, Override, resolve_name

log = logging.getLogger(__name__)
FALL_PENALTY = 10.0


@dataclass(frozen=True)
class FitResult:
    """Estimates (name → value), their ± (name → σ or nan), the fit and the predictions.

    ``predicted``/``measured``: (T, 6) per trial [mm, mm, deg, mm, mm, deg]; ``fell_*`` (T,).
    """

    base: str
    values: dict[str, object]
    sigma: dict[str, float]
    identifiable: dict[str, bool]
    spans: dict[str, tuple[float, float]]
    rms_mm: float
    rms_deg: float
    cost: float
    evaluations: int
    trials: tuple[Trial, ...]
    predicted: np.ndarray
    measured: np.ndarray
    fell_predicted: np.ndarray
    fell_measured: np.ndarray
    fixed: tuple[Override, ...] = field(default=())
    interval: dict[str, tuple[float, float]] = field(default_factory=dict)


def fit_trials(
    trials: Sequence[Trial],
    fit: Sequence[str],
    robot: str = "khr1-21",
    fixed: Sequence[Override] = (),
    sigma_mm: float = 1.0,
    sigma_deg: float = 0.5,
    max_nfev: int = 40,
    threads: int = 0,
    profile_points: int = 5,
) -> FitResult:
    """Fit the options ``fit`` (dotted names) to ``trials`` on robot ``robot`` + ``fixed``;
    ``profile_points`` (0: none) cost evaluations per fitted option bound its ± (module doc)."""
    base = load_robot(robot, overrides=fixed)
    names = list(fit)
    if not names:
        raise CalibrationError("--fit: name at least one model option to fit")
    for n in names:
        resolve_name(n, base.joints.names, f"--fit {n}")
    paths = sorted({t.motion for t in trials})
    motions = [load_motion(p, base) for p in paths]
    index = np.array([paths.index(t.motion) for t in trials])
    measured = np.array([t.outcome for t in trials])
    fell_measured = np.array([t.fell for t in trials])
    if fell_measured.all():
        raise CalibrationError("every trial fell: there are no landings to fit")
    scale = np.array([sigma_mm, sigma_mm, sigma_deg] * 2)
    choices = [n for n in names if OPTIONS[_key(n)].choices]
    cont = [n for n in names if n not in choices]
    spans = {n: _span(base, n) for n in cont}
    settings = SimSettings(nthread=threads)
    evaluations = 0

    def outcome(values: dict[str, object]):
        nonlocal evaluations
        evaluations += 1
        sets = tuple(fixed) + tuple(Override(k, v, f"calibrate {k}") for k, v in values.items())
        model = DynamicModel(load_robot(robot, overrides=sets), settings)
        return predict(model, motions)

    def residuals(values: dict[str, object]) -> np.ndarray:
        pred, fell = outcome(values)
        r = (pred[index] - measured) / scale
        r[fell_measured] = 0.0  # a fall's feet are not compared
        miss = (fell[index] != fell_measured).astype(float) * FALL_PENALTY
        return np.concatenate([r.ravel(), miss])

    best = None
    for choice in _product(base, choices):
        lo = np.array([spans[n][0] for n in cont])
        hi = np.array([spans[n][1] for n in cont])
        x0 = np.clip([float(base.description.option(_key(n)).value) if "." not in n[6:]
                      else float(_joint_value(base, n)) for n in cont], lo, hi)  # fmt: skip
        x0 = np.minimum(np.maximum(x0, lo + 0.01 * (hi - lo)), hi - 0.01 * (hi - lo))

        def fun(x, choice=choice):
            return residuals({**choice, **dict(zip(cont, (float(v) for v in x), strict=True))})

        if cont:
            x0 = _coarse_start(fun, x0, lo, hi)
            res = least_squares(fun, x0, bounds=(lo, hi), x_scale=hi - lo, diff_step=0.02,
                                max_nfev=max_nfev, method="trf")  # fmt: skip
            x, cost, jac = res.x, float(res.cost), res.jac
        else:
            x, jac = x0, np.zeros((0, 0))
            cost = 0.5 * float(np.sum(fun(x0) ** 2))
        log.info(
            "calibrate %s: cost %.4g at %s", choice or "-", cost, dict(zip(cont, x, strict=True))
        )
        if best is None or cost < best[0]:
            best = (cost, choice, x, jac)
    if best is None:
        raise CalibrationError("calibrate: no candidate model was fitted")
    cost, choice, x, jac = best
    values: dict[str, object] = {**choice, **dict(zip(cont, (float(v) for v in x), strict=True))}
    sigma = _sigma(jac, cost, cont, len(trials) * 6)
    s2 = max(2.0 * cost / max(len(trials) * 6 - len(cont), 1), 1.0)
    interval: dict[str, tuple[float, float]] = {}
    for i, n in enumerate(cont if profile_points > 0 else []):
        grid = np.linspace(spans[n][0], spans[n][1], profile_points)
        chi2 = []
        for g in grid:
            xi = np.array(x, dtype=float)
            xi[i] = g
            r = residuals({**choice, **dict(zip(cont, (float(v) for v in xi), strict=True))})
            chi2.append(float(np.sum(r**2)))
        interval[n] = profile_interval(grid, np.array(chi2), float(x[i]), 2.0 * cost, s2)
        sigma[n] = max(sigma[n], 0.5 * (interval[n][1] - interval[n][0]))
        log.info("calibrate %s: profile χ² %s → 1σ interval %s", n, np.round(chi2, 2), interval[n])
    pred, fell = outcome(values)
    ok = ~fell_measured
    err = pred[index] - measured
    rms_mm = _rms(err[ok][:, [0, 1, 3, 4]])
    rms_deg = _rms(err[ok][:, [2, 5]])
    ident = {n: bool(math.isfinite(sigma[n]) and sigma[n] < spans[n][1] - spans[n][0]
                     and (n not in interval or interval[n][1] - interval[n][0]
                          <= 0.5 * (spans[n][1] - spans[n][0])))
             for n in cont}  # fmt: skip
    ident |= {n: True for n in choices}
    sigma |= {n: math.nan for n in choices}
    return FitResult(robot, values, sigma, ident, spans, rms_mm, rms_deg, cost, evaluations,
                     tuple(trials), pred[index], measured, fell[index], fell_measured,
                     tuple(fixed), interval)  # fmt: skip


def profile_interval(
    grid: np.ndarray, chi2: np.ndarray, x: float, chi2_min: float, s2: float
) -> tuple[float, float]:
    """The 1σ interval of an option from χ² (K,) at the values ``grid`` (K,, ascending) and its
    minimum ``chi2_min`` at the estimate ``x``: from the lowest to the highest value whose χ² is
    within ``s2`` of the minimum, each end moved out to where χ² crosses that level (linearly
    between it and its outside neighbour; the span's end if it has none)."""
    v = np.append(grid, x)
    c = np.append(chi2, chi2_min)
    order = np.argsort(v, kind="stable")
    v, c = v[order], c[order]
    level = chi2_min + s2
    inside = np.flatnonzero(c <= level)
    ends = []
    for i, j in ((int(inside.min()), -1), (int(inside.max()), 1)):
        k = i + j
        if k < 0 or k >= v.size:
            ends.append(float(v[i]))
            continue
        w = (level - c[i]) / max(c[k] - c[i], 1e-12)
        ends.append(float(v[i] + np.clip(w, 0.0, 1.0) * (v[k] - v[i])))
    return (ends[0], ends[1])


def _coarse_start(fun, x0: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The best of the table's values and a coarse grid over the spans (the simulated outcome
    is not smooth enough for finite differences to find a far minimum from the table's values).
    """
    n = len(x0)
    per = 5 if n == 1 else 3 if n <= 3 else 1
    if per == 1:
        return x0
    axes = [
        np.linspace(a + 0.05 * (b - a), b - 0.05 * (b - a), per)
        for a, b in zip(lo, hi, strict=True)
    ]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, n)
    best, best_cost = x0, float(np.sum(fun(x0) ** 2))
    for x in grid:
        cost = float(np.sum(fun(x) ** 2))
        if cost < best_cost:
            best, best_cost = x, cost
    return best


def _key(name: str) -> str:
    parts = name.split(".")
    return f"servo.{parts[2]}" if len(parts) == 3 else name


def _joint_value(robot, name: str) -> float:
    _, joint, key = name.split(".")
    return float(robot.description.servo_value(joint, key))


def _span(robot, name: str) -> tuple[float, float]:
    key = _key(name)
    p = robot.description.option(key)
    if p.uncertainty:
        return (float(p.uncertainty[0]), float(p.uncertainty[1]))
    o = OPTIONS[key]
    lo, hi = o.bounds
    return (lo + (1e-6 if o.lo_open else 0.0), hi)


def _product(robot, choices: list[str]) -> list[dict[str, object]]:
    out: list[dict[str, object]] = [{}]
    for n in choices:
        out = [{**c, n: v} for c in out for v in OPTIONS[n].choices]
    return out


def _sigma(jac: np.ndarray, cost: float, names: list[str], m: int) -> dict[str, float]:
    if not names:
        return {}
    dof = max(m - len(names), 1)
    s2 = max(2.0 * cost / dof, 1.0)  # residuals are in units of the measuring accuracy
    try:
        cov = np.linalg.pinv(jac.T @ jac) * s2
        sd = np.sqrt(np.clip(np.diag(cov), 0.0, None))
        sd[np.linalg.norm(jac, axis=0) < 1e-9] = math.inf
    except np.linalg.LinAlgError:
        sd = np.full(len(names), math.inf)
    return {n: float(v) for n, v in zip(names, sd, strict=True)}


def _rms(a: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(a)))) if a.size else math.nan
