import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from wmr_gym.envs.render import COLORS
from wmr_gym.registration import ENV_IDS


def test_rgb_array_frames_show_the_robot_where_its_pose_says():
    env = gym.make("WMRTrack-v0", render_mode="rgb_array")
    env.reset(seed=0, options={"start": "paper"})
    first = env.render()
    assert first.shape == (600, 600, 3) and first.dtype == np.uint8
    for _ in range(150):
        env.step(np.array([0.6, 0.3], np.float32))
    frame = env.render()
    assert not np.array_equal(frame, first)
    renderer = env.unwrapped._renderer
    x, y, theta = env.unwrapped.physics.pose()
    # the chassis' body lies 3 cm behind the axle (the heading mark points forward from the axle)
    col, row = renderer.world_to_px(x - 0.03 * np.cos(theta), y - 0.03 * np.sin(theta))
    assert tuple(frame[row, col]) == COLORS["chassis"]
    # and nowhere near where the robot started
    col0, row0 = renderer.world_to_px(-0.2 - 0.03, -0.3)
    assert tuple(frame[row0, col0]) != COLORS["chassis"]
    env.close()


def test_human_mode_runs_headless():
    env = gym.make("WMRTrack-v0", render_mode="human")
    env.reset(seed=0)
    for _ in range(5):
        env.step(env.action_space.sample())
    assert env.unwrapped._renderer.window is not None
    env.close()
    env.close()  # twice is fine


def test_env_checker_passes_with_rendering_checks():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(gym.make("WMRTrack-v0", render_mode="rgb_array").unwrapped, skip_render_check=False)


@pytest.mark.parametrize("env_id", sorted(ENV_IDS))
def test_every_registered_id_renders(env_id):
    env = gym.make(env_id, render_mode="rgb_array")
    env.reset(seed=1)
    env.step(env.action_space.sample())
    frame = env.render()
    assert frame.shape == (600, 600, 3) and frame.std() > 5
    env.close()


def test_no_render_mode_never_imports_pygame():
    code = (
        "import sys, gymnasium as gym, wmr_gym\n"
        "env = gym.make('WMRTrack-v0'); env.reset(seed=0); env.step(env.action_space.sample())\n"
        "assert 'pygame' not in sys.modules, 'pygame was imported'\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)


def test_the_trail_records_every_step_however_seldom_render_is_called():
    env = gym.make("WMRTrack-v0", render_mode="rgb_array")
    env.reset(seed=0, options={"start": "paper"})
    for _ in range(50):
        env.step(np.array([0.5, 0.2], np.float32))
    base = env.unwrapped
    assert len(base._trail) == 51  # the reset pose and every step, with no render() call at all
    first = env.render()
    second = env.render()  # a second frame at the same step keeps the trail
    assert np.array_equal(first, second) and len(base._trail) == 51
    env.reset(seed=1)
    assert len(base._trail) == 1  # a new episode starts a new trail


def test_the_random_env_draws_the_current_episodes_reference():
    env = gym.make("WMRTrackRandom-v0", render_mode="rgb_array")
    env.reset(seed=0)
    first = env.render()
    env.reset(seed=1)
    second = env.render()
    renderer = env.unwrapped._renderer
    np.testing.assert_array_equal(renderer._path, env.unwrapped._reference_table[:, :2])  # this episode's path
    assert not np.array_equal(first, second)
