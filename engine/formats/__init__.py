"""Motion file formats: the native JSON format (exporters for robot boards live beside it)."""

from engine.formats.native import (
    FORMAT,
    VERSION,
    load_motion,
    motion_from_dict,
    motion_schema,
    motion_to_dict,
    save_motion,
)

__all__ = [
    "FORMAT",
    "VERSION",
    "load_motion",
    "motion_from_dict",
    "motion_schema",
    "motion_to_dict",
    "save_motion",
]
