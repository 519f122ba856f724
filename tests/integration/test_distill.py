"""Distillation (wmr_gym.rl.distill): the residual target inverts the composition, the MPC follows the applied
command, a tiny DAgger run with a cheap expert imitates it, and a distilled run folder fine-tunes with PPO."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import wmr_gym  # noqa: F401
from wmr_gym.rl.distill import DistillConfig, distill, residual_target
from wmr_gym.rl.policies import load_policy
from wmr_gym.rl.residual import ResidualSpec, compose, env_action

ROOT = Path(__file__).resolve().parents[2]
CONFIG = ROOT / "agents" / "configs" / "distill_mpc.yml"


def test_the_residual_target_inverts_the_composition_in_both_frames():
    rng = np.random.default_rng(0)
    obs = np.zeros((200, 13), np.float32)
    obs[:, :3] = rng.normal(0, 0.05, (200, 3))
    obs[:, 3] = rng.choice([-1, 1], 200) * rng.uniform(0.05, 0.35, 200)  # forwards and backwards, slow and fast
    obs[:, 4] = rng.normal(0, 1, 200)
    base = rng.uniform(-0.5, 0.5, (200, 2))
    expert = np.clip(base + rng.normal(0, 0.1, (200, 2)), -1, 1)
    residual = ResidualSpec(scale=(1.0, 1.0), travel_frame=True, speed_frame=True)
    target = residual_target(expert, base, obs, residual)
    inside = np.all(np.abs(target) < 1, axis=1)  # where the target was not clipped
    rebuilt = compose(base.astype(np.float32), env_action(target.astype(np.float32), obs, True, True), 1.0)
    assert inside.mean() > 0.8
    assert np.abs(rebuilt[inside] - expert[inside]).max() < 1e-6


def test_through_a_fade_the_target_rebuilds_the_expert_where_the_fade_lets_the_network_act():
    """With fade_m, residual_target divides the correction by the fade's factor d / fade_m (hand-worked: a 0.1
    correction at d = 0.35 m under a 0.7 m fade is a target of 0.2), gives 0 where the fade removes the correction,
    and target_weights weighs each state by the factor squared; composed through the fade, the targets rebuild the
    expert's action wherever they were not clipped."""
    from wmr_gym.rl.distill import target_weights

    residual = ResidualSpec(scale=(1.0, 1.0), fade_m=0.7)
    obs = np.zeros((3, 13), np.float32)
    obs[:, 0] = [0.35, 0.0, 1.4]  # d = 0.35 m (factor 0.5), 0 (factor 0: the base law alone), 1.4 m (factor 1)
    obs[:, 3] = 0.2
    base = np.zeros((3, 2))
    expert = np.full((3, 2), 0.1)
    assert np.allclose(residual_target(expert, base, obs, residual), [[0.2, 0.2], [0.0, 0.0], [0.1, 0.1]])
    assert np.allclose(target_weights(obs, residual), [0.25, 0.0, 1.0])
    assert target_weights(obs, dataclasses.replace(residual, fade_m=None)) is None

    rng = np.random.default_rng(1)
    obs = np.zeros((300, 13), np.float32)
    obs[:, :3] = rng.normal(0, 0.3, (300, 3))
    obs[:, 3] = rng.choice([-1, 1], 300) * rng.uniform(0.05, 0.35, 300)
    base = rng.uniform(-0.5, 0.5, (300, 2))
    expert = np.clip(base + rng.normal(0, 0.05, (300, 2)), -1, 1)
    residual = dataclasses.replace(residual, travel_frame=True, speed_frame=True, fade_start_m=0.05)
    target = residual_target(expert, base, obs, residual)
    acting = (target_weights(obs, residual) > 0) & np.all(np.abs(target) < 1, axis=1)
    rebuilt = compose(base.astype(np.float32), env_action(target.astype(np.float32), obs, True, True), 1.0, obs,
                      0.7, 0.05)  # fmt: skip
    assert acting.mean() > 0.6
    assert np.abs(rebuilt[acting] - expert[acting]).max() < 1e-5


