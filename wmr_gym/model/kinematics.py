"""The kinematic model of the paper as pure functions: (7), (8) and its inverse, the error state (10)-(13),
the error dynamics (14) and the domain (15).

Conventions (Fig. 3): x forward, y to the left, theta counter-clockwise; wheel pairs are ordered (right, left).
Functions take arrays with any leading batch shape (``pose`` of shape (..., 3)), so the single env, the vector env
and the controllers share them.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wmr_gym.model.ops import ArrayOps, ScalarOps

FloatArray = NDArray[np.float64]


def wrap_angle(angle: ArrayLike) -> FloatArray | float:
    """Wrap an angle (rad) to [-pi, pi)."""
    return (np.asarray(angle, dtype=np.float64) + np.pi) % (2.0 * np.pi) - np.pi


def wheels_to_body(wheel_speeds: ArrayLike, wheel_radius_m: float, wheel_separation_m: float) -> FloatArray:
    """(8): wheel speeds (..., 2) = (w_R, w_L) in rad/s to body velocities (..., 2) = (v, w) in m/s, rad/s."""
    speeds = np.asarray(wheel_speeds, dtype=np.float64)
    right, left = speeds[..., 0], speeds[..., 1]
    v = wheel_radius_m * (right + left) / 2.0  # (8)
    w = wheel_radius_m * (right - left) / wheel_separation_m  # (8)
    return np.stack([v, w], axis=-1)


def body_to_wheels(body_velocity: ArrayLike, wheel_radius_m: float, wheel_separation_m: float) -> FloatArray:
    """Inverse of (8): (v, w) of shape (..., 2) to wheel speeds (w_R, w_L) in rad/s."""
    vel = np.asarray(body_velocity, dtype=np.float64)
    v, w = vel[..., 0], vel[..., 1]
    half_turn = w * wheel_separation_m / 2.0
    return np.stack([(v + half_turn) / wheel_radius_m, (v - half_turn) / wheel_radius_m], axis=-1)


def unicycle_rates(pose: ArrayLike, body_velocity: ArrayLike) -> FloatArray:
    """(7): q' = S(q) u, for pose (..., 3) and u = (v, w) of shape (..., 2)."""
    q = np.asarray(pose, dtype=np.float64)
    u = np.asarray(body_velocity, dtype=np.float64)
    theta = q[..., 2]
    return np.stack([np.cos(theta) * u[..., 0], np.sin(theta) * u[..., 0], u[..., 1]], axis=-1)


def integrate_unicycle(pose: ArrayLike, body_velocity: ArrayLike, dt_s: float) -> FloatArray:
    """Exact solution of (7) over dt_s with (v, w) held constant (an arc, or a segment when w = 0)."""
    q = np.asarray(pose, dtype=np.float64)
    u = np.asarray(body_velocity, dtype=np.float64)
    v, w, theta = u[..., 0], u[..., 1], q[..., 2]
    dtheta = w * dt_s
    small = np.abs(dtheta) < 1e-9
    # sin(x)/x and (1 - cos x)/x, with their series where x is tiny
    safe = np.where(small, 1.0, dtheta)
    sinc = np.where(small, 1.0 - dtheta**2 / 6.0, np.sin(safe) / safe)
    cosc = np.where(small, dtheta / 2.0, (1.0 - np.cos(safe)) / safe)
    dist = v * dt_s
    dx = dist * (np.cos(theta) * sinc - np.sin(theta) * cosc)
    dy = dist * (np.sin(theta) * sinc + np.cos(theta) * cosc)
    return np.stack([q[..., 0] + dx, q[..., 1] + dy, theta + dtheta], axis=-1)


def error_state(pose: ArrayLike, reference_pose: ArrayLike) -> FloatArray:
    """(10)-(11): q_e = T(q) (q_r - q), in the robot's frame, with theta_e wrapped to [-pi, pi)."""
    q = np.asarray(pose, dtype=np.float64)
    qr = np.asarray(reference_pose, dtype=np.float64)
    q, qr = np.broadcast_arrays(q, qr)
    theta = q[..., 2]
    error = error_in_robot_frame(q[..., 0], q[..., 1], theta, np.cos(theta), np.sin(theta), *np.moveaxis(qr, -1, 0))
    return np.stack(error, axis=-1)


