import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

from wmr_gym.controllers import KanayamaController, SlidingModeController
from wmr_gym.envs.vector import INFO_KEYS, WMRTrackVectorEnv
from wmr_gym.registration import ENV_IDS


def lockstep(env_id, n=3, steps=2300, seed=20, policy=None, **env_kwargs):
    """Step the vector env and n single envs (seeds seed + i) with the same actions, autoresetting the singles
    the NEXT_STEP way; every observation and info value must agree bit for bit (the reward, its costs and the
    distance to 1e-14: tanh and hypot). Returns the largest pose difference seen (0.0)."""
    venv = gym.make_vec(env_id, num_envs=n, **env_kwargs)
    obs, info = venv.reset(seed=seed)
    singles = [gym.make(env_id, **env_kwargs) for _ in range(n)]
    single_obs = [env.reset(seed=seed + i)[0] for i, env in enumerate(singles)]
    assert np.array_equal(np.array(single_obs), obs)
    rng = np.random.default_rng(0)
    restart = [False] * n
    worst = 0.0
    for _ in range(steps):
        actions = policy.predict(obs)[0] if policy else rng.uniform(-1, 1, (n, 2)).astype(np.float32)
        obs, reward, terminated, truncated, info = venv.step(actions)
        for i, env in enumerate(singles):
            if restart[i]:
                single, _ = env.reset()
                assert np.array_equal(single, obs[i]) and reward[i] == 0.0
                restart[i] = False
                continue
            single, single_reward, term, trunc, single_info = env.step(actions[i])
            worst = max(worst, float(np.abs(single_info["pose"] - info["pose"][i]).max()))
            assert (term, trunc) == (terminated[i], truncated[i])
            # the reward's tanh and the distance's hypot are math's on one robot and NumPy's on a batch: they agree
            # to the last bit or two; everything else (the state, the observation) bit for bit
            assert single_reward == pytest.approx(reward[i], rel=1e-14, abs=1e-15)
            assert np.array_equal(single, obs[i])
            for key in INFO_KEYS:
                if key.startswith("reward_") or key == "position_error":
                    assert single_info[key] == pytest.approx(info[key][i], rel=1e-14, abs=1e-15), key
                else:
                    assert np.array_equal(single_info[key], info[key][i]), key
            restart[i] = term or trunc
    return worst


@pytest.mark.parametrize("env_id", sorted(ENV_IDS))
def test_robot_i_reproduces_the_single_env_with_seed_plus_i(env_id):
    # random actions: episodes end (lost) and restart, so autoresets and reseeding are exercised
    assert lockstep(env_id, steps=600) <= 1e-9


def test_equivalence_with_the_extra_observations_the_agents_train_on():
    extras = ("wheel_speeds", "last_action", "error_integral", "fine_error")
    assert lockstep("WMRTrackRandom-v0", n=3, steps=700, extra_observations=extras) == 0.0
    # the reference's velocities ahead, with episodes short enough that the 1 s lead reads past the episode's table
    previews = ("reference_preview", "fine_error", "reference_ahead")
    assert lockstep("WMRTrackRandom-v0", n=2, steps=400, extra_observations=previews, max_episode_steps=150) == 0.0


def test_the_reference_preview_is_the_references_velocities_half_a_second_and_a_second_ahead():
    env = gym.make("WMRTrack-v0", extra_observations=("reference_preview", "reference_ahead"))
    obs, _ = env.reset(seed=0)
    reference = env.unwrapped.reference
    for step in range(3):
        t = step * 0.01
        expected = [*reference.sample(t + 0.5)[3:], *reference.sample(t + 1.0)[3:], *reference.sample(t + 0.2)[3:]]
        assert obs[5:] == pytest.approx(np.array(expected, np.float32), abs=1e-6)
        obs, *_ = env.step(np.zeros(2, np.float32))
    # the paper's circle: v_r = 0.25 m/s and w_r = 0.5 rad/s at every lead
    assert obs[5:] == pytest.approx([0.25, 0.5, 0.25, 0.5, 0.25, 0.5])


def test_equivalence_over_whole_episodes_under_a_controller():
    env = gym.make_vec("WMRTrackRandom-v0", num_envs=2)
    assert lockstep("WMRTrackRandom-v0", n=2, steps=2100, policy=SlidingModeController.for_env(env)) <= 1e-9


