"""The safety supervisor (wmr_gym.rl.supervisor): its monitor's hysteresis by hand, a runaway policy kept from losing
the robot, bit-exact actions where it never trips, per-robot state in the vector env, and the C firmware step."""

from __future__ import annotations

import contextlib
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
                      release_position_m=0.1, min_fallback_steps=2, hold_growth=1, probation_position_m=10.0,
                      lockout_takeovers=0, agreement_steps=0)  # fmt: skip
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
    assert takeovers == 1 and active[-1]  # its shadow actions never agree with the fallback's: never handed back
    assert record.position_error.max() < 0.9


@pytest.mark.parametrize("command", [(1.0, 1.0), (-1.0, 0.3), (1.0, -1.0), (0.5, 0.25)])
def test_a_policy_that_keeps_failing_is_not_handed_the_robot_back(command):
    """The full-turn runaway of issue 40 (and three more): under the default monitor the robot is within 2 cm of the
    reference on average over the last 5 s of the paper's scenario, the full turn over the whole of it (a hand-back on
    the position error alone left it 0.36 m away on average)."""
    record = run_episode(gym.make("WMRTrack-v0"), Supervised(Constant(command)), seed=0, options={"start": "paper"})
    assert not record.terminated
    assert record.position_error[-500:].mean() < 0.02
    if command == (1.0, 1.0):
        assert record.position_error[-500:].max() < 0.02


def test_the_hold_grows_with_every_takeover_and_the_lockout_keeps_the_fallback():
    monitor = Monitor(trip_position_m=0.5, watch_position_m=0.3, trip_growth_m=10.0, growth_window_steps=2,
                      release_position_m=0.1, min_fallback_steps=2, hold_growth=3, probation_position_m=0.5,
                      lockout_takeovers=3, agreement_steps=0)  # fmt: skip
    supervisor = Supervised("smc", monitor=monitor)
    supervisor._reset(1)
    # trip, hold 2 periods (released on the third); trip again, hold 2 * 3 = 6; the third trip locks the fallback in
    errors = [0.6] + [0.05] * 3 + [0.6] + [0.05] * 7 + [0.6] + [0.05] * 30
    active = [bool(supervisor.monitor_step(np.array([e]))[0]) for e in errors]
    assert active[:4] == [True, True, True, False]
    assert active[4:12] == [True] * 7 + [False]
    assert all(active[12:]) and supervisor.interventions.tolist() == [3]
    assert monitor.hold_steps(np.array([1, 2, 3, 40])).tolist() == [2, 6, 18, 1_000_000]


def test_the_hand_back_waits_for_the_shadow_actions_to_agree():
    monitor = Monitor(trip_position_m=0.5, watch_position_m=0.3, trip_growth_m=10.0, release_position_m=0.1,
                      min_fallback_steps=0, agreement_steps=3, probation_position_m=0.5)  # fmt: skip
    supervisor = Supervised("smc", monitor=monitor)
    supervisor._reset(1)
    # under the fallback from the trip; agreeing periods 1, 2 (a disagreement restarts the count), then 1, 2, 3
    agreeing = [False, True, True, False, True, True, True, True]
    active = [bool(supervisor.monitor_step(np.array([0.6 if k == 0 else 0.05]), agreeing=np.array([a]))[0])
              for k, a in enumerate(agreeing)]  # fmt: skip
    assert active == [True, True, True, True, True, True, False, False]


class Malformed(Constant):
    """Tracks with the SMC, and from ``after`` calls on returns ``bad`` (a NaN, a shape, None, a string)."""

    def __init__(self, bad, after: int = 0, robots=None) -> None:
        super().__init__()
        self.bad, self.after, self.robots, self.calls = bad, after, robots, 0
        self.smc = load_policy("smc")

    def bind(self, env):
        self.smc.bind(env)
        self.calls = 0
        return self

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        self.calls += 1
        action = self.smc.predict(observation)[0]
        if self.calls <= self.after:
            return action, state
        if self.robots is None:
            return self.bad, state
        action = np.array(action, dtype=np.float64)
        action[self.robots] = self.bad
        return action, state


