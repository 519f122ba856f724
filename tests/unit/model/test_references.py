import math

import gymnasium as gym
import numpy as np
import pytest

from wmr_gym.model.params import RobotParams
from wmr_gym.model.references import REFERENCES, ConstantVelocityReference, PathReference, make_reference, sinusoid_path


def wrapped(x):
    return (x + np.pi) % (2 * np.pi) - np.pi


@pytest.mark.parametrize("name", sorted(REFERENCES))
def test_each_reference_satisfies_9_by_finite_differences(name):
    reference = make_reference(name)
    reference.reset(np.random.default_rng(3))
    t = np.linspace(0.05, 19.9, 80)
    h = 1e-6
    a, b = reference.tabulate(t), reference.tabulate(t + h)
    rates = (b[:, :3] - a[:, :3]) / h
    rates[:, 2] = wrapped(b[:, 2] - a[:, 2]) / h
    expected = np.stack([a[:, 3] * np.cos(a[:, 2]), a[:, 3] * np.sin(a[:, 2]), a[:, 4]], axis=-1)  # (9)
    assert rates == pytest.approx(expected, abs=1e-5)
    # reverse versions drive backwards, forward ones forwards
    assert np.all(np.sign(a[:, 3]) == (-1 if name.endswith("_reverse") else 1))
    # sample and tabulate agree
    assert reference.sample(3.21) == pytest.approx(tuple(reference.tabulate(np.array([3.21]))[0]))
    reference.check_feasible(RobotParams())


def test_the_paper_circle():
    ref = make_reference("circle")
    x, y, theta, v, w = ref.sample(0.0)
    assert (x, y, theta, v, w) == pytest.approx((0.0, 0.0, math.pi / 4, 0.25, 0.5))
    # a full lap (4 pi s) returns to the start; the centre is 0.5 m to the left of the start heading
    assert ref.sample(4 * math.pi)[:2] == pytest.approx((0.0, 0.0), abs=1e-12)
    centre = np.array([-math.sin(math.pi / 4), math.cos(math.pi / 4)]) * 0.5
    for t in np.linspace(0, 10, 7):
        assert np.hypot(*(np.array(ref.sample(t)[:2]) - centre)) == pytest.approx(0.5)


def test_random_references_are_reproducible_from_the_seed_and_differ_between_seeds():
    ref = make_reference("random")
    t = np.arange(0, 20, 0.01)
    ref.reset(np.random.default_rng(5))
    a = ref.tabulate(t)
    ref.reset(np.random.default_rng(5))
    b = ref.tabulate(t)
    ref.reset(np.random.default_rng(6))
    c = ref.tabulate(t)
    assert np.array_equal(a, b) and not np.allclose(a, c)
    assert np.abs(a[:, 3]).min() >= 0.1 - 1e-12  # bounded away from zero
    # in the env, the reference comes from the env's np_random at reset
    env = gym.make("WMRTrackRandom-v0")
    first = env.reset(seed=11)[1]["reference_pose"]
    assert np.array_equal(env.reset(seed=11)[1]["reference_pose"], first)
    assert not np.array_equal(env.reset(seed=12)[1]["reference_pose"], first)


def test_infeasible_references_are_refused_naming_the_limit():
    params = RobotParams()
    with pytest.raises(ValueError, match="max_linear_speed_m_per_s"):
        ConstantVelocityReference(0.5, 0.0).check_feasible(params)
    with pytest.raises(ValueError, match="max_angular_speed_rad_per_s"):
        ConstantVelocityReference(0.05, 10.0).check_feasible(params)
    with pytest.raises(ValueError, match="wheel_setpoint_limit_rad_per_s"):
        ConstantVelocityReference(0.35, 2.0).check_feasible(params)
    with pytest.raises(ValueError, match="max_linear_speed_m_per_s"):
        gym.make("WMRTrack-v0", reference=PathReference(sinusoid_path(speed_m_per_s=0.5)))
    with pytest.raises(ValueError, match="v_r_m_per_s"):
        ConstantVelocityReference(0.0, 0.5)
    # a weaker motor makes the paper's own circle infeasible
    with pytest.raises(ValueError, match="limit"):
        gym.make("WMRTrack-v0", supply_voltage_v=4.0)


