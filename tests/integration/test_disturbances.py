import math

import gymnasium as gym
import numpy as np
import pytest

from tests.conftest import paper_run
from wmr_gym.controllers import SlidingModeController
from wmr_gym.model.disturbances import HARDWARE, RANDOMIZED_RANGES, DisturbanceModel, Disturbances
from wmr_gym.model.params import RobotParams
from wmr_gym.physics import RobotPhysics


def bench_speed(disturbances, volts=6.0, steps=100):
    physics = RobotPhysics(RobotParams(), disturbances, wheels_off_ground=True)
    physics.reset((0.0, 0.0, 0.0))
    history = []
    for _ in range(steps):
        physics.step(volts, volts)
        history.append(physics.wheel_speeds)
    return np.array(history)


def drive_open_loop(steps=300, action=(0.6, 0.0), **kwargs):
    env = gym.make("WMRTrack-v0", **kwargs)
    env.reset(seed=0, options={"start": "paper"})
    for _ in range(steps):
        _, _, _, _, info = env.step(np.array(action, np.float32))
    return info, env


def test_motor_mismatch_changes_gain_and_time_constant_per_wheel():
    nominal = bench_speed(Disturbances())
    mismatched = bench_speed(Disturbances(motor_gain_scale=(1.0, 0.9), motor_time_constant_scale=(1.0, 1.5)))
    assert mismatched[-1, 0] == pytest.approx(nominal[-1, 0])
    assert mismatched[-1, 1] == pytest.approx(0.9 * nominal[-1, 1], rel=1e-3)  # static gain
    assert mismatched[4, 1] / mismatched[-1, 1] < nominal[4, 1] / nominal[-1, 1]  # slower rise


def test_wheel_radius_mismatch_curves_a_straight_command():
    # the command stage thinks both wheels are equal: a smaller left wheel makes the robot veer left
    nominal, _ = drive_open_loop()
    info, _ = drive_open_loop(wheel_radius_scale=(1.0, 0.97))
    assert abs(nominal["pose"][2]) < 1e-9
    assert info["pose"][2] > 0.05
    # a wider track turns slower than commanded
    spin, _ = drive_open_loop(action=(0.0, 0.3))
    wide, _ = drive_open_loop(action=(0.0, 0.3), wheel_separation_scale=1.1)
    assert wide["pose"][2] < spin["pose"][2] * 0.95


def test_payload_slows_the_start_and_an_offset_centre_of_mass_shifts_it():
    light, _ = drive_open_loop(steps=20)
    heavy, _ = drive_open_loop(steps=20, payload_mass_kg=0.5, payload_inertia_kgm2=2e-4)
    assert np.hypot(*(heavy["pose"][:2] - [-0.2, -0.3])) < np.hypot(*(light["pose"][:2] - [-0.2, -0.3]))
    _, env = drive_open_loop(steps=1, payload_mass_kg=0.5, payload_offset_m=(0.05, 0.0))
    assert env.unwrapped.physics.plant.com_m[0] == pytest.approx(0.025)  # (0.5 * 0 + 0.5 * 0.05) / 1.0


def test_low_friction_makes_the_robot_skid():
    def worst_slip(**kwargs):
        _, env = drive_open_loop(steps=150, action=(1.0, 0.0), **kwargs)  # up to speed, then turn hard
        return max(abs(env.step(np.array([1.0, 0.3], np.float32))[4]["lateral_slip"]) for _ in range(100))

    assert worst_slip() < 2e-3
    assert worst_slip(friction_scale=0.06) > 0.05


def test_encoder_quantisation_shows_in_the_measured_speeds():
    info, env = drive_open_loop(steps=100, encoder_counts_per_rev=100)
    measured = np.array(env.unwrapped._measured_speeds)
    step = 2 * math.pi / 100 / 0.01  # one count per period, in rad/s
    assert np.allclose(measured / step, np.round(measured / step))
    assert np.abs(measured - info["wheel_speeds"]).max() > 0.01


def test_supply_sag_and_actuation_delay():
    nominal, _ = drive_open_loop(steps=200, action=(1.0, 0.0))
    sagging, _ = drive_open_loop(steps=200, action=(1.0, 0.0), supply_voltage_scale=0.7)
    assert sagging["wheel_speeds"][0] < nominal["wheel_speeds"][0] * 0.9  # the top speed drops
    env = gym.make("WMRTrack-v0", actuation_delay_steps=3)
    env.reset(seed=0)
    speeds = []
    for _ in range(5):
        speeds.append(env.step(np.array([1.0, 0.0], np.float32))[4]["wheel_speeds"][0])
    assert speeds[:3] == [0.0, 0.0, 0.0] and speeds[3] > 0


