"""The nonlinear MPC baseline: tracking, hard wheel limits, fallback, batching and determinism."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import wmr_gym  # noqa: F401
from wmr_gym.experiments.metrics import tracking_metrics
from wmr_gym.experiments.rollouts import run_episode
from wmr_gym.rl.policies import load_policy

pytest.importorskip("casadi", reason="the MPC needs the mpc extra (CasADi)")

from wmr_gym.controllers import MPCController, MPCWeights  # noqa: E402


def requested_setpoints(env, actions: np.ndarray) -> np.ndarray:
    """Wheel set-points (right, left) in rad/s that the actions ask for, before the limiter: the inverse of (8)."""
    base = env.unwrapped
    p = base.params
    v = actions[:, 0].astype(np.float64) * base.max_linear_speed_m_per_s
    w = actions[:, 1].astype(np.float64) * base.max_angular_speed_rad_per_s
    half = w * p.wheel_separation_m / (2.0 * p.wheel_radius_m)
    return np.stack([v / p.wheel_radius_m + half, v / p.wheel_radius_m - half], axis=-1)


def run_recording_actions(env_id: str, **options):
    env = gym.make(env_id, start="paper")
    mpc = MPCController.for_env(env, **options)
    actions = []

    class Recorder:
        def predict(self, obs, deterministic=True):
            action, _ = mpc.predict(obs)
            actions.append(action)
            return action, None

    record = run_episode(env, Recorder(), seed=0)
    return env, mpc, record, np.array(actions)


@pytest.fixture(scope="module")
def circle_run():
    return run_recording_actions("WMRTrack-v0")


def test_tracks_the_paper_circle_better_than_the_smc(circle_run):
    env, mpc, record, actions = circle_run
    metrics = tracking_metrics(record)
    smc = tracking_metrics(run_episode(gym.make("WMRTrack-v0", start="paper"), load_policy("smc"), seed=0))
    assert metrics["rms_position_error_m"] < 0.120 < smc["rms_position_error_m"]
    assert metrics["mean_position_error_last_5s_m"] < 1e-4
    assert mpc.stats["fallbacks"] == 0 and mpc.stats["solves"] == len(actions) == 2000


def test_wheel_limits_are_hard_constraints(circle_run):
    env, _, record, actions = circle_run
    limit = env.unwrapped.params.wheel_setpoint_limit_rad_per_s
    requested = requested_setpoints(env, actions)
    assert np.abs(requested).max() <= limit  # at every step, the transient's saturated wheel included
    assert np.abs(requested).max() > 0.99 * limit  # the limit is reached: the bound is active, not idle
    # so the limiter passes the MPC's set-points unchanged (up to float32 rounding of the action)
    np.testing.assert_allclose(record.wheel_setpoints[1:], requested, rtol=0, atol=1e-9)


def test_tracks_the_figure_eight():
    _, mpc, record, _ = run_recording_actions("WMRTrackFigure8-v0")
    assert tracking_metrics(record)["mean_position_error_last_5s_m"] < 1e-3
    assert mpc.stats["fallbacks"] == 0


def test_a_failed_solve_takes_the_fallback_and_is_counted():
    env = gym.make("WMRTrack-v0", start="paper")
    mpc = MPCController.for_env(env, max_qp_iterations=1)  # qrqp cannot finish an active-set change in 1
    obs, _ = env.reset(seed=0)
    for _ in range(50):
        action, _ = mpc.predict(obs)
        assert np.all(np.isfinite(action)) and np.all(np.abs(action) <= 1.0)
        obs, *_ = env.step(action)
    assert 0 < mpc.stats["fallbacks"] <= mpc.stats["solves"] == 50
    assert mpc.episode_fallbacks == [mpc.stats["fallbacks"]]


def test_batched_predict_on_the_vector_env_matches_single_envs():
    steps, n = 150, 2
    venv = gym.make_vec("WMRTrackRandom-v0", num_envs=n)
    batched = MPCController.for_env(venv)
    obs, _ = venv.reset(seed=7)
    vector_actions = []
    for _ in range(steps):
        action, _ = batched.predict(obs)
        vector_actions.append(action)
        obs, *_ = venv.step(action)
    for i in range(n):
        env = gym.make("WMRTrackRandom-v0")
        single = MPCController.for_env(env)
        o, _ = env.reset(seed=7 + i)
        for k in range(steps):
            a, _ = single.predict(o)
            np.testing.assert_array_equal(a, vector_actions[k][i])  # bit for bit: one solve per robot
            o, *_ = env.step(a)


def test_deterministic_and_restarts_each_episode():
    env = gym.make("WMRTrackFigure8-v0")
    mpc = MPCController.for_env(env)
    runs = []
    for _ in range(2):
        obs, _ = env.reset(seed=3)
        actions = []
        for _ in range(100):
            action, _ = mpc.predict(obs)
            actions.append(action)
            obs, *_ = env.step(action)
        runs.append(np.array(actions))
    np.testing.assert_array_equal(runs[0], runs[1])  # the second episode does not inherit the first's plan


def test_ipopt_solver_runs_silently(capfd):
    env = gym.make("WMRTrack-v0", start="paper")
    mpc = MPCController.for_env(env, solver="ipopt", horizon_steps=10)
    obs, _ = env.reset(seed=0)
    for _ in range(5):
        obs, *_ = env.step(mpc.predict(obs)[0])
    assert mpc.stats["fallbacks"] == 0
    out, err = capfd.readouterr()
    assert "Ipopt" not in out + err and "EXIT" not in out + err


def test_reachable_by_name_and_needs_an_env():
    policy = load_policy("mpc")
    with pytest.raises(ValueError, match="bind"):
        policy.predict(np.zeros(5, dtype=np.float32))
    env = gym.make("WMRTrack-v0")
    obs, _ = env.reset(seed=0)
    action, _ = load_policy("mpc", env=env).predict(obs)
    assert action.shape == (2,) and action.dtype == np.float32


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"horizon_steps": 0}, "horizon_steps"),
        ({"step_s": 0.015}, "whole number of control periods"),
        ({"solver": "osqp"}, "solver"),
        ({"wheel_lag_s": -1.0}, "wheel_lag_s"),
        ({"weights": (1, 2)}, "MPCWeights"),
    ],
)
def test_bad_options_are_refused(kwargs, match):
    with pytest.raises((ValueError, TypeError), match=match):
        MPCController(**kwargs)
    with pytest.raises(ValueError, match="position_m"):
        MPCWeights(position_m=0.0)
