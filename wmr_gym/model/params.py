"""Physical, actuator and timing parameters of the robot, in one frozen dataclass.

Every field carries its unit in its name or docstring. The defaults are Table 2 of the paper (r, R), the motor
model (28) converted to SI units (docs/paper.md, "Units"), the PI gains of (29), and documented choices for what the
paper does not give (mass, inertia, friction, wheel inertia).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from wmr_gym.model.checks import pair, real

TWO_PI = 2.0 * math.pi
MAX_SUBSTEPS = 1000  # physics substeps per control period

# The plausible range of each scalar field (a robot between a toy and a small cart); values outside are refused.
PARAM_RANGES: dict[str, tuple[float, float]] = {
    "wheel_radius_m": (1e-3, 1.0),
    "wheel_separation_m": (1e-2, 5.0),
    "mass_kg": (1e-3, 1e3),
    "inertia_kgm2": (1e-7, 1e3),
    "gravity_m_per_s2": (0.1, 100.0),
    "friction": (0.0, 5.0),
    "motor_pole_per_s": (0.1, 1e4),
    "motor_gain_rev_per_s2_per_v": (0.0, 1e4),
    "wheel_inertia_kgm2": (1e-8, 1.0),
    "supply_voltage_v": (0.1, 1e3),
    "pi_kp_v_per_rev_s": (0.0, 1e4),
    "pi_ki_v_per_rev": (0.0, 1e5),
    "setpoint_limit_fraction": (0.0, 1.0),
    "control_dt_s": (1e-4, 1.0),
    "physics_dt_s": (1e-5, 1.0),
}
_POSITIVE = ("motor_gain_rev_per_s2_per_v", "pi_kp_v_per_rev_s", "setpoint_limit_fraction")  # (0, high]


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
        motor_gain_rev_per_s2_per_v: b = 3.846 rev/s^2 per volt, as (28) states it in rev/s (docs/paper.md);
            the simulation uses ``motor_gain_rad_per_s2_per_v`` = 2 pi b = 24.17.
        wheel_inertia_kgm2: J, rotor and gearbox inertia reflected to the wheel shaft. With (28) it fixes the
            torque constant: stall torque = J b u. 2.5e-4 gives 53 mN m (1.67 N at the rim) at 8.7 V.
        supply_voltage_v: |u| is clipped to this (the H-bridge supply; Table 1 tops out at 8.7 V).

    PI loop (29), identical on both wheels (Remark 5.1), acting on the speed error in rev/s:
        pi_kp_v_per_rev_s: Kp = 6.96 V per rev/s.
        pi_ki_v_per_rev: Ki = 17.94 V per rev (V per rev/s per s).
        setpoint_limit_fraction: wheel-speed set-points are limited to this fraction of the no-load top speed
            ``b/a * supply_voltage`` (13.7 rad/s by default), so that the PI loop keeps headroom.

    Ranges: every field must lie in its plausible range, ``PARAM_RANGES`` (com_offset_m: within +-0.5 m forward
    and between the wheels sideways); values outside, and values that are not real numbers, are refused.

    Timing:
        control_dt_s: period of the control loop, PI loops and the agent's actions (100 Hz).
        physics_dt_s: pymunk substep. Must divide control_dt_s. The default, 10 ms (one substep per control
            period), was chosen by the convergence study (``scripts/physics_convergence.py``, docs/model.md): it
            stays within 5 mm of a 2 kHz run on every reference, and tests/integration/test_physics.py checks it.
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
        for name, (low, high) in PARAM_RANGES.items():
            value = real(name, getattr(self, name), low, high, low_open=low == 0.0 and name in _POSITIVE)
            object.__setattr__(self, name, value)
        forward, left = pair("com_offset_m", self.com_offset_m, -0.5, 0.5, unit="m", meaning="(forward, left) in m",
                             scalar_for_both=False)  # fmt: skip
        half_track = self.wheel_separation_m / 2.0
        if abs(left) > half_track:
            raise ValueError(
                f"com_offset_m's left component must lie between the wheels, within +-{half_track:g} m "
                f"(wheel_separation_m / 2), got {left!r}"
            )
        object.__setattr__(self, "com_offset_m", (forward, left))
        ratio = self.control_dt_s / self.physics_dt_s
        # 1e-6: float32 values of the two periods (rounded to 6e-8 each) still divide
        if abs(ratio - round(ratio)) > 1e-6 * ratio or round(ratio) < 1 or round(ratio) > MAX_SUBSTEPS:
            raise ValueError(
                f"physics_dt_s must divide control_dt_s = {self.control_dt_s} s into a whole number of "
                f"substeps, 1 to {MAX_SUBSTEPS}, got physics_dt_s = {self.physics_dt_s} s"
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
