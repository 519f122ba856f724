import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

from tests.conftest import paper_run
from wmr_gym.controllers import KanayamaController, SlidingModeController
from wmr_gym.registration import ENV_IDS


@pytest.mark.parametrize("env_id", sorted(ENV_IDS))
def test_every_registered_id_passes_both_env_checkers(env_id):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gym_check_env(gym.make(env_id).unwrapped)
        sb3_check_env(gym.make(env_id), warn=True)
    assert gym.make(env_id).spec.max_episode_steps * 0.01 == pytest.approx(20.0)  # 20 s at 100 Hz


@pytest.mark.parametrize("env_id", sorted(ENV_IDS))
def test_the_smc_tracks_every_registered_scenario(env_id):
    record = paper_run(SlidingModeController, env_id)
    late = record.time >= 15.0
    if "error_estimate" in record.extra:
        # navigating by odometry, the robot tracks what it believes; the truth drifts by the odometry's error
        believed = np.hypot(*record.extra["error_estimate"][:, :2].T)
        assert believed[late].max() < 0.02
        assert record.position_error[late].max() < 0.05
    else:
        assert record.position_error[late].max() < 0.02


def test_kanayama_tracks_in_reverse_too():
    record = paper_run(KanayamaController, "WMRTrackReverse-v0")
    assert record.position_error[record.time >= 15.0].max() < 0.02