def test_pushes_move_the_robot_and_are_reproducible():
    def run(seed):
        env = gym.make("WMRTrack-v0", push_rate_per_s=20.0, push_impulse_n_s=0.05)
        env.reset(seed=seed, options={"start": "paper"})
        return np.array([env.step(np.zeros(2, np.float32))[4]["pose"] for _ in range(100)])

    a, b, c = run(0), run(0), run(1)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert np.hypot(*(a[-1, :2] - [-0.2, -0.3])) > 0.005  # pushed although commanded to stand still


def test_odometry_matches_the_truth_without_noise_and_drifts_with_it():
    def odometry_gap(**kwargs):
        env = gym.make("WMRTrack-v0", pose_source="odometry", **kwargs)
        controller = SlidingModeController.for_env(env)
        obs, info = env.reset(seed=0, options={"start": "paper"})
        gap = 0.0
        for _ in range(2000):
            obs, _, _, _, info = env.step(controller.predict(obs)[0])
            gap = max(gap, float(np.hypot(*(info["pose_estimate"][:2] - info["pose"][:2]))))
        # the observation is the error of the estimate; info keeps the truth
        assert obs[:3] == pytest.approx(info["error_estimate"].astype(np.float32), abs=1e-6)
        return gap

    # Without sensor errors odometry (encoder distance along the mid-period heading) follows the truth closely:
    # the groove moves the body along the chord of each substep's arc, which is where that heading points
    # (0.02 mm over the 20 s at the default 10 ms; 2.8 mm at 5 ms with the earlier force traction and tangent groove).
    assert odometry_gap() < 1e-3
    assert odometry_gap(physics_dt_s=0.0005) < 1e-3
    drift = odometry_gap(encoder_counts_per_rev=3200, gyro_noise_std_rad_per_s=0.01, gyro_bias_rad_per_s=0.005)
    assert drift > 0.01
    assert odometry_gap(wheel_radius_scale=(1.0, 0.97)) > 0.01  # odometry uses the nominal radius


def test_randomized_preset_draws_a_new_robot_per_seed_and_honours_overrides():
    env = gym.make("WMRTrack-v0", disturbance="randomized")
    env.reset(seed=1)
    first = env.unwrapped.disturbances
    env.reset(seed=1)
    assert env.unwrapped.disturbances == first
    env.reset(seed=2)
    assert env.unwrapped.disturbances != first
    for name, (low, high) in RANDOMIZED_RANGES.items():
        value = np.atleast_1d(getattr(first, name))
        assert np.all((low <= value) & (value <= high)), name
    fixed = gym.make("WMRTrack-v0", disturbance="randomized", friction_scale=0.3)
    for seed in range(3):
        fixed.reset(seed=seed)
        assert fixed.unwrapped.disturbances.friction_scale == 0.3


def test_hardware_preset_and_bad_disturbances():
    env = gym.make("WMRTrackHardware-v0")
    assert env.unwrapped.disturbances == HARDWARE
    assert (
        gym.make("WMRTrackHardware-v0", encoder_counts_per_rev=1000).unwrapped.disturbances.encoder_counts_per_rev
        == 1000
    )
    for kwargs, name in [
        ({"motor_gain_scale": (1.0, -1.0)}, "motor_gain_scale"),
        ({"encoder_counts_per_rev": 3.5}, "encoder_counts_per_rev"),
        ({"pose_source": "gps"}, "pose_source"),
        ({"disturbance": "storm"}, "disturbance"),
        ({"push_rate_per_s": -1.0}, "push_rate_per_s"),
        ({"gyro_bias_rad_per_s": math.nan}, "gyro_bias_rad_per_s"),
    ]:
        with pytest.raises(ValueError, match=name):
            gym.make("WMRTrack-v0", **kwargs)
    with pytest.raises(ValueError, match="unknown disturbance"):
        DisturbanceModel("none", motor_gain=1.0)


def test_the_papers_claim_smc_rejects_matched_input_uncertainty():
    """Section 1 / Remark 5.1: with the motors 10 % apart in gain and the wheels 3 % apart in radius, the SMC
    still brings the position error under 2 cm by t = 15 s on the circle."""
    record = paper_run(motor_gain_scale=(1.05, 0.95), wheel_radius_scale=(1.015, 0.985))
    assert record.position_error[record.time >= 15.0].max() < 0.02
    record = paper_run(
        motor_gain_scale=(0.95, 1.05), wheel_radius_scale=(0.985, 1.015), motor_time_constant_scale=(1.2, 0.9)
    )
    assert record.position_error[record.time >= 15.0].max() < 0.02
