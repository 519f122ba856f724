import json
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from wmr_gym.evaluation import run_vector_episodes
from wmr_gym.policies import load_policy

ROOT = Path(__file__).resolve().parents[1]
PRETRAINED = ROOT / "agents" / "pretrained"
PRETRAINED_PPO = PRETRAINED / "ppo"


def test_tiny_pipeline_trains_and_evaluates(tmp_path):
    """Train a few thousand steps (plain and residual), then evaluate both with the comparison harness."""
    for name, extra in (("plain", []), ("residual", ["--residual"]), ("sac", ["--algo", "sac"])):
        subprocess.run(
            [sys.executable, str(ROOT / "agents" / "train.py"), "--timesteps", "2048", "--n-envs", "4",
             "--eval-freq", "1024", "--no-progress-bar", "--out", str(tmp_path / name), *extra],
            check=True, capture_output=True, timeout=600,
        )  # fmt: skip
        manifest = json.loads((tmp_path / name / "manifest.json").read_text())
        assert manifest["timesteps"] >= 2048 and manifest["seed"] == 0
        assert manifest["packages"]["stable-baselines3"] and "git_commit" in manifest
        assert (tmp_path / name / "vecnormalize.pkl").exists() and (tmp_path / name / "progress.csv").exists()
        assert (manifest["residual"] is not None) == (name == "residual")
        assert manifest["algo"] == ("sac" if name == "sac" else "ppo")
    out = tmp_path / "compare"
    subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "compare.py"), "--policies", "smc", str(tmp_path / "plain"),
         str(tmp_path / "residual"), "--episodes", "2", "--seconds", "1", "--out", str(out)],
        check=True, capture_output=True, timeout=600,
    )  # fmt: skip
    for name in ("episodes.csv", "summary.csv", "aggregate.json", "table.md", "trajectories.png", "errors.png",
                 "boxplots.png", "profiles.png"):  # fmt: skip
        assert (out / name).stat().st_size > 100
    rows = (out / "episodes.csv").read_text().splitlines()
    # policies x cells (the paper's 2, transient 5 x 3 + 4 x 2 out of distribution, steady state 9) x episodes
    assert len(rows) == 1 + 3 * (2 + 23 + 9) * 2


def test_residual_with_zero_correction_is_the_smc():
    import gymnasium as gym

    from wmr_gym.controllers import SlidingModeController
    from wmr_gym.wrappers import ResidualControl

    env = ResidualControl(gym.make("WMRTrack-v0"), scale=0.3)
    plain = gym.make("WMRTrack-v0")
    smc = SlidingModeController.for_env(plain)
    obs, _ = env.reset(seed=0)
    plain_obs, _ = plain.reset(seed=0)
    for _ in range(300):
        obs, *_ = env.step(np.zeros(2, np.float32))
        plain_obs, *_ = plain.step(smc.predict(plain_obs)[0])
    assert np.array_equal(obs, plain_obs)


def test_residual_fade_is_linear_in_the_position_error():
    from wmr_gym.wrappers import compose

    base = np.array([[0.1, -0.2]] * 4, dtype=np.float32)
    residual = np.ones((4, 2), dtype=np.float32)
    # x_e, y_e of the observations: d = 0, 2.5 cm, 5 cm, 10 cm against a 5 cm fade
    obs = np.array([[0.0, 0.0], [0.015, 0.02], [0.03, 0.04], [0.1, 0.0]], dtype=np.float32)
    applied = compose(base, residual, (0.5, 0.05), obs, fade_m=0.05)
    gains = np.array([0.0, 0.5, 1.0, 1.0])
    expected = base + gains[:, None] * np.array([0.5, 0.05])
    assert applied == pytest.approx(expected, abs=1e-6)
    assert compose(base[0], residual[0], 0.5, obs[1], fade_m=None) == pytest.approx([0.6, 0.3])
    assert compose(base[0], 10 * residual[0], 0.5, obs[1], fade_m=None) == pytest.approx([1.0, 1.0])  # clipped
    # with the fade reaching zero at 1 cm: nothing below it, (d - 1 cm) / 4 cm above
    started = compose(base, residual, (0.5, 0.05), obs, fade_m=0.05, fade_start_m=0.01)
    gains = np.array([0.0, 0.375, 1.0, 1.0])
    assert started == pytest.approx(base + gains[:, None] * np.array([0.5, 0.05]), abs=1e-6)


def test_residual_fade_arguments_are_checked():
    import gymnasium as gym

    from wmr_gym.wrappers import ResidualControl

    for kwargs, name in (({"fade_m": -1.0}, "fade_m"), ({"fade_m": 0.05, "fade_start_m": 0.05}, "fade_start_m"),
                         ({"fade_start_m": 0.01}, "fade_start_m"), ({"scale": 0.0}, "scale")):  # fmt: skip
        with pytest.raises(ValueError, match=name):
            ResidualControl(gym.make("WMRTrack-v0"), **kwargs)


