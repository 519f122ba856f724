"""The C-level adapter against pymunk's public API on the same bodies."""

from __future__ import annotations

import pymunk
import pytest

from wmr_gym.physics import _chipmunk as chipmunk


@pytest.fixture
def body():
    space = pymunk.Space()
    body = pymunk.Body(0.5, 1e-3)
    space.add(body)
    return space, body


def test_writes_are_what_the_public_setters_leave(body):
    space, b = body
    twin_space = pymunk.Space()
    twin = pymunk.Body(0.5, 1e-3)
    twin_space.add(twin)
    pointer = chipmunk.body_pointer(b)
    chipmunk.set_body_angle(pointer, 0.7)
    chipmunk.set_body_position(pointer, (0.25, -0.5))
    chipmunk.set_body_velocity(pointer, (0.1, 0.2))
    chipmunk.set_body_angular_velocity(pointer, -1.5)
    chipmunk.set_body_mass(pointer, 0.8)
    chipmunk.set_body_moment(pointer, 2e-3)
    twin.angle, twin.position, twin.velocity, twin.angular_velocity = 0.7, (0.25, -0.5), (0.1, 0.2), -1.5
    twin.mass, twin.moment = 0.8, 2e-3
    for name in ("angle", "position", "velocity", "angular_velocity", "mass", "moment", "rotation_vector"):
        assert getattr(b, name) == getattr(twin, name), name
    assert b.local_to_world((0.1, 0.05)) == twin.local_to_world((0.1, 0.05))  # the transform was updated too
    # and the same step from the same state
    chipmunk.space_step(chipmunk.space_pointer(space), 0.01)
    twin_space.step(0.01)
    assert (b.position, b.angle, b.velocity) == (twin.position, twin.angle, twin.velocity)


def test_reads_are_what_the_public_getters_give(body):
    _, b = body
    b.angle, b.position, b.velocity, b.angular_velocity = -2.0, (1.5, 2.5), (-0.3, 0.4), 0.9
    pointer = chipmunk.body_pointer(b)
    assert chipmunk.body_angle(pointer) == b.angle
    position, velocity = chipmunk.body_position(pointer), chipmunk.body_velocity(pointer)
    assert (position.x, position.y) == tuple(b.position)
    assert (velocity.x, velocity.y) == tuple(b.velocity)
    assert chipmunk.body_angular_velocity(pointer) == b.angular_velocity


def test_place_at_rest_clears_motion_and_forces(body):
    _, b = body
    b.velocity, b.angular_velocity, b.force, b.torque = (1.0, 1.0), 2.0, (3.0, 4.0), 5.0
    chipmunk.place_at_rest(chipmunk.body_pointer(b), 1.25, (0.5, 0.75))
    assert (b.angle, tuple(b.position)) == (1.25, (0.5, 0.75))
    assert (tuple(b.velocity), b.angular_velocity, tuple(b.force), b.torque) == ((0.0, 0.0), 0.0, (0.0, 0.0), 0.0)