def error_in_robot_frame(x, y, theta, cos_theta, sin_theta, x_r, y_r, theta_r):
    """(10) elementwise, on Python floats or arrays alike: (x_e, y_e, theta_e) of the pose (x, y, theta), whose
    cosine and sine the caller has, against the reference pose (x_r, y_r, theta_r)."""
    dx, dy = x_r - x, y_r - y
    wrapped = (theta_r - theta + math.pi) % (2.0 * math.pi) - math.pi  # wrap_angle
    return cos_theta * dx + sin_theta * dy, -sin_theta * dx + cos_theta * dy, wrapped


def error_state_scalar(pose: tuple[float, float, float], reference_pose) -> tuple[float, float, float]:
    """error_state for one pose as Python floats (the single env's hot path); same arithmetic."""
    theta = pose[2]
    x_r, y_r, theta_r = reference_pose[0], reference_pose[1], reference_pose[2]
    return error_in_robot_frame(pose[0], pose[1], theta, math.cos(theta), math.sin(theta), x_r, y_r, theta_r)


def reference_pose_from_error(pose: ArrayLike, error: ArrayLike) -> FloatArray:
    """Inverse of (10) via (12): q_r = q + T^-1(q) q_e (theta wrapped)."""
    q = np.asarray(pose, dtype=np.float64)
    e = np.asarray(error, dtype=np.float64)
    c, s = np.cos(q[..., 2]), np.sin(q[..., 2])
    return np.stack(
        [
            q[..., 0] + c * e[..., 0] - s * e[..., 1],
            q[..., 1] + s * e[..., 0] + c * e[..., 1],
            wrap_angle(q[..., 2] + e[..., 2]),
        ],
        axis=-1,
    )


def pose_from_error(reference_pose: ArrayLike, error: ArrayLike) -> FloatArray:
    """The robot pose q that has error state ``error`` with respect to ``reference_pose``."""
    qr = np.asarray(reference_pose, dtype=np.float64)
    e = np.asarray(error, dtype=np.float64)
    theta = qr[..., 2] - e[..., 2]
    c, s = np.cos(theta), np.sin(theta)
    return np.stack(
        [qr[..., 0] - (c * e[..., 0] - s * e[..., 1]), qr[..., 1] - (s * e[..., 0] + c * e[..., 1]), theta],
        axis=-1,
    )


def pose_from_error_scalar(reference_pose, error) -> tuple[float, float, float]:
    """pose_from_error for one pose as Python floats (resets of the vector env's robots); same arithmetic."""
    theta = reference_pose[2] - error[2]
    c, s = math.cos(theta), math.sin(theta)
    return (
        reference_pose[0] - (c * error[0] - s * error[1]),
        reference_pose[1] - (s * error[0] + c * error[1]),
        theta,
    )


def error_dynamics(error: ArrayLike, v_r: ArrayLike, w_r: ArrayLike, body_velocity: ArrayLike) -> FloatArray:
    """(14): e' = [v_r cos(te) - v + ye w, v_r sin(te) - xe w, w_r - w]."""
    e = np.asarray(error, dtype=np.float64)
    u = np.asarray(body_velocity, dtype=np.float64)
    v_ref, w_ref = np.asarray(v_r, dtype=np.float64), np.asarray(w_r, dtype=np.float64)
    xe, ye, te = e[..., 0], e[..., 1], e[..., 2]
    v, w = u[..., 0], u[..., 1]
    return np.stack([v_ref * np.cos(te) - v + ye * w, v_ref * np.sin(te) - xe * w, w_ref - w], axis=-1)


def in_domain(error: ArrayLike, v_r: ArrayLike, c1: float) -> NDArray[np.bool_] | bool:
    """(15): x_e > -c1 (1 + y_e^2) for v_r >= 0; for v_r < 0 the mirrored domain of (27), x_e < c1 (1 + y_e^2).

    The boundary is the singular set of E (Remark 4.2), where the sliding-mode law cannot be evaluated.
    """
    e = np.asarray(error, dtype=np.float64)
    return domain_15(e[..., 0], e[..., 1], np.asarray(v_r), c1, ArrayOps)


def domain_15(x_e: Any, y_e: Any, v_r: Any, c1: float, ops: Any = ScalarOps) -> Any:
    """(15) elementwise, on floats (ScalarOps) or arrays (ArrayOps) with the same IEEE arithmetic (y_e * y_e, so
    that the single and the vector env agree bit for bit): the one implementation of the domain."""
    bound = c1 * (1.0 + y_e * y_e)
    return ops.where(v_r >= 0.0, x_e > -bound, x_e < bound)
