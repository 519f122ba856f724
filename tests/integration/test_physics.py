import math

import gymnasium as gym
import numpy as np
import pytest

from tests.conftest import paper_run
from wmr_gym.controllers import KanayamaController, SlidingModeController
from wmr_gym.model.kinematics import integrate_unicycle, wheels_to_body


def drive(env, action, steps):
    infos = []
    for _ in range(steps):
        _, _, terminated, truncated, info = env.step(np.asarray(action, dtype=np.float32))
        infos.append(info)
    return infos


def test_right_wheel_faster_turns_left_as_8_says():
    env = gym.make("WMRTrack-v0")
    env.reset(seed=0, options={"start": "paper"})
    infos = drive(env, [0.5, 0.2], 100)
    right, left = infos[-1]["wheel_speeds"]
    assert right > left > 0
    assert infos[-1]["pose"][2] > 0.2  # theta grew: counter-clockwise
    start = infos[0]["pose"]
    heading = np.array([math.cos(start[2]), math.sin(start[2])])
    assert np.dot(infos[-1]["pose"][:2] - start[:2], heading) > 0  # moved forward (x in the robot's frame)


def test_with_the_sides_swapped_every_controller_fails(monkeypatch):
    """The convention matters: mirror the wheels (right wheel at +R/2) and no controller can track."""
    import wmr_gym.physics.robot as physics

    original = physics.TractionModel.from_plant

    def swapped(plant):
        model = original(plant)
        return physics.dataclasses.replace(model, arm_right_m=model.arm_left_m, arm_left_m=model.arm_right_m)

    monkeypatch.setattr(physics.TractionModel, "from_plant", staticmethod(swapped))
    for controller in (SlidingModeController, KanayamaController):
        record = paper_run(controller)
        assert record.terminated or record.position_error[-500:].min() > 0.05  # never within 5 cm in the last 5 s
        # while the physics stays sound: the wheels roll without sliding sideways (the failure is the steering's)
        assert np.abs(record.lateral_slip).max() < 2e-3 and np.all(np.isfinite(record.pose))


def test_lateral_slip_on_the_paper_circle_is_below_2_mm_per_s(smc_paper_record):
    assert np.abs(smc_paper_record.lateral_slip).max() < 2e-3


def test_a_sharp_turn_on_a_slippery_floor_skids():
    env = gym.make("WMRTrack-v0", friction=0.05)
    env.reset(seed=0, options={"start": "paper"})
    drive(env, [1.0, 0.0], 150)  # up to speed; traction limited, but straight
    infos = drive(env, [1.0, 1.0], 100)  # full turn rate at speed needs m v w >> mu m g
    assert max(abs(i["lateral_slip"]) for i in infos) > 0.05
    # the same manoeuvre at normal friction does not skid
    env = gym.make("WMRTrack-v0")
    env.reset(seed=0, options={"start": "paper"})
    drive(env, [1.0, 0.0], 150)
    infos = drive(env, [1.0, 1.0], 100)
    assert max(abs(i["lateral_slip"]) for i in infos) < 2e-3


def dead_reckoning_gap(env, actions):
    """Max distance between the pymunk pose and (7)-(8) integrated from the measured wheel speeds."""
    p = env.unwrapped.params
    _, info = env.reset(seed=0, options={"start": "paper"})
    pose = info["pose"]
    speeds = info["wheel_speeds"]
    gap = 0.0
    for action in actions:
        _, _, _, _, info = env.step(np.asarray(action, dtype=np.float32))
        mean_speeds = (speeds + info["wheel_speeds"]) / 2
        pose = integrate_unicycle(
            pose, wheels_to_body(mean_speeds, p.wheel_radius_m, p.wheel_separation_m), p.control_dt_s
        )
        speeds = info["wheel_speeds"]
        gap = max(gap, float(np.hypot(*(pose[:2] - info["pose"][:2]))))
    return gap, pose, info


def test_pymunk_follows_the_kinematic_model_in_steady_driving():
    env = gym.make("WMRTrack-v0")
    env.reset(seed=0)
    drive(env, [0.6, 0.2], 300)  # settle the wheel speeds first
    p = env.unwrapped.params
    info = drive(env, [0.6, 0.2], 1)[0]
    pose, speeds, gap = info["pose"], info["wheel_speeds"], 0.0
    for info in drive(env, [0.6, 0.2], 1000):  # 10 s
        body = wheels_to_body((speeds + info["wheel_speeds"]) / 2, p.wheel_radius_m, p.wheel_separation_m)
        pose = integrate_unicycle(pose, body, p.control_dt_s)
        speeds = info["wheel_speeds"]
        gap = max(gap, float(np.hypot(*(pose[:2] - info["pose"][:2]))))
    assert gap < 5e-3


def test_dead_reckoning_drift_under_hard_acceleration_is_bounded():
    """Full-scale steps from rest (documented in docs/model.md): wheel speeds sampled at 100 Hz miss the
    fast part of the transient, and the drift stays at millimetres."""
    env = gym.make("WMRTrack-v0")
    actions = [[1.0, 0.0]] * 100 + [[-1.0, 0.5]] * 100 + [[1.0, -1.0]] * 100
    gap, _, _ = dead_reckoning_gap(env, actions)
    assert gap < 0.02


def max_gap(record, reference) -> float:
    return float(np.hypot(*(record.pose[:, :2] - reference.pose[:, :2]).T).max())


def test_default_physics_rate_is_within_5_mm_of_2_khz(monkeypatch):
    import wmr_gym.physics.robot as physics

    fine = paper_run(physics_dt_s=0.0005)
    gap = max_gap(paper_run(), fine)
    assert gap < 5e-3
    # first order in the substep: half the substep, about half the gap
    assert 0.35 * gap < max_gap(paper_run(physics_dt_s=0.005), fine) < 0.65 * gap
    # the groove along the chord of the next move, not the tangent at the start, is what buys the margin
    monkeypatch.setattr(physics, "GROOVE_LEAD", 0.0)
    assert max_gap(paper_run(), fine) > 2.0 * gap


def test_traction_moves_the_robot_in_the_same_substep():
    """Chipmunk moves bodies before it integrates forces; the traction is an impulse so that it does not lag.
    From rest, one substep under voltage moves the robot by h times its new velocity (semi-implicit Euler)."""
    from wmr_gym.model.params import RobotParams
    from wmr_gym.physics import RobotPhysics

    physics = RobotPhysics(RobotParams())
    physics.reset((0.0, 0.0, 0.0))
    physics.step(4.0, 4.0)
    forward, sideways, _ = physics.body_velocity()
    x, y, theta = physics.pose()
    assert forward > 0.01
    assert x == pytest.approx(0.01 * forward, rel=1e-9)
    assert (y, theta, sideways) == (0.0, 0.0, 0.0)
    # and the wheel rolled exactly that far: rim travel r * angle = distance
    assert physics.wheel_angles[0] * 0.0315 == pytest.approx(x, rel=1e-9)
