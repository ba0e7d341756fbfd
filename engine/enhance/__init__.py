"""The enhancer: change a motion's keyframes until the simulated robot does what was drawn.

``enhance(robot, motion, settings)`` runs the paper's PR+ conjugate gradient (``nlcg``) or a
Levenberg–Marquardt least-squares method (``lm``) on x = (Θ, τ) with batched finite-difference
gradients and prefix reuse, inside the set D of motions in which the robot does not fall.
"""

from typing import TYPE_CHECKING, Any

from engine.enhance.enhance_settings import EnhanceSettings
from engine.enhance.result import EnhanceResult, IterLog, Status

if TYPE_CHECKING:
    from engine.enhance.driver import enhance

__all__ = ["EnhanceResult", "EnhanceSettings", "IterLog", "Status", "enhance"]


def __getattr__(name: str) -> Any:
    """``enhance`` is imported on first use: the result, settings and state types (what the job
    store reads) do not pull in the dynamics (MuJoCo)."""
    if name == "enhance":
        from engine.enhance.driver import enhance  # noqa: PLC0415 - PEP 562 lazy attribute

        return enhance
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