def test_same_step_autoreset_puts_the_last_observation_in_final_obs():
    venv = gym.make_vec("WMRTrack-v0", num_envs=2, autoreset_mode=AutoresetMode.SAME_STEP, max_episode_steps=50)
    single = gym.make("WMRTrack-v0", max_episode_steps=50)
    obs, _ = venv.reset(seed=0)
    single.reset(seed=0)
    for _ in range(50):
        action = np.full((2, 2), 0.3, np.float32)
        obs, reward, terminated, truncated, info = venv.step(action)
        last, *_ = single.step(action[0])
    assert truncated.all() and not terminated.any()
    assert np.array_equal(info["final_obs"][0], last) and info["_final_obs"].all()
    assert info["final_info"]["time"][0] == pytest.approx(0.5)
    # the returned observation already starts the next episode
    assert info["time"][0] == 0.0
    assert not np.array_equal(obs[0], last)


def test_next_step_autoreset_spends_one_step_on_the_reset():
    venv = gym.make_vec("WMRTrack-v0", num_envs=2, max_episode_steps=10)
    venv.reset(seed=0)
    for _ in range(10):
        _, _, _, truncated, info = venv.step(np.zeros((2, 2), np.float32))
    assert truncated.all() and info["time"][0] == pytest.approx(0.1)
    obs, reward, terminated, truncated, info = venv.step(np.ones((2, 2), np.float32))
    assert np.all(reward == 0.0) and not truncated.any() and np.all(info["time"] == 0.0)
    assert obs[:, :3] == pytest.approx(info["error"].astype(np.float32))


def test_seeding_spaces_and_reset_mask():
    venv = gym.make_vec("WMRTrackRandom-v0", num_envs=4)
    assert isinstance(venv.unwrapped, WMRTrackVectorEnv)
    assert venv.observation_space.shape == (4, 5) and venv.action_space.shape == (4, 2)
    assert venv.single_action_space == gym.spaces.Box(-1, 1, (2,), np.float32)
    a, _ = venv.reset(seed=3)
    b, _ = venv.reset(seed=3)
    c, _ = venv.reset(seed=4)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert np.array_equal(a[1], c[0])  # robot 1 of seed 3 is robot 0 of seed 4
    assert venv.observation_space.contains(a)
    venv.step(np.full((4, 2), 0.5, np.float32))
    mask = np.array([True, False, False, False])
    obs, info = venv.reset(seed=[3, None, None, None], options={"reset_mask": mask})
    assert np.array_equal(obs[0], a[0]) and info["time"][1] > 0
    assert set(INFO_KEYS) <= set(info)


def test_batched_controllers_run_a_whole_vector_env_in_one_call():
    venv = gym.make_vec("WMRTrack-v0", num_envs=8)
    obs, _ = venv.reset(seed=0, options={"start": "paper"})
    for controller in (SlidingModeController.for_env(venv), KanayamaController.for_env(venv)):
        actions, _ = controller.predict(obs)
        assert actions.shape == (8, 2)
        for i in range(8):
            assert np.array_equal(actions[i], controller.predict(obs[i])[0])


def test_bad_arguments_raise():
    for kwargs, name in [
        ({"num_envs": 0}, "num_envs"),
        ({"num_envs": 2.5}, "num_envs"),
        ({"num_envs": 2, "autoreset_mode": "sometimes"}, "autoreset_mode"),
        ({"num_envs": 2, "friction": -1.0}, "friction"),
    ]:
        with pytest.raises(ValueError, match=name):
            gym.make_vec("WMRTrack-v0", **kwargs)
    venv = gym.make_vec("WMRTrack-v0", num_envs=3)
    venv.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(3, 2\)"):
        venv.step(np.zeros((2, 2)))
    with pytest.raises(ValueError, match="finite"):
        venv.step(np.full((3, 2), np.nan))


