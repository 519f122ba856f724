import os
from pathlib import Path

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


ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "agents" / "configs"


def train_tiny(out, config: str = "ppo.yml", algo: str = "ppo", timesteps: int = 2048, eval_freq: int = 1024, **kw):
    """A tiny training run in-process (wmr_gym.rl.training): 4 robots, two evaluations by default."""
    from wmr_gym.rl.training import TrainConfig, train

    return train(TrainConfig(config_file=CONFIGS / config, algo=algo, timesteps=timesteps, n_envs=4,
                             eval_freq=eval_freq, out=out, verbose=False, **kw))  # fmt: skip


@pytest.fixture(scope="session")
def tiny_runs(tmp_path_factory):
    """One tiny run each of PPO, residual PPO and SAC, trained once for the whole session: {name: run folder}."""
    pytest.importorskip("stable_baselines3")
    import torch

    torch.set_num_threads(1)
    root = tmp_path_factory.mktemp("tiny_runs")
    runs = {"plain": ("ppo.yml", "ppo"), "residual": ("residual_ppo.yml", "ppo"), "sac": ("sac.yml", "sac")}
    for name, (config, algo) in runs.items():
        # only the plain run's validation curve is tested (two evaluations); the others train without one, which
        # takes a fifth of the time
        train_tiny(root / name, config, algo, eval_freq=1024 if name == "plain" else 0)
    return {name: root / name for name in runs}

