"""Observation features as objects: a new feature is one ``register_feature`` call, and the single env, the vector
env, the observation space and the travel and speed frames all know it."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import wmr_gym  # noqa: F401
from wmr_gym.envs.observation import (
    EXTRA_OBSERVATIONS,
    Feature,
    ObservationFeature,
    feature_names,
    register_feature,
    speed_frame_observation,
    travel_frame_observation,
    unregister_feature,
)


@pytest.fixture
def heading_feature():
    feature = register_feature(ObservationFeature(
        "heading_trig", (Feature("sin_theta_e", "1", "+-1", 1.0), Feature("cos_theta_e", "1", "+-1", 1.0)),
        lambda inputs, ops: [ops.sin(inputs.base[2]), ops.cos(inputs.base[2])],
        travel=(("sin_theta_e", 1.0), ("cos_theta_e", 1.0)), speed_power=(0, 0),
    ))  # fmt: skip
    yield feature
    unregister_feature("heading_trig")


def test_a_new_feature_is_one_entry(heading_feature):
    extras = ("last_action", "heading_trig")
    assert feature_names(extras)[-2:] == ("sin_theta_e", "cos_theta_e")
    env = gym.make("WMRTrack-v0", extra_observations=extras)
    assert env.observation_space.shape == (9,) and env.observation_space.high[-2:].tolist() == [1.0, 1.0]
    vector = gym.make_vec("WMRTrack-v0", num_envs=2, extra_observations=extras)
    obs, _ = env.reset(seed=4)
    batch, _ = vector.reset(seed=[4, 5])
    for _ in range(20):
        assert np.array_equal(obs, batch[0])  # single and vector bit for bit
        assert obs[-2:] == pytest.approx([np.sin(obs[2]), np.cos(obs[2])], abs=1e-6)
        obs, *_ = env.step(np.array([0.3, 0.1], np.float32))
        batch, *_ = vector.step(np.array([[0.3, 0.1], [0.0, 0.0]], np.float32))
    features = env.unwrapped.observation_features
    backwards = obs.copy()
    backwards[3] = -0.2
    assert np.array_equal(travel_frame_observation(backwards, features)[-2:], backwards[-2:])  # its travel signs
    assert np.array_equal(speed_frame_observation(backwards, features)[-2:], backwards[-2:])  # and speed powers


def test_a_misspelt_feature_is_refused_with_a_suggestion():
    with pytest.raises(ValueError, match=r"'fine_eror' \(did you mean 'fine_error'\?\)"):
        gym.make("WMRTrack-v0", extra_observations=["fine_eror"])
    with pytest.raises(ValueError, match="registered already"):
        register_feature(ObservationFeature("fine_error", EXTRA_OBSERVATIONS["fine_error"], lambda i, o: [],
                                            (("fine_x_e", 1.0), ("fine_y_e", 1.0)), (0, 0)))  # fmt: skip
