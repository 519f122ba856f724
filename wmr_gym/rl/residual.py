"""Residual control: the agent's action is a correction added to a classical controller's.

    env = ResidualControl(gym.make("WMRTrackRandom-v0"), scale=0.3)          # the paper's SMC underneath
    venv = ResidualControlVector(gym.make_vec("WMRTrackRandom-v0", num_envs=16))

The applied (normalised) action is ``clip(base(obs) + scale * a, -1, 1)`` (optionally faded near the
reference, ``fade_m`` and ``fade_start_m``), where ``base`` is the controller's ``predict`` on the env's own
observation (the paper's SMC, the tuned SMC or the kinematic feedforward) and ``a`` in [-1, 1]^2 the agent's,
optionally chosen in the travel and speed frames (``travel_frame``, ``speed_frame``); with ``base_ahead`` the
controller reads the reference's velocities 0.2 s ahead (the ``reference_ahead`` feature) in place of v_r and w_r,
so that it anticipates the motors' lag. With ``a = 0`` the env
behaves exactly as under the controller, so the agent starts from its law and learns what to change. Rewards and
episodes are the env's, observations too unless a frame is asked for. ``info["base_action"]`` (single env) reports
the controller's part.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any

import gymnasium as gym
import numpy as np

from wmr_gym.controllers import TrackingController
from wmr_gym.controllers.base import env_command_limits
from wmr_gym.controllers.registry import controller_entry, controller_names
from wmr_gym.envs.observation import (
    speed_frame_action,
    speed_frame_observation,
    travel_frame_action,
    travel_frame_observation,
)
from wmr_gym.model.checks import boolean, real


def compose(
    base_action: np.ndarray,
    residual: np.ndarray,
    scale: Any,
    observation: Any = None,
    fade_m: float | None = None,
    fade_start_m: float = 0.0,
) -> np.ndarray:
    """The applied action: the controller's plus the scaled residual, clipped to the action space.

    With ``fade_m``, the residual is further multiplied by ``clip((d - fade_start_m) / (fade_m - fade_start_m), 0, 1)``,
    d the position error of the observation (single or batched): near the reference the correction fades out
    (linearly from fade_m down to fade_start_m, and is zero below that) and the controller's own steady state is
    kept.
    """
    residual = np.asarray(residual, dtype=np.float32) * np.asarray(scale, dtype=np.float32)
    if fade_m is not None:
        if isinstance(fade_m, float) and isinstance(fade_start_m, float) and 0.0 <= fade_start_m < fade_m < np.inf:
            # the wrappers' checked floats: compose runs every step, so the checks of fade_gain are skipped
            gain = _gain(np.asarray(observation, dtype=np.float32), fade_m, fade_start_m)
        else:
            gain = fade_gain(observation, fade_m, fade_start_m)
        residual = residual * gain[..., None]
    return np.clip(base_action + residual, -1.0, 1.0).astype(np.float32)


def fade_gain(observation: Any, fade_m: float, fade_start_m: float = 0.0) -> np.ndarray:
    """The fade's factor on the correction, in [0, 1], for an observation (d,) or a batch (N, d):
    ``clip((d - fade_start_m) / (fade_m - fade_start_m), 0, 1)`` with d the position error (m), in float32 as the
    wrappers apply it."""
    fade, start = check_fade(fade_m, fade_start_m)
    if fade is None:
        raise ValueError("fade_gain needs a fade: fade_m a distance > 0 in m, got None")
    obs = np.asarray(observation, dtype=np.float32)
    if obs.ndim not in (1, 2) or obs.shape[-1] < 2:
        raise ValueError(f"observation must be (d,) or (N, d) with x_e and y_e first, got shape {obs.shape}")
    if not np.all(np.isfinite(obs[..., :2])):
        raise ValueError("observation's x_e and y_e must be finite (no NaN or inf): the fade is read from them")
    return _gain(obs, fade, start)


def _gain(obs: np.ndarray, fade_m: float, fade_start_m: float) -> np.ndarray:
    """fade_gain's arithmetic on a float32 observation, its arguments checked (the wrappers' hot path)."""
    distance = np.hypot(obs[..., 0], obs[..., 1])
    return np.clip((distance - fade_start_m) / (fade_m - fade_start_m), 0.0, 1.0)


def _check_scale(scale: Any) -> float | tuple[float, float]:
    """One scale for both action components, or a (v, w) pair."""
    try:
        values = np.atleast_1d(np.asarray(scale, dtype=np.float64))
    except (TypeError, ValueError):
        values = np.array([np.nan])
    if (isinstance(scale, (bool, np.bool_)) or values.shape not in ((1,), (2,)) or not np.all(np.isfinite(values))
            or np.any(values <= 0)):
        raise ValueError(f"scale must be a number > 0 or a (v, w) pair of them, got {scale!r}")
    return float(values[0]) if values.shape == (1,) else (float(values[0]), float(values[1]))


def agent_observation(obs: Any, features: tuple[str, ...], travel_frame: bool, speed_frame: bool) -> np.ndarray:
    """What a residual agent observes of the env's observation(s): in the travel frame, the speed frame, both
    (they commute) or neither."""
    if travel_frame:
        obs = travel_frame_observation(obs, features)
    return speed_frame_observation(obs, features) if speed_frame else obs


def env_action(action: Any, obs: Any, travel_frame: bool, speed_frame: bool) -> np.ndarray:
    """A residual agent's action, chosen in its frames, in the env's: ``obs`` is the env's own observation."""
    if speed_frame:
        action = speed_frame_action(action, obs)
    return travel_frame_action(action, obs) if travel_frame else action


