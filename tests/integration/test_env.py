import math
import pickle
import warnings

import cloudpickle
import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

from wmr_gym.envs.observation import DEFAULT_REWARD_WEIGHTS, INFO_NAMES, tracking_reward
from wmr_gym.model.kinematics import error_dynamics, error_state, wrap_angle


def test_gymnasium_and_sb3_env_checkers_pass_without_warnings():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gym_check_env(gym.make("WMRTrack-v0").unwrapped)
        sb3_check_env(gym.make("WMRTrack-v0"), warn=True)


def test_spaces():
    env = gym.make("WMRTrack-v0")
    assert env.action_space == gym.spaces.Box(-1, 1, (2,), np.float32)
    assert env.observation_space.dtype == np.float32 and env.observation_space.shape == (5,)
    assert np.all(np.isfinite(env.observation_space.high))
    assert env.spec.max_episode_steps * env.unwrapped.params.control_dt_s == pytest.approx(20.0)  # Section 5.1


def rollout(env, seed, steps=300, action_seed=0):
    rng = np.random.default_rng(action_seed)
    obs, info = env.reset(seed=seed)
    out = [obs.tobytes(), info["pose"].tobytes()]
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        out += [obs.tobytes(), info["pose"].tobytes(), info["voltages"].tobytes(), np.float64(reward).tobytes()]
        if terminated or truncated:
            obs, info = env.reset()
    return out


def test_same_seed_same_episode_bit_for_bit():
    a = rollout(gym.make("WMRTrack-v0"), seed=7)
    b = rollout(gym.make("WMRTrack-v0"), seed=7)
    assert a == b
    assert rollout(gym.make("WMRTrack-v0"), seed=8) != a
    # resetting the same env with the same seed again gives the same episode (fresh Space, no warm start)
    env = gym.make("WMRTrack-v0")
    assert rollout(env, seed=7) == rollout(env, seed=7)


def test_copies_are_exact_or_refused():
    import copy

    # before the first reset a copy is exact: every episode it runs is the original's, bit for bit
    for env_id in ("WMRTrack-v0", "WMRTrackHardware-v0", "WMRTrackRandom-v0"):
        env = gym.make(env_id)
        clones = [cloudpickle.loads(cloudpickle.dumps(env)), pickle.loads(pickle.dumps(env)), copy.deepcopy(env)]
        runs = []
        for e in (env, *clones):
            e.reset(seed=3)
            runs.append([e.step(np.array([0.4, 0.1], np.float32))[0].tobytes() for _ in range(150)])
        assert all(run == runs[0] for run in runs[1:]), env_id
        # mid-episode pymunk cannot carry the groove joint's warm start over: refused, with the way out
        for copier in (pickle.dumps, cloudpickle.dumps, copy.deepcopy):
            with pytest.raises(TypeError, match="before its first reset"):
                copier(env)
    venv = gym.make_vec("WMRTrack-v0", num_envs=2)
    with pytest.raises(TypeError, match="make it in each process"):
        pickle.dumps(venv)


def test_paper_start_is_exact_and_random_start_is_drawn_around_it():
    env = gym.make("WMRTrack-v0")
    obs, info = env.reset(seed=0, options={"start": "paper"})
    assert tuple(info["pose"]) == (-0.2, -0.3, 0.0)
    assert info["reference_pose"] == pytest.approx([0.0, 0.0, math.pi / 4])
    errors = np.array([env.reset(seed=s)[1]["error"] for s in range(200)])
    assert np.all(np.abs(errors - [0.2, 0.3, math.pi / 4]) <= [0.1 + 1e-12, 0.1 + 1e-12, math.pi / 8 + 1e-12])
    assert errors.std(axis=0).min() > 0.02
    assert gym.make("WMRTrack-v0", start="paper").reset(seed=5)[1]["pose"].tolist() == [-0.2, -0.3, 0.0]


