"""The actuator chain below the body command: the command-limiting stage, the PI speed loops (29) and the DC
motor (28).

All functions are elementwise: pass Python floats with ``ScalarOps`` (the single env) or NumPy arrays with
``ArrayOps`` (the vector env). Wheel quantities come in (right, left) pairs.
"""

from __future__ import annotations

import math
from typing import Any

from wmr_gym.model.ops import ScalarOps
from wmr_gym.model.params import TWO_PI


def limit_wheel_setpoints(
    v_m_per_s: Any,
    w_rad_per_s: Any,
    wheel_radius_m: float,
    wheel_separation_m: float,
    limit_rad_per_s: float,
    ops: Any = ScalarOps,
) -> tuple[Any, Any]:
    """Inverse of (8) with steering priority: wheel set-points (right, left) in rad/s, each within +-limit_rad_per_s.

    The rule: the half-difference (w_R - w_L)/2 = w R / (2 r), which alone sets the turn rate, is kept whole up to
    the limit; the mean (w_R + w_L)/2 = v / r, which sets the speed, gets what headroom is left,
    ``limit - |half-difference|``. So when the motors cannot deliver both v and w, the robot slows down but keeps
    turning as commanded. Clipping each wheel on its own would instead clip both wheels together at the start of
    the paper's scenario, remove the steering and let the loop diverge (docs/paper.md, "Saturation").
    """
    limit = limit_rad_per_s
    half_difference = ops.clip(w_rad_per_s * wheel_separation_m / (2.0 * wheel_radius_m), -limit, limit)
    mean_headroom = limit_rad_per_s - ops.abs(half_difference)
    mean = ops.clip(v_m_per_s / wheel_radius_m, -mean_headroom, mean_headroom)
    return mean + half_difference, mean - half_difference


def pi_step(
    setpoint_rad_per_s: Any,
    measured_rad_per_s: Any,
    integral_rev: Any,
    kp_v_per_rev_s: float,
    ki_v_per_rev: float,
    dt_s: float,
    supply_voltage_v: float,
    ops: Any = ScalarOps,
) -> tuple[Any, Any]:
    """One sample of the PI loop (29): returns (voltage in V, new integral state in rev).

    The error is taken in rev/s, the unit (29)'s gains belong to (docs/paper.md). The integral is advanced by
    backward rectangles (the current error is added before the output is computed). Anti-windup by clamping: the
    integral is frozen while the output would saturate and the error pushes it further into saturation, so it
    never winds up beyond what the supply can deliver. The output is clipped to +-supply_voltage_v.
    """
    error_rev_s = (setpoint_rad_per_s - measured_rad_per_s) / TWO_PI
    candidate = integral_rev + error_rev_s * dt_s
    unclipped = kp_v_per_rev_s * error_rev_s + ki_v_per_rev * candidate  # (29)
    winding_up = (ops.abs(unclipped) > supply_voltage_v) & (error_rev_s * unclipped > 0.0)
    integral = ops.where(winding_up, integral_rev, candidate)
    voltage = ops.clip(kp_v_per_rev_s * error_rev_s + ki_v_per_rev * integral, -supply_voltage_v, supply_voltage_v)
    return voltage, integral


def motor_step_coefficients(motor_pole_per_s: float, dt_s: float) -> tuple[float, float]:
    """(decay, phi) for the exact step of (28) over dt_s: ``w+ = decay w + phi (b u - tau / J)``.

    decay = exp(-a dt), phi = (1 - exp(-a dt)) / a, exact for an input held constant over the step.
    """
    decay = math.exp(-motor_pole_per_s * dt_s)
    return decay, (1.0 - decay) / motor_pole_per_s