def test_random_reference_grows_in_bounded_memory_with_the_same_values():
    from wmr_gym.model.references import RandomReference

    grown, fresh = RandomReference(), RandomReference()
    for ref in (grown, fresh):
        ref.reset(np.random.default_rng(5))
    late = np.array([299.99])
    for t in np.arange(0.0, 300.0, 0.5):  # an endless episode, sampled as it goes
        grown.tabulate(np.array([t]))
    assert len(grown._grid_xy) <= RandomReference.GRID_WINDOW  # 2 minutes of grid at most, not 5
    np.testing.assert_array_equal(grown.tabulate(late), fresh.tabulate(late))  # bit for bit the one-go values
    np.testing.assert_array_equal(grown.tabulate(np.array([1.0])), fresh.tabulate(np.array([1.0])))  # behind


def test_random_reference_feasibility_is_checked_on_its_worst_case():
    from wmr_gym.model.params import RobotParams
    from wmr_gym.model.references import RandomReference

    RandomReference().check_feasible(RobotParams())  # the default fits
    with pytest.raises(ValueError, match="w_max_rad_per_s"):
        RandomReference(0.30, 0.08, 3.2).check_feasible(RobotParams())  # drew 13.3 rad/s against 12.3 at times
    with pytest.raises(ValueError, match="motors cannot follow"):
        gym.make("WMRTrackRandom-v0", supply_voltage_v=6.0)


def test_random_circles_cover_the_speed_range_within_the_wheel_bound():
    from wmr_gym.model.references import RandomCircleReference

    reference = RandomCircleReference()
    rng = np.random.default_rng(7)
    draws = []
    for _ in range(2000):
        reference.reset(rng)
        draws.append(reference.velocities)
    v, w = np.array(draws).T
    assert v.min() >= 0.08 and v.max() <= 0.36 and v.min() < 0.09 and v.max() > 0.35  # the whole range, no more
    assert np.abs(w).max() <= 1.8 and np.abs(w).max() > 1.7
    # the rim speed of the faster wheel, (8) inverted: |v| + |w| R / 2 with R = 0.09 m, never past the bound
    assert np.max(v + np.abs(w) * 0.045) <= 0.368 + 1e-12
    # each draw is a constant-velocity reference: a circle of radius v / w about its centre
    reference.reset(np.random.default_rng(1))
    rows = reference.tabulate(np.linspace(0.0, 20.0, 50))
    v_r, w_r = reference.velocities
    centre = rows[0, :2] + v_r / w_r * np.array([-np.sin(rows[0, 2]), np.cos(rows[0, 2])])
    assert np.linalg.norm(rows[:, :2] - centre, axis=1) == pytest.approx(abs(v_r / w_r), abs=1e-9)
    with pytest.raises(ValueError, match="v_max_m_per_s"):
        RandomCircleReference(v_min_m_per_s=0.3, v_max_m_per_s=0.2)


def test_the_mixed_reference_draws_each_kind_from_the_env_seed():
    def kinds(seed):
        env = gym.make("WMRTrackRandom-v0", reference="random_mixed")
        out = []
        for episode in range(40):
            env.reset(seed=seed if episode == 0 else None)
            out.append(type(env.unwrapped.reference.active).__name__)
        return out

    first = kinds(5)
    assert first == kinds(5)  # reproducible from the seed
    assert 10 < first.count("RandomCircleReference") < 30 and set(first) == {"RandomCircleReference",
                                                                                "RandomReference"}
    from wmr_gym.model.references import MixedReference, paper_circle, random_reference

    with pytest.raises(ValueError, match="weights must sum to 1"):
        MixedReference([paper_circle(), random_reference()], [0.5, 0.6])
    both = MixedReference([paper_circle(), random_reference(reverse=True)], [0.5, 0.5])  # a mixture of directions
    rng = np.random.default_rng(0)
    for _ in range(20):
        both.reset(rng)
        assert both.reverse == both.active.reverse == (both.tabulate(np.zeros(1))[0, 3] < 0)
    with pytest.raises(TypeError, match=r"references\[0\] must be a Reference"):
        MixedReference(["circle"], [1.0])
    with pytest.raises(TypeError, match="weights must be a list"):
        MixedReference([paper_circle()], "1")
