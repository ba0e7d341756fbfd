"""The Jacobian Levenberg–Marquardt steps with: full finite differences, or Broyden updates.

``jacobian="fd"`` differences every column at every iterate (one simulation per free
component). ``jacobian="broyden"`` differences once, then corrects the matrix after every
batch of trial points with Broyden's ("good") secant update, for all trials of the batch at
once:

.. math::
    J \\leftarrow J + (\\Delta R - J\\,\\Delta Z)(\\Delta Z^T \\Delta Z)^{-1} \\Delta Z^T

(ΔZ (n, q): trials − iterate in scaled units, ΔR (m, q) their residual changes), and keeps G =
JᵀJ (n, n) up to date with the same low-rank algebra, so an iteration costs the trial
simulations plus a few passes over J (m, n). The matrix is re-differenced when it is
``jacobian_refresh`` iterations old, when its steps find nothing lower, or when an accepted step
gained less than a tenth of what the model predicted. When an updated step lowers χ by less than
a quarter of what the last differenced step did (the model has gone stale where it matters),
only the third of the columns with the largest norm (the variables whose recent effect was
largest) is differenced again; the others keep their updated values. With ``linearise``, a
matrix with linearised columns never stops the run: where its steps find nothing lower (or
too little), every column is differenced once before the run may stop.

Exact resume: the state holds where the last full Jacobian was taken (z, χ, residuals) and the
trial batches since; a resumed run re-simulates those (deterministic for a thread count), so
its matrix is the uninterrupted run's bit for bit, at the price of one gradient's simulations.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import blas

from engine.enhance.evaluator import Budget, Evaluator, Point, run_batch
from engine.enhance.gradient import fd_gradient
from engine.enhance.linearised import Lineariser, hybrid_jacobian
from engine.enhance.space import DecisionSpace
from engine.enhance.state import COLUMNS_ENTRY, BroydenMemory

POOR_GAIN = 0.1  # actual / predicted decrease of χ² below this: re-difference
STALL = 0.25  # relative decrease below this share of the last differenced step's: columns
SECANT_RCOND = 1e-2  # trial directions below this share of the largest singular value: unused
COLUMNS = 1 / 3  # share of the columns (largest norm first) a stalled model differences


class JacobianModel:
    """J (m, n) of the residuals at the current iterate, its Gram matrix and dropped columns."""

    def __init__(self, evaluate: Evaluator, space: DecisionSpace, kind: str, refresh: int,
                 linearise: bool = False):  # fmt: skip
        self.evaluate, self.space = evaluate, space
        self.lineariser = Lineariser(evaluate) if linearise else None
        self.kind, self.refresh = kind, max(int(refresh), 1)
        self.jac: np.ndarray | None = None  # (m, n)
        self.gram: np.ndarray | None = None  # JᵀJ (n, n)
        self.dropped = np.zeros(space.n, dtype=bool)
        self.linearised = np.zeros(space.n, dtype=bool)  # last full J: columns not differenced
        self.exact_next = False  # the next full Jacobian differences every column (linearise)
        self.memory: BroydenMemory | None = None  # what rebuilds jac exactly
        self.pending: BroydenMemory | None = None  # restored, not yet rebuilt
        self.fresh = False  # jac is a full finite-difference Jacobian at the current iterate
        self.partial = False  # some of its columns were just differenced again
        self._chosen_last = np.zeros(0, dtype=int)
        self.full_count = 0  # full finite-difference Jacobians taken (for reports)

    @property
    def trusted(self) -> bool:
        """Whether a step of the current matrix may stop the run: a full Jacobian just taken,
        with no linearised column (a linearised matrix that finds nothing lower is differenced
        in full before the run stops: the linearisation is inexact away from the first iterate)."""
        return self.fresh and not self.linearised.any()

    def get(self, point: Point, budget: Budget) -> tuple[np.ndarray, np.ndarray, bool]:
        """(J (m, n), dropped (n,), fresh) at ``point``; differences or rebuilds as needed."""
        if self.kind == "fd":
            jac, dropped = self._full(point, budget)
            self.full_count += 1
            self.fresh = True
            return jac, dropped, True
        if self.pending is not None:
            self._rebuild(self.pending, budget)
            self.pending = None
        mem = self.memory
        if self.jac is None or mem is None or mem.stale or mem.age >= self.refresh:
            self._difference(point, budget)
        elif mem.stalled:
            self._columns(point, self._chosen(), budget)
            self.memory = mem.with_columns(self._chosen_last)
        assert self.jac is not None  # _difference (or an earlier call) set it
        return self.jac, self.dropped, self.fresh

    def observe(self, point: Point, trials: list[Point], accepted: int) -> None:
        """Secant updates from one batch of ``trials`` around ``point`` (accepted: index or −1)."""
        if self.kind == "fd" or self.memory is None:
            return
        was_fresh = self.fresh or self.partial
        self._secant(point, trials)
        mem = self.memory.with_batch(np.array([p.z for p in trials]), accepted)
        if accepted >= 0:
            drop = (point.chi - trials[accepted].chi) / max(point.chi, 1e-300)
            if was_fresh:
                mem = mem.with_decrease(drop)
            elif drop < STALL * mem.fresh_decrease:
                mem = mem.stalled_copy()
        self.memory = mem
        self.fresh = self.partial = False

    def invalidate(self, exact: bool = False) -> None:
        """Re-difference at the next :meth:`get` (the model misled the last step); ``exact``:
        every column by finite differences, none linearised."""
        self.exact_next = self.exact_next or exact
        if self.memory is not None:
            self.memory = self.memory.stale_copy()

    def predicted_gain(self, point: Point, new: Point, jr: np.ndarray) -> float:
        """Actual over model-predicted decrease of χ² for the step point → new (1 for fd).

        ``jr`` = Jᵀr at ``point`` (n,): the prediction −2 jrᵀΔz − Δzᵀ G Δz needs no pass over J.
        """
        if self.kind == "fd" or self.gram is None:
            return 1.0
        dz = new.z - point.z
        pred = float(-2.0 * jr @ dz - dz @ self.gram @ dz)
        actual = float(point.chi**2 - new.chi**2)
        return actual / pred if pred > 0 else 1.0

    def _full(self, point: Point, budget: Budget) -> tuple[np.ndarray, np.ndarray]:
        """A full Jacobian (m, n) and its dropped columns (n,): differenced, or hybrid."""
        exact, self.exact_next = self.exact_next, False
        if self.lineariser is not None and not exact:
            jac, dropped, self.linearised = hybrid_jacobian(self.lineariser, self.space, point,
                                                            budget)  # fmt: skip
            return jac, dropped
        self.linearised = np.zeros(self.space.n, dtype=bool)
        fd = fd_gradient(self.evaluate, self.space, point, budget)
        assert fd.jac is not None  # lm points carry residuals
        return fd.jac, fd.dropped

    def _difference(self, point: Point, budget: Budget) -> None:
        exact = self.exact_next and self.lineariser is not None
        jac, dropped = self._full(point, budget)
        self.full_count += 1
        assert point.residuals is not None
        self.jac = np.asfortranarray(jac)  # updated in place: a fresh array (no copy if F-ordered)
        self.gram = self.jac.T @ self.jac
        self.dropped = dropped.copy()
        self.memory = BroydenMemory(point.z.copy(), point.chi, point.residuals.copy(), (),
                                    exact=exact)  # fmt: skip
        self.fresh, self.partial = True, False

    def _chosen(self) -> np.ndarray:
        """The columns a stalled model differences again: the largest norms (ties by index)."""
        assert self.jac is not None
        norms = np.linalg.norm(self.jac, axis=0)
        k = max(1, round(COLUMNS * self.space.n))
        self._chosen_last = np.sort(np.argsort(-norms, kind="stable")[:k])
        return self._chosen_last

    def _columns(self, point: Point, cols: np.ndarray, budget: Budget) -> None:
        """Forward differences of the residuals in ``cols`` only (the paper's fall rule)."""
        assert self.jac is not None and self.gram is not None and point.residuals is not None
        sp = self.space
        h, z = sp.fd_step[cols], point.z
        sign = np.where(z[cols] + h <= sp.upper[cols], 1.0, -1.0)
        dz = np.eye(sp.n)[cols] * (sign * h)[:, None]
        probes = run_batch(self.evaluate, budget, z + dz, point, probes=True)
        room = np.where(sign > 0, z[cols] - h >= sp.lower[cols], z[cols] + h <= sp.upper[cols])
        for k, p in enumerate(probes):
            if p.fell and room[k]:  # the other side, as fd_gradient does; dropped if it falls
                again = run_batch(self.evaluate, budget, z - dz[k], point, probes=True)[0]
                probes[k], sign[k] = again, -sign[k]
        for k, (i, p) in enumerate(zip(cols, probes, strict=True)):
            self.dropped[i] = p.fell or p.residuals is None
            self.jac[:, i] = (
                0.0 if self.dropped[i] else (p.residuals - point.residuals) / (sign[k] * h[k])
            )
        cross = self.jac.T @ self.jac[:, cols]  # (n, k): the Gram matrix's changed rows/columns
        self.gram[:, cols] = cross
        self.gram[cols, :] = cross.T
        self.partial = True
        self.full_count += len(cols) / sp.n

    def _secant(self, point: Point, trials: list[Point]) -> None:
        """One multi-secant update from all standing trials: J ΔZ = ΔR afterwards (on the
        trials' well-posed span): J ← J + (ΔR − J ΔZ) ΔZ⁺, one low-rank product in place (a few
        passes over J, whatever the number of trials), G = JᵀJ updated by the same algebra."""
        assert self.jac is not None and self.gram is not None and point.residuals is not None
        ok = [p for p in trials if not p.fell and p.residuals is not None]
        if not ok:
            return
        dz = np.array([p.z - point.z for p in ok]).T  # (n, q)
        dz[self.dropped] = 0.0  # dropped columns stay 0 until the next full Jacobian
        keep = np.sum(dz * dz, axis=0) > 1e-24
        if not np.any(keep):
            return
        dz = np.ascontiguousarray(dz[:, keep])
        dr = np.array([p.residuals for p, k in zip(ok, keep, strict=True) if k]).T
        dr = dr - point.residuals[:, None]  # (m, q)
        basis, sv, vt = np.linalg.svd(dz, full_matrices=False)
        use = sv > SECANT_RCOND * sv[0]  # near-parallel trials: only their well-posed span
        zr = basis[:, use]  # (n, r) orthonormal
        rr = (dr - self.jac @ dz) @ (vt[use].T / sv[use])  # (m, r): (ΔR − JΔZ) ΔZ⁺ = rr zrᵀ
        ju = self.jac.T @ rr  # (n, r), with the old J
        self.gram += ju @ zr.T + zr @ ju.T + zr @ (rr.T @ rr) @ zr.T
        # scipy's stubs do not declare the generated BLAS wrappers such as dgemm
        self.jac = blas.dgemm(  # pyright: ignore[reportAttributeAccessIssue]
            1.0, rr, zr, beta=1.0, c=self.jac, trans_b=True, overwrite_c=True
        )

    def _rebuild(self, mem: BroydenMemory, budget: Budget) -> None:
        """Re-simulate a restored memory: the same full Jacobian, then the same updates."""
        ref = Point(mem.z.copy(), mem.chi, False, mem.residuals.copy())
        later, self.exact_next = self.exact_next, mem.exact  # the record's kind, then the state's
        self._difference(ref, budget)
        self.exact_next = later
        base = ref
        for zs, accepted in mem.iterations:
            if accepted == COLUMNS_ENTRY:
                self._columns(base, zs[0].astype(int), budget)
                continue
            pts = run_batch(self.evaluate, budget, zs, base)
            self.observe(base, pts, accepted)
            if accepted >= 0:
                base = pts[accepted]
        self.memory = mem  # the saved one (its stale flag included)
        self.fresh = not mem.iterations and not mem.stale