def test_observation_is_the_error_state_10_of_the_poses_in_info():
    env = gym.make("WMRTrack-v0")
    obs, info = env.reset(seed=1)
    rng = np.random.default_rng(0)
    for _ in range(200):
        expected = error_state(info["pose"], info["reference_pose"])
        assert obs[:3] == pytest.approx(expected.astype(np.float32), abs=1e-6)
        assert info["error"] == pytest.approx(expected, abs=1e-12)
        assert obs[3:] == pytest.approx([0.25, 0.5])
        obs, _, _, _, info = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        assert -math.pi <= info["error"][2] < math.pi


def test_error_evolves_as_14_given_the_measured_body_velocities():
    """Finite differences over each 10 ms period against (14) at the trapezoidal mean of the chassis' measured
    velocities. Tolerance: 2 % of the largest rate seen; the residual comes from the velocities varying
    non-linearly within a period (the wheels respond to each new voltage), about 0.5 % here."""
    env = gym.make("WMRTrack-v0")
    _, info = env.reset(seed=2)
    physics = env.unwrapped.physics
    dt = env.unwrapped.params.control_dt_s
    worst, largest = 0.0, 0.0
    for k in range(400):
        e0, vel0 = info["error"], physics.body_velocity()
        action = np.array([0.5 * math.sin(k / 30), 0.4 * math.cos(k / 50)], np.float32)
        _, _, _, _, info = env.step(action)
        vel1 = physics.body_velocity()
        u = [(vel0[0] + vel1[0]) / 2, (vel0[2] + vel1[2]) / 2]
        change = info["error"] - e0
        change[2] = wrap_angle(change[2])  # theta_e may cross +-pi
        predicted = error_dynamics(e0 + change / 2, 0.25, 0.5, u)
        measured = change / dt
        if k >= 10:  # the first 0.1 s starts the wheels from rest, far from linear within a period
            worst = max(worst, float(np.abs(measured - predicted).max()))
        largest = max(largest, float(np.abs(measured).max()))
    assert largest > 1.0  # the test drives real transients
    assert worst < 0.02 * largest


def test_info_holds_fresh_objects_with_every_key():
    env = gym.make("WMRTrack-v0")
    _, info0 = env.reset(seed=0)
    _, _, _, _, info1 = env.step(env.action_space.sample())
    keys = set(INFO_NAMES)
    assert keys == set(info0) == set(info1)  # exactly the documented keys (no odometry here)
    for key, value in info0.items():
        if isinstance(value, np.ndarray):
            assert not np.shares_memory(value, info1[key])
    assert info1["time"] == pytest.approx(0.01)
    assert info1["error"].dtype == np.float64


def test_reward_is_bounded_and_never_pays_for_speed():
    env = gym.make("WMRTrack-v0")
    env.reset(seed=0, options={"start": "paper"})
    for _ in range(20):
        _, reward, _, _, info = env.step(np.zeros(2, np.float32))
        assert 0.0 <= reward <= 1.0
    # never pays for speed: driving at full speed from the paper's start, each step's reward is what its error
    # alone is worth (the action held, so no rate cost), whatever the speed
    env.reset(seed=0, options={"start": "paper"})
    env.step(np.array([1.0, 0.0], np.float32))  # one step to take the action rate out of what follows
    for _ in range(20):
        _, fast_reward, _, _, info = env.step(np.array([1.0, 0.0], np.float32))
        expected, *_ = tracking_reward(info["position_error"], info["error"][2], 0.0, DEFAULT_REWARD_WEIGHTS)
        assert fast_reward == pytest.approx(expected, abs=1e-15) and fast_reward < 1.0
    # a change of action costs: the rate term, w_u |a_t - a_(t-1)| / (2 sqrt 2)
    _, jerk_reward, _, _, info = env.step(np.array([-1.0, 0.0], np.float32))
    expected, *_ = tracking_reward(info["position_error"], info["error"][2], 0.0, DEFAULT_REWARD_WEIGHTS)
    assert jerk_reward == pytest.approx(expected - 0.1 * 2.0 / (2.0 * math.sqrt(2.0)), abs=1e-12)


