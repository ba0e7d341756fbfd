"""Board timing profiles: a keyframe interval τ ↔ the nearest code the board can play.

The boards store no durations: an RCB-1 pose has a speed level 0–7, an RCB-3 POS a speed code,
an RCB-4 pose a frame count (khr1.md §4). A profile says how long a pose takes for each code,
given the largest channel move m [deg] of that pose:

.. math::
    \\text{rate:}\\ d = \\max(m_0, m)\\, r_c, \\quad
    \\text{rate\\_table:}\\ d = \\max(m_0, m) / v(c), \\quad
    \\text{fixed:}\\ d = s_c, \\quad
    \\text{frames:}\\ d = c\\, T_f

and quantisation picks the code whose d is nearest to τ; the timing error is d − τ [s]. The tables
are data (``profiles/*.toml``) that a user replaces with measured values.
"""

from __future__ import annotations

import functools
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from engine.errors import FormatError

T = TypeVar("T")

PROFILES_DIR = Path(__file__).resolve().parent / "profiles"
KINDS = ("rate", "rate_table", "fixed", "frames")
BOARDS = ("rcb1", "rcb3", "rcb4")


@dataclass(frozen=True)
class TimingProfile:
    """One board's timing (and, for the RCB-3, angle-scale) table.

    Attributes:
        name: profile name (file stem).
        board: ``rcb1``, ``rcb3`` or ``rcb4``.
        kind: ``rate``, ``rate_table``, ``fixed`` or ``frames`` (module docstring).
        codes: playable codes (C,), ascending.
        table: per-code parameter (C,): s/deg (rate), deg/s (rate_table, interpolated),
            s (fixed) or s per frame × code (frames); see :meth:`durations`.
        min_move_deg: m₀, the smallest move the rate kinds time [deg].
        start_code: code written for the start pose (keyframe 0).
        units_per_90deg: RCB-3 angle scale per channel (24,) [units per 90°].
        source: where the numbers come from.
    """

    name: str
    board: str
    kind: str
    codes: tuple[int, ...]
    table: tuple[float, ...]
    min_move_deg: float
    start_code: int
    units_per_90deg: tuple[float, ...]
    source: str

    def durations(self, move_deg: float) -> np.ndarray:
        """Duration (C,) [s] of a pose under each code, for a largest move ``move_deg`` [deg]."""
        t = np.array(self.table)
        if self.kind == "rate":
            return max(self.min_move_deg, move_deg) * t
        if self.kind == "rate_table":
            return max(self.min_move_deg, move_deg) / t
        return t  # fixed, frames: independent of the move

    def duration(self, code: int, move_deg: float) -> float:
        """Duration [s] of a pose played with ``code`` whose largest move is ``move_deg``."""
        if code not in self.codes:
            raise FormatError(
                f"{self.board} profile {self.name!r}: code {code} is not playable; "
                f"playable: {self.codes[0]}…{self.codes[-1]}"
            )
        return float(self.durations(move_deg)[self.codes.index(code)])

    def durations_of(self, codes, move_deg: np.ndarray) -> np.ndarray:
        """Durations (N,) [s] of N poses played with ``codes`` (N,) whose largest moves are
        ``move_deg`` (N,) [deg] (FormatError for a code the profile cannot play)."""
        index = {c: i for i, c in enumerate(self.codes)}
        bad = [c for c in codes if c not in index]
        if bad:
            self.duration(bad[0], 0.0)  # raises, naming the code
        t = np.array(self.table)[[index[c] for c in codes]]
        m = np.maximum(self.min_move_deg, np.asarray(move_deg, dtype=float))
        if self.kind == "rate":
            return m * t
        if self.kind == "rate_table":
            return m / t
        return t

    def nearest(self, tau: float, move_deg: float) -> tuple[int, float]:
        """The code whose duration is nearest to ``tau`` [s], and that duration [s]."""
        d = self.durations(move_deg)
        i = int(np.argmin(np.abs(d - tau)))
        return self.codes[i], float(d[i])

    def quantise(self, tau: np.ndarray, move_deg: np.ndarray) -> tuple[tuple[int, ...], np.ndarray]:
        """Nearest codes (K,) and their durations (K,) [s] for intervals tau (K,) [s] whose poses
        move at most move_deg (K,) [deg]; the timing error is durations − tau."""
        tau, move = np.asarray(tau, dtype=float), np.asarray(move_deg, dtype=float)
        if tau.shape != move.shape:
            raise FormatError(f"tau {tau.shape} and move_deg {move.shape} must match")
        picks = [self.nearest(float(t), float(m)) for t, m in zip(tau, move, strict=True)]
        return tuple(c for c, _ in picks), np.array([d for _, d in picks])


def load_profile(name_or_path: str | Path) -> TimingProfile:
    """A shipped profile by name (``rcb1``, ``rcb1-wait``, ``rcb3``, ``rcb4``) or a TOML file."""
    text = str(name_or_path)
    path = Path(text) if Path(text).suffix else PROFILES_DIR / f"{text}.toml"
    if not path.is_file():
        shipped = sorted(p.stem for p in PROFILES_DIR.glob("*.toml"))
        raise FormatError(f"{text}: timing profile not found; shipped profiles: {shipped}")
    return _load(path.resolve(), path.stat().st_mtime_ns)


