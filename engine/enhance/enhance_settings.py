"""The enhancer's settings: typed defaults, validation with clear messages, JSON round-trip."""

from __future__ import annotations

import dataclasses
import math
import numbers
from dataclasses import dataclass, fields
from typing import Any

from engine.budgets import check_enhance_settings, is_finite, shown
from engine.errors import EnhanceError, RobustError
from engine.measure.grid import MeasureSettings
from engine.robust.ranges import ROBUST_MAX, RobustRanges

METHODS = ("lm", "nlcg")
JACOBIANS = ("fd", "broyden")  # engine/enhance/broyden.py
JACOBIAN_REFRESH_MAX = 1000


@dataclass(frozen=True)
class EnhanceSettings:
    """How to enhance a motion (units in the names: rad, s).

    Masks: ``free_keyframes`` are keyframe indices 1…K whose angles may change (None: 1…K−1, the
    paper's default with the first and last fixed; keyframe 0, the start pose, is always fixed);
    ``free_joints`` are joint names (None: all); ``free_intervals`` are interval indices 1…K,
    interval k ending at keyframe k (None: all; ``()`` fixes every τ).

    Scaling: the optimisers work on z = (x − x₀)/s with s = ``scale_theta`` [rad] for angles and
    ``scale_tau`` [s] for intervals; finite-difference steps are physical (``fd_step_theta`` [rad],
    ``fd_step_tau`` [s]).

    Norm: every motion is scored against Γ_Kin of the motion as authored on the grid 0…T₀ +
    ``settle_time`` [s] every ``sample_dt`` [s]; ``weights`` is {"position": 1/m, "orientation":
    1/rad, "groups": {group: [position, orientation]}} (default 1 and 0.1, the paper's).

    ``subdivide`` p: refine the motion first, each interval split into p equal ones with
    linearly interpolated keyframes (same servo targets, same χ; more free keyframes), so the
    result has p·K phases; masks then index the refined motion. Linear motions only.

    ``export_aware``: simulate the motion as the board will play it after export to
    ``export_format`` (default ``hth-csv``) with timing profile ``export_profile`` (a shipped
    name or TOML path; default the board's): whole degrees, speed codes, slow keyframes as
    sub-poses (engine/formats/khr1/playback.py); ``motion`` of the result stays the decision
    motion, ``played`` its export. Needs
    ``fd_step_theta`` of at least one degree. ``check_derivatives``: compare forward with central
    differences at the start (reported as EnhanceResult.derivative_error). ``seed`` is recorded
    for reproducibility; both methods are deterministic for a fixed machine.

    ``robust`` N ≥ 1: minimise f = mean χ + ``robust_lambda``·(standard deviation of χ) over N
    models drawn once per run with ``robust_seed`` from ``robust_ranges`` ({"friction": [lo, hi],
    "mass", "kp", "stall": factor spans, "tilt_deg": the largest floor tilt}; None: the defaults,
    narrowed by a calibration overlay's fitted uncertainty); a fall in any model is a fall
    (engine/robust/objective.py; χ in the trace and the result is then f). 0: the nominal model.

    ``jacobian`` (lm only; nlcg always differences): ``"fd"`` a full finite-difference Jacobian
    at every iterate, ``"broyden"`` one, then Broyden secant updates from the trial points,
    re-differenced at the latest after ``jacobian_refresh`` iterations (1…1000) or when the
    updated matrix misleads a step (engine/enhance/broyden.py). ``linearise`` (lm, nominal
    model): every full Jacobian takes the angle columns whose servo targets settle before the
    first change of support from the dynamics linearised along the iterate's run, the rest by
    finite differences (engine/enhance/linearised.py; off by default, see
    docs/enhancer-goals.md for what it saves); such a matrix never stops the run: before a
    stop every column is differenced once.
    """

    method: str = "lm"
    max_iter: int = 30
    time_limit: float | None = None
    fd_step_theta: float = 2e-3
    fd_step_tau: float = 2e-3
    scale_theta: float = 0.02
    scale_tau: float = 0.02
    free_keyframes: tuple[int, ...] | None = None
    free_joints: tuple[str, ...] | None = None
    free_intervals: tuple[int, ...] | None = None
    tau_min: float = 0.02
    tau_max: float = 5.0
    fixed_duration: bool = False
    gtol: float = 1e-6
    ftol: float = 1e-4
    initial_step: float = 1.0
    line_search_points: int = 4
    lm_damping: float = 1e-2
    weights: dict | None = None
    export_aware: bool = False
    export_format: str | None = None
    export_profile: str | None = None
    check_derivatives: bool = False
    seed: int = 0
    threads: int | None = None
    settle_time: float = MeasureSettings.settle_time
    sample_dt: float = MeasureSettings.sample_dt
    subdivide: int = 1
    robust: int = 0
    robust_seed: int = 0
    robust_lambda: float = 0.0
    robust_ranges: dict | None = None
    jacobian: str = "fd"
    jacobian_refresh: int = 8
    linearise: bool = False

    def __post_init__(self) -> None:
        for name in ("free_keyframes", "free_joints", "free_intervals"):
            v = getattr(self, name)
            if v is not None and not isinstance(v, tuple):
                if isinstance(v, str | bytes | dict) or not hasattr(v, "__iter__"):
                    raise EnhanceError(f"{name} must be a list or null, got {v!r}")
                object.__setattr__(self, name, tuple(v))

    def validate(self) -> EnhanceSettings:
        """Raise EnhanceError naming the bad setting and value; returns self when all is well."""
        _check_types(self)
        if self.method not in METHODS:
            raise EnhanceError(f"unknown method {self.method!r}; methods: {list(METHODS)}")
        if not isinstance(self.max_iter, int) or self.max_iter < 0:
            raise EnhanceError(f"max_iter must be an integer >= 0, got {self.max_iter!r}")
        if self.time_limit is not None:
            _positive("time_limit", self.time_limit)
        for name in ("fd_step_theta", "fd_step_tau", "scale_theta", "scale_tau", "initial_step"):
            _positive(name, getattr(self, name))
        for name in ("gtol", "ftol", "lm_damping"):
            _non_negative(name, getattr(self, name))
        _positive("tau_min", self.tau_min)
        _positive("tau_max", self.tau_max)
        _positive("sample_dt", self.sample_dt)
        _non_negative("settle_time", self.settle_time)
        if not self.tau_max > self.tau_min:
            raise EnhanceError(f"tau_max ({self.tau_max}) must exceed tau_min ({self.tau_min})")
        if not isinstance(self.line_search_points, int) or self.line_search_points < 1:
            raise EnhanceError(
                f"line_search_points must be an integer >= 1, got {self.line_search_points!r}"
            )
        if (
            not isinstance(self.subdivide, int)
            or isinstance(self.subdivide, bool)
            or (self.subdivide < 1)
        ):
            raise EnhanceError(f"subdivide must be an integer >= 1, got {self.subdivide!r}")
        _check_linearise(self)
        if self.jacobian not in JACOBIANS:
            raise EnhanceError(f"unknown jacobian {self.jacobian!r}; jacobians: {list(JACOBIANS)}")
        if not 1 <= self.jacobian_refresh <= JACOBIAN_REFRESH_MAX:
            raise EnhanceError(
                f"jacobian_refresh must be an integer in [1, {JACOBIAN_REFRESH_MAX}] iterations, "
                f"got {self.jacobian_refresh!r}"
            )
        if self.threads is not None and (not isinstance(self.threads, int) or self.threads < 1):
            raise EnhanceError(f"threads must be an integer >= 1 or None, got {self.threads!r}")
        if self.export_aware and self.fd_step_theta < math.radians(1.0) - 1e-12:
            raise EnhanceError(
                f"export_aware needs fd_step_theta >= 1 degree ({math.radians(1.0):.5f} rad): the "
                f"board stores whole degrees, got {self.fd_step_theta!r} rad"
            )
        for name in ("free_keyframes", "free_joints", "free_intervals"):
            v = getattr(self, name)
            if v is not None and name != "free_intervals" and len(v) == 0:
                raise EnhanceError(f"empty mask: {name} is () — nothing of that kind may change")
        if self.free_keyframes is not None and any(k < 1 for k in self.free_keyframes):
            raise EnhanceError(
                f"free_keyframes {list(self.free_keyframes)}: keyframe 0 is the start pose and "
                "stays fixed; use indices 1…K"
            )
        if self.free_intervals is not None and any(k < 1 for k in self.free_intervals):
            raise EnhanceError(
                f"free_intervals {list(self.free_intervals)}: intervals are numbered 1…K"
            )
        if isinstance(self.robust, bool) or not 0 <= self.robust <= ROBUST_MAX:
            raise EnhanceError(
                f"robust must be an integer in [0, {ROBUST_MAX}] models, got {shown(self.robust)}"
            )
        _non_negative("robust_lambda", self.robust_lambda)
        if not -(2**63) <= self.robust_seed <= 2**63 - 1:
            raise EnhanceError(
                f"robust_seed must be a 64-bit integer, got {shown(self.robust_seed)}"
            )
        if self.robust_ranges is not None:
            try:
                RobustRanges.from_dict(self.robust_ranges)
            except RobustError as e:
                raise EnhanceError(f"robust_ranges: {e}") from e
        check_enhance_settings(self)  # the ranges that size a run (engine/budgets.py)
        return self

    def to_dict(self) -> dict:
        """JSON-ready dict (tuples become lists)."""
        out = {}
        for f in fields(self):
            v = getattr(self, f.name)
            out[f.name] = list(v) if isinstance(v, tuple) else v
        return out

    @classmethod
    def from_dict(cls, data: dict) -> EnhanceSettings:
        """Settings from a dict as written by to_dict; unknown keys are an EnhanceError."""
        if not isinstance(data, dict):
            raise EnhanceError(f"enhance settings must be a JSON object, got {type(data).__name__}")
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise EnhanceError(f"unknown enhance setting(s) {unknown}; settings: {sorted(known)}")
        kw: dict[str, Any] = {k: tuple(v) if isinstance(v, list) else v for k, v in data.items()}
        return cls(**kw)

    def replace(self, **changes: Any) -> EnhanceSettings:
        """A copy with some settings changed."""
        return dataclasses.replace(self, **changes)


