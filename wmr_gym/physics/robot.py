"""The pymunk world: a rigid chassis on two friction-limited wheels, driven by two DC motors.

The design (docs/model.md, "The wheels"):

* The chassis is one dynamic pymunk body (mass, inertia, centre of mass possibly off the axle). pymunk integrates
  it: its pose is never written during a step, and its velocity changes only by the traction impulses and the
  solver.
* **Sideways**, the wheels may not slide: the constraint (5)-(6) is a ``pymunk.GrooveJoint`` between the chassis'
  axle midpoint and a kinematic "ground" body that is re-placed under the axle, at rest and aligned with the chord
  of the arc the axle travels next (``GROOVE_LEAD``), before every substep. With ``max_bias = 0`` it is a pure
  velocity constraint, and its ``max_force`` is the Coulomb limit ``mu m g``: push harder (a sharp turn at speed,
  a slippery floor) and the robot skids.
* **Along** the heading, each wheel's rim speed ``r w_i`` meets the ground speed of its contact point. The
  traction forces are the impulses that make the two agree at the end of the substep (the same velocity-level
  contact pymunk uses sideways, solved in closed form because it couples the motors to the body), each clipped to
  its Coulomb limit ``mu N_i``, and applied to the chassis as impulses before pymunk's step
  (``traction_impulse``). A clipped wheel spins or locks against the floor.
* Each wheel's speed follows the motor model (28) with the traction torque ``r F_i`` as its load, integrated
  exactly over the substep for the held voltage. Off the ground (``wheels_off_ground=True``, the bench test of
  the motors) the load is zero and the wheels follow (28) alone.

Wheel quantities are ordered (right, left); the right wheel is at ``y = -R/2`` in the robot's frame.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, NamedTuple, Union

import numpy as np
import pymunk
import pymunk.batch

from wmr_gym.model.actuators import motor_step_coefficients
from wmr_gym.model.disturbances import Disturbances
from wmr_gym.model.ops import ArrayOps, ScalarOps, stack_columns
from wmr_gym.model.params import RobotParams
from wmr_gym.physics import _chipmunk as chipmunk

_cos, _sin = math.cos, math.sin
_get_angle, _get_position, _get_velocity = chipmunk.body_angle, chipmunk.body_position, chipmunk.body_velocity
_get_angular_velocity, _set_angular_velocity = chipmunk.body_angular_velocity, chipmunk.set_body_angular_velocity
_set_angle, _set_position = chipmunk.set_body_angle, chipmunk.set_body_position
_set_velocity = chipmunk.set_body_velocity
_space_step = chipmunk.space_step

Float = Union[float, np.ndarray]  # noqa: UP007 - one robot's value, or an (N,) array of a batch's

GROOVE_HALF_LENGTH_M = 1.0  # the groove only has to contain the axle, which is re-placed on it every substep
# The groove is aligned with theta + GROOVE_LEAD h w, where the chord of the body's next move points. Chipmunk's
# step moves the bodies first (turning the chassis by h w) and solves the constraints after; the velocity the
# groove leaves moves the body in the following substep, while it turns from theta + h w to theta + 2 h w. The
# chord of that arc points along theta + 1.5 h w. Aligned with theta instead (the tangent at the start), every
# substep would leave a sideways error of order h^2 w v, first order over a run (docs/model.md).
GROOVE_LEAD = 1.5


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
    gravity_m_per_s2: float
    physics_dt_s: float
    n_substeps: int

    @classmethod
    def build(cls, params: RobotParams, disturbances: Disturbances | None = None) -> Plant:
        d = disturbances or Disturbances()
        scale_r, scale_l = d.motor_time_constant_scale
        poles = (params.motor_pole_per_s / scale_r, params.motor_pole_per_s / scale_l)
        static_gain = params.motor_static_gain_rad_per_s_per_v
        gains = (static_gain * d.motor_gain_scale[0] * poles[0], static_gain * d.motor_gain_scale[1] * poles[1])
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
            wheel_radius_m=(params.wheel_radius_m * d.wheel_radius_scale[0],
                            params.wheel_radius_m * d.wheel_radius_scale[1]),
            wheel_separation_m=params.wheel_separation_m * d.wheel_separation_scale,
            motor_pole_per_s=poles,
            motor_gain_rad_per_s2_per_v=gains,
            wheel_inertia_kgm2=params.wheel_inertia_kgm2,
            mass_kg=mass,
            inertia_kgm2=inertia,
            com_m=com,
            friction=params.friction * d.friction_scale,
            gravity_m_per_s2=params.gravity_m_per_s2,
            physics_dt_s=params.physics_dt_s,
            n_substeps=params.n_substeps,
        )


@dataclass(frozen=True)
class TractionModel:
    """Constants of one physics substep (see ``traction_kernel``), each named per wheel.

    For one robot every field is a float; ``BatchRobotPhysics`` holds one whose per-robot fields are (N,) arrays
    (``TractionModel.zeros``), filled robot by robot with ``write_row``.
    """

    dt_s: float
    decay_right: Float  # exp(-a h)
    decay_left: Float
    gain_right: Float  # (1 - exp(-a h)) / a * b: wheel speed per volt over a substep
    gain_left: Float
    radius_right_m: Float
    radius_left_m: Float
    load_right: Float  # phi r / J: wheel speed lost per newton of traction (rad/s per N)
    load_left: Float
    arm_right_m: Float  # lever arm of a forward force at each contact about the centre of mass
    arm_left_m: Float
    mobility_inverse_rr: Float  # (h G + diag(phi r^2 / J))^-1, N per m/s
    mobility_inverse_rl: Float
    mobility_inverse_lr: Float
    mobility_inverse_ll: Float
    force_limit_right_n: Float  # mu N_i
    force_limit_left_n: Float
    inverse_mass_per_kg: Float
    inverse_inertia_per_kgm2: Float

    @classmethod
    def from_plant(cls, plant: Plant) -> TractionModel:
        h = plant.physics_dt_s
        decay_right, phi_right = motor_step_coefficients(plant.motor_pole_per_s[0], h)
        decay_left, phi_left = motor_step_coefficients(plant.motor_pole_per_s[1], h)
        phi = (phi_right, phi_left)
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
        weight = m * plant.gravity_m_per_s2
        share_right = min(max(0.5 - com_left / plant.wheel_separation_m, 0.0), 1.0)
        gain = plant.motor_gain_rad_per_s2_per_v
        return cls(
            dt_s=h,
            decay_right=decay_right,
            decay_left=decay_left,
            gain_right=phi[0] * gain[0],
            gain_left=phi[1] * gain[1],
            radius_right_m=r[0],
            radius_left_m=r[1],
            load_right=phi[0] * r[0] / inertia_w,
            load_left=phi[1] * r[1] / inertia_w,
            arm_right_m=arm_right,
            arm_left_m=arm_left,
            mobility_inverse_rr=a22 / det,
            mobility_inverse_rl=-a12 / det,
            mobility_inverse_lr=-a12 / det,
            mobility_inverse_ll=a11 / det,
            force_limit_right_n=plant.friction * weight * share_right,
            force_limit_left_n=plant.friction * weight * (1.0 - share_right),
            inverse_mass_per_kg=1.0 / m,
            inverse_inertia_per_kgm2=1.0 / inertia,
        )

    @classmethod
    def zeros(cls, dt_s: float, num_robots: int) -> TractionModel:
        """A batch's model: every per-robot field an (N,) array of zeros, to fill with ``write_row``."""
        return cls(dt_s, **{f.name: np.zeros(num_robots) for f in dataclasses.fields(cls) if f.name != "dt_s"})

    def write_row(self, index: int, model: TractionModel) -> None:
        """Set robot ``index`` of this batch model to the one-robot ``model``, field by field (by name)."""
        if model.dt_s != self.dt_s:
            raise ValueError(f"the robot's substep {model.dt_s} s differs from the batch's {self.dt_s} s")
        for f in dataclasses.fields(self):
            if f.name != "dt_s":
                getattr(self, f.name)[index] = getattr(model, f.name)


