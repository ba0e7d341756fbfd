"""Kondo KHR-1 board formats: channel map, timing profiles, HTH CSV, RCB-3 .RCB, RCB-1 upload."""

from engine.formats.khr1.channels import ChannelMap, channel_map, load_home
from engine.formats.khr1.quantise import (
    FORMAT_BOARD,
    BoardPoses,
    QuantiseReport,
    quantise_motion,
)
from engine.formats.khr1.timing import TimingProfile, default_profile, load_profile

__all__ = [
    "FORMAT_BOARD",
    "BoardPoses",
    "ChannelMap",
    "QuantiseReport",
    "TimingProfile",
    "channel_map",
    "default_profile",
    "load_home",
    "load_profile",
    "quantise_motion",
]