def test_reward_at_a_hand_worked_value():
    # d = 2 cm, theta_e = 0.5 rad, |a_t - a_(t-1)| = sqrt 2 (half the largest change):
    # c_p = (tanh(1) + tanh(0.04)) / 2 = (0.761594 + 0.039979) / 2 = 0.400787; c_h = tanh(1) = 0.761594; rate 0.5
    # reward = 1 - (0.8 * 0.400787 + 0.1 * 0.761594 + 0.1 * 0.5) = 0.553211
    reward, position_cost, heading_cost = tracking_reward(0.02, -0.5, 0.5, DEFAULT_REWARD_WEIGHTS)
    assert position_cost == pytest.approx(0.400787, abs=1e-6)
    assert heading_cost == pytest.approx(0.761594, abs=1e-6)
    assert reward == pytest.approx(0.553211, abs=1e-6)
    # on the reference, at rest, the reward is 1: the best there is
    assert tracking_reward(0.0, 0.0, 0.0, DEFAULT_REWARD_WEIGHTS)[0] == 1.0


def test_episode_ends_when_lost_and_truncates_at_20_s():
    env = gym.make("WMRTrack-v0")
    env.reset(seed=0)
    for _ in range(2000):
        _, _, terminated, truncated, info = env.step(np.array([-1.0, 0.0], np.float32))
        if terminated:
            break
    assert terminated and not truncated and info["position_error"] > 1.0
    env = gym.make("WMRTrack-v0", lost_distance_m=100.0)
    env.reset(seed=0)
    steps = 0
    truncated = False
    while not truncated:
        _, _, terminated, truncated, info = env.step(np.zeros(2, np.float32))
        steps += 1
    assert steps == 2000 and info["time"] == pytest.approx(20.0)


def test_bad_actions():
    env = gym.make("WMRTrack-v0").unwrapped
    env.reset(seed=0)
    for bad in ([np.nan, 0.0], [0.0, np.inf], [0.1, 0.2, 0.3], [[0.1, 0.2]], "go", 0.5):
        with pytest.raises(ValueError, match="action"):
            env.step(bad)
    # out-of-range actions are clipped: same episode as with the clipped action
    a = gym.make("WMRTrack-v0").unwrapped
    b = gym.make("WMRTrack-v0").unwrapped
    a.reset(seed=0)
    b.reset(seed=0)
    for _ in range(10):
        oa = a.step(np.array([5.0, -3.0]))[0]
        ob = b.step(np.array([1.0, -1.0], np.float32))[0]
        assert oa.tobytes() == ob.tobytes()


def test_action_command_conversions_round_trip():
    env = gym.make("WMRTrack-v0").unwrapped
    action = np.array([0.25, -0.5], np.float32)
    v, w = env.action_to_command(action)
    assert v == pytest.approx(0.25 * env.max_linear_speed_m_per_s)
    assert env.command_to_action(v, w) == pytest.approx(action)
    assert env.command_to_action(10.0, -100.0).tolist() == [1.0, -1.0]