def traction_kernel(model: TractionModel, ops: Any = ScalarOps):
    """The substep of the wheels and their traction as a function with the model's constants bound.

    Returns ``step(w_R, w_L, u_R, u_L, forward_speed_cm, angular_speed) -> (w_R+, w_L+, F_R, F_L)`` in rad/s, V,
    m/s, rad/s and N: the traction forces that make each rim speed ``r_i w_i`` equal its contact point's ground
    speed at the end of the substep (clipped to the Coulomb limits), and the wheel speeds after (28) with that
    load. ``forward_speed_cm`` is the centre of mass' velocity along the heading. Elementwise: Python floats with
    ScalarOps (the single env), NumPy arrays with ArrayOps (the vector env); the same arithmetic either way.
    """
    decay_right, decay_left = model.decay_right, model.decay_left
    gain_right, gain_left = model.gain_right, model.gain_left
    r_right, r_left = model.radius_right_m, model.radius_left_m
    k_right, k_left = model.load_right, model.load_left
    arm_right, arm_left = model.arm_right_m, model.arm_left_m
    m11, m12 = model.mobility_inverse_rr, model.mobility_inverse_rl
    m21, m22 = model.mobility_inverse_lr, model.mobility_inverse_ll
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


def traction_impulse(
    vx, vy, omega, c, s, force_right, force_left, h, arm_right, arm_left, inverse_mass, inverse_inertia
):
    """The chassis' velocity (vx, vy, w) after the substep's traction impulses: the forces F_R, F_L (N) along the
    heading (c, s) = (cos theta, sin theta) for h seconds, at the contacts' lever arms (m). Elementwise.

    Applied as an impulse before pymunk's step, not as a force: Chipmunk moves the bodies before it integrates
    forces, so a force would move the robot one substep late, a lag that is first order in h. The arithmetic is
    the one ``cpBodyApplyImpulseAtWorldPoint`` does (v += j / m, w += (r x j) / I).
    """
    impulse = h * (force_right + force_left)
    return (
        vx + impulse * c * inverse_mass,
        vy + impulse * s * inverse_mass,
        omega + h * (arm_right * force_right + arm_left * force_left) * inverse_inertia,
    )


