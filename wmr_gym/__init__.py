"""wmr-gym: Gymnasium environments for trajectory tracking with a two-wheeled differential-drive robot.

Importing the package registers the environment ids (see ``wmr_gym.registration``).
"""

from wmr_gym.registration import register_envs

__version__ = "0.1.0"

register_envs()
