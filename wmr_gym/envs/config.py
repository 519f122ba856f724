"""The configuration of a WMRTrack env, parsed and validated once: the single and the vector env share it."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from wmr_gym.envs.observation import DEFAULT_REWARD_WEIGHTS, check_extra_observations, feature_names, observation_high
from wmr_gym.envs.scenario import check_start
from wmr_gym.model.checks import real
from wmr_gym.model.disturbances import DISTURBANCE_NAMES, DisturbanceModel, Disturbances
from wmr_gym.model.params import PARAM_NAMES, RobotParams
from wmr_gym.model.references import Reference, make_reference


@dataclass(frozen=True)
class TrackConfig:
    """What ``WMRTrackEnv(**kwargs)`` was asked for, checked: see the env's Arguments section.

    params: the nominal robot; disturbance_model: the preset and overrides; reference: the reference (one
    instance: each robot of a vector env gets a copy); start: "paper", "random" or "near"; lost_distance_m (m);
    reward_weights: (position, heading, action rate); extra_observations: names of EXTRA_OBSERVATIONS.
    """

    params: RobotParams
    disturbance_model: DisturbanceModel
    reference: Reference
    start: str
    lost_distance_m: float
    reward_weights: tuple[float, float, float]
    extra_observations: tuple[str, ...]

    @classmethod
    def from_kwargs(
        cls,
        reference: str | Reference = "circle",
        start: str = "random",
        lost_distance_m: float = 1.0,
        reward_weights: tuple[float, float, float] = DEFAULT_REWARD_WEIGHTS,
        disturbance: str | Disturbances = "none",
        extra_observations: tuple[str, ...] = (),
        params: RobotParams | None = None,
        **overrides: Any,
    ) -> TrackConfig:
        param_overrides = {k: v for k, v in overrides.items() if k in PARAM_NAMES}
        disturbance_overrides = {k: v for k, v in overrides.items() if k in DISTURBANCE_NAMES}
        unknown = sorted(set(overrides) - set(param_overrides) - set(disturbance_overrides))
        if unknown:
            raise ValueError(
                f"unknown argument(s) {', '.join(unknown)}; allowed: the env's own, the robot parameters "
                f"({', '.join(PARAM_NAMES)}) and the disturbances ({', '.join(DISTURBANCE_NAMES)})"
            )
        if params is not None and not isinstance(params, RobotParams):
            raise TypeError(f"params must be a wmr_gym.model.params.RobotParams (or None: Table 2's), got "
                            f"{params!r} of type {type(params).__name__}")  # fmt: skip
        robot = (params or RobotParams()).replace(**param_overrides)
        model = DisturbanceModel(disturbance, **disturbance_overrides)
        lost = real("lost_distance_m", lost_distance_m, 0.0, 100.0, low_open=True, unit="m")
        allowed = "three numbers >= 0 (position, heading, action rate) summing to at most 1"
        if isinstance(reward_weights, (str, bytes)) or not hasattr(reward_weights, "__len__"):
            raise TypeError(f"reward_weights must be {allowed}, got {reward_weights!r}")
        if len(reward_weights) != 3:
            raise ValueError(f"reward_weights must be {allowed}, got {reward_weights!r}")
        w0, w1, w2 = (real(f"reward_weights[{i}]", w, 0.0) for i, w in enumerate(reward_weights))
        weights = (w0, w1, w2)
        if sum(weights) == 0.0:  # the reward would be the same at every step, with nothing to learn from
            raise ValueError(f"reward_weights must weigh at least one cost (a reward of all-zero weights is "
                             f"constant), got {reward_weights!r}")  # fmt: skip
        if sum(weights) > 1.0 + 1e-12:
            raise ValueError(f"reward_weights must be {allowed}, got {reward_weights!r} (sum {sum(weights):g})")
        ref = make_reference(reference)
        ref.check_feasible(robot)
        return cls(robot, model, ref, check_start(start), lost, weights,
                   check_extra_observations(extra_observations))  # fmt: skip

    @property
    def observation_high(self) -> np.ndarray:
        """The observation space's upper bound (float32); the lower bound is its negative."""
        p = self.params
        return observation_high(
            self.lost_distance_m, p.max_linear_speed_m_per_s, p.max_angular_speed_rad_per_s, self.extra_observations
        )

    @property
    def observation_features(self) -> tuple[str, ...]:
        """The name of each entry of the observation, in order."""
        return feature_names(self.extra_observations)


class ConfiguredEnv:
    """The public attributes both envs expose from their ``TrackConfig``, assigned by name (``adopt``)."""

    config: TrackConfig
    params: RobotParams
    disturbance_model: DisturbanceModel
    reference: Reference
    start: str
    lost_distance_m: float
    reward_weights: tuple[float, float, float]
    extra_observations: tuple[str, ...]
    observation_features: tuple[str, ...]
    max_linear_speed_m_per_s: float
    max_angular_speed_rad_per_s: float

    def adopt(self, config: TrackConfig) -> None:
        """Take ``config``'s robot, reference, start, limits and observation layout as this env's attributes."""
        self.config = config
        self.params = config.params
        self.disturbance_model = config.disturbance_model
        self.reference = config.reference
        self.start = config.start
        self.lost_distance_m = config.lost_distance_m
        self.reward_weights = config.reward_weights
        self.extra_observations = config.extra_observations
        self.observation_features = config.observation_features
        self.max_linear_speed_m_per_s = config.params.max_linear_speed_m_per_s
        self.max_angular_speed_rad_per_s = config.params.max_angular_speed_rad_per_s