def lateral_slip(c, s, groove_heading, vx, vy, omega, axle_x, axle_y, ops: Any = ScalarOps):
    """Sideways speed (m/s) of the axle midpoint across the groove, whose direction is ``groove_heading``: what the
    groove drove to zero unless its friction limit was reached. (c, s) are the cosine and sine of the chassis'
    angle, (vx, vy) and ``omega`` its velocity (centre of mass), (axle_x, axle_y) the axle in its frame.
    Elementwise."""
    rx, ry = c * axle_x - s * axle_y, s * axle_x + c * axle_y
    return -ops.sin(groove_heading) * (vx - omega * ry) + ops.cos(groove_heading) * (vy + omega * rx)


def new_space() -> pymunk.Space:
    """A Space for robots: no gravity (the floor is the plane), one solver iteration.

    Each robot's only constraint is its own groove joint, so one iteration solves it exactly (10 iterations
    change the paper's trajectory by 1e-14 m).
    """
    space = pymunk.Space()
    space.iterations = 1
    return space


def place_robot(chassis: pymunk.Body, ground: pymunk.Body, pose, axle_local: tuple[float, float]) -> None:
    """Put a robot at rest with its axle midpoint at ``pose`` (only at reset, never during a step)."""
    x, y, theta = (float(c) for c in pose)
    c, s = math.cos(theta), math.sin(theta)
    ax, ay = axle_local
    # origin = centre of mass
    chipmunk.place_at_rest(chipmunk.body_pointer(chassis), theta, (x - (c * ax - s * ay), y - (s * ax + c * ay)))
    anchor = chipmunk.body_pointer(ground)
    chipmunk.set_body_position(anchor, (x, y))
    chipmunk.set_body_angle(anchor, theta)


def substep_motion(
    kernel, speed_right, speed_left, voltage_right, voltage_left, theta, c, s, vx, vy, omega, constants
):
    """The arithmetic of one physics substep, for one robot (floats) or a batch (arrays) alike.

    From the chassis as pymunk left it (heading theta with its cosine and sine, velocity of the centre of mass)
    and the wheels: the wheels and their traction (``traction_kernel``), the chassis' velocity after the traction
    impulses, and the heading of the groove for pymunk's next step. Returns (speed_right, speed_left, force_right,
    force_left, vx, vy, omega, groove_heading).
    """
    speed_right, speed_left, force_right, force_left = kernel(
        speed_right, speed_left, voltage_right, voltage_left, c * vx + s * vy, omega
    )
    vx, vy, omega = traction_impulse(
        vx, vy, omega, c, s, force_right, force_left, constants.dt_s, constants.arm_right_m, constants.arm_left_m,
        constants.inverse_mass_per_kg, constants.inverse_inertia_per_kgm2,
    )  # fmt: skip
    return speed_right, speed_left, force_right, force_left, vx, vy, omega, theta + constants.groove_lead_s * omega


