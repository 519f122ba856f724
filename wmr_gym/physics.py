"""The pymunk world: a rigid chassis on two friction-limited wheels, driven by two DC motors.

The design (docs/model.md, "The wheels"):

* The chassis is one dynamic pymunk body (mass, inertia, centre of mass possibly off the axle). pymunk integrates
  it; its pose and velocity are never written during a step.
* **Sideways**, the wheels may not slide: the constraint (5)-(6) is a ``pymunk.GrooveJoint`` between the chassis'
  axle midpoint and a kinematic "ground" body that is re-placed under the axle, aligned with the heading and at
  rest, before every substep. With ``max_bias = 0`` it is a pure velocity constraint, and its ``max_force`` is the
  Coulomb limit ``mu m g``: push harder (a sharp turn at speed, a slippery floor) and the robot skids.
* **Along** the heading, each wheel's rim speed ``r w_i`` meets the ground speed of its contact point. The
  traction forces are the impulses that make the two agree at the end of the substep (the same velocity-level
  contact pymunk uses sideways, solved in closed form because it couples the motors to the body), each clipped to
  its Coulomb limit ``mu N_i``. A clipped wheel spins or locks against the floor.
* Each wheel's speed follows the motor model (28) with the traction torque ``r F_i`` as its load, integrated
  exactly over the substep for the held voltage. Off the ground (``wheels_off_ground=True``, the bench test of
  the motors) the load is zero and the wheels follow (28) alone.

Wheel quantities are ordered (right, left); the right wheel is at ``y = -R/2`` in the robot's frame.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import pymunk
from pymunk._chipmunk import lib as _lib

from wmr_gym.actuators import motor_step_coefficients
from wmr_gym.disturbances import Disturbances
from wmr_gym.ops import ScalarOps
from wmr_gym.params import RobotParams

GROOVE_HALF_LENGTH_M = 1.0  # the groove only has to contain the axle, which is re-placed on it every substep


@dataclass(frozen=True)
class Plant:
    """The robot as it physically is: the nominal RobotParams changed by the Disturbances.

    Per-wheel pairs are (right, left). The centre of mass and the inertia combine chassis and payload by the
    parallel-axis theorem; positions are (forward, left) relative to the axle midpoint.
    """

    wheel_radius_m: tuple[float, float]
    wheel_separation_m: float
    motor_pole_per_s: tuple[float, float]  # a of (28)
    motor_gain_rad_per_s2_per_v: tuple[float, float]  # b of (28)
    wheel_inertia_kgm2: float
    mass_kg: float
    inertia_kgm2: float
    com_m: tuple[float, float]
    friction: float
    gravity_mps2: float
    physics_dt_s: float
    n_substeps: int

    @classmethod
    def build(cls, params: RobotParams, disturbances: Disturbances | None = None) -> Plant:
        d = disturbances or Disturbances()
        poles = tuple(params.motor_pole_per_s / s for s in d.motor_time_constant_scale)
        static_gain = params.motor_static_gain_rad_per_s_per_v
        gains = tuple(static_gain * g * a for g, a in zip(d.motor_gain_scale, poles, strict=True))
        m0, mp = params.mass_kg, d.payload_mass_kg
        c0, cp = params.com_offset_m, d.payload_offset_m
        mass = m0 + mp
        com = ((m0 * c0[0] + mp * cp[0]) / mass, (m0 * c0[1] + mp * cp[1]) / mass)
        inertia = (
            params.inertia_kgm2
            + m0 * ((c0[0] - com[0]) ** 2 + (c0[1] - com[1]) ** 2)
            + d.payload_inertia_kgm2
            + mp * ((cp[0] - com[0]) ** 2 + (cp[1] - com[1]) ** 2)
        )
        return cls(
            wheel_radius_m=tuple(params.wheel_radius_m * s for s in d.wheel_radius_scale),
            wheel_separation_m=params.wheel_separation_m * d.wheel_separation_scale,
            motor_pole_per_s=poles,
            motor_gain_rad_per_s2_per_v=gains,
            wheel_inertia_kgm2=params.wheel_inertia_kgm2,
            mass_kg=mass,
            inertia_kgm2=inertia,
            com_m=com,
            friction=params.friction * d.friction_scale,
            gravity_mps2=params.gravity_mps2,
            physics_dt_s=params.physics_dt_s,
            n_substeps=params.n_substeps,
        )


@dataclass(frozen=True)
class TractionModel:
    """Constants of one physics substep (see ``traction_kernel``); pairs are (right, left)."""

    dt_s: float
    decay: tuple[float, float]  # exp(-a h)
    phi_gain: tuple[float, float]  # (1 - exp(-a h)) / a * b: wheel speed per volt over a substep
    wheel_radius_m: tuple[float, float]
    load_coefficient: tuple[float, float]  # phi r / J: wheel speed lost per newton of traction (rad/s per N)
    arm_right_m: float  # lever arm of a forward force at each contact about the centre of mass
    arm_left_m: float
    inverse_mobility: tuple[float, float, float, float]  # (h G + diag(phi r^2 / J))^-1, row-major, N per m/s
    force_limit_right_n: float  # mu N_i
    force_limit_left_n: float

    @classmethod
    def from_plant(cls, plant: Plant) -> TractionModel:
        h = plant.physics_dt_s
        coefficients = [motor_step_coefficients(a, h) for a in plant.motor_pole_per_s]
        decay = tuple(c[0] for c in coefficients)
        phi = tuple(c[1] for c in coefficients)
        r, inertia_w = plant.wheel_radius_m, plant.wheel_inertia_kgm2
        com_forward, com_left = plant.com_m
        half_track = plant.wheel_separation_m / 2.0
        # right contact at (0, -R/2), left at (0, +R/2) from the axle; arm = -(y of the contact from the CoM)
        arm_right = com_left + half_track
        arm_left = com_left - half_track
        m, inertia = plant.mass_kg, plant.inertia_kgm2
        compliance = tuple(phi[i] * r[i] ** 2 / inertia_w for i in range(2))
        # G: velocity change along the heading at contact i per unit impulse at contact j
        g_rr = 1.0 / m + arm_right * arm_right / inertia
        g_rl = 1.0 / m + arm_right * arm_left / inertia
        g_ll = 1.0 / m + arm_left * arm_left / inertia
        a11, a12, a22 = h * g_rr + compliance[0], h * g_rl, h * g_ll + compliance[1]
        det = a11 * a22 - a12 * a12
        # Normal loads: the wheels carry the weight, shared by the lateral position of the centre of mass
        # (the caster is taken as load-free and frictionless).
        weight = m * plant.gravity_mps2
        share_right = min(max(0.5 - com_left / plant.wheel_separation_m, 0.0), 1.0)
        return cls(
            dt_s=h,
            decay=decay,
            phi_gain=tuple(phi[i] * plant.motor_gain_rad_per_s2_per_v[i] for i in range(2)),
            wheel_radius_m=r,
            load_coefficient=tuple(phi[i] * r[i] / inertia_w for i in range(2)),
            arm_right_m=arm_right,
            arm_left_m=arm_left,
            inverse_mobility=(a22 / det, -a12 / det, -a12 / det, a11 / det),
            force_limit_right_n=plant.friction * weight * share_right,
            force_limit_left_n=plant.friction * weight * (1.0 - share_right),
        )


def traction_kernel(model: TractionModel, ops: Any = ScalarOps):
    """The substep of the wheels and their traction as a function with the model's constants bound.

    Returns ``step(w_R, w_L, u_R, u_L, forward_speed_cm, angular_speed) -> (w_R+, w_L+, F_R, F_L)`` in rad/s, V,
    m/s, rad/s and N: the traction forces that make each rim speed ``r_i w_i`` equal its contact point's ground
    speed at the end of the substep (clipped to the Coulomb limits), and the wheel speeds after (28) with that
    load. ``forward_speed_cm`` is the centre of mass' velocity along the heading. Elementwise: Python floats with
    ScalarOps (the single env), NumPy arrays with ArrayOps (the vector env); the same arithmetic either way.
    """
    decay_right, decay_left = model.decay
    gain_right, gain_left = model.phi_gain
    r_right, r_left = model.wheel_radius_m
    k_right, k_left = model.load_coefficient
    arm_right, arm_left = model.arm_right_m, model.arm_left_m
    m11, m12, m21, m22 = model.inverse_mobility
    limit_right, limit_left = model.force_limit_right_n, model.force_limit_left_n
    clip = ops.clip

    def step(speed_right, speed_left, voltage_right, voltage_left, forward_speed_cm, angular_speed):
        free_right = decay_right * speed_right + gain_right * voltage_right  # (28) without load, exact
        free_left = decay_left * speed_left + gain_left * voltage_left
        slip_right = r_right * free_right - (forward_speed_cm + angular_speed * arm_right)
        slip_left = r_left * free_left - (forward_speed_cm + angular_speed * arm_left)
        force_right = clip(m11 * slip_right + m12 * slip_left, -limit_right, limit_right)
        force_left = clip(m21 * slip_right + m22 * slip_left, -limit_left, limit_left)
        return free_right - k_right * force_right, free_left - k_left * force_left, force_right, force_left

    return step


class RobotPhysics:
    """One robot in its own pymunk Space, advanced one control period at a time.

    Attributes after ``reset``/``step``: ``wheel_speeds`` (right, left; rad/s), ``wheel_angles`` (right, left;
    rad since reset, the encoders' shafts), ``traction_n`` (right, left; N),
    ``lateral_slip_mps`` (sideways speed of the axle midpoint relative to the wheels' rolling direction at the
    last substep; m/s).
    """

    def __init__(
        self, params: RobotParams, disturbances: Disturbances | None = None, wheels_off_ground: bool = False
    ) -> None:
        self.params = params
        self.wheels_off_ground = wheels_off_ground
        self.space: pymunk.Space | None = None
        self._n_substeps = params.n_substeps
        self.set_disturbances(disturbances or Disturbances())

    def set_disturbances(self, disturbances: Disturbances) -> None:
        """Rebuild the plant for new disturbances (takes effect at the next ``reset``)."""
        self.disturbances = disturbances
        self.plant = Plant.build(self.params, disturbances)
        self.model = TractionModel.from_plant(self.plant)
        self._axle_local = (-self.plant.com_m[0], -self.plant.com_m[1])
        self._build_kernels()

    def _build_kernels(self) -> None:
        self._kernel = traction_kernel(self.model)
        # On the test bench (wheels off the ground) the traction is zero: no friction to push against.
        self._kernel_off_ground = traction_kernel(
            dataclasses.replace(self.model, force_limit_right_n=0.0, force_limit_left_n=0.0)
        )

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()  # the Space pickles itself (pymunk); the kernels are rebuilt
        del state["_kernel"], state["_kernel_off_ground"]
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._build_kernels()

    def reset(self, pose: tuple[float, float, float], wheel_speeds: tuple[float, float] = (0.0, 0.0)) -> None:
        """Build a fresh Space (no warm-start impulses carried over) with the robot at rest at ``pose``."""
        p = self.plant
        space = pymunk.Space()
        chassis = pymunk.Body(p.mass_kg, p.inertia_kgm2)
        x, y, theta = (float(c) for c in pose)
        c, s = math.cos(theta), math.sin(theta)
        ax, ay = self._axle_local
        chassis.angle = theta
        chassis.position = (x - (c * ax - s * ay), y - (s * ax + c * ay))  # origin at the centre of mass
        ground = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        ground.position, ground.angle = (x, y), theta
        groove = pymunk.GrooveJoint(
            ground, chassis, (-GROOVE_HALF_LENGTH_M, 0.0), (GROOVE_HALF_LENGTH_M, 0.0), self._axle_local
        )
        groove.max_bias = 0.0  # a velocity constraint: never pulls the robot back onto a line
        groove.max_force = p.friction * p.mass_kg * p.gravity_mps2  # (5)-(6) up to Coulomb's limit
        space.add(chassis, ground, groove)
        self.space, self.chassis, self.ground, self.groove = space, chassis, ground, groove
        self.wheel_speeds = (float(wheel_speeds[0]), float(wheel_speeds[1]))
        self.wheel_angles = (0.0, 0.0)
        self.traction_n = (0.0, 0.0)
        self.lateral_slip_mps = 0.0

    def step(self, voltage_right: float, voltage_left: float) -> None:
        """Advance one control period with the voltages held (zero-order hold, as a PWM bridge does)."""
        model = self.model
        # Chipmunk's C functions through pymunk's own cffi binding: the same calls pymunk's Body and Space
        # properties make, without their Python wrappers (a third of the env's step time otherwise).
        chassis, ground, space = self.chassis._body, self.ground._body, self.space._space
        get_angle, get_velocity = _lib.cpBodyGetAngle, _lib.cpBodyGetVelocity
        get_angular_velocity, get_position = _lib.cpBodyGetAngularVelocity, _lib.cpBodyGetPosition
        set_force, set_torque = _lib.cpBodySetForce, _lib.cpBodySetTorque
        set_position, set_angle, space_step = _lib.cpBodySetPosition, _lib.cpBodySetAngle, _lib.cpSpaceStep
        ax, ay = self._axle_local
        arm_right, arm_left = model.arm_right_m, model.arm_left_m
        h = model.dt_s
        kernel = self._kernel_off_ground if self.wheels_off_ground else self._kernel
        speed_right, speed_left = self.wheel_speeds
        angle_right, angle_left = self.wheel_angles
        cos, sin = math.cos, math.sin
        for _ in range(self._n_substeps):
            theta = get_angle(chassis)
            c, s = cos(theta), sin(theta)
            velocity = get_velocity(chassis)
            omega = get_angular_velocity(chassis)
            speed_right, speed_left, force_right, force_left = kernel(
                speed_right, speed_left, voltage_right, voltage_left, c * velocity.x + s * velocity.y, omega
            )
            # the encoders' shaft angles, integrated like pymunk integrates the body (semi-implicit Euler: the
            # new speed over the substep), so that a wheel that does not slip rolls exactly the body's distance
            angle_right += h * speed_right
            angle_left += h * speed_left
            total = force_right + force_left
            set_force(chassis, (total * c, total * s))
            set_torque(chassis, arm_right * force_right + arm_left * force_left)
            position = get_position(chassis)
            set_position(ground, (position.x + c * ax - s * ay, position.y + s * ax + c * ay))
            set_angle(ground, theta)
            space_step(space, h)
        # Sideways speed of the axle in the frame the last solve used (before pymunk rotated the body): what
        # the groove drove to zero unless its friction limit was reached.
        velocity = get_velocity(chassis)
        omega = get_angular_velocity(chassis)
        rx, ry = c * ax - s * ay, s * ax + c * ay
        self.lateral_slip_mps = -s * (velocity.x - omega * ry) + c * (velocity.y + omega * rx)
        self.wheel_speeds = (speed_right, speed_left)
        self.wheel_angles = (angle_right, angle_left)
        self.traction_n = (force_right, force_left)

    # Read-outs ---------------------------------------------------------------------------------------------
    def pose(self) -> tuple[float, float, float]:
        """(x, y, theta) of the axle midpoint, the point whose kinematics is (7)."""
        theta = _lib.cpBodyGetAngle(self.chassis._body)
        c, s = math.cos(theta), math.sin(theta)
        position = _lib.cpBodyGetPosition(self.chassis._body)
        px, py = position.x, position.y
        ax, ay = self._axle_local
        return (px + c * ax - s * ay, py + s * ax + c * ay, theta)

    def chassis_angle(self) -> float:
        """The chassis' heading (rad), unwrapped since reset."""
        return _lib.cpBodyGetAngle(self.chassis._body)

    def body_velocity(self) -> tuple[float, float, float]:
        """(forward, sideways, angular) velocity of the axle midpoint in the robot's current frame (m/s, rad/s)."""
        theta = self.chassis.angle
        c, s = math.cos(theta), math.sin(theta)
        vx, vy = self.chassis.velocity
        omega = self.chassis.angular_velocity
        ax, ay = self._axle_local
        rx, ry = c * ax - s * ay, s * ax + c * ay
        wx, wy = vx - omega * ry, vy + omega * rx
        return (c * wx + s * wy, -s * wx + c * wy, omega)

    def apply_impulse(self, impulse_n_s: tuple[float, float], point_offset_m: tuple[float, float] = (0.0, 0.0)) -> None:
        """An external push: a world-frame impulse (N s) at a point given in the robot's frame relative to the
        centre of mass."""
        point = self.chassis.local_to_world(point_offset_m)
        self.chassis.apply_impulse_at_world_point(impulse_n_s, point)
