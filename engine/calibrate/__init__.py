"""Calibration and sensitivity of the robot model (issue #13, method.md §9)."""
