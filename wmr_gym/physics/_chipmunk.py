"""The one module that reaches below pymunk's public API: Chipmunk's C functions through pymunk's cffi binding.

The physics calls these in its inner loop, where pymunk's Python properties (``body.velocity = ...``) cost a few
times the C call they wrap. Each name here is the very C function pymunk's own property calls (pymunk 7,
``pymunk/body.py`` and ``pymunk/space.py``), so a body written through this module is in the state the public
setter would leave it in; ``tests/unit/physics/test_chipmunk.py`` checks every function against the public API on
the same bodies. Functions take the C pointer of a body or space (``body_pointer``, ``space_pointer``); vectors are
(x, y) tuples and come back as cffi ``cpVect`` structs with ``.x`` and ``.y``.
"""

from __future__ import annotations

from typing import Any

import pymunk
from pymunk._chipmunk import lib as _lib

# Reading a body
body_angle = _lib.cpBodyGetAngle
body_position = _lib.cpBodyGetPosition
body_velocity = _lib.cpBodyGetVelocity
body_angular_velocity = _lib.cpBodyGetAngularVelocity
# Writing a body
set_body_angle = _lib.cpBodySetAngle
set_body_position = _lib.cpBodySetPosition
set_body_velocity = _lib.cpBodySetVelocity
set_body_angular_velocity = _lib.cpBodySetAngularVelocity
set_body_force = _lib.cpBodySetForce
set_body_torque = _lib.cpBodySetTorque
set_body_mass = _lib.cpBodySetMass
set_body_moment = _lib.cpBodySetMoment
# Stepping a space
space_step = _lib.cpSpaceStep


def body_pointer(body: pymunk.Body) -> Any:
    """The ``cpBody*`` behind a pymunk Body."""
    return body._body


def space_pointer(space: pymunk.Space) -> Any:
    """The ``cpSpace*`` behind a pymunk Space."""
    return space._space


def place_at_rest(body: Any, angle_rad: float, position: tuple[float, float]) -> None:
    """Put a body (its pointer) at a pose with no velocity, force or torque."""
    set_body_angle(body, angle_rad)
    set_body_position(body, position)
    set_body_velocity(body, (0.0, 0.0))
    set_body_angular_velocity(body, 0.0)
    set_body_force(body, (0.0, 0.0))
    set_body_torque(body, 0.0)


__all__ = [
    "body_angle",
    "body_angular_velocity",
    "body_pointer",
    "body_position",
    "body_velocity",
    "place_at_rest",
    "set_body_angle",
    "set_body_angular_velocity",
    "set_body_force",
    "set_body_mass",
    "set_body_moment",
    "set_body_position",
    "set_body_torque",
    "set_body_velocity",
    "space_pointer",
    "space_step",
]