def _check_linearise(s: EnhanceSettings) -> None:
    if s.linearise and (s.method != "lm" or s.robust):
        raise EnhanceError(
            f"linearise applies to lm on the nominal model, got method {s.method!r}, "
            f"robust {s.robust!r}"
        )


def _positive(name: str, v) -> None:
    if not isinstance(v, int | float) or not is_finite(v) or v <= 0:
        raise EnhanceError(f"{name} must be a finite number > 0, got {shown(v)}")


def _non_negative(name: str, v) -> None:
    if not isinstance(v, int | float) or not is_finite(v) or v < 0:
        raise EnhanceError(f"{name} must be a finite number >= 0, got {shown(v)}")


_INTS = (
    "max_iter",
    "line_search_points",
    "seed",
    "subdivide",
    "robust",
    "robust_seed",
    "jacobian_refresh",
)
_BOOLS = ("fixed_duration", "export_aware", "check_derivatives", "linearise")


def _check_types(s: EnhanceSettings) -> None:
    """Refuse a setting of the wrong JSON type (e.g. from a --settings file), naming it."""
    for name in _INTS + (("threads",) if s.threads is not None else ()):
        v = getattr(s, name)
        if not isinstance(v, numbers.Integral) or isinstance(v, bool):
            raise EnhanceError(f"{name} must be an integer, got {v!r}")
    for name in _BOOLS:
        if not isinstance(getattr(s, name), bool):
            raise EnhanceError(f"{name} must be true or false, got {getattr(s, name)!r}")
    if not isinstance(s.jacobian, str):
        raise EnhanceError(
            f"jacobian must be a string, one of {list(JACOBIANS)}, got {s.jacobian!r}"
        )
    if not isinstance(s.method, str):
        raise EnhanceError(f"method must be a string, one of {list(METHODS)}, got {s.method!r}")
    for name, kind in (("free_keyframes", int), ("free_intervals", int), ("free_joints", str)):
        v = getattr(s, name)
        kinds = numbers.Integral if kind is int else str
        if v is not None and any(not isinstance(x, kinds) or isinstance(x, bool) for x in v):
            what = "integers" if kind is int else "joint names"
            raise EnhanceError(f"{name} must be a list of {what} or null, got {list(v)!r}")
    if s.weights is not None and not isinstance(s.weights, dict):
        raise EnhanceError(f"weights must be an object or null, got {s.weights!r}")
    if s.export_format is not None and not isinstance(s.export_format, str):
        raise EnhanceError(f"export_format must be a format name or null, got {s.export_format!r}")
