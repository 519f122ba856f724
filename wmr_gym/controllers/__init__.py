"""Classical tracking controllers; each follows SB3's ``predict`` protocol on WMRTrack observations."""

from wmr_gym.controllers.base import TrackingController, env_command_limits
from wmr_gym.controllers.kanayama import KanayamaController
from wmr_gym.controllers.smc import SlidingModeController, saturation

CONTROLLERS = {"smc": SlidingModeController, "kanayama": KanayamaController}

__all__ = [
    "CONTROLLERS",
    "KanayamaController",
    "SlidingModeController",
    "TrackingController",
    "env_command_limits",
    "saturation",
]
