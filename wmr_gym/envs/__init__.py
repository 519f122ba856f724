"""The environments of the suite."""

from wmr_gym.envs.track import WMRTrackEnv

__all__ = ["WMRTrackEnv"]
