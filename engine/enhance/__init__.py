"""The enhancer: change a motion's keyframes until the simulated robot does what was drawn.

``enhance(robot, motion, settings)`` runs the paper's PR+ conjugate gradient (``nlcg``) or a
Levenberg–Marquardt least-squares method (``lm``) on x = (Θ, τ) with batched finite-difference
gradients and prefix reuse, inside the set D of motions in which the robot does not fall.
"""

from engine.enhance.driver import enhance
from engine.enhance.result import EnhanceResult, IterLog, Status
from engine.enhance.settings import EnhanceSettings

__all__ = ["EnhanceResult", "EnhanceSettings", "IterLog", "Status", "enhance"]
