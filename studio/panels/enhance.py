"""Enhance panel: the enhancer's settings as a form; *Launch* queues a job in the job store.

The job runs in the store's worker processes, never in the studio; the studio keeps editing.
"""

from __future__ import annotations

import logging
import re
from typing import Any

from engine.budgets import limits_of
from engine.errors import EnhanceError, StudioError
from engine.robot import Robot
from studio import validation
from studio.panels import Panel, PanelContext, notify

log = logging.getLogger(__name__)

LIMBS = ("all", "legs", "arms", "head")
AUTO_PARTS = 0  # the form's "Parts per interval" for automatic (as `gaitstudio enhance` chooses)

# The form's numbers: field → (label, default, step, hint); their bounds are the server's
# (studio/validation.py ENHANCE_FIELDS), so widget and check cannot disagree.
NUMBERS: dict[str, tuple[str, float, float, str]] = {
    "max_iter": (
        "Max iterations", 20, 1,
        "the most optimiser iterations (each simulates the motion several times)",
    ),
    "time_limit": ("Time limit (s)", 0.0, 1.0, "stop after this many seconds of work; 0: no limit"),
    "feet_weight": (
        "Feet weight", 1.0, 0.1, "how much the feet's error counts in χ (1 = as the other segments)"
    ),
    "head_weight": (
        "Head weight", 1.0, 0.1, "how much the head's error counts in χ (1 = as the other segments)"
    ),
    "subdivide": (
        "Parts per interval", AUTO_PARTS, 1,
        "program parts per drawn interval; 0: automatic (as many as help and fit)",
    ),
    "robust": (
        "Robust: models", 0, 1,
        "0: fit the nominal model; N: minimise the mean χ over N perturbed models (friction, "
        "masses, servos, floor tilt; each iteration costs N× the simulations)",
    ),
    "robust_seed": (
        "Robust: seed", 0, 1, "which N models are drawn (the same seed, the same models)"
    ),
    "robust_lambda": (
        "Robust: spread weight", 0.0, 0.1,
        "λ in mean χ + λ·(spread of χ over the models); 0: the mean only",
    ),
    "ftol": (
        "Stop below rel. gain", 1e-4, 1e-4,
        "ftol: stop when an iteration improves χ by less than this fraction; "
        "0: use the whole budget",
    ),
}  # fmt: skip


def _number(gui, name: str):
    """The number widget of form field ``name`` (NUMBERS), bounded as the server checks it."""
    label, default, step, hint = NUMBERS[name]
    low, high, _ = validation.ENHANCE_FIELDS[name]
    return gui.add_number(label, default, min=low, max=high, step=step, hint=hint)


def parse_indices(text: str, what: str, highest: int = 1000) -> tuple[int, ...] | None:
    """'' → None (the default set), 'none' → (), '1, 3-5' → (1, 3, 4, 5) (indices ≤ highest)."""
    return validation.indices(text, what, highest)


def free_joints(robot: Robot, limb: str, names: str) -> tuple[str, ...] | None:
    """Joint names from a limb choice ('all' → None) or, if given, a comma list of names."""
    listed = tuple(n for n in re.split(r"[,\s]+", names.strip()) if n)
    if listed:
        unknown = [n for n in listed if n not in robot.joints.names]
        if unknown:
            raise EnhanceError(f"free joints: unknown joint(s) {unknown}")
        return listed
    if limb == "all":
        return None
    if limb == "head":
        return tuple(n for n in robot.joints.names if "head" in n or "neck" in n)
    key = ("hip", "knee", "ankle") if limb == "legs" else ("shoulder", "elbow")
    return tuple(n for n in robot.joints.names if any(k in n for k in key))