@pytest.mark.parametrize("name", ["ppo", "residual_ppo"])
def test_shipped_agent_tracks_the_paper_circle(name):
    path = PRETRAINED / name
    if not (path / "model.zip").exists():
        pytest.fail(f"{path} has no model.zip: the shipped agent is missing")
    policy = load_policy(path)
    (record,) = run_vector_episodes("WMRTrack-v0", policy, 0, 1, start="paper", **policy.env_kwargs)
    assert not record.terminated and record.time[-1] == pytest.approx(20.0)
    assert record.position_error[record.time > 15.0].mean() < 0.02
    assert (path / "COMMAND").read_text().strip().startswith("python agents/train.py")


def test_evaluate_takes_any_policy_and_fits_the_env_to_it():
    from wmr_gym.evaluation import evaluate

    ppo = evaluate(PRETRAINED_PPO, "WMRTrack-v0", seeds=[0], start="paper", max_steps=300)
    smc = evaluate("smc", "WMRTrack-v0", seeds=[0, 1], start="paper", max_steps=300)
    assert len(ppo) == 1 and len(smc) == 2 and smc[0]["seed"] == 0
    assert smc[0]["rms_position_error_m"] == smc[1]["rms_position_error_m"]  # the paper's start: deterministic
    assert 0.0 < ppo[0]["rms_position_error_m"] < 0.5 and not ppo[0]["terminated"]  # 3 s: the transient
    # the same episode run by hand, with the env made to the agent's needs, gives the same number
    from wmr_gym.evaluation import run_episode
    from wmr_gym.metrics import tracking_metrics

    policy = load_policy(PRETRAINED_PPO)
    env = gym.make("WMRTrack-v0", max_episode_steps=300, **policy.env_kwargs)
    by_hand = tracking_metrics(run_episode(env, policy, seed=0, options={"start": "paper"}))
    assert by_hand["rms_position_error_m"] == ppo[0]["rms_position_error_m"]


def test_training_prints_each_evaluation_and_stops_cleanly_on_ctrl_c(tmp_path):
    import signal
    import time

    out = tmp_path / "interrupted"
    process = subprocess.Popen(
        [sys.executable, "-u", str(ROOT / "agents" / "train.py"), "--timesteps", "1000000", "--n-envs", "4",
         "--eval-freq", "1024", "--no-progress-bar", "--out", str(out)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    lines = []
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline:
        line = process.stdout.readline()
        lines.append(line)
        if "eval return" in line:
            break
    assert "mean position error" in lines[-1] and "steps/s" in lines[-1], lines  # visible in a file or a pipe
    process.send_signal(signal.SIGINT)
    stdout, stderr = process.communicate(timeout=300)
    assert process.returncode == 0, stderr
    assert "Traceback" not in stderr and "interrupted at" in stdout
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["interrupted"] is True and manifest["timesteps"] < 1_000_000
    policy = load_policy(out)  # the folder is whole: checksums, statistics, model
    action, _ = policy.predict(np.zeros(len(policy.observation_features), np.float32))
    assert action.shape == (2,)


def test_residual_sac_without_a_config_is_refused_clearly():
    done = subprocess.run([sys.executable, str(ROOT / "agents" / "train.py"), "--algo", "sac", "--residual"],
                          capture_output=True, text=True, timeout=120)  # fmt: skip
    assert done.returncode != 0 and "Traceback" not in done.stderr
    assert "residual_sac.yml" in done.stderr and "--config" in done.stderr


def test_an_rl_zoo3_run_folder_loads_and_enjoys(tmp_path):
    train = [sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", "WMRTrackRandom-v0", "--gym-packages",
             "wmr_gym", "--conf-file", str(ROOT / "agents" / "configs" / "ppo.yml"), "-n", "4096", "-f", str(tmp_path),
             "--eval-freq", "-1", "--seed", "0"]  # fmt: skip
    subprocess.run(train, check=True, capture_output=True, timeout=600, cwd=tmp_path)
    folder = tmp_path / "ppo" / "WMRTrackRandom-v0_1"
    policy = load_policy(folder)  # the model, its VecNormalize statistics and the env_kwargs of config.yml
    assert policy.env_kwargs == {"extra_observations": ["wheel_speeds", "last_action", "error_integral"]}
    assert policy.normalizer is not None and policy.observed.startswith("x_e")
    from wmr_gym.evaluation import evaluate

    (result,) = evaluate(folder, "WMRTrack-v0", seeds=[0], max_steps=50)  # the env made to fit it
    assert result["rms_position_error_m"] > 0
    enjoy = [sys.executable, "-m", "rl_zoo3.enjoy", "--algo", "ppo", "--env", "WMRTrackRandom-v0", "--gym-packages",
             "wmr_gym", "-f", str(tmp_path), "--no-render", "-n", "100"]  # fmt: skip
    done = subprocess.run(enjoy, capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
