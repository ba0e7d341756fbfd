"""The exception tree: one root, one subclass per subsystem."""

from __future__ import annotations


class StudioError(Exception):
    """Root of every error gaitstudio raises on purpose (bad input, impossible settings)."""


class ModelError(StudioError):
    """A robot description is missing, malformed or inconsistent."""


class MotionError(StudioError):
    """A motion (keyframes Θ, intervals τ, support u) is invalid."""


class SimulationError(StudioError):
    """The dynamic model could not be run as asked."""


class EnhanceError(StudioError):
    """The enhancer's settings are invalid."""


class JobError(StudioError):
    """The job store or a worker refused an operation."""


class FormatError(StudioError):
    """A keyframe file (native or a robot board's) could not be read or written."""


class MeasureError(StudioError):
    """A simulated motion could not be measured against its reference as asked."""


class CalibrationError(StudioError):
    """Measurements (trials, bench logs) or calibration settings are invalid."""


class LibraryError(StudioError):
    """The motion library refused an operation (a bad or taken name, slot, a missing motion)."""


class RobustError(StudioError):
    """A robustness check or a robust enhancement was asked for with invalid settings."""
