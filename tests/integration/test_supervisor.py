"""The safety supervisor (wmr_gym.rl.supervisor): its monitor's hysteresis by hand, a runaway policy kept from losing
the robot, bit-exact actions where it never trips, per-robot state in the vector env, and the C firmware step."""

from __future__ import annotations

import ctypes
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import wmr_gym  # noqa: F401
from wmr_gym.experiments.rollouts import evaluate, run_episode, run_vector_episodes
from wmr_gym.export.native import FLOATS, compile_library
from wmr_gym.rl.policies import load_policy
from wmr_gym.rl.supervisor import Monitor, Supervised

from .test_export import needs_compiler

AGENT = "residual_ppo_tuned_frames"


class Constant:
    """Drives one normalised command forever (a learned policy gone wrong)."""

    def __init__(self, action=(-1.0, 0.3)) -> None:
        self.action = np.asarray(action, dtype=np.float32)
        self.name, self.env_kwargs = "constant", {}

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        shape = np.shape(observation)[:-1] + (2,)
        return np.broadcast_to(self.action, shape).copy(), state


def test_the_monitor_trips_holds_and_hands_back_with_hysteresis():
    monitor = Monitor(trip_position_m=0.5, watch_position_m=0.3, trip_growth_m=0.1, growth_window_steps=2,
                      release_position_m=0.1, min_fallback_steps=2)  # fmt: skip
    supervisor = Supervised("smc", monitor=monitor)
    supervisor._reset(1)
    errors = [0.2, 0.6, 0.05, 0.05, 0.05, 0.05, 0.2, 0.35, 0.5]
    # 0.6 > 0.5 trips; under the fallback for 0, then 1 period (not yet 2) below 0.1; the third period below 0.1
    # hands back; 0.2 is in bounds; 0.35 is 0.3 more than two periods back (0.05), past 0.3: trips on growth
    expected = [False, True, True, True, False, False, False, True, True]
    active = [bool(supervisor.monitor_step(np.array([e]))[0]) for e in errors]
    assert active == expected
    assert supervisor.interventions.tolist() == [2]
    assert supervisor.fallback_steps.tolist() == [5]


def test_a_runaway_policy_loses_the_robot_and_the_supervisor_keeps_it():
    env = gym.make("WMRTrack-v0")
    alone = run_episode(env, Constant(), seed=0, options={"start": "paper"})
    assert alone.terminated and alone.position_error[-1] > 1.0
    supervised = Supervised(Constant())
    record = run_episode(env, supervised, seed=0, options={"start": "paper"})
    assert not record.terminated and len(record) == 2001
    active = record.extra["fallback_active"]
    takeovers = int(np.sum(active[1:] & ~active[:-1]))
    assert takeovers >= 2  # handed back, ran away again, taken over again
    assert record.position_error.max() < 0.9


def test_where_the_monitor_never_trips_the_actions_are_the_policys_bit_for_bit():
    policy = load_policy(AGENT)
    env = gym.make("WMRTrack-v0", **policy.env_kwargs)
    alone = run_episode(env, policy, seed=0, options={"start": "paper"})
    supervised = Supervised(load_policy(AGENT))
    record = run_episode(env, supervised, seed=0, options={"start": "paper"})
    assert not record.extra["fallback_active"].any()
    assert np.array_equal(record.pose, alone.pose) and np.array_equal(record.voltages, alone.voltages)


def test_each_robot_of_the_vector_env_has_its_own_monitor():
    """Robots 0-2 track with the SMC (never tripping), robots 3-5 run away: the first three are the unsupervised
    SMC's episodes bit for bit, the others are taken over and kept."""

    class Mixed(Constant):
        def __init__(self):
            super().__init__()
            self.smc = load_policy("smc")

        def bind(self, env):
            self.smc.bind(env)
            return self

        def predict(self, observation, state=None, episode_start=None, deterministic=True):
            action = self.smc.predict(observation)[0]
            action[3:] = self.action
            return action, state

    plain = run_vector_episodes("WMRTrack-v0", load_policy("smc"), 0, 6, start="random", max_steps=600)
    records = run_vector_episodes("WMRTrack-v0", Supervised(Mixed()), 0, 6, start="random", max_steps=600)
    for i in range(3):
        assert not records[i].extra["fallback_active"].any()
        assert np.array_equal(records[i].pose, plain[i].pose)
    for i in range(3, 6):
        assert records[i].extra["fallback_active"].any() and not records[i].terminated