@functools.lru_cache(maxsize=32)
def _load(path: Path, mtime_ns: int) -> TimingProfile:
    """The parsed profile at ``path`` (cached per modification time: a replaced file reloads)."""
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as e:
        raise FormatError(f"{path}: not a readable TOML profile: {e}") from None
    return _parse(path, data)


def default_profile(board: str) -> TimingProfile:
    """The shipped default profile of ``board``."""
    return load_profile(board)


def _parse(path: Path, d: dict) -> TimingProfile:
    board, kind = _get(d, "board", str, path), _get(d, "kind", str, path)
    if board not in BOARDS:
        raise FormatError(f"{path}: board: {board!r} is not one of {list(BOARDS)}")
    if kind not in KINDS:
        raise FormatError(f"{path}: kind: {kind!r} is not one of {list(KINDS)}")
    if kind in ("rate", "fixed"):
        codes = [int(c) for c in _numbers(d, "codes", path, integer=True)]
        table = _numbers(d, "s_per_deg" if kind == "rate" else "seconds", path)
        if len(table) != len(codes):
            raise FormatError(f"{path}: codes and their table need the same length")
    else:
        lo, hi = _get(d, "code_min", int, path), _get(d, "code_max", int, path)
        if not 0 <= lo <= hi <= 255:
            raise FormatError(f"{path}: code_min…code_max must lie in 0…255, got {lo}…{hi}")
        codes = list(range(lo, hi + 1))
        if kind == "frames":
            period = _get(d, "frame_period_s", float, path)
            if period <= 0:
                raise FormatError(f"{path}: frame_period_s must be > 0, got {period}")
            table = [c * period for c in codes]
        else:
            table = _rate_table(d, path, codes)
    if len(set(codes)) != len(codes) or codes != sorted(codes) or not codes:
        raise FormatError(f"{path}: codes must be distinct and ascending")
    if min(table) <= 0:
        raise FormatError(f"{path}: every duration or rate must be > 0 (code_min ≥ 1 for frames)")
    start = _get(d, "start_code", int, path)
    if start not in codes:
        raise FormatError(f"{path}: start_code {start} is not a playable code")
    return TimingProfile(
        name=path.stem,
        board=board,
        kind=kind,
        codes=tuple(codes),
        table=tuple(float(v) for v in table),
        min_move_deg=float(d.get("min_move_deg", 0.0)),
        start_code=start,
        units_per_90deg=_scales(d, path),
        source=str(d.get("source", "")),
    )


def _rate_table(d: dict, path: Path, codes: list[int]) -> list[float]:
    xs = _numbers(d, "rate_codes", path, integer=True)
    vs = _numbers(d, "rate_deg_per_s", path)
    if len(xs) != len(vs) or len(xs) < 2 or list(xs) != sorted(set(xs)):
        raise FormatError(f"{path}: rate_codes must be ascending and match rate_deg_per_s")
    if min(vs) <= 0:
        raise FormatError(f"{path}: rate_deg_per_s must all be > 0")
    return list(np.interp(codes, xs, vs))


def _scales(d: dict, path: Path) -> tuple[float, ...]:
    base = float(d.get("units_per_90deg", 256.0))
    out = [base] * 24
    over = d.get("channel_units_per_90deg", {})
    if not isinstance(over, dict):
        raise FormatError(f"{path}: channel_units_per_90deg must be a table of channel = units")
    for key, v in over.items():
        if not key.isdigit() or not 1 <= int(key) <= 24:
            raise FormatError(f"{path}: channel_units_per_90deg: {key!r} is not a channel 1…24")
        if isinstance(v, bool) or not isinstance(v, int | float) or v <= 0:
            raise FormatError(f"{path}: channel_units_per_90deg.{key}: must be > 0, got {v!r}")
        out[int(key) - 1] = float(v)
    if base <= 0:
        raise FormatError(f"{path}: units_per_90deg must be > 0")
    return tuple(out)


def _get(d: dict, key: str, kind: type[T], path: Path) -> T:
    if key not in d:
        raise FormatError(f"{path}: missing key {key!r}")
    v: Any = d[key]
    if kind is float and isinstance(v, int) and not isinstance(v, bool):
        v = float(v)
    if not isinstance(v, kind) or isinstance(v, bool):
        raise FormatError(f"{path}: {key}: expected {kind.__name__}, got {v!r}")
    return v


def _numbers(d: dict, key: str, path: Path, integer: bool = False) -> list[float]:
    v = _get(d, key, list, path)
    kinds = (int,) if integer else (int, float)
    for i, x in enumerate(v):
        if isinstance(x, bool) or not isinstance(x, kinds):
            raise FormatError(f"{path}: {key}[{i}]: not a{'n integer' if integer else ' number'}")
    return [float(x) for x in v]
