"""The robot's sensors: wheel encoders, a yaw-rate gyro, and odometry from the two (as on the paper's hardware).

Scalar functions on Python floats (the single env's hot path); the vector env applies the same formulas to arrays.
"""

from __future__ import annotations

import math

from wmr_gym.kinematics import wrap_angle_scalar
from wmr_gym.params import TWO_PI


def encoder_angle(angle_rad: float, counts_per_rev: int) -> float:
    """The shaft angle an incremental encoder reports: whole counts (rounded towards -inf), in rad.

    ``counts_per_rev = 0`` is an ideal encoder (the angle itself).
    """
    if counts_per_rev == 0:
        return angle_rad
    return math.floor(angle_rad * counts_per_rev / TWO_PI) * (TWO_PI / counts_per_rev)


class Odometry:
    """Dead reckoning from the encoders (distance) and the gyro (heading), at the control rate.

    Each period: ``ds = r (d_phi_R + d_phi_L) / 2`` from the encoders' angle increments with the nominal radius r,
    ``d_theta = gyro_rate * dt``, and the position advances along the mid-period heading. The gyro is modelled as
    rate-integrating over the period (its reading is the mean rate plus bias and noise), so with ideal sensors the
    heading is exact and the position error is the second-order error of the mid-point rule.
    """

    def __init__(self, wheel_radius_m: float) -> None:
        self.wheel_radius_m = wheel_radius_m
        self.pose = (0.0, 0.0, 0.0)

    def reset(self, pose: tuple[float, float, float]) -> None:
        """Start from a known pose (the robot is placed at the start)."""
        self.pose = (float(pose[0]), float(pose[1]), float(pose[2]))

    def update(self, d_angle_right: float, d_angle_left: float, gyro_rate: float, dt_s: float) -> None:
        x, y, theta = self.pose
        distance = self.wheel_radius_m * (d_angle_right + d_angle_left) / 2.0
        d_theta = gyro_rate * dt_s
        mid = theta + d_theta / 2.0
        self.pose = (x + distance * math.cos(mid), y + distance * math.sin(mid), wrap_angle_scalar(theta + d_theta))
