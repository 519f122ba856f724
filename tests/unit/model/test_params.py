import math

import gymnasium as gym
import pytest

from wmr_gym.model.params import RobotParams


def test_derived_limits_follow_the_motor_model_in_rev_per_second():
    p = RobotParams()
    # (28): static gain 3.846 / 15.385 = 0.25 rev/s per volt
    assert p.motor_static_gain_rad_per_s_per_v == pytest.approx(2 * math.pi * 3.846 / 15.385)
    assert p.max_wheel_speed_rad_per_s == pytest.approx(13.665, abs=1e-3)  # docs/paper.md: about 13.7 rad/s at 8.7 V
    assert p.max_linear_speed_m_per_s == pytest.approx(0.9 * 13.665 * 0.0315, rel=1e-4)
    assert p.max_angular_speed_rad_per_s == pytest.approx(2 * 0.0315 * 0.9 * 13.665 / 0.09, rel=1e-4)
    assert p.n_substeps == 1
    assert RobotParams(physics_dt_s=0.0025).n_substeps == 4


@pytest.mark.parametrize(
    "overrides, name",
    [
        ({"wheel_radius_m": 0.0}, "wheel_radius_m"),
        ({"wheel_separation_m": -0.09}, "wheel_separation_m"),
        ({"mass_kg": 0.0}, "mass_kg"),
        ({"control_dt_s": 0.0}, "control_dt_s"),
        ({"physics_dt_s": -1.0}, "physics_dt_s"),
        ({"physics_dt_s": 0.003}, "physics_dt_s"),
        ({"friction": -0.1}, "friction"),
        ({"supply_voltage_v": float("nan")}, "supply_voltage_v"),
        ({"setpoint_limit_fraction": 1.5}, "setpoint_limit_fraction"),
        ({"com_offset_m": (0.0,)}, "com_offset_m"),
        ({"wheel_diameter": 0.06}, "wheel_diameter"),
    ],
)
def test_bad_parameters_raise_value_error_naming_them(overrides, name):
    with pytest.raises(ValueError, match=name):
        gym.make("WMRTrack-v0", **overrides)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"start": "nowhere"}, "start"),
        ({"lost_distance_m": 0}, "lost_distance_m"),
        ({"reward_weights": (1, 1, 1)}, "reward_weights"),
        ({"reference": "spiral"}, "reference"),
        ({"render_mode": "ascii"}, "render_mode"),
    ],
)
def test_bad_env_arguments_raise_value_error(kwargs, name):
    with pytest.raises(ValueError, match=name):
        gym.make("WMRTrack-v0", **kwargs)


def test_parameters_are_frozen_and_overridable_at_make():
    env = gym.make("WMRTrack-v0", friction=0.05, mass_kg=0.8)
    assert env.unwrapped.params.friction == 0.05
    assert env.unwrapped.params.mass_kg == 0.8
    with pytest.raises(AttributeError):
        env.unwrapped.params.friction = 1.0