@pytest.mark.parametrize("bad", [np.array([np.nan, np.nan]), np.array([np.inf, np.inf]), np.array([np.nan, 0.1]),
                                 np.zeros(3), np.float32(0.0), np.zeros((1, 2)), np.zeros((2, 2)), None, "left"],
                         ids=["nan", "inf", "one nan", "(3,)", "()", "(1, 2)", "(2, 2)", "None", "a string"])
def test_a_malformed_action_trips_the_monitor_and_the_fallback_acts(bad):
    env = gym.make("WMRTrack-v0")
    supervised = Supervised(Malformed(bad, after=10))
    with pytest.warns(RuntimeWarning, match="returned .* the fallback smc_tuned takes over") as caught:
        record = run_episode(env, supervised, seed=0, options={"start": "paper"}, max_steps=300)
    assert len([w for w in caught if "Supervised" in str(w.message)]) == 1  # once per episode
    active = record.extra["fallback_active"]
    assert not active[1:11].any() and active[11:].all()  # from the first malformed action on, the fallback drives
    assert supervised.interventions.tolist() == [1] and supervised.malformed_actions.tolist() == [290]
    assert np.isfinite(record.voltages).all() and not record.terminated


def test_a_non_finite_action_for_one_robot_of_four_trips_that_robot_only():
    supervised = Supervised(Malformed(np.nan, robots=[2]))
    obs = np.array([[0.1, 0.0, 0.0, 0.2, 0.0]] * 4)
    supervised.bind(gym.make("WMRTrack-v0"))
    with pytest.warns(RuntimeWarning, match=r"robot\(s\) \[2\]"):
        action, _ = supervised.predict(obs)
    assert supervised.active.tolist() == [False, False, True, False] and np.isfinite(action).all()


def test_the_supervisors_own_arguments_are_checked():
    with pytest.raises(ValueError, match="episode_start must be None or booleans"):
        Supervised("smc").predict(np.zeros(5), episode_start="yes")
    for fallback in (None, load_policy("smc")):
        with pytest.raises(ValueError, match="fallback must be a classical controller's name"):
            Supervised("smc", fallback=fallback)

    class Triple(Constant):
        def predict(self, observation, state=None, episode_start=None, deterministic=True):
            return np.zeros(2), None, None

    with pytest.raises(TypeError, match=r"must return \(action, state\)"):
        Supervised(Triple()).predict(np.zeros(5))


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
     ({"min_fallback_steps": 1.5}, "min_fallback_steps"), ({"hold_growth": 0}, "hold_growth"),
     ({"agreement_tolerance": float("nan")}, "agreement_tolerance"), ({"agreement_steps": -1}, "agreement_steps"),
     ({"lockout_takeovers": True}, "lockout_takeovers"),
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


def _supervised_library(tmp_path: Path, supervised: Supervised, override: str = ""):
    """The supervised firmware step of ``supervised``'s policy, compiled; ``override``: C that replaces the policy's
    ``wmr_policy_act`` (it may call the real one as ``exported_policy_act``)."""
    from wmr_gym.export.c_float import generate_c
    from wmr_gym.export.c_supervisor import supervise_c

    header, source = supervise_c(*generate_c(supervised.policy), supervised)
    if override:
        source = source.replace("void wmr_policy_act(const float *obs, float *action)",
                                "void exported_policy_act(const float *obs, float *action)")  # fmt: skip
        source += "\nvoid exported_policy_act(const float *obs, float *action);\n" + override
    Path(tmp_path / "wmr_policy.h").write_text(header)
    Path(tmp_path / "wmr_policy.c").write_text(source)
    return compile_library(tmp_path)


