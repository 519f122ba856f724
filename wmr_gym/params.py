"""Physical, actuator and timing parameters of the robot, in one frozen dataclass.

Every field carries its unit in its name or docstring. The defaults are Table 2 of the paper (r, R), the motor
model (28) converted to SI units (paper-notes, "Units"), the PI gains of (29), and documented choices for what the
paper does not give (mass, inertia, friction, wheel inertia).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class RobotParams:
    """Parameters of the simulated robot (SI units unless the name says otherwise).

    Geometry (Table 2):
        wheel_radius_m: r, radius of each drive wheel.
        wheel_separation_m: R, distance between the two wheels' contact points ("width" in (8)).

    Rigid body (not in the paper; a small kit robot of this size):
        mass_kg: chassis mass including motors and battery.
        inertia_kgm2: moment of inertia about the vertical axis through the centre of mass.
        com_offset_m: position (forward, left) of the centre of mass relative to the axle midpoint, in the
            robot's frame. (0, 0) puts it on the axle, so a load-free ball caster carries no weight.
        gravity_m_per_s2: gravitational acceleration, for the wheels' normal loads.
        friction: tyre-ground Coulomb friction coefficient mu (dimensionless). 0.8 is rubber on a dry floor;
            about 0.05 is a slippery floor.

    DC motor (28), ``w' = -a w + b u - tau_load / J``:
        motor_pole_per_s: a = 15.385 1/s (time constant 65 ms).
        motor_gain_rev_per_s2_per_v: b = 3.846 rev/s^2 per volt, as (28) states it in rev/s (paper-notes);
            the simulation uses ``motor_gain_rad_per_s2_per_v`` = 2 pi b = 24.17.
        wheel_inertia_kgm2: J, rotor and gearbox inertia reflected to the wheel shaft. With (28) it fixes the
            torque constant: stall torque = J b u. 2.5e-4 gives 53 mN m (1.67 N at the rim) at 8.7 V.
        supply_voltage_v: |u| is clipped to this (the H-bridge supply; Table 1 tops out at 8.7 V).

    PI loop (29), identical on both wheels (Remark 5.1), acting on the speed error in rev/s:
        pi_kp_v_per_rev_s: Kp = 6.96 V per rev/s.
        pi_ki_v_per_rev: Ki = 17.94 V per rev (V per rev/s per s).
        setpoint_limit_fraction: wheel-speed set-points are limited to this fraction of the no-load top speed
            ``b/a * supply_voltage`` (13.7 rad/s by default), so that the PI loop keeps headroom.

    Timing:
        control_dt_s: period of the control loop, PI loops and the agent's actions (100 Hz).
        physics_dt_s: pymunk substep. Must divide control_dt_s. The default, 10 ms (one substep per control
            period), was chosen by the convergence study (``scripts/physics_convergence.py``, docs/model.md): it
            stays within 5 mm of a 2 kHz run on every reference, and tests/test_physics.py checks it.
    """

    wheel_radius_m: float = 0.0315
    wheel_separation_m: float = 0.09
    mass_kg: float = 0.5
    inertia_kgm2: float = 1.0e-3
    com_offset_m: tuple[float, float] = (0.0, 0.0)
    gravity_m_per_s2: float = 9.81
    friction: float = 0.8
    motor_pole_per_s: float = 15.385
    motor_gain_rev_per_s2_per_v: float = 3.846
    wheel_inertia_kgm2: float = 2.5e-4
    supply_voltage_v: float = 8.7
    pi_kp_v_per_rev_s: float = 6.96
    pi_ki_v_per_rev: float = 17.94
    setpoint_limit_fraction: float = 0.9
    control_dt_s: float = 0.01
    physics_dt_s: float = 0.01

    def __post_init__(self) -> None:
        positive = (
            "wheel_radius_m",
            "wheel_separation_m",
            "mass_kg",
            "inertia_kgm2",
            "gravity_m_per_s2",
            "motor_pole_per_s",
            "motor_gain_rev_per_s2_per_v",
            "wheel_inertia_kgm2",
            "supply_voltage_v",
            "pi_kp_v_per_rev_s",
            "control_dt_s",
            "physics_dt_s",
        )
        for name in positive:
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
                raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
        for name in ("friction", "pi_ki_v_per_rev"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
                raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
        if not 0.0 < self.setpoint_limit_fraction <= 1.0:
            raise ValueError(f"setpoint_limit_fraction must lie in (0, 1], got {self.setpoint_limit_fraction!r}")
        offset = self.com_offset_m
        if len(offset) != 2 or not all(isinstance(c, (int, float)) and math.isfinite(c) for c in offset):
            raise ValueError(f"com_offset_m must be two finite numbers (forward, left) in m, got {offset!r}")
        ratio = self.control_dt_s / self.physics_dt_s
        if abs(ratio - round(ratio)) > 1e-9 * ratio or round(ratio) < 1:
            raise ValueError(
                f"physics_dt_s must divide control_dt_s = {self.control_dt_s} s into a whole number of "
                f"substeps, got physics_dt_s = {self.physics_dt_s} s"
            )

    # Derived quantities -------------------------------------------------------------------------------
    @property
    def n_substeps(self) -> int:
        """Physics substeps per control period."""
        return round(self.control_dt_s / self.physics_dt_s)

    @property
    def motor_gain_rad_per_s2_per_v(self) -> float:
        """b of (28) in rad/s^2 per volt."""
        return TWO_PI * self.motor_gain_rev_per_s2_per_v

    @property
    def motor_static_gain_rad_per_s_per_v(self) -> float:
        """No-load steady-state wheel speed per volt, b/a (rad/s per V)."""
        return self.motor_gain_rad_per_s2_per_v / self.motor_pole_per_s

    @property
    def max_wheel_speed_rad_per_s(self) -> float:
        """No-load top speed of a wheel at the supply voltage (rad/s)."""
        return self.motor_static_gain_rad_per_s_per_v * self.supply_voltage_v

    @property
    def wheel_setpoint_limit_rad_per_s(self) -> float:
        """Largest wheel-speed set-point the command stage passes to a PI loop (rad/s)."""
        return self.setpoint_limit_fraction * self.max_wheel_speed_rad_per_s

    @property
    def max_linear_speed_m_per_s(self) -> float:
        """v limit of the action space: both wheels at the set-point limit."""
        return self.wheel_radius_m * self.wheel_setpoint_limit_rad_per_s

    @property
    def max_angular_speed_rad_per_s(self) -> float:
        """w limit of the action space: wheels at +-the set-point limit, by (8)."""
        return 2.0 * self.wheel_radius_m * self.wheel_setpoint_limit_rad_per_s / self.wheel_separation_m

    def replace(self, **overrides: Any) -> RobotParams:
        """A copy with some fields changed; unknown names raise ValueError listing the allowed ones."""
        check_field_names(overrides)
        return dataclasses.replace(self, **overrides)


PARAM_NAMES: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(RobotParams))


def check_field_names(overrides: dict[str, Any]) -> None:
    """Raise ValueError for names that are not fields of RobotParams."""
    unknown = sorted(set(overrides) - set(PARAM_NAMES))
    if unknown:
        raise ValueError(f"unknown robot parameter(s) {', '.join(unknown)}; allowed: {', '.join(PARAM_NAMES)}")