def axle_position(px, py, c, s, axle_x, axle_y):
    """World position of the axle midpoint from the centre of mass (px, py), the heading's cosine and sine and the
    axle's offset in the robot's frame. Elementwise."""
    return px + c * axle_x - s * axle_y, py + s * axle_x + c * axle_y


class SubstepConstants(NamedTuple):
    """What ``substep_motion`` needs besides the state: floats for one robot, (N,) arrays for a batch."""

    dt_s: float
    arm_right_m: Float
    arm_left_m: Float
    inverse_mass_per_kg: Float
    inverse_inertia_per_kgm2: Float
    groove_lead_s: float  # GROOVE_LEAD h: the groove's heading leads the chassis' by this times w

    @classmethod
    def of(cls, model: TractionModel) -> SubstepConstants:
        return cls(model.dt_s, model.arm_right_m, model.arm_left_m, model.inverse_mass_per_kg,
                   model.inverse_inertia_per_kgm2, GROOVE_LEAD * model.dt_s)  # fmt: skip


def wheel_constraint(
    ground: pymunk.Body, chassis: pymunk.Body, plant: Plant, axle_local: tuple[float, float]
) -> pymunk.GrooveJoint:
    """The constraint (5)-(6): the axle may not move sideways, up to Coulomb's limit."""
    groove = pymunk.GrooveJoint(ground, chassis, (-GROOVE_HALF_LENGTH_M, 0.0), (GROOVE_HALF_LENGTH_M, 0.0), axle_local)
    groove.max_bias = 0.0  # a velocity constraint: never pulls the robot back onto a line
    groove.max_force = plant.friction * plant.mass_kg * plant.gravity_m_per_s2
    return groove


