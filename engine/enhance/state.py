"""The optimiser's state after an iteration: what a resumed run needs to continue exactly.

A run resumed from an :class:`OptimiserState` (``enhance(..., resume=state)``) takes the same
steps as the run that wrote it would have taken, so it ends with the same χ bit for bit (for the
same thread count): the state holds the current iterate (z, χ, residuals, exactly), the method's
own memory (Levenberg–Marquardt's damping μ; PR+ conjugate gradient's previous gradient,
direction and step) and, if the run decided to stop after this iteration, why. Arrays are
written as base64 of little-endian float64, so the JSON form round-trips every bit (NaN and ±inf
included).
"""

from __future__ import annotations

import base64
import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from engine.enhance.result import Status
from engine.errors import EnhanceError


def array_to_json(a: np.ndarray) -> dict[str, Any]:
    """A float64 array → {"shape": [...], "f8": base64} (exact, JSON-safe)."""
    a = np.ascontiguousarray(a, dtype="<f8")
    return {"shape": list(a.shape), "f8": base64.b64encode(a.tobytes()).decode("ascii")}


def array_from_json(d: dict[str, Any]) -> np.ndarray:
    """The array written by :func:`array_to_json` (a new, writable float64 array)."""
    raw = base64.b64decode(d["f8"].encode("ascii"), validate=True)
    return np.frombuffer(raw, dtype="<f8").reshape(tuple(int(s) for s in d["shape"])).copy()


def _opt_array_to_json(a: np.ndarray | None) -> dict[str, Any] | None:
    return None if a is None else array_to_json(a)


def _opt_array_from_json(d: dict[str, Any] | None) -> np.ndarray | None:
    return None if d is None else array_from_json(d)


COLUMNS_ENTRY = -2  # an entry of BroydenMemory.iterations that differenced columns again


@dataclass(frozen=True, eq=False)
class BroydenMemory:
    """What rebuilds a Broyden-updated Jacobian exactly (engine/enhance/broyden.py).

    Attributes:
        z, chi, residuals: the iterate (n,), its χ and residuals (m,) where the last full
            finite-difference Jacobian was taken.
        iterations: what happened since, in order: (zs (B, n), index of the accepted trial or
            −1 when the batch found nothing lower) per trial batch, or (columns (1, k) as
            floats, COLUMNS_ENTRY) where those columns were differenced again.
        stale: the model is to be re-differenced in full at the next iteration.
        stalled: some of its columns are to be differenced again at the next iteration.
        fresh_decrease: relative χ decrease of the last step taken right after differencing.
        exact: the full Jacobian differenced every column (``linearise`` then linearised none).
    """

    z: np.ndarray
    chi: float
    residuals: np.ndarray
    iterations: tuple[tuple[np.ndarray, int], ...]
    stale: bool = False
    stalled: bool = False
    fresh_decrease: float = 0.0
    exact: bool = False

    @property
    def age(self) -> int:
        """Iterations (accepted batches) since the last full Jacobian."""
        return sum(1 for _, a in self.iterations if a >= 0)

    def _with(self, **kw: Any) -> BroydenMemory:
        return dataclasses.replace(self, **kw)

    def with_batch(self, zs: np.ndarray, accepted: int) -> BroydenMemory:
        """This memory with one more trial batch."""
        return self._with(iterations=(*self.iterations, (np.array(zs, dtype=float), int(accepted))))

    def with_columns(self, cols: np.ndarray) -> BroydenMemory:
        """This memory after differencing ``cols`` again (no longer stalled)."""
        entry = (np.asarray(cols, dtype=float).reshape(1, -1), COLUMNS_ENTRY)
        return self._with(iterations=(*self.iterations, entry), stalled=False)

    def with_decrease(self, decrease: float) -> BroydenMemory:
        """This memory with the relative decrease of a step right after differencing."""
        return self._with(fresh_decrease=float(decrease))

    def stale_copy(self) -> BroydenMemory:
        """This memory marked for a full re-differencing."""
        return self._with(stale=True)

    def stalled_copy(self) -> BroydenMemory:
        """This memory marked for differencing its largest columns again."""
        return self._with(stalled=True)

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dict (exact)."""
        return {
            "z": array_to_json(self.z),
            "chi": array_to_json(np.array([self.chi, self.fresh_decrease])),
            "residuals": array_to_json(self.residuals),
            "iterations": [[array_to_json(zs), int(a)] for zs, a in self.iterations],
            "stale": bool(self.stale),
            "stalled": bool(self.stalled),
        } | ({"exact": True} if self.exact else {})

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> BroydenMemory:
        """From :meth:`to_dict`."""
        chi, decrease = array_from_json(d["chi"])
        return cls(
            z=array_from_json(d["z"]),
            chi=float(chi),
            residuals=array_from_json(d["residuals"]),
            iterations=tuple((array_from_json(zs), int(a)) for zs, a in d["iterations"]),
            stale=bool(d["stale"]),
            stalled=bool(d["stalled"]),
            fresh_decrease=float(decrease),
            exact=bool(d.get("exact", False)),
        )


@dataclass(frozen=True, eq=False)
class LMState:
    """Levenberg–Marquardt's memory between iterations: the damping factor μ (dimensionless),
    with ``jacobian="broyden"`` what rebuilds its updated Jacobian (None with "fd"), and
    whether the next full Jacobian is to difference every column (``linearise``)."""

    mu: float
    jacobian: BroydenMemory | None = None
    exact_next: bool = False

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dict."""
        out: dict[str, Any] = {"mu": float(self.mu)}
        if self.jacobian is not None:
            out["jacobian"] = self.jacobian.to_dict()
        if self.exact_next:
            out["exact_next"] = True
        return out

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> LMState:
        """From :meth:`to_dict`."""
        jac = d.get("jacobian")
        return cls(
            mu=float(d["mu"]),
            jacobian=None if jac is None else BroydenMemory.from_dict(jac),
            exact_next=bool(d.get("exact_next", False)),
        )