def base_controllers() -> tuple[str, ...]:
    """The controllers a residual agent can correct, by the name its config and manifest record: the registry's
    entries with ``residual_base`` ("smc", the paper's gains; "smc_tuned", baselines/tune.py's; "feedforward",
    the reference's velocities alone, no feedback)."""
    return controller_names(residual_base=True)


def base_law(name: str = "smc") -> TrackingController:
    """One of ``base_controllers()`` by name, with its registered gains."""
    bases = base_controllers()
    if not isinstance(name, str) or name not in bases:
        raise ValueError(f"controller must be a TrackingController or one of {list(bases)}, got {name!r}")
    return controller_entry(name).build()


def base_controller(controller: TrackingController | str | None, env: Any) -> TrackingController:
    """The residual's base for ``env``: a TrackingController as given, or ``base_law(controller)`` with ``env``'s
    command limits."""
    if isinstance(controller, TrackingController):
        return controller
    return base_law("smc" if controller is None else controller).with_limits(*env_command_limits(env))


def ahead_index(features: tuple[str, ...], base_ahead: Any, what: str = "base_ahead") -> int | None:
    """Where the base law finds the reference's velocities ahead (the index of ``v_r_ahead`` in ``features``) if
    ``base_ahead``, else None; ``what`` names the law in the error."""
    if not boolean("base_ahead", base_ahead):
        return None
    if "v_r_ahead" not in features:
        raise ValueError(f"{what} needs the env's reference_ahead feature (extra_observations=[..., "
                         f"'reference_ahead']); the observation is {list(features)}")  # fmt: skip
    return tuple(features).index("v_r_ahead")


def base_observation(obs: Any, index: int | None) -> Any:
    """What the base law reads of the env's observation(s): the observation itself, or with ``index`` (from
    ``ahead_index``) v_r and w_r replaced by the velocities ahead at ``index`` and ``index + 1``."""
    if index is None:
        return obs
    seen = np.array(obs, copy=True)
    if seen.ndim == 0 or seen.shape[-1] < index + 2:
        raise ValueError(f"the base law reads v_r and w_r ahead at entries {index} and {index + 1} of the "
                         f"observation, which has shape {seen.shape}")  # fmt: skip
    seen[..., 3:5] = seen[..., index : index + 2]
    return seen


def check_fade(fade_m: Any, fade_start_m: Any) -> tuple[float | None, float]:
    """(fade_m, fade_start_m) as floats: fade_m None or a finite distance > 0 (m), fade_start_m in [0, fade_m)."""
    fade = None if fade_m is None else real("fade_m", fade_m, 0.0, low_open=True, unit="m (or None: no fade)")
    start = real("fade_start_m", fade_start_m, 0.0, fade, high_open=True, unit="m") if fade is not None else (
        real("fade_start_m", fade_start_m, 0.0, unit="m"))  # fmt: skip
    if start and fade is None:
        raise ValueError("fade_start_m needs fade_m")
    return fade, start