class RobotPhysics:
    """One robot in its own pymunk Space, advanced one control period at a time.

    Attributes after ``reset``/``step``: ``wheel_speeds`` (right, left; rad/s), ``wheel_angles`` (right, left;
    rad since reset, the encoders' shafts), ``traction_n`` (right, left; N),
    ``lateral_slip_m_per_s`` (sideways speed of the axle midpoint relative to the wheels' rolling direction at the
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
        if self.space is not None:
            raise TypeError(
                "a WMRTrack robot cannot be copied or pickled exactly mid-episode: pymunk does not expose the groove "
                "joint's accumulated impulse (Chipmunk's warm start), so a copy would drift from the original by "
                "1e-16 m and more. Copy or pickle the env before its first reset(), or make a new env and reset it "
                "with the same seed"
            )
        state = self.__dict__.copy()  # the kernels are rebuilt
        for name in ("_kernel", "_kernel_off_ground", "_chassis_pointer", "_ground_pointer", "_space_pointer"):
            state.pop(name, None)
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._build_kernels()

    def reset(self, pose: tuple[float, float, float], wheel_speeds: tuple[float, float] = (0.0, 0.0)) -> None:
        """Build a fresh Space (no warm-start impulses carried over) with the robot at rest at ``pose``."""
        space = new_space()
        chassis = pymunk.Body(self.plant.mass_kg, self.plant.inertia_kgm2)
        ground = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        place_robot(chassis, ground, pose, self._axle_local)
        groove = wheel_constraint(ground, chassis, self.plant, self._axle_local)
        space.add(chassis, ground, groove)
        self.space, self.chassis, self.ground, self.groove = space, chassis, ground, groove
        self.wheel_speeds = (float(wheel_speeds[0]), float(wheel_speeds[1]))
        self.wheel_angles = (0.0, 0.0)
        self.traction_n = (0.0, 0.0)
        self.lateral_slip_m_per_s = 0.0
        self._bind()
        self._read_state()

    def _bind(self) -> None:
        """What every step needs, looked up once per episode: Chipmunk's pointers and the substep's constants."""
        self._chassis_pointer = chipmunk.body_pointer(self.chassis)
        self._ground_pointer = chipmunk.body_pointer(self.ground)
        assert self.space is not None  # built by reset
        self._space_pointer = chipmunk.space_pointer(self.space)
        self._constants = SubstepConstants.of(self.model)

    def step(self, voltage_right: float, voltage_left: float) -> None:
        """Advance one control period with the voltages held (zero-order hold, as a PWM bridge does)."""
        chassis, ground, space = self._chassis_pointer, self._ground_pointer, self._space_pointer
        constants = self._constants
        h = constants.dt_s
        ax, ay = self._axle_local
        kernel = self._kernel_off_ground if self.wheels_off_ground else self._kernel
        speed_right, speed_left = self.wheel_speeds
        angle_right, angle_left = self.wheel_angles
        theta, c, s, px, py, vx, vy, omega = self._state  # as pymunk left the chassis
        for _ in range(self._n_substeps):
            speed_right, speed_left, force_right, force_left, vx, vy, omega, groove_heading = substep_motion(
                kernel, speed_right, speed_left, voltage_right, voltage_left, theta, c, s, vx, vy, omega, constants
            )
            # the encoders' shaft angles advance with the new speeds, as the body does with its new velocity: a
            # wheel that does not slip rolls exactly the distance its contact point travels
            angle_right += h * speed_right
            angle_left += h * speed_left
            _set_velocity(chassis, (vx, vy))
            _set_angular_velocity(chassis, omega)
            _set_position(ground, axle_position(px, py, c, s, ax, ay))
            _set_angle(ground, groove_heading)
            _space_step(space, h)
            theta, c, s, px, py, vx, vy, omega = self._read_state()
        self.lateral_slip_m_per_s = lateral_slip(c, s, groove_heading, vx, vy, omega, ax, ay)
        self.wheel_speeds = (speed_right, speed_left)
        self.wheel_angles = (angle_right, angle_left)
        self.traction_n = (force_right, force_left)

    def _read_state(self) -> tuple[float, ...]:
        """Read the chassis from pymunk: (theta, cos theta, sin theta, x, y, vx, vy, w) of its centre of mass; kept
        for the next substep (nothing else moves the chassis between two) and for ``pose``."""
        chassis = self._chassis_pointer
        theta = _get_angle(chassis)
        c, s = _cos(theta), _sin(theta)
        position, velocity = _get_position(chassis), _get_velocity(chassis)
        px, py = position.x, position.y
        self._state = state = (theta, c, s, px, py, velocity.x, velocity.y, _get_angular_velocity(chassis))
        self._pose = (*axle_position(px, py, c, s, *self._axle_local), theta)
        self.pose_cos, self.pose_sin = c, s
        return state

    # Read-outs ---------------------------------------------------------------------------------------------
    def pose(self) -> tuple[float, float, float]:
        """(x, y, theta) of the axle midpoint, the point whose kinematics is (7). ``pose_cos`` and ``pose_sin`` hold
        the cosine and sine of theta."""
        return self._pose

    def chassis_angle(self) -> float:
        """The chassis' heading (rad), unwrapped since reset."""
        return self._state[0]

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
        self._read_state()


