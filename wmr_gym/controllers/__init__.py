"""Classical tracking controllers; each follows SB3's ``predict`` protocol on WMRTrack observations. The names the
rest of the suite knows them by are in ``wmr_gym.controllers.registry``."""

from wmr_gym.controllers.base import TrackingController, env_command_limits
from wmr_gym.controllers.feedforward import FeedforwardController
from wmr_gym.controllers.kanayama import KanayamaController
from wmr_gym.controllers.mpc import MPCController, MPCWeights
from wmr_gym.controllers.registry import REGISTRY, ControllerEntry, controller_entry, register_controller
from wmr_gym.controllers.smc import SlidingModeController, saturation

# views of the registry kept for 0.1's names: the laws on the error state alone, and the planners, by class
CONTROLLERS = {e.name: e.cls for e in REGISTRY.values() if e.gains == "paper" and not e.planner}
PLANNERS = {e.name: e.cls for e in REGISTRY.values() if e.planner}

__all__ = [
    "CONTROLLERS",
    "ControllerEntry",
    "FeedforwardController",
    "KanayamaController",
    "MPCController",
    "MPCWeights",
    "PLANNERS",
    "REGISTRY",
    "SlidingModeController",
    "TrackingController",
    "controller_entry",
    "env_command_limits",
    "register_controller",
    "saturation",
]