def test_sb3_adapter_trains_ppo_under_vecmonitor_vecnormalize_and_evalcallback(tmp_path):
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import EvalCallback
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from wmr_gym.rl.sb3 import make_sb3_vec_env

    venv = VecNormalize(VecMonitor(make_sb3_vec_env("WMRTrackRandom-v0", n_envs=4, seed=0, max_episode_steps=100)))
    eval_env = VecNormalize(
        VecMonitor(make_sb3_vec_env("WMRTrack-v0", n_envs=2, seed=1, max_episode_steps=100)),
        training=False,
        norm_reward=False,
    )
    callback = EvalCallback(eval_env, eval_freq=64, n_eval_episodes=2, log_path=str(tmp_path), verbose=0)
    model = PPO("MlpPolicy", venv, n_steps=64, batch_size=64, n_epochs=2, seed=0, verbose=0)
    model.learn(512, callback=callback)
    assert model.num_timesteps >= 512
    assert np.isfinite(callback.last_mean_reward) and callback.last_mean_reward > 0
    # episodes ended and were reported by VecMonitor with SB3's terminal conventions
    assert len(model.ep_info_buffer) > 0
    assert venv.get_attr("max_linear_speed_m_per_s")[0] == pytest.approx(0.3874, abs=1e-3)


def test_sb3_adapter_follows_the_terminal_observation_convention():
    from wmr_gym.rl.sb3 import make_sb3_vec_env

    venv = make_sb3_vec_env("WMRTrack-v0", n_envs=2, seed=0, max_episode_steps=30)
    single = gym.make("WMRTrack-v0", max_episode_steps=30)
    venv.reset()
    single.reset(seed=0)
    action = np.full((2, 2), 0.2, np.float32)
    for step in range(30):
        obs, rewards, dones, infos = venv.step(action)
        last, *_ = single.step(action[0])
        assert rewards.dtype == np.float32 and dones.dtype == bool
        assert dones.all() == (step == 29)  # truncated at the time limit, not before
    first, _ = single.reset()
    for i in range(2):
        assert "terminal_observation" in infos[i] and infos[i]["TimeLimit.truncated"] is True
    assert np.array_equal(infos[0]["terminal_observation"], last)  # the last observation of the old episode
    assert not np.array_equal(obs[0], last)  # and obs is the new episode's first (SB3 resets in the same step)
    assert infos[0]["time"] == pytest.approx(0.30)  # the final info's per-robot values, not the fresh episode's


def test_episode_steps_truncate_the_first_episodes_and_only_them():
    venv = gym.make_vec("WMRTrack-v0", num_envs=3, max_episode_steps=50, autoreset_mode=AutoresetMode.SAME_STEP)
    venv.reset(seed=0, options={"episode_steps": [5, 50, 12]})
    ends: list[list[int]] = [[], [], []]
    for t in range(1, 111):
        _, _, terminated, truncated, _ = venv.step(np.zeros((3, 2), np.float32))
        assert not terminated.any()
        for i in np.flatnonzero(truncated):
            ends[i].append(t)
    assert ends == [[5, 55, 105], [50, 100], [12, 62]]  # the first episode cut, every later one the full 50 steps


@pytest.mark.parametrize("steps", [[0, 5, 5], [5, 5], [5, 5, 51], [1.5, 2, 3], ["a", "b", "c"], [np.nan, 1, 1]])
def test_episode_steps_out_of_range_are_refused_by_name(steps):
    venv = gym.make_vec("WMRTrack-v0", num_envs=3, max_episode_steps=50)
    with pytest.raises(ValueError, match=r"options\['episode_steps'\] must be 3 whole numbers from 1 to"):
        venv.reset(seed=0, options={"episode_steps": steps})


def test_staggered_training_robots_leave_step_and_repeat_by_seed():
    from wmr_gym.rl.sb3 import make_sb3_vec_env

    def first_truncations(seed: int) -> np.ndarray:
        venv = make_sb3_vec_env("WMRTrack-v0", n_envs=6, seed=seed, stagger_episodes=True, max_episode_steps=40)
        venv.reset()
        first = np.zeros(6, int)
        for t in range(1, 41):
            _, _, dones, infos = venv.step(np.zeros((6, 2), np.float32))
            for i in np.flatnonzero(dones & (first == 0)):
                assert infos[i]["TimeLimit.truncated"]  # a cut, which PPO bootstraps, not a loss
                first[i] = t
        return first

    a, b = first_truncations(3), first_truncations(3)
    assert np.array_equal(a, b) and (a >= 1).all() and (a <= 40).all() and len(set(a.tolist())) > 1
    assert not np.array_equal(a, first_truncations(4))
    plain = make_sb3_vec_env("WMRTrack-v0", n_envs=2, seed=3, max_episode_steps=40)  # off: the full length
    plain.reset()
    assert not any(plain.step(np.zeros((2, 2), np.float32))[2].any() for _ in range(39))