def settings_from_form(
    robot: Robot, form: dict[str, Any], n_phases: int | None = None
) -> dict[str, Any]:
    """The enhancer settings dict (EnhanceSettings fields) the form's values ask for, after the
    server-side check of every field (studio/validation.py; indices ≤ ``n_phases``)."""
    n_phases = limits_of(robot).keyframes_max if n_phases is None else n_phases
    validation.check_enhance_form(form, n_phases)
    out: dict[str, Any] = {
        "method": str(form["method"]),
        "max_iter": int(form["max_iter"]),
        "time_limit": float(form["time_limit"]) if float(form["time_limit"]) > 0 else None,
        "free_keyframes": parse_indices(form["free_keyframes"], "free keyframes", n_phases),
        "free_joints": free_joints(robot, form["limb"], form["joints"]),
        "free_intervals": parse_indices(form["free_intervals"], "free intervals", n_phases),
        "export_aware": bool(form["export_aware"]),
        "ftol": float(form["ftol"]),
        "subdivide": max(1, int(form.get("subdivide", AUTO_PARTS))),
        "robust": int(form.get("robust", 0)),
        "robust_seed": int(form.get("robust_seed", 0)),
        "robust_lambda": float(form.get("robust_lambda", 0.0)),
        "weights": {
            "position": 1.0,
            "orientation": 0.1,
            "groups": {
                "feet": [float(form["feet_weight"]), 0.1 * float(form["feet_weight"])],
                "head": [float(form["head_weight"]), 0.1 * float(form["head_weight"])],
            },
        },
    }
    if out["export_aware"]:
        out["export_format"] = "hth-csv"
        out["fd_step_theta"] = 0.0175  # one degree: the board stores whole degrees
    return {k: (list(v) if isinstance(v, tuple) else v) for k, v in out.items()}


class EnhancePanel(Panel):
    """The *Enhance* folder: method, masks, weights, budget, export-aware, *Launch* (the queued
    job becomes the one shown)."""

    def __init__(self, ctx: PanelContext) -> None:
        self._ctx, self._jobs = ctx, ctx.jobs
        gui = ctx.server.gui
        with gui.add_folder("Enhance"):
            self.launch = gui.add_button(
                "Launch job", hint="queue an enhancement of the document with the settings below"
            )
            self.method = gui.add_dropdown(
                "Method",
                ("lm", "nlcg"),
                initial_value="lm",
                hint="lm: Levenberg–Marquardt (fast near a solution); nlcg: nonlinear conjugate "
                "gradients (cheaper per iteration)",
            )
            self.max_iter = _number(gui, "max_iter")
            self.time_limit = _number(gui, "time_limit")
            self.free_keyframes = gui.add_text(
                "Free keyframes",
                "",
                hint="which keyframes may change: empty = all inner ones, e.g. '1, 3-4'",
            )
            self.limb = gui.add_dropdown(
                "Free limbs",
                LIMBS,
                initial_value="all",
                hint="which limbs' joints may change (unless Free joints names them)",
            )
            self.joints = gui.add_text(
                "Free joints",
                "",
                hint="joint names, comma-separated (left_hip_pitch, …); empty: the limbs' joints",
            )
            self.free_intervals = gui.add_text(
                "Free intervals",
                "",
                hint="which intervals τ may change: empty = all, 'none', or e.g. '2, 5-6'",
            )
            self.feet_weight = _number(gui, "feet_weight")
            self.head_weight = _number(gui, "head_weight")
            # the defaults of `gaitstudio enhance` and `jobs submit`: export-aware (where the robot
            # has a board channel map), automatic parts
            self.export_aware = gui.add_checkbox(
                "Export-aware (hth-csv)",
                ctx.robot.description.has_channel_map,
                hint="optimise what the board plays: whole degrees and its timing (hth-csv)",
            )
            self.subdivide = _number(gui, "subdivide")
            self.robust = _number(gui, "robust")
            self.robust_seed = _number(gui, "robust_seed")
            self.robust_lambda = _number(gui, "robust_lambda")
            self.ftol = _number(gui, "ftol")
        self.launch.on_click(lambda e: self.launch_job(e.client))

    def form(self) -> dict[str, Any]:
        """The form's current values."""
        names = ("method", "max_iter", "time_limit", "free_keyframes", "limb", "joints")
        names += ("free_intervals", "feet_weight", "head_weight", "export_aware", "ftol")
        names += ("subdivide", "robust", "robust_seed", "robust_lambda")
        return {n: getattr(self, n).value for n in names}

    def launch_job(self, client=None) -> int | None:
        """Queue the making of a program of the current document (warm-started from its program
        if it has one, as `gaitstudio enhance` of a file with one); the job id (None: refused)."""
        try:
            doc = self._ctx.session.document  # its program, if any, is the job's warm start
            settings = settings_from_form(self._ctx.robot, self.form(), doc.drawn.n_phases)
            # the form's parts (0: automatic, as the CLI) and export-awareness as shown
            parts = int(self.subdivide.value) or None
            board = {"parts": parts, "export_aware": settings["export_aware"]}
            job = self._jobs.submit(doc, settings, **board)
        except (StudioError, ValueError) as e:
            log.info("job refused: %s", e)
            notify(self._ctx.server, client, "Job not queued", str(e), color="red")
            return None
        notify(self._ctx.server, client, "Job queued", f"job {job.id}: {job.name}")
        self._jobs.select(job.id)
        return job.id
