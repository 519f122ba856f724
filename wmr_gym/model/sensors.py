"""The robot's sensors: wheel encoders, a yaw-rate gyro, and odometry from the two (as on the paper's hardware).

Elementwise functions: Python floats with ``ScalarOps`` (the single env), NumPy arrays with ``ArrayOps`` (the
vector env), the same arithmetic either way. ``Odometry`` keeps one robot's dead-reckoned pose.
"""

from __future__ import annotations

from typing import Any

from wmr_gym.model.ops import ScalarOps
from wmr_gym.model.params import TWO_PI


def encoder_angle(angle_rad: Any, counts_per_rev: Any, ops: Any = ScalarOps) -> Any:
    """The shaft angle an incremental encoder reports: whole counts (rounded towards -inf), in rad.

    ``counts_per_rev = 0`` is an ideal encoder (the angle itself). Elementwise.
    """
    safe = ops.where(counts_per_rev > 0, counts_per_rev, 1)
    quantised = ops.floor(angle_rad * safe / TWO_PI) * (TWO_PI / safe)
    return ops.where(counts_per_rev > 0, quantised, angle_rad)


def gyro_rate(heading_rad: Any, last_heading_rad: Any, dt_s: float, bias_rad_per_s: Any) -> Any:
    """A rate-integrating gyro's reading over one period: the mean yaw rate plus its bias (rad/s). Elementwise;
    the caller adds the noise, drawn from its robot's generator."""
    return (heading_rad - last_heading_rad) / dt_s + bias_rad_per_s


def odometry_step(x, y, theta, d_angle_right, d_angle_left, gyro_rate_rad_per_s, dt_s, wheel_radius_m, ops=ScalarOps):
    """One period of dead reckoning: ``ds = r (d_phi_R + d_phi_L) / 2`` from the encoders' angle increments with
    the nominal radius r, ``d_theta = gyro_rate dt``, the position advanced along the mid-period heading and the
    heading wrapped to [-pi, pi). Elementwise; returns (x, y, theta)."""
    distance = wheel_radius_m * (d_angle_right + d_angle_left) / 2.0
    d_theta = gyro_rate_rad_per_s * dt_s
    mid = theta + d_theta / 2.0
    wrapped = (theta + d_theta + TWO_PI / 2.0) % TWO_PI - TWO_PI / 2.0  # kinematics.wrap_angle
    return x + distance * ops.cos(mid), y + distance * ops.sin(mid), wrapped


class Odometry:
    """Dead reckoning from the encoders (distance) and the gyro (heading), at the control rate.

    The gyro is modelled as rate-integrating over the period (its reading is the mean rate plus bias and noise),
    so with ideal sensors the heading is exact and the position error is the second-order error of the mid-point
    rule (``odometry_step``).
    """

    def __init__(self, wheel_radius_m: float) -> None:
        self.wheel_radius_m = wheel_radius_m
        self.pose = (0.0, 0.0, 0.0)

    def reset(self, pose: tuple[float, float, float]) -> None:
        """Start from a known pose (the robot is placed at the start)."""
        self.pose = (float(pose[0]), float(pose[1]), float(pose[2]))

    def update(self, d_angle_right: float, d_angle_left: float, gyro_rate: float, dt_s: float) -> None:
        self.pose = odometry_step(*self.pose, d_angle_right, d_angle_left, gyro_rate, dt_s, self.wheel_radius_m)
