"""What every classical controller of the suite shares: the SB3 policy protocol on the env's observations."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wmr_gym.model.checks import check_observation, real


def env_command_limits(env: Any) -> tuple[float, float]:
    """(max_linear_speed_m_per_s, max_angular_speed_rad_per_s) of a WMRTrack env, a Gymnasium vector env or an SB3
    VecEnv.

    These are the command values that action +-1 maps to.
    """
    names = ("max_linear_speed_m_per_s", "max_angular_speed_rad_per_s")
    if hasattr(env, "get_attr") and hasattr(env, "num_envs") and not hasattr(env, "unwrapped"):
        return float(env.get_attr(names[0])[0]), float(env.get_attr(names[1])[0])  # SB3 VecEnv
    target = env.unwrapped if hasattr(env, "unwrapped") else env
    if all(hasattr(target, name) for name in names):
        return float(getattr(target, names[0])), float(getattr(target, names[1]))
    if hasattr(env, "get_wrapper_attr"):
        return float(env.get_wrapper_attr(names[0])), float(env.get_wrapper_attr(names[1]))
    raise ValueError(f"cannot read the command limits {names} from {env!r}; pass them explicitly")


class TrackingController(ABC):
    """A state-feedback law on the error state (10), usable where a trained SB3 agent is.

    ``command(error, v_r, w_r)`` returns the body command (v, w) in m/s and rad/s for one error state (shape (3,))
    or a batch (shape (N, 3), with v_r and w_r of shape (N,)). ``predict`` follows SB3's policy protocol on the
    env's observations ``[x_e, y_e, theta_e, v_r, w_r]`` and returns the env's normalised actions, so
    ``stable_baselines3.common.evaluation.evaluate_policy`` runs it unchanged. The normalisation needs the env's
    command limits: set them with ``for_env(env)`` or ``with_limits(v_max, w_max)``.
    """

    max_linear_speed_m_per_s: float | None = None
    max_angular_speed_rad_per_s: float | None = None

    @abstractmethod
    def command(self, error: ArrayLike, v_r: ArrayLike, w_r: ArrayLike) -> NDArray[np.float64]:
        """Body command(s) (..., 2) = (v, w) for error state(s) (..., 3)."""

    def with_limits(self, max_linear_speed_m_per_s: float, max_angular_speed_rad_per_s: float):
        """Set the command values that action +-1 stands for; returns self."""
        self.max_linear_speed_m_per_s = real("max_linear_speed_m_per_s", max_linear_speed_m_per_s, 0.0, low_open=True)
        self.max_angular_speed_rad_per_s = real(
            "max_angular_speed_rad_per_s", max_angular_speed_rad_per_s, 0.0, low_open=True
        )
        return self

    @classmethod
    def for_env(cls, env: Any, **gains: Any):
        """A controller with the given gains, normalising its actions for ``env``'s command limits."""
        return cls(**gains).with_limits(*env_command_limits(env))

    def command_from_observation(self, observation: ArrayLike) -> NDArray[np.float64]:
        """Body command(s) (..., 2) from env observation(s) (..., 5 or more: extra features are ignored)."""
        obs = check_observation(observation, 5)
        return self.command(obs[..., :3], obs[..., 3], obs[..., 4])

    def predict(
        self,
        observation: ArrayLike,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[NDArray[np.float32], Any]:
        """SB3's protocol: normalised float32 action(s) (..., 2) in [-1, 1] for observation(s) (..., 5)."""
        if self.max_linear_speed_m_per_s is None or self.max_angular_speed_rad_per_s is None:
            raise ValueError("the controller has no command limits; build it with for_env(env) or with_limits()")
        command = self.command_from_observation(observation)
        scale = np.array([self.max_linear_speed_m_per_s, self.max_angular_speed_rad_per_s])
        return np.clip(command / scale, -1.0, 1.0).astype(np.float32), state
