"""Type aliases of the KHR-1 format API (imported by the other modules for annotations only)."""

from __future__ import annotations

from pathlib import Path

from engine.formats.khr1.channels import ChannelMap
from engine.formats.khr1.timing import TimingProfile
from engine.robot import Robot, RobotDescription

RobotLike = Robot | RobotDescription  # a loaded robot, or just its description table
HomeLike = ChannelMap | str | Path | None  # a channel map, a home file, or None (factory home)
ProfileLike = TimingProfile | str | Path | None  # a profile, a shipped name, a file, or None
