import math

import numpy as np
import pytest

from wmr_gym.model.kinematics import (
    body_to_wheels,
    error_dynamics,
    error_state,
    error_state_scalar,
    in_domain,
    integrate_unicycle,
    pose_from_error,
    reference_pose_from_error,
    unicycle_rates,
    wheels_to_body,
    wrap_angle,
)


def test_wheel_map_8_and_its_inverse_on_the_paper_circle():
    # docs/paper.md: the circle needs about 8.65 rad/s (right) and 7.22 rad/s (left)
    wheels = body_to_wheels([0.25, 0.5], 0.0315, 0.09)
    assert wheels == pytest.approx([8.6508, 7.2222], abs=1e-4)
    assert wheels_to_body(wheels, 0.0315, 0.09) == pytest.approx([0.25, 0.5])
    # right faster than left turns left (w > 0)
    assert wheels_to_body([2.0, 1.0], 0.0315, 0.09)[1] > 0


def test_error_state_10_at_the_paper_start():
    e = error_state([-0.2, -0.3, 0.0], [0.0, 0.0, math.pi / 4])
    assert e == pytest.approx([0.2, 0.3, math.pi / 4])
    # rotated robot: the error is expressed in the robot's frame
    e = error_state([0.0, 0.0, math.pi / 2], [0.0, 1.0, math.pi / 2])
    assert e == pytest.approx([1.0, 0.0, 0.0], abs=1e-12)
    assert error_state_scalar((0.1, -0.2, 0.3), (0.5, 0.4, -3.0)) == pytest.approx(
        tuple(error_state([0.1, -0.2, 0.3], [0.5, 0.4, -3.0]))
    )


def test_error_inverses_round_trip_and_angles_wrap():
    rng = np.random.default_rng(1)
    q = rng.uniform(-2, 2, (50, 3))
    e = rng.uniform(-1, 1, (50, 3))
    assert error_state(q, reference_pose_from_error(q, e)) == pytest.approx(e)
    qr = rng.uniform(-2, 2, (50, 3))
    assert error_state(pose_from_error(qr, e), qr) == pytest.approx(e)
    assert wrap_angle(math.pi) == pytest.approx(-math.pi)
    assert -math.pi <= wrap_angle(7.0) < math.pi


def test_error_dynamics_14_match_finite_differences_of_the_exact_motion():
    rng = np.random.default_rng(2)
    dt = 1e-6
    for _ in range(20):
        q, qr = rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3)
        u, ur = rng.uniform(-0.5, 0.5, 2), rng.uniform(-0.5, 0.5, 2)
        e0 = error_state(q, qr)
        e1 = error_state(integrate_unicycle(q, u, dt), integrate_unicycle(qr, ur, dt))
        assert (e1 - e0) / dt == pytest.approx(error_dynamics(e0, ur[0], ur[1], u), abs=1e-5)


def test_unicycle_rates_7_are_the_derivative_of_the_exact_arc():
    q, u = np.array([0.3, -0.1, 2.0]), np.array([0.25, 0.5])
    h = 1e-7
    assert (integrate_unicycle(q, u, h) - q) / h == pytest.approx(unicycle_rates(q, u), abs=1e-6)


def test_exact_arc_integration_of_7():
    # a full circle returns to its start; w = 0 gives a straight segment
    q = integrate_unicycle([1.0, 2.0, 0.3], [0.25, 0.5], 2 * math.pi / 0.5)
    assert q[:2] == pytest.approx([1.0, 2.0], abs=1e-12)
    assert integrate_unicycle([0, 0, 0], [1.0, 0.0], 2.0) == pytest.approx([2.0, 0.0, 0.0])


def test_domain_15():
    assert in_domain([0.0, 0.0, 0.0], 0.25, 0.6)
    assert not in_domain([-0.61, 0.0, 0.0], 0.25, 0.6)
    assert in_domain([-0.61, 0.2, 0.0], 0.25, 0.6)  # -0.6 (1 + 0.04) = -0.624
    assert not in_domain([0.61, 0.0, 0.0], -0.25, 0.6)  # mirrored for (27)
