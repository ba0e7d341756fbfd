"""Motion generators: the paper's test motions, computed with IK."""

from engine.gaits.step import PHASES, forward_step

__all__ = ["PHASES", "forward_step"]
