import math

import numpy as np
import pytest

from wmr_gym.model.actuators import limit_wheel_setpoints, pi_step
from wmr_gym.model.ops import ArrayOps
from wmr_gym.model.params import RobotParams
from wmr_gym.physics import RobotPhysics

P = RobotParams()


def test_limiter_keeps_the_steering_when_the_motors_cannot_deliver_both():
    limit = P.wheel_setpoint_limit_rad_per_s
    # the SMC's first command in the paper's scenario: v = 0.913 m/s, w = 2.12 rad/s (32 and 26 rad/s at the wheels)
    right, left = limit_wheel_setpoints(0.913, 2.1215, P.wheel_radius_m, P.wheel_separation_m, limit)
    assert max(abs(right), abs(left)) == pytest.approx(limit)
    assert P.wheel_radius_m * (right - left) / P.wheel_separation_m == pytest.approx(2.1215)  # w kept whole
    assert P.wheel_radius_m * (right + left) / 2 < 0.913  # v gives way
    # within the limits the limiter is the exact inverse of (8)
    right, left = limit_wheel_setpoints(0.25, 0.5, P.wheel_radius_m, P.wheel_separation_m, limit)
    assert (right, left) == pytest.approx((8.6508, 7.2222), abs=1e-4)
    # an impossible turn rate alone is clipped to the limit, with no speed left
    right, left = limit_wheel_setpoints(0.2, 50.0, P.wheel_radius_m, P.wheel_separation_m, limit)
    assert (right, left) == pytest.approx((limit, -limit))


def test_limiter_vectorised_equals_scalar():
    rng = np.random.default_rng(0)
    v, w = rng.uniform(-1, 1, 100), rng.uniform(-15, 15, 100)
    right, left = limit_wheel_setpoints(v, w, 0.0315, 0.09, 12.0, ArrayOps)
    for i in range(100):
        assert (right[i], left[i]) == limit_wheel_setpoints(float(v[i]), float(w[i]), 0.0315, 0.09, 12.0)


def test_pi_29_in_rev_per_second_units():
    # 1 rev/s of error on an empty integrator: Kp * 1 + Ki * 0.01
    u, integral = pi_step(2 * math.pi, 0.0, 0.0, 6.96, 17.94, 0.01, 8.7)
    assert integral == pytest.approx(0.01)
    assert u == pytest.approx(6.96 + 17.94 * 0.01)


def test_pi_anti_windup_freezes_the_integral_in_saturation():
    integral, kp, ki = 0.0, 6.96, 17.94
    for _ in range(500):  # a set-point far beyond reach for 5 s
        u, integral = pi_step(100.0, 5.0, integral, kp, ki, 0.01, 8.7)
        assert u == 8.7
    assert integral < 0.01  # frozen at once: (100-5)/2pi rev/s of error alone saturates
    # when the set-point comes back into reach the output leaves saturation on the next sample
    u, integral = pi_step(5.0, 5.0, integral, kp, ki, 0.01, 8.7)
    assert abs(u) < 0.2
    # the counterfactual: the same loop with the clamp disabled (a supply it never reaches) winds up to 15 rev in
    # those 5 s, 270 V of integral action that would hold the output saturated long after the set-point returned
    wound = 0.0
    for _ in range(500):
        _, wound = pi_step(100.0, 5.0, wound, kp, ki, 0.01, math.inf)
    assert wound == pytest.approx((100.0 - 5.0) / (2 * math.pi) * 5.0, rel=1e-9)
    assert min(pi_step(5.0, 5.0, wound, kp, ki, 0.01, 8.7)[0], 8.7) == 8.7  # still saturated with the set-point met


def test_pi_tracks_a_wheel_setpoint_step_with_no_steady_state_error():
    physics = RobotPhysics(P)
    physics.reset((0.0, 0.0, 0.0))
    integral = [0.0, 0.0]
    setpoint = 8.0
    history = []
    for _ in range(500):
        u = []
        for i in range(2):
            ui, integral[i] = pi_step(setpoint, physics.wheel_speeds[i], integral[i], 6.96, 17.94, 0.01, 8.7)
            u.append(ui)
        physics.step(*u)
        history.append(physics.wheel_speeds[0])
    assert history[-1] == pytest.approx(setpoint, rel=1e-4)
    assert max(history) < setpoint * 1.1  # no large overshoot
    # under load (the robot's mass on the wheels) the step is slower than the PI loop alone on the bench
    bench = RobotPhysics(P, wheels_off_ground=True)
    bench.reset((0.0, 0.0, 0.0))
    integral = [0.0, 0.0]
    bench_history = []
    for _ in range(50):
        u0, integral[0] = pi_step(setpoint, bench.wheel_speeds[0], integral[0], 6.96, 17.94, 0.01, 8.7)
        bench.step(u0, u0)
        bench_history.append(bench.wheel_speeds[0])
    assert bench_history[2] > history[2] + 1.0  # 30 ms in: 4.0 rad/s on the bench, 2.6 under load


def test_motor_28_time_constant_and_static_gain_off_the_ground():
    """A voltage step with the wheels off the ground: (28) has a = 15.385 1/s (65 ms), gain 0.25 rev/s/V."""
    physics = RobotPhysics(P, wheels_off_ground=True)
    physics.reset((0.0, 0.0, 0.0))
    volts = 8.7
    speeds = [0.0]
    for _ in range(200):
        physics.step(volts, volts)
        speeds.append(physics.wheel_speeds[0])
    speeds = np.array(speeds)
    times = np.arange(len(speeds)) * P.control_dt_s
    static_gain_rev = speeds[-1] / volts / (2 * math.pi)
    assert static_gain_rev == pytest.approx(3.846 / 15.385, rel=0.02)
    target = (1 - math.exp(-1)) * speeds[-1]
    tau = np.interp(target, speeds, times)
    assert tau == pytest.approx(1 / 15.385, rel=0.02)
    assert physics.pose() == (0.0, 0.0, 0.0)  # on the bench the robot does not move