@dataclass(frozen=True, eq=False)
class CGState:
    """PR+ conjugate gradient's memory: previous projected gradient (n,), direction (n,) in z
    units and accepted step length α (None before the first step or after a restart)."""

    g_prev: np.ndarray | None
    d_prev: np.ndarray | None
    alpha_prev: float | None

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dict."""
        return {
            "g_prev": _opt_array_to_json(self.g_prev),
            "d_prev": _opt_array_to_json(self.d_prev),
            "alpha_prev": None if self.alpha_prev is None else float(self.alpha_prev),
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> CGState:
        """From :meth:`to_dict`."""
        alpha = d.get("alpha_prev")
        return cls(
            g_prev=_opt_array_from_json(d.get("g_prev")),
            d_prev=_opt_array_from_json(d.get("d_prev")),
            alpha_prev=None if alpha is None else float(alpha),
        )


METHOD_STATES: dict[str, type[LMState] | type[CGState]] = {"lm": LMState, "nlcg": CGState}


@dataclass(frozen=True, eq=False)
class OptimiserState:
    """Where a run stands after iteration ``iteration`` (0: the initial motion was scored).

    Attributes:
        method: "lm" or "nlcg" (the state belongs to that method).
        iteration: iterations done so far (the next one is ``iteration + 1``).
        z: (n,) scaled decision vector of the current (best) iterate.
        chi: χ at z.
        residuals: (m,) residuals at z (Σ r² = χ²), or None if the evaluator has none.
        chi_initial: χ of the initial motion (iteration 0).
        method_state: the method's own memory (LMState or CGState).
        stop: the status the run stopped with after this iteration, or None if it goes on.
    """

    method: str
    iteration: int
    z: np.ndarray
    chi: float
    residuals: np.ndarray | None
    chi_initial: float
    method_state: LMState | CGState
    stop: Status | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dict (exact: floats as repr, arrays as base64 float64)."""
        return {
            "method": self.method,
            "iteration": int(self.iteration),
            "z": array_to_json(self.z),
            "chi": array_to_json(np.array([self.chi, self.chi_initial])),
            "residuals": _opt_array_to_json(self.residuals),
            "method_state": self.method_state.to_dict(),
            "stop": None if self.stop is None else self.stop.value,
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> OptimiserState:
        """From :meth:`to_dict`; EnhanceError if it is not one."""
        try:
            method = str(d["method"])
            chi, chi_initial = array_from_json(d["chi"])
            return cls(
                method=method,
                iteration=int(d["iteration"]),
                z=array_from_json(d["z"]),
                chi=float(chi),
                residuals=_opt_array_from_json(d.get("residuals")),
                chi_initial=float(chi_initial),
                method_state=METHOD_STATES[method].from_dict(d["method_state"]),
                stop=None if d.get("stop") is None else Status(d["stop"]),
            )
        except (KeyError, TypeError, ValueError, AttributeError) as e:
            raise EnhanceError(f"not an optimiser state: {type(e).__name__}: {e}") from e
