"""A stable-baselines3 ``VecEnv`` over the native vector env, so that SB3 trains on all robots of one Space.

    from wmr_gym.rl.sb3 import make_sb3_vec_env
    venv = VecNormalize(VecMonitor(make_sb3_vec_env("WMRTrackRandom-v0", n_envs=16, seed=0)))
    model = PPO("MlpPolicy", venv)

SB3's ``VecEnv`` and Gymnasium's ``VectorEnv`` differ in their autoreset and info conventions; the adapter runs
the native env in ``SAME_STEP`` mode and translates: ``final_obs`` becomes ``infos[i]["terminal_observation"]``,
``infos[i]["TimeLimit.truncated"]`` is ``truncated and not terminated``, the reset infos go to ``reset_infos``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvObs, VecEnvStepReturn

import wmr_gym  # noqa: F401  (registers the ids)
from wmr_gym.envs.vector import INFO_KEYS, WMRTrackVectorEnv
from wmr_gym.model.checks import boolean, whole

# scalar info values SB3 users read per robot (the rest stays in the native env's batched infos)
PER_ROBOT_INFO = ("position_error", "time", "reward_position", "reward_heading", "reward_action_rate")


class WMRTrackSB3VecEnv(VecEnv):
    """SB3 ``VecEnv`` over a ``WMRTrackVectorEnv`` in SAME_STEP autoreset mode.

    The robots share one configuration, so ``get_attr`` reads the vector env's attribute (through its wrappers,
    such as ``max_linear_speed_m_per_s`` or ``params``) once for each robot asked for, and ``env_method`` calls the
    vector env's method once and returns its result for each robot asked for. ``set_attr`` sets an attribute of
    the vector env, for every robot at once.

    ``stagger_episodes=True`` cuts each robot's first episode after a random number of steps (uniform from 1 to
    ``max_episode_steps``, drawn from the seed given to ``seed()``; a truncation, which PPO bootstraps). Robots
    started together would otherwise stay in step: with 256 robots a 1 M-step run sees two episodes a robot, and
    every rollout would hold the same few tenths of a second of all of them (the first of them only the start
    transients), so that each update fits one phase of the episode. Staggered, every rollout holds every phase.
    Later episodes have the full length; without the flag nothing changes.
    """

    def __init__(self, vector_env: gym.vector.VectorEnv, stagger_episodes: bool = False) -> None:
        native = vector_env.unwrapped
        if not isinstance(native, WMRTrackVectorEnv):
            raise ValueError(f"vector_env must be (a wrapper of) a WMRTrackVectorEnv, got {type(native).__name__}")
        if native.autoreset_mode != AutoresetMode.SAME_STEP:
            raise ValueError("vector_env must use autoreset_mode=AutoresetMode.SAME_STEP for SB3")
        self.venv = vector_env  # before super().__init__, which reads render_mode through get_attr
        self.native = native
        super().__init__(vector_env.num_envs, vector_env.single_observation_space, vector_env.single_action_space)
        self._actions: np.ndarray | None = None
        self.stagger_episodes = boolean("stagger_episodes", stagger_episodes)
        if self.stagger_episodes and not native.time_limited:
            raise ValueError("stagger_episodes needs a time limit: the vector env has max_episode_steps=-1")
        self._stagger_rng: np.random.Generator | None = None

    def reset(self) -> VecEnvObs:
        seeds = self._seeds if any(s is not None for s in self._seeds) else None
        options = self._options[0] if self._options and self._options[0] else None
        if self.stagger_episodes:
            if self._stagger_rng is None or seeds is not None:  # its own stream: the robots' draws stay as they were
                first = None if seeds is None else seeds[0]
                self._stagger_rng = np.random.default_rng(None if first is None else [int(first), 0x57A6])
            most = self.native.max_episode_steps
            options = {**(options or {}), "episode_steps": self._stagger_rng.integers(1, most + 1, self.num_envs)}
        obs, info = self.venv.reset(seed=seeds, options=options)  # type: ignore[arg-type]  # the native vector env takes a list of seeds
        self.reset_infos = self._split(info, range(self.num_envs))
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self) -> VecEnvStepReturn:
        obs, rewards, terminated, truncated, info = self.venv.step(self._actions)
        dones = terminated | truncated
        infos = self._split(info, range(self.num_envs))
        for i in np.flatnonzero(dones):
            infos[i]["terminal_observation"] = info["final_obs"][i]
            infos[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
            final = info["final_info"]
            infos[i].update({key: final[key][i] for key in PER_ROBOT_INFO})
            self.reset_infos[i] = self._split(info, [i])[0]
        return obs, rewards.astype(np.float32), dones, infos

    @staticmethod
    def _split(info: dict[str, Any], indices) -> list[dict[str, Any]]:
        """One dict per robot of ``indices`` with its PER_ROBOT_INFO values as Python scalars: each key's column
        converted once (``tolist``), not element by element."""
        rows = list(indices)
        columns = [np.asarray(info[key])[rows].tolist() for key in PER_ROBOT_INFO]
        return [dict(zip(PER_ROBOT_INFO, values, strict=True)) for values in zip(*columns, strict=True)]

    def close(self) -> None:
        self.venv.close()

    def _attribute(self, name: str) -> Any:
        for env in (self.venv, self.native):
            try:
                return getattr(env, name)
            except AttributeError:
                continue
        raise AttributeError(f"the vector env has no attribute {name!r}")

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        value = self._attribute(attr_name)
        return [value for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        if sorted(self._get_indices(indices)) != list(range(self.num_envs)):
            raise ValueError(f"set_attr({attr_name!r}) sets the shared configuration: indices must be all robots")
        setattr(self.native, attr_name, value)

    def env_method(self, method_name: str, *method_args, indices: VecEnvIndices = None, **method_kwargs) -> list[Any]:
        result = self._attribute(method_name)(*method_args, **method_kwargs)
        return [result for _ in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]  # the robots are bare WMRTrackEnv instances

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [None for _ in range(self.num_envs)]


def make_sb3_vec_env(
    env_id: str = "WMRTrack-v0",
    n_envs: int = 1,
    seed: int | None = None,
    residual: dict[str, Any] | None = None,
    stagger_episodes: bool = False,
    **env_kwargs: Any,
):
    """The native vector env of ``env_id`` with ``n_envs`` robots, as an SB3 VecEnv (seeded if ``seed`` is given).

    ``residual`` (keyword arguments of ``ResidualControlVector``: scale, fade_m) wraps it for residual RL on the SMC;
    ``stagger_episodes`` staggers the robots' first episodes (see ``WMRTrackSB3VecEnv``).
    """
    from wmr_gym.registration import check_env_id

    check_env_id(env_id)
    if residual is not None and not isinstance(residual, dict):
        raise TypeError(f"residual must be None or ResidualControlVector's keyword arguments (a dict), got "
                        f"{residual!r}")  # fmt: skip
    if seed is not None:
        whole("seed", seed, 0)
    vector_env = gym.make_vec(env_id, num_envs=n_envs, autoreset_mode=AutoresetMode.SAME_STEP, **env_kwargs)
    if residual is not None:
        from wmr_gym.rl.residual import ResidualControlVector

        vector_env = ResidualControlVector(vector_env, **residual)
    venv = WMRTrackSB3VecEnv(vector_env, stagger_episodes=stagger_episodes)
    if seed is not None:
        venv.seed(seed)
    return venv


__all__ = ["INFO_KEYS", "WMRTrackSB3VecEnv", "make_sb3_vec_env"]