class BatchRobotPhysics:
    """N robots in one pymunk Space, read and written with ``pymunk.batch``; the arithmetic in NumPy.

    Each robot is exactly a ``RobotPhysics``: the same bodies and groove joint, the same ``traction_kernel``
    (on arrays), the same substeps. Robots do not touch each other (no shapes), so the solver treats their
    constraints independently. ``pymunk.batch.set_space_bodies`` writes the same fields of every body: the
    chassis' position and angle are written back exactly as read in the same substep (unchanged, bit for bit),
    along with their forces, while the ground bodies are re-placed under the axles.

    Arrays: ``wheel_speeds`` and ``wheel_angles`` (N, 2), ``lateral_slip_m_per_s`` (N,).
    """

    _READ = (
        pymunk.batch.BodyFields.ANGLE
        | pymunk.batch.BodyFields.POSITION
        | pymunk.batch.BodyFields.VELOCITY
        | (pymunk.batch.BodyFields.ANGULAR_VELOCITY)
    )
    _WRITE = _READ  # the chassis' new velocities; everything else as read (the ground re-placed, at rest)

    def __init__(self, params: RobotParams, num_robots: int) -> None:
        n = int(num_robots)
        self.params, self.n = params, n
        self._n_substeps = params.n_substeps
        self.model = TractionModel.zeros(params.physics_dt_s, n)  # (N,) arrays, one row per robot
        self._kernel = traction_kernel(self.model, ArrayOps)  # binds the arrays: updated in place per robot
        self._constants = SubstepConstants.of(self.model)
        self.axle_local = np.zeros((n, 2))
        self.space = new_space()
        nominal = Plant.build(params)
        self.chassis, self.ground, self.grooves = [], [], []
        for _ in range(n):
            chassis = pymunk.Body(nominal.mass_kg, nominal.inertia_kgm2)
            ground = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
            groove = wheel_constraint(ground, chassis, nominal, (0.0, 0.0))
            self.space.add(chassis, ground, groove)
            self.chassis.append(chassis)
            self.ground.append(ground)
            self.grooves.append(groove)
        # rows of each body in pymunk.batch's native order, found by id rather than assumed
        ids = pymunk.batch.Buffer()
        pymunk.batch.get_space_bodies(self.space, pymunk.batch.BodyFields.BODY_ID, ids)
        row_of = {body_id: row for row, body_id in enumerate(memoryview(ids.int_buf()).cast("P"))}
        chassis_rows = np.array([row_of[b.id] for b in self.chassis])
        ground_rows = np.array([row_of[b.id] for b in self.ground])
        # pymunk lists dynamic and kinematic bodies in insertion order: chassis 0, ground 0, chassis 1, ... Use
        # strided slices (much faster than index arrays) when that holds, index arrays otherwise.
        interleaved = np.array_equal(chassis_rows, np.arange(0, 2 * n, 2)) and np.array_equal(
            ground_rows, np.arange(1, 2 * n, 2)
        )
        self._chassis_rows = slice(0, 2 * n, 2) if interleaved else chassis_rows
        self._ground_rows = slice(1, 2 * n, 2) if interleaved else ground_rows
        self._read_buffer = pymunk.batch.Buffer()
        self._write = np.zeros((2 * n, 6))  # [angle, px, py, vx, vy, w] per body (the ground bodies stay at rest)
        self._write_buffer = pymunk.batch.Buffer()
        self._write_buffer.set_float_buf(self._write)
        self.wheel_speeds = np.zeros((n, 2))
        self.wheel_angles = np.zeros((n, 2))
        self.lateral_slip_m_per_s = np.zeros(n)
        self.plants: list[Plant] = [nominal] * n
        self._initialised = np.zeros(n, dtype=bool)
        self._state: np.ndarray | None = None
        self._pose: np.ndarray | None = None
        self.pose_cos: np.ndarray = np.zeros(0)
        self.pose_sin: np.ndarray = np.zeros(0)

    def __getstate__(self) -> dict:
        raise TypeError(
            "the native vector env cannot be copied or pickled (its robots share one pymunk Space, and Chipmunk's "
            "warm-start impulses are not exposed): make it in each process with gym.make_vec instead"
        )

    def set_robot(self, index: int, plant: Plant, pose) -> None:
        """Reset robot ``index`` at rest at ``pose`` with the given plant, as ``RobotPhysics.reset`` does."""
        if plant != self.plants[index] or not self._initialised[index]:
            self.model.write_row(index, TractionModel.from_plant(plant))
            self._initialised[index] = True
        axle_local = (-plant.com_m[0], -plant.com_m[1])
        self.axle_local[index] = axle_local
        chassis, ground = self.chassis[index], self.ground[index]
        pointer = chipmunk.body_pointer(chassis)
        chipmunk.set_body_mass(pointer, plant.mass_kg)  # what Body.mass / Body.moment set (both > 0: Plant)
        chipmunk.set_body_moment(pointer, plant.inertia_kgm2)
        place_robot(chassis, ground, pose, axle_local)
        # a new joint: no warm-start impulse carried over from the last episode
        self.space.remove(self.grooves[index])
        self.grooves[index] = wheel_constraint(ground, chassis, plant, axle_local)
        self.space.add(self.grooves[index])
        self.wheel_speeds[index] = 0.0
        self.wheel_angles[index] = 0.0
        self.lateral_slip_m_per_s[index] = 0.0
        self.plants[index] = plant
        theta, position = chipmunk.body_angle(pointer), chipmunk.body_position(pointer)
        if self._state is not None:  # keep the cached read valid: this robot now stands still at its new pose
            self._state[index] = (theta, position.x, position.y, 0.0, 0.0, 0.0)
        if self._pose is not None:  # copy on write: arrays handed out earlier never change
            self._pose, self.pose_cos, self.pose_sin = self._pose.copy(), self.pose_cos.copy(), self.pose_sin.copy()
            c, s = math.cos(theta), math.sin(theta)
            self._pose[index] = (*axle_position(position.x, position.y, c, s, *axle_local), theta)
            self.pose_cos[index], self.pose_sin[index] = c, s

    def _read(self) -> np.ndarray:
        """(N, 6) chassis states [angle, px, py, vx, vy, w], read from the Space (cached until it changes), and
        with them the poses and their headings' cosine and sine."""
        if self._state is None:
            self._read_buffer.clear()
            pymunk.batch.get_space_bodies(self.space, self._READ, self._read_buffer)
            rows = np.frombuffer(self._read_buffer.float_buf(), dtype=np.float64).reshape(-1, 6)
            self._state = rows[self._chassis_rows].copy()  # the buffer is reused by the next read
            self._set_pose(self._state)
        return self._state

    def step(self, voltage_right: np.ndarray, voltage_left: np.ndarray) -> None:
        """Advance every robot one control period with its voltages held."""
        constants = self._constants
        h = constants.dt_s
        ax, ay = self.axle_local[:, 0], self.axle_local[:, 1]
        speed_right, speed_left = self.wheel_speeds[:, 0].copy(), self.wheel_speeds[:, 1].copy()
        angle_right, angle_left = self.wheel_angles[:, 0].copy(), self.wheel_angles[:, 1].copy()
        write, chassis_rows, ground_rows = self._write, self._chassis_rows, self._ground_rows
        centred = not self.axle_local.any()
        space = chipmunk.space_pointer(self.space)
        for _ in range(self._n_substeps):
            state = self._read()  # [angle, px, py, vx, vy, w]
            theta, px, py = state[:, 0], state[:, 1], state[:, 2]
            c, s = self.pose_cos, self.pose_sin
            speed_right, speed_left, force_right, force_left, vx, vy, omega, groove_heading = substep_motion(
                self._kernel, speed_right, speed_left, voltage_right, voltage_left, theta, c, s, state[:, 3],
                state[:, 4], state[:, 5], constants,
            )  # fmt: skip
            angle_right += h * speed_right
            angle_left += h * speed_left
            write[chassis_rows, 0:3] = state[:, 0:3]  # unchanged, as read
            write[chassis_rows, 3] = vx
            write[chassis_rows, 4] = vy
            write[chassis_rows, 5] = omega
            write[ground_rows, 0] = groove_heading
            if centred:  # every axle at its centre of mass: px + c 0 - s 0 is px, bit for bit
                write[ground_rows, 1:3] = state[:, 1:3]
            else:
                write[ground_rows, 1], write[ground_rows, 2] = axle_position(px, py, c, s, ax, ay)
            pymunk.batch.set_space_bodies(self.space, self._WRITE, self._write_buffer)
            _space_step(space, h)
            self._state = None
        state = self._read()
        c, s = self.pose_cos, self.pose_sin
        self.lateral_slip_m_per_s = lateral_slip(
            c, s, groove_heading, state[:, 3], state[:, 4], state[:, 5], ax, ay, ArrayOps
        )
        self.wheel_speeds = stack_columns(speed_right, speed_left)
        self.wheel_angles = stack_columns(angle_right, angle_left)

    def _set_pose(self, state: np.ndarray) -> None:
        """The axle midpoints' poses from chassis states (N, 6), with the cosine and sine of their headings."""
        theta = state[:, 0]
        c, s = np.cos(theta), np.sin(theta)
        self._pose = stack_columns(*axle_position(state[:, 1], state[:, 2], c, s, *self.axle_local.T), theta)
        self.pose_cos, self.pose_sin = c, s

    def pose(self) -> np.ndarray:
        """(N, 3): the axle midpoints' poses (a fresh array). ``pose_cos`` and ``pose_sin`` (N,) hold the cosine
        and sine of their headings."""
        self._read()
        assert self._pose is not None  # _read fills it
        return self._pose.copy()

    def apply_impulse(self, index: int, impulse_n_s: tuple[float, float]) -> None:
        """An external push on robot ``index``'s centre of mass (world frame, N s)."""
        chassis = self.chassis[index]
        chassis.apply_impulse_at_world_point(impulse_n_s, chassis.local_to_world((0.0, 0.0)))
        self._state = None