def _supervised_state(window: int):
    from .test_export import State

    class SupervisedState(ctypes.Structure):
        _fields_ = [*State._fields_[:3], ("fallback_active", ctypes.c_int), ("fallback_held", ctypes.c_int),
                    ("monitor_seen", ctypes.c_int), ("fallback_hold", ctypes.c_int), ("takeovers", ctypes.c_int),
                    ("agreed", ctypes.c_int), ("error_ring", ctypes.c_float * window),
                    ("started", ctypes.c_int)]  # fmt: skip

    return SupervisedState()


def _follow(lib, supervised: Supervised, steps: int, env_kwargs: dict):
    """Run the Python supervisor in the env and the C firmware step beside it on the same states: (whether the
    fallback drove each period in Python, in C, the worst voltage difference, the C state)."""
    env = gym.make("WMRTrack-v0", **env_kwargs)
    supervised.bind(env)
    obs, info = env.reset(seed=0, options={"start": "paper"})
    state = _supervised_state(supervised.monitor.growth_window_steps)
    lib.wmr_controller_reset(ctypes.byref(state))
    voltages = np.zeros(2, np.float32)
    worst, switches, c_active = 0.0, [], []
    for _ in range(steps):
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
    return switches, c_active, worst, state


@needs_compiler
def test_the_firmware_step_with_the_supervisor_gives_the_envs_voltages(tmp_path):
    """A monitor that trips at the paper's start and hands back once the tuned SMC has converged and the policy's
    shadow actions agree with it: the C firmware step follows the Python supervisor through both switches, in its
    voltages."""
    monitor = Monitor(trip_position_m=0.3, watch_position_m=0.2, trip_growth_m=0.05, growth_window_steps=10,
                      release_position_m=0.02, min_fallback_steps=100, agreement_steps=0)  # fmt: skip
    policy = load_policy(AGENT)
    supervised = Supervised(policy, monitor=monitor)
    lib = _supervised_library(tmp_path, supervised)
    switches, c_active, worst, _ = _follow(lib, supervised, 1000, policy.env_kwargs)
    assert switches[0] and not switches[-1]  # taken over at the start, handed back
    assert c_active == switches
    assert worst < 1e-3


@needs_compiler
@pytest.mark.parametrize("case", ["nan", "runaway", "probation"])
def test_the_firmware_step_refuses_a_malformed_or_failing_policy_as_python_does(tmp_path, case):
    """The policy's C replaced by one that returns NaN from its 51st call on, or a constant full turn from its
    first: the C firmware step trips where Python does, never hands the robot back (the NaN keeps restarting the
    hold, the runaway's shadow actions never agree with the fallback's), and its voltages stay finite and the
    env's."""
    policy = load_policy(AGENT)
    if case == "nan":
        override = ("void wmr_policy_act(const float *obs, float *action)\n{\n    static int calls;\n"
                    "    exported_policy_act(obs, action);\n    if (++calls > 50) action[0] = NAN;\n}\n")
        python_policy = Malformed(np.array([np.nan, 0.0]), after=50)
        python_policy.smc = policy
    else:
        override = ("void wmr_policy_act(const float *obs, float *action)\n{\n    (void)obs;\n    action[0] = 1.0f;\n"
                "    action[1] = 1.0f;\n}\n")
        python_policy = Constant((1.0, 1.0))
    monitor = Monitor(min_fallback_steps=20)
    if case == "probation":  # the other hand-back rules: probation at 0.1 m, lock-out at the second takeover
        monitor = Monitor(min_fallback_steps=20, agreement_steps=0, probation_position_m=0.1, lockout_takeovers=2,
                          hold_growth=2)  # fmt: skip
    lib = _supervised_library(tmp_path, Supervised(policy, monitor=monitor), override)
    with pytest.warns(RuntimeWarning) if case == "nan" else contextlib.nullcontext():
        switches, c_active, worst, state = _follow(lib, Supervised(python_policy, monitor=monitor), 700,
                                                   policy.env_kwargs)  # fmt: skip
    assert c_active == switches and switches[-1] and state.takeovers == (2 if case == "probation" else 1)
    assert (switches.index(True) == 50) if case == "nan" else any(switches)
    assert worst < 1e-3