def test_episode_start_resets_a_robots_monitor():
    supervisor = Supervised(Constant(), monitor=Monitor(min_fallback_steps=10_000))
    far = np.array([[0.8, 0.0, 0.0, 0.2, 0.0], [0.1, 0.0, 0.0, 0.2, 0.0]])
    supervisor.predict(far)
    assert supervisor.active.tolist() == [True, False]
    supervisor.predict(far[[1, 1]], episode_start=np.array([True, False]))
    assert supervisor.active.tolist() == [False, False] and supervisor.interventions.tolist() == [0, 0]


def test_evaluate_reports_takeovers_and_time_under_the_fallback():
    (result,) = evaluate(Supervised(Constant()), "WMRTrack-v0", seeds=[0], start="paper", max_steps=800)
    assert not result["terminated"]
    assert result["interventions"] >= 1 and 0 < result["time_under_fallback_s"] <= 8.0


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [({"trip_position_m": -1.0}, "trip_position_m"), ({"watch_position_m": 2.0}, "watch_position_m"),
     ({"growth_window_steps": 0}, "growth_window_steps"), ({"release_position_m": 0.7}, "release_position_m"),
     ({"min_fallback_steps": 1.5}, "min_fallback_steps"),
     ({"trip_position_m": 0.01}, "watch_position_m .*at most trip_position_m; its default is 0.4 m")],
)  # fmt: skip
def test_a_bad_monitor_is_refused_naming_its_field(kwargs, message):
    with pytest.raises((TypeError, ValueError), match=message):
        Monitor(**kwargs)


def test_the_fallback_must_be_a_classical_law():
    with pytest.raises(ValueError, match="fallback must be a classical controller"):
        Supervised("smc", fallback="mpc")
    with pytest.raises(ValueError, match="policy must be"):
        Supervised(object())


@needs_compiler
def test_the_firmware_step_with_the_supervisor_gives_the_envs_voltages(tmp_path):
    """A monitor that trips at the paper's start and hands back once the tuned SMC has converged: the C firmware
    step follows the Python supervisor through both switches, in its voltages."""
    from wmr_gym.export.c_float import generate_c
    from wmr_gym.export.c_supervisor import supervise_c

    from .test_export import State

    monitor = Monitor(trip_position_m=0.3, watch_position_m=0.2, trip_growth_m=0.05, growth_window_steps=10,
                      release_position_m=0.02, min_fallback_steps=100)  # fmt: skip
    policy = load_policy(AGENT)
    supervised = Supervised(policy, monitor=monitor)
    header, source = supervise_c(*generate_c(policy), supervised)
    Path(tmp_path / "wmr_policy.h").write_text(header)
    Path(tmp_path / "wmr_policy.c").write_text(source)
    lib = compile_library(tmp_path)

    class SupervisedState(ctypes.Structure):
        _fields_ = [*State._fields_[:3], ("fallback_active", ctypes.c_int), ("fallback_held", ctypes.c_int),
                    ("monitor_seen", ctypes.c_int), ("error_ring", ctypes.c_float * monitor.growth_window_steps),
                    ("started", ctypes.c_int)]  # fmt: skip

    env = gym.make("WMRTrack-v0", **policy.env_kwargs)
    supervised.bind(env)
    obs, info = env.reset(seed=0, options={"start": "paper"})
    state = SupervisedState()
    lib.wmr_controller_reset(ctypes.byref(state))
    voltages = np.zeros(2, np.float32)
    worst, switches, c_active = 0.0, [], []
    for _ in range(1000):
        pose = np.ascontiguousarray(info["pose"], np.float32)
        ref = np.ascontiguousarray(np.r_[info["reference_pose"], obs[3:5]], np.float32)
        speeds = np.ascontiguousarray(info["wheel_speeds"], np.float32)
        lib.wmr_controller_step(ctypes.byref(state), pose.ctypes.data_as(FLOATS), ref.ctypes.data_as(FLOATS),
                                speeds.ctypes.data_as(FLOATS), voltages.ctypes.data_as(FLOATS))  # fmt: skip
        action = supervised.predict(obs)[0]
        switches.append(bool(supervised.active[0]))
        c_active.append(bool(state.fallback_active))
        obs, _, _, _, info = env.step(action)
        worst = max(worst, float(np.abs(voltages - info["voltages"]).max()))
    assert switches[0] and not switches[-1]  # taken over at the start, handed back
    assert c_active == switches
    assert worst < 1e-3