@dataclass(frozen=True)
class ResidualSpec:
    """How a residual agent's action is composed with its base law: ``ResidualControl``'s options as one checked
    value, which run manifests record (``RunManifest.residual``, as a dict) and every consumer reads by attribute
    (the policy's ``predict``, the distillation, the ONNX and C exports).

    Attributes:
        controller: the base law, a name of ``base_controllers()``.
        scale: the largest correction per component (v, w), in normalised action units.
        fade_m: the position error (m) below which the correction fades out, or None (no fade).
        fade_start_m: where the fade reaches zero (m), below ``fade_m``.
        travel_frame, speed_frame: the frames the agent observes and acts in.
        base_ahead: the base law reads v_r and w_r 0.2 s ahead (the ``reference_ahead`` feature).
    """

    controller: str = "smc"
    scale: tuple[float, float] = (1.0, 1.0)
    fade_m: float | None = None
    fade_start_m: float = 0.0
    travel_frame: bool = False
    speed_frame: bool = False
    base_ahead: bool = False

    def __post_init__(self) -> None:
        if self.controller not in base_controllers():
            raise ValueError(f"controller must be one of {list(base_controllers())}, got {self.controller!r}")
        scale = _check_scale(self.scale)
        object.__setattr__(self, "scale", scale if isinstance(scale, tuple) else (scale, scale))
        fade_m, fade_start_m = check_fade(self.fade_m, self.fade_start_m)
        object.__setattr__(self, "fade_m", fade_m)
        object.__setattr__(self, "fade_start_m", fade_start_m)
        for name in ("travel_frame", "speed_frame", "base_ahead"):
            object.__setattr__(self, name, boolean(name, getattr(self, name)))

    @classmethod
    def from_mapping(cls, options: Mapping[str, Any]) -> ResidualSpec:
        """From a manifest's or a config's dict of ``ResidualControl`` options; a ValueError names an unknown one."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(options) - known)
        if unknown:
            raise ValueError(f"unknown residual options {unknown}: the options are {sorted(known)}")
        values = dict(options)
        if values.get("fade_start_m") is None:
            values.pop("fade_start_m", None)
        return cls(**values)

    @property
    def frames(self) -> tuple[bool, bool]:
        """(travel_frame, speed_frame)."""
        return self.travel_frame, self.speed_frame


class _Residual:
    """What both wrappers share: remember the last observation, add the controller's action to the agent's."""

    controller: TrackingController
    scale: float | tuple[float, float]
    fade_m: float | None
    fade_start_m: float
    env: Any

    travel_frame: bool
    speed_frame: bool
    base_ahead: int | None  # where the base law reads the velocities ahead (ahead_index), or None
    _features: tuple[str, ...]

    def _agent_view(self, obs: np.ndarray) -> np.ndarray:
        return agent_observation(obs, self._features, self.travel_frame, self.speed_frame)

    def _setup(self, controller: Any, scale: Any, fade_m: Any, fade_start_m: Any, travel_frame: Any,
               speed_frame: Any, base_ahead: Any, env: Any) -> None:
        """What both wrappers' __init__ do after the base class's: the base law for ``env``, the scale, the fade
        and the frames."""
        if not hasattr(env.unwrapped, "observation_features"):
            raise TypeError(f"env must be a WMRTrack env (gym.make or gym.make_vec of a WMRTrack id), got {env!r}")
        wrapped = env
        while wrapped is not None:  # a residual on a residual would add its base law twice
            if isinstance(wrapped, _Residual):
                raise ValueError("env is a residual env already: wrap the WMRTrack env once, with the base law and "
                                 "options you mean")  # fmt: skip
            wrapped = getattr(wrapped, "env", None)
        self.controller = base_controller(controller, env)
        self.scale = _check_scale(scale)
        self.fade_m, self.fade_start_m = check_fade(fade_m, fade_start_m)
        self._setup_frames(travel_frame, speed_frame)
        self.base_ahead = ahead_index(self._features, base_ahead)
        self._obs: np.ndarray | None = None

    def _setup_frames(self, travel_frame: Any, speed_frame: Any) -> None:
        self.travel_frame = boolean("travel_frame", travel_frame)
        self.speed_frame = boolean("speed_frame", speed_frame)
        self._features = tuple(self.env.unwrapped.observation_features)
        if self.speed_frame:
            unbounded = gym.spaces.Box(-np.inf, np.inf, (len(self._features),), np.float32)
            if isinstance(self, gym.vector.VectorWrapper):
                self.single_observation_space = unbounded
                self.observation_space = gym.vector.utils.batch_space(unbounded, self.num_envs)
            else:
                self.observation_space = unbounded  # type: ignore[has-type]  # gymnasium declares the spaces in __init__

    def reset(self, **kwargs: Any):
        obs, info = self.env.reset(**kwargs)
        self._obs = obs
        return self._agent_view(obs), info

    def _residual_step(self, action: Any):
        if self._obs is None:
            raise RuntimeError("call reset() before step()")
        base, _ = self.controller.predict(base_observation(self._obs, self.base_ahead))
        action = env_action(action, self._obs, self.travel_frame, self.speed_frame)
        applied = compose(base, action, self.scale, self._obs, self.fade_m, self.fade_start_m)
        obs, reward, terminated, truncated, info = self.env.step(applied)
        self._obs = obs
        if (self.travel_frame or self.speed_frame) and "final_obs" in info:  # SAME_STEP autoreset: None or a robot's
            final = info["final_obs"].copy()
            for i, robot_obs in enumerate(final):
                final[i] = None if robot_obs is None else self._agent_view(robot_obs)
            info["final_obs"] = final
        return base, (self._agent_view(obs), reward, terminated, truncated, info)


class ResidualControl(_Residual, gym.Wrapper):  # type: ignore[misc]  # gymnasium declares the spaces in __init__
    """Residual RL on a single WMRTrack env (see the module docstring).

    Args:
        env: a WMRTrack env.
        controller: the base controller: a ``TrackingController``, or a name of ``base_controllers()`` ("smc", the
            paper's gains, the default; "smc_tuned", the gains of baselines/tune.py; "feedforward", the reference's
            velocities alone), built for this env.
        scale: the largest correction, in normalised action units (0.3: 30 % of the full command range); a (v, w)
            pair scales the two components separately.
        fade_m: if given, the correction fades linearly to zero as the position error falls below this distance (m),
            so that near the reference the controller's own steady state is kept.
        fade_start_m: where the fade reaches zero (m, below ``fade_m``; 0 by default): below it the controller acts
            alone.
        travel_frame: the agent observes and acts in the travel frame (``wmr_gym.envs.observation.TRAVEL_FRAME``):
            where v_r < 0 the robot's front and back are exchanged, so driving backwards looks to it like driving
            forwards. The base controller sees the env's own observation.
        speed_frame: the agent observes and acts in the speed frame (``wmr_gym.envs.observation.SPEED_FRAME``): speeds
            divided and time integrals multiplied by k = |v_r| / 0.2 m/s, its action multiplied by k, so every
            reference looks to it like one at 0.2 m/s with the same curvature. Its observation space is then
            unbounded (the rescaled entries leave the env's bounds).
        base_ahead: the base controller reads v_r and w_r 0.2 s ahead (the env's ``reference_ahead`` feature, which
            it must observe) in place of the current ones: a law that anticipates the motors' lag.
    """

    def __init__(
        self,
        env: gym.Env,
        controller: TrackingController | str | None = None,
        scale: Any = 0.3,
        fade_m: float | None = None,
        fade_start_m: float = 0.0,
        travel_frame: bool = False,
        speed_frame: bool = False,
        base_ahead: bool = False,
    ) -> None:
        gym.Wrapper.__init__(self, env)
        self._setup(controller, scale, fade_m, fade_start_m, travel_frame, speed_frame, base_ahead, env)

    def step(self, action: Any):
        base, result = self._residual_step(action)
        result[4]["base_action"] = base
        return result


class ResidualControlVector(_Residual, gym.vector.VectorWrapper):  # type: ignore[misc]  # gymnasium declares the spaces in __init__
    """Residual RL on the native vector env: one batched controller call per step."""

    def __init__(
        self,
        env: gym.vector.VectorEnv,
        controller: TrackingController | str | None = None,
        scale: Any = 0.3,
        fade_m: float | None = None,
        fade_start_m: float = 0.0,
        travel_frame: bool = False,
        speed_frame: bool = False,
        base_ahead: bool = False,
    ) -> None:
        gym.vector.VectorWrapper.__init__(self, env)
        self._setup(controller, scale, fade_m, fade_start_m, travel_frame, speed_frame, base_ahead, env.unwrapped)

    def step(self, actions: Any):
        return self._residual_step(actions)[1]
