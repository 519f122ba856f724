import os

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")

import gymnasium as gym  # noqa: E402
import pytest  # noqa: E402

import wmr_gym  # noqa: E402, F401
from wmr_gym.controllers import SlidingModeController  # noqa: E402
from wmr_gym.experiments.rollouts import run_episode  # noqa: E402


def paper_run(controller_cls=SlidingModeController, env_id="WMRTrack-v0", **env_kwargs):
    """One 20 s episode of a controller from the paper's start."""
    env = gym.make(env_id, **env_kwargs)
    record = run_episode(env, controller_cls.for_env(env), seed=0, options={"start": "paper"})
    env.close()
    return record


@pytest.fixture(scope="session")
def smc_paper_record():
    return paper_run()
