"""Classical tracking controllers; each follows SB3's ``predict`` protocol on WMRTrack observations."""

from wmr_gym.controllers.base import TrackingController, env_command_limits
from wmr_gym.controllers.feedforward import FeedforwardController
from wmr_gym.controllers.kanayama import KanayamaController
from wmr_gym.controllers.mpc import MPCController, MPCWeights
from wmr_gym.controllers.smc import SlidingModeController, saturation

CONTROLLERS = {"smc": SlidingModeController, "kanayama": KanayamaController}  # laws on the error state alone
PLANNERS = {"mpc": MPCController}  # controllers that also read the env's reference preview (CasADi: the mpc extra)

__all__ = [
    "CONTROLLERS",
    "FeedforwardController",
    "KanayamaController",
    "MPCController",
    "MPCWeights",
    "PLANNERS",
    "SlidingModeController",
    "TrackingController",
    "env_command_limits",
    "saturation",
]
