"""The oracle (wmr_gym.experiments.optimal) on short episodes: its model is the env's, its relaxation bounds every
controller, and its set-point plan is carried out by the env as planned."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import wmr_gym  # noqa: F401
from wmr_gym.experiments.optimal import episode_problem, model_rollout, solve_episode, wheel_map
from wmr_gym.experiments.rollouts import evaluate, run_episode
from wmr_gym.rl.policies import load_policy

pytest.importorskip("casadi")


def test_the_wheel_map_is_the_envs_own_step_and_the_hand_worked_no_load_limit():
    """A, B from the traction kernel against the env's physics stepped by hand; and against (28) worked by hand:
    the wheel and chassis share the torque, so each mode's pole is a J / (J + load) with its load m r^2 / 2 (sum)
    or 2 I r^2 / R^2 (difference); over 10 ms the sum mode decays by about exp(-15.385 * 0.502 * 0.01)."""
    env = gym.make("WMRTrack-v0")
    env.reset(seed=0, options={"start": "paper"})
    physics = env.unwrapped.physics
    a, b = wheel_map(physics.model)
    wheels = np.array(physics.wheel_speeds)
    for voltages in ([8.0, 5.0], [-3.0, 6.0], [0.5, 0.5]):
        physics.step(*voltages)
        expected = a @ wheels + b @ np.array(voltages)
        wheels = np.array(physics.wheel_speeds)
        # pymunk's groove constraint moves the chassis by its iterative solver, so the rolling constraint the map
        # assumes holds to about 1e-6 of the speeds (measured: 7e-7 rad/s from rest)
        assert np.allclose(wheels, expected, rtol=1e-5, atol=1e-6)
    j, r, m = 2.5e-4, 0.0315, 0.5
    share = j / (j + m * r**2 / 2.0)
    sum_mode = a[0, 0] + a[0, 1]
    assert sum_mode == pytest.approx(np.exp(-15.385 * share * 0.01), rel=2e-3)


def test_the_models_rollout_follows_the_env_under_a_controllers_voltages():
    problem = episode_problem("WMRTrack-v0", 0, {"start": "paper"}, max_episode_steps=200)
    env = gym.make("WMRTrack-v0", max_episode_steps=200)
    record = run_episode(env, load_policy("kanayama_tuned", env=env), seed=0, options={"start": "paper"})
    wheels, poses = model_rollout(problem, record.voltages[1:])
    assert np.abs(wheels - record.wheel_speeds).max() < 0.02  # rad/s, of up to 12
    assert np.abs(poses[:, :2] - record.pose[:, :2]).max() < 1e-4  # m


@pytest.fixture(scope="module")
def optimum():
    return solve_episode("WMRTrack-v0", 0, {"start": "paper"}, max_seconds=1.5)


def test_the_relaxation_bounds_every_controller_and_the_plan(optimum):
    """1.5 s of the paper's scenario: the relaxation below the set-point plan, and every controller's RMS at least
    the relaxation (the MPC too)."""
    bound = optimum.relaxation.rms_m
    assert optimum.relaxation.status == optimum.setpoints.status == "solved"
    assert 0.0 < bound <= optimum.setpoints.rms_m
    for controller in ("smc", "smc_tuned", "kanayama_tuned", "mpc"):
        [row] = evaluate(controller, "WMRTrack-v0", seeds=[0], start="paper", max_steps=150)
        assert row["rms_position_error_m"] >= bound, controller


def test_the_set_point_plan_is_carried_out_by_the_env(optimum):
    """Replayed open loop as actions, the plan tracks within 1 % of what the model promised (the PI loops never
    saturate in it, so the env's loop is the plan's)."""
    planned = optimum.setpoints.rms_m
    assert optimum.setpoints_replayed_rms_m == pytest.approx(planned, rel=0.01)
    assert optimum.setpoints_tracked_rms_m == pytest.approx(planned, rel=0.01)  # the feedback around the plan
    assert np.abs(optimum.setpoints.decisions).max() <= optimum.problem.setpoint_limit_rad_per_s + 1e-6


def test_an_episode_with_pushes_or_noisy_sensors_has_no_bound():
    with pytest.raises(ValueError, match=r"has no bound: its pushes, sensor noise or actuation delay"):
        episode_problem("WMRTrackRandom-v0", 1003, {"start": "random"}, disturbance="randomized")
    with pytest.raises(ValueError, match="has no bound"):
        episode_problem("WMRTrackHardware-v0", 0, {"start": "paper"})


def test_the_teacher_is_not_worse_than_the_mpc_on_a_short_episode():
    """The privileged teacher (the plan tracked by the tuned Kanayama law) on 1.5 s of the paper's scenario and of a
    random-start circle on the randomized robot (pushes, encoders: it plans on the episode's robot all the same)."""
    from wmr_gym.experiments.optimal import teacher_episode

    teacher = teacher_episode("WMRTrack-v0", 0, {"start": "paper"}, 1.5)
    [mpc] = evaluate("mpc", "WMRTrack-v0", seeds=[0], start="paper", max_steps=150)
    assert teacher["status"] == "solved" and not teacher["terminated"]
    assert teacher["rms_position_error_m"] <= mpc["rms_position_error_m"]
    randomized = teacher_episode("WMRTrack-v0", 1003, {"start": "random"}, 1.5, disturbance="randomized")
    [mpc] = evaluate("mpc", "WMRTrack-v0", seeds=[1003], start="random", max_steps=150, disturbance="randomized")
    assert randomized["rms_position_error_m"] <= mpc["rms_position_error_m"]