def test_a_weighted_fit_ignores_the_states_it_gives_no_weight():
    """fit(weights=...): a state of weight 0 does not move the network; the rest are fitted."""
    import torch

    from wmr_gym.rl.distill import Student, fit
    from wmr_gym.rl.training import TrainConfig, build_model, resolve

    config = TrainConfig(config_file=CONFIG, timesteps=1, eval_freq=0, verbose=False, n_envs=2, threads=1)
    plan = resolve(config)
    model, train_env, eval_env = build_model(config, plan)
    features = tuple(f"f{k}" for k in range(model.observation_space.shape[0]))
    student = Student(model.policy, plan["residual"], features, base=None)
    rng = np.random.default_rng(0)
    views = rng.normal(0, 1, (512, len(features)))
    targets = np.clip(0.3 * views[:, :2], -1, 1)
    targets[256:] = 0.9  # what the weight-0 half would pull the network to
    weights = np.r_[np.ones(256), np.zeros(256)]
    fit(student, views, targets, 30, 64, 1e-2, rng, weights=weights)
    with torch.no_grad():
        out = student.output(torch.as_tensor(views, dtype=torch.float32)).numpy()
    train_env.close()
    eval_env.close()
    assert np.mean((out[:256] - targets[:256]) ** 2) < 0.01  # fitted
    assert np.mean((out[256:] - 0.9) ** 2) > 0.1  # not pulled to the ignored targets


def test_the_mpc_remembers_the_applied_command_not_its_own():
    from wmr_gym.controllers.mpc import MPCController

    env = gym.make("WMRTrack-v0")
    mpc = MPCController.for_env(env)
    obs, _ = env.reset(seed=0, options={"start": "paper"})
    mpc.predict(obs)
    mpc.applied(np.array([0.5, -0.2]))
    robot = mpc._robots[0]
    r, sep = mpc.wheel_radius_m, mpc.wheel_separation_m
    v, w = 0.5 * mpc.max_linear_speed_m_per_s, -0.2 * mpc.max_angular_speed_rad_per_s
    assert np.allclose(robot.last, [(v + w * sep / 2) / r, (v - w * sep / 2) / r])  # (8) inverted, within limits
    with pytest.raises(ValueError, match="actions must be finite"):
        mpc.applied(np.array([[0.1, 0.2], [0.3, 0.4]]))


def test_a_tiny_dagger_run_imitates_a_cheap_expert(tmp_path):
    """The tuned SMC as the expert, 2 rounds of 4,096 states: on held-out states (the expert's own episodes from
    other seeds) the student's actions are the expert's to within 0.05 in mean (measured 0.020)."""
    out = tmp_path / "student"
    manifest = distill(DistillConfig(config_file=CONFIG, expert="smc_tuned", rounds=2, states_per_round=4096,
                                     n_envs=16, epochs=20, out=out, validate=False, verbose=False))  # fmt: skip
    assert manifest.source == "agents/distill.py" and (out / "distill.csv").read_text().count("\n") == 3
    student = load_policy(str(out))  # an ordinary run folder, through the safe path
    expert = load_policy("smc_tuned")
    env = gym.make_vec("WMRTrackRandom-v0", num_envs=8, **student.env_kwargs)
    student.bind(env)
    expert.bind(env)
    obs, _ = env.reset(seed=777)
    gaps = []
    for _ in range(300):
        expert_action = expert.predict(obs)[0]
        gaps.append(np.abs(student.predict(obs)[0] - expert_action).mean())
        obs, *_ = env.step(expert_action)
    env.close()
    assert float(np.mean(gaps)) < 0.05


def test_the_fits_learning_rate_decays_linearly_to_zero_when_asked():
    """fit(decay=True): Adam's rate falls linearly over the fit's minibatches to 0 at the end, so the last
    minibatch's step is (almost) nothing; the loss still falls; without decay the rate stays constant."""
    import torch

    from wmr_gym.rl.distill import fit

    class Linear:  # the part of a Student that fit uses
        def __init__(self):
            torch.manual_seed(0)
            self.policy = type("P", (), {})()
            self.policy.mlp_extractor = type("M", (), {})()
            self.policy.mlp_extractor.policy_net = torch.nn.Identity()
            self.policy.action_net = torch.nn.Linear(3, 2)

        def normalise(self, views):
            return views

        def output(self, x):
            return self.policy.action_net(x)

    rng = np.random.default_rng(0)
    views = rng.normal(size=(256, 3)).astype(np.float32)
    targets = (views @ np.array([[1.0, -2.0], [0.5, 0.0], [0.0, 3.0]])).astype(np.float32)
    rates = []
    original = torch.optim.Adam.step

    def recording(self, *args, **kwargs):
        rates.append(self.param_groups[0]["lr"])
        return original(self, *args, **kwargs)

    torch.optim.Adam.step = recording
    try:
        decayed = fit(Linear(), views, targets, 4, 64, 1e-2, np.random.default_rng(1), decay=True)
        rates_decayed, rates[:] = list(rates), []
        constant = fit(Linear(), views, targets, 4, 64, 1e-2, np.random.default_rng(1))
    finally:
        torch.optim.Adam.step = original
    assert len(rates_decayed) == 16 and rates_decayed[0] == 1e-2
    assert np.allclose(rates_decayed, [1e-2 * (1 - k / 16) for k in range(16)])
    assert rates == [1e-2] * 16 and np.isfinite(decayed) and np.isfinite(constant)