def _random_and_extreme_action(k: int, rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
    """Step k's action: 200 steps of uniform noise, then 200 of the box's corners and edges, flipping sign."""
    extremes = np.array([[1, 1], [1, -1], [-1, 1], [-1, -1], [1, 0], [0, 1]], np.float32)
    if (k // 200) % 2:
        return np.broadcast_to(extremes[(k // 7) % len(extremes)] * (1 if (k // 3) % 2 else -1), shape)
    return rng.uniform(-1, 1, shape).astype(np.float32)


def test_long_run_of_random_and_extreme_actions_stays_finite_and_in_space():
    """20,000 steps of one env (its checker on), then 100,000 robot-steps of the vector env (bit for bit the single
    env's: tests/integration/test_vector.py), through many lost robots and resets."""
    env = gym.make("WMRTrack-v0")
    space = env.observation_space
    rng = np.random.default_rng(0)
    obs, _ = env.reset(seed=0)
    episodes = 0
    for k in range(20_000):
        obs, reward, terminated, truncated, info = env.step(_random_and_extreme_action(k, rng, (2,)))
        assert space.contains(obs) and math.isfinite(reward)
        if terminated or truncated:
            obs, _ = env.reset()
            episodes += 1
    assert episodes > 4
    venv = gym.make_vec("WMRTrack-v0", num_envs=50)
    low, high = venv.single_observation_space.low, venv.single_observation_space.high
    obs, _ = venv.reset(seed=0)
    ended = 0
    for k in range(2_000):
        obs, reward, terminated, truncated, _ = venv.step(_random_and_extreme_action(k, rng, (50, 2)))
        assert obs.dtype == np.float32 and np.all((obs >= low) & (obs <= high)) and np.all(np.isfinite(reward))
        ended += int(np.sum(terminated | truncated))
    assert ended > 20


def test_fine_error_feature_at_hand_worked_values_and_in_the_env():
    from wmr_gym.envs.observation import FeatureInputs, extra_feature_values

    # tanh(5 mm / 5 mm) = tanh(1) = 0.7615941559557649; tanh(-1 mm / 5 mm) = -tanh(0.2) = -0.197375320224904
    inputs = FeatureInputs((0.005, -0.001, 0.0, 0.25, 0.5), (0.0, 0.0), (0.0, 0.0), (0.0, 0.0), 1.0)
    fine = extra_feature_values(("fine_error",), inputs)
    assert fine == pytest.approx([0.7615941559557649, -0.197375320224904], abs=1e-15)
    env = gym.make("WMRTrack-v0", start="near", extra_observations=("last_action", "fine_error"))
    assert env.observation_space.shape == (9,) and env.observation_space.high[-2:].tolist() == [1.0, 1.0]
    obs, info = env.reset(seed=3)
    for _ in range(50):  # of the error in double precision (info's), then rounded like the rest of obs
        expected = np.tanh(info["error"][:2] / 0.005).astype(np.float32)
        assert np.array_equal(obs[-2:], expected) and np.all(np.abs(obs[-2:]) <= 1.0)
        obs, _, _, _, info = env.step(np.array([0.2, 0.0], np.float32))


def test_reference_ahead_feature_is_the_reference_0_2_s_later_in_both_envs_to_the_episode_end():
    from wmr_gym.controllers.base import env_command_limits
    from wmr_gym.controllers.registry import controller_entry

    kwargs = {"extra_observations": ("reference_ahead",), "max_episode_steps": 120}
    for env_id in ("WMRTrackRandom-v0", "WMRTrack-v0"):
        venv = gym.make_vec(env_id, num_envs=2, **kwargs)
        singles = [gym.make(env_id, **kwargs) for _ in range(2)]
        assert venv.single_observation_space.shape == (7,)
        high = venv.single_observation_space.high
        assert high[5:].tolist() == high[3:5].tolist()  # bounded as v_r and w_r
        law = controller_entry("kanayama_tuned").build().with_limits(*env_command_limits(venv))
        obs, _ = venv.reset(seed=4)
        assert obs.tobytes() == np.stack([e.reset(seed=4 + i)[0] for i, e in enumerate(singles)]).tobytes()
        for step in range(119):  # the last 20 steps read past the tabulated episode
            preview = venv.unwrapped.reference_preview(21)  # 20 periods of 10 ms ahead: row 20
            assert np.array_equal(obs[:, 5:], preview[:, 20, 3:5].astype(np.float32)), step
            assert np.array_equal(obs[:, 3:5], preview[:, 0, 3:5].astype(np.float32))
            action = law.predict(obs)[0]
            obs, _, terminated, truncated, _ = venv.step(action)
            single = np.stack([e.step(action[i])[0] for i, e in enumerate(singles)])
            assert not terminated.any() and (step == 118 or not truncated.any())
            if step < 118:
                assert obs.tobytes() == single.tobytes(), step
        if env_id == "WMRTrackRandom-v0":  # a random reference changes speed within 0.2 s somewhere
            assert np.any(preview[:, 20, 3] != preview[:, 0, 3])