def test_a_distilled_folder_fine_tunes_from_its_own_weights(tmp_path):
    from wmr_gym.rl.training import TrainConfig, build_model, initialise_from, train

    student_dir = tmp_path / "student"
    distill(DistillConfig(config_file=CONFIG, expert="smc_tuned", rounds=1, states_per_round=1024, n_envs=16,
                          epochs=2, out=student_dir, validate=False, verbose=False))  # fmt: skip
    config = TrainConfig(config_file=CONFIG, n_envs=16, timesteps=1024, eval_freq=0, out=tmp_path / "tuned",
                         init_from=student_dir, verbose=False,
                         hyperparameters={"n_steps": 64, "batch_size": 256})  # fmt: skip
    model, train_env, _ = build_model(config)
    initialise_from(model, train_env, student_dir)
    student = load_policy(str(student_dir))
    obs = np.random.default_rng(0).normal(0, 1, (64, 13)).astype(np.float32)
    normalised = student.normalizer.normalize_obs(obs)
    assert np.array_equal(model.policy.predict(normalised, deterministic=True)[0],
                          student.model.policy.predict(normalised, deterministic=True)[0])  # fmt: skip
    manifest = train(config)
    assert manifest.timesteps >= 1024 and load_policy(str(tmp_path / "tuned")).name == manifest.name


def test_a_critic_warmup_holds_the_actor_still_then_lets_it_learn(tmp_path):
    """critic_warmup_steps: for the first steps the actor (weights and log_std) takes no gradient while the critic
    learns, at the warm-up rate; after them both learn, at the config's rate; the run folder saves and loads."""
    from wmr_gym.rl.training import WARMUP_LEARNING_RATE, TrainConfig, build_model, frozen_actor_callback

    config = TrainConfig(config_file=CONFIG, n_envs=16, timesteps=2048, eval_freq=0, verbose=False,
                         hyperparameters={"n_steps": 64, "batch_size": 256})  # fmt: skip
    model, _, _ = build_model(config)
    policy = model.policy

    def snapshot():
        actor = [*policy.mlp_extractor.policy_net.parameters(), *policy.action_net.parameters(), policy.log_std]
        return [p.detach().clone() for p in actor], [p.detach().clone() for p in policy.value_net.parameters()]

    def moved(before, after):
        return max(float((a - b).abs().max()) for a, b in zip(before, after, strict=True))

    actor0, critic0 = snapshot()
    callback = frozen_actor_callback(2048)
    model.learn(2048, callback=callback)  # two rollouts of 1,024, both inside the warm-up
    actor1, critic1 = snapshot()
    assert moved(actor0, actor1) == 0.0 and moved(critic0, critic1) > 0.0
    assert policy.optimizer.param_groups[0]["lr"] == WARMUP_LEARNING_RATE
    model.learn(1024, callback=callback, reset_num_timesteps=False)  # past it: the actor learns, at 5e-5
    actor2, _ = snapshot()
    assert moved(actor1, actor2) > 0.0 and policy.optimizer.param_groups[0]["lr"] == 5e-5
    assert all(p.requires_grad for p in policy.parameters())
    model.save(tmp_path / "model.zip")  # the schedule it leaves behind pickles
    with pytest.raises(ValueError, match="critic_warmup_steps must be a whole number >= 0"):
        frozen_actor_callback(-1)


def test_an_annealed_log_std_takes_no_gradient_and_follows_its_schedule():
    """log_std_schedule [start, end]: PPO's log std starts at ``start``, takes no gradient, and before each update
    is set on the straight line from start to end at the budget's fraction done (SB3's progress before that
    rollout's update); the rest of the policy still learns."""
    from wmr_gym.rl.training import TrainConfig, annealed_log_std_callback, build_model

    config = TrainConfig(config_file=CONFIG, n_envs=16, timesteps=4096, eval_freq=0, verbose=False,
                         hyperparameters={"n_steps": 64, "batch_size": 256, "n_epochs": 1})  # fmt: skip
    model, _, _ = build_model(config)
    before = [p.detach().clone() for p in model.policy.action_net.parameters()]
    model.learn(4096, callback=annealed_log_std_callback(-1.0, -3.0))  # four rollouts of 1,024
    # the last rollout ends with 3/4 of the budget done (SB3 updates its progress after the rollout callback)
    assert model.policy.log_std.tolist() == [-1.0 - 2.0 * 0.75] * 2
    assert not model.policy.log_std.requires_grad
    after = [p.detach() for p in model.policy.action_net.parameters()]
    assert max(float((a - b).abs().max()) for a, b in zip(before, after, strict=True)) > 0.0
