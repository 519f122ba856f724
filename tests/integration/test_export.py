"""The C export against Python: the policy map, a closed-loop episode, the firmware step; and the ONNX export."""

from __future__ import annotations

import ctypes
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import wmr_gym  # noqa: F401
from wmr_gym.export import export
from wmr_gym.export.native import COMPILER, FLOATS, NativePolicy, compile_library, episode_observations  # noqa: F401
from wmr_gym.rl.policies import load_policy

ROOT = Path(__file__).resolve().parents[2]
AGENTS = ROOT / "wmr_gym" / "agents"


def needs_compiler(test):
    """Marks a test that compiles C (``cc``), skipped where no compiler is found."""
    return pytest.mark.cc(pytest.mark.skipif(COMPILER is None, reason="no C compiler (cc or gcc) found")(test))


POLICIES = [
    "smc",
    "kanayama",
    str(AGENTS / "ppo/seed_0"),
    str(AGENTS / "residual_ppo/seed_0"),
]
ACT_BOUND = 1e-5  # float32 against float64 arithmetic: |C - Python| per action component
# In the speed frame v_r / k is nearly constant (0.2 m/s to within an ULP), so VecNormalize divides it by a std of
# about 1e-4: one ULP of it (the C's 1 / k against the wrapper's powf(k, -1), 0.05 % of speeds) moves the network's
# input by 1.5e-4 and the action by up to 1.3e-5 (measured)
ACT_BOUND_SPEED_FRAME = 5e-5


class State(ctypes.Structure):  # wmr_state of wmr_policy.h
    _fields_ = [("pi_integral", ctypes.c_float * 2), ("last_action", ctypes.c_float * 2),
                ("error_integral", ctypes.c_float * 2), ("started", ctypes.c_int)]  # fmt: skip


def build(spec: str, folder: Path, fixed_point: bool = False) -> ctypes.CDLL:
    return NativePolicy.build(spec, folder, fixed_point).library


def c_act(lib: ctypes.CDLL, obs: np.ndarray) -> np.ndarray:
    return NativePolicy(lib).act(obs)


def c_act_batch(lib: ctypes.CDLL, observations: np.ndarray) -> np.ndarray:
    return np.array([c_act(lib, obs) for obs in observations])


FIXED_POINT = [("smc", True), ("kanayama", True), ("smc_tuned", True)]  # wmr_gym.export.c_fixed
RESIDUAL_ON_TUNED = str(AGENTS / "residual_ppo_tuned_frames/seed_1")  # the C composes it with the tuned SMC
# residuals chosen in the agent's frames: on the tuned SMC and on the feedforward, in the travel and speed frames
IN_FRAMES = [str(AGENTS / name / "seed_0") for name in ("residual_ppo_tuned_frames", "ppo_feedforward_speed")]
# the MPC distilled onto the tuned Kanayama law, in the frames: the C and ONNX compose it with that law's gains
ON_KANAYAMA = str(AGENTS / "mpc_student_kanayama_faded/seed_0")
# the same on the law fed the reference 0.2 s ahead, which the network observes too (WMR_REF_DIM 7)
ON_KANAYAMA_AHEAD = str(AGENTS / "mpc_student_kanayama_ahead_faded/seed_0")
FRAMED = (*IN_FRAMES, ON_KANAYAMA, ON_KANAYAMA_AHEAD)  # the networks in the frames: tested backwards and fast too
ALL = [(spec, False) for spec in POLICIES + IN_FRAMES] + [("kanayama_tuned", False), (RESIDUAL_ON_TUNED, False),
                                                          (ON_KANAYAMA, False)]  # fmt: skip
ALL += FIXED_POINT
AHEAD = [("kanayama_tuned_ahead", False), ("kanayama_tuned_ahead", True)]  # the law fed v_r and w_r 0.2 s ahead
# and the student on it, in float32 (its fixed point, the distilled student's family, drives the 20 s loop below)
ALL += AHEAD
AHEAD_FIRMWARE = [*AHEAD, (ON_KANAYAMA_AHEAD, False)]
# every shipped network family in fixed point (wmr_gym.export.quantize): PPO; residual on the SMC, the tuned SMC and
# the feedforward; the travel and speed frames; SAC with its Hardtanh
FIXED_NETWORKS = [(str(AGENTS / "ppo/seed_0"), True), (str(AGENTS / "residual_ppo/seed_0"), True),
                  (RESIDUAL_ON_TUNED, True), *((spec, True) for spec in IN_FRAMES),
                  (str(AGENTS / "sac/seed_0"), True), (ON_KANAYAMA, True)]  # fmt: skip
# (the distilled students' first layers take their input in Q12: ON_KANAYAMA covers that path)
ALL += FIXED_NETWORKS
FIXED_NETWORK_BOUND = 2e-3  # |C - Python| per action component, the target; measured 4e-5 to 1.1e-3 (SAC)


def variant_id(case: tuple[str, bool]) -> str:
    spec, fixed = case
    path = Path(spec)
    name = f"{path.parent.name}-{path.name}" if path.name.startswith("seed_") else path.name
    return name + ("-fixed" if fixed else "")


def firmware_voltage_error(lib: ctypes.CDLL, policy, env, steps: int, **reset) -> tuple[float, dict]:
    """Drive ``env`` with the Python policy and feed the C firmware step the same pose, reference sample (with the
    velocities ahead where the agent observes them) and (ideal-encoder) wheel speeds each period: the largest
    difference of its voltages from the env's, and the last info."""
    policy.bind(env)
    obs, info = env.reset(**reset)
    state = State()
    lib.wmr_controller_reset(ctypes.byref(state))
    voltages = np.zeros(2, np.float32)
    worst = 0.0
    features = tuple(env.unwrapped.observation_features)
    # the velocities ahead that an agent observes, in ref's order: 0.5 s and 1 s ahead, then 0.2 s ahead
    ahead = [features.index(name) for name in ("v_r_0.5s", "w_r_0.5s", "v_r_1s", "w_r_1s", "v_r_ahead", "w_r_ahead")
             if name in features]  # fmt: skip
    for _ in range(steps):
        pose = np.ascontiguousarray(info["pose"], np.float32)
        # the reference sample, and the velocities ahead for an agent that observes them (WMR_REF_DIM 5 to 11)
        ref = np.ascontiguousarray(np.r_[info["reference_pose"], obs[3:5], obs[ahead]], np.float32)
        speeds = np.ascontiguousarray(info["wheel_speeds"], np.float32)  # ideal encoders: the PI loops' input
        lib.wmr_controller_step(ctypes.byref(state), pose.ctypes.data_as(FLOATS), ref.ctypes.data_as(FLOATS),
                                speeds.ctypes.data_as(FLOATS), voltages.ctypes.data_as(FLOATS))  # fmt: skip
        obs, _, _, _, info = env.step(policy.predict(obs)[0])
        worst = max(worst, float(np.abs(voltages - info["voltages"]).max()))
    return worst, info


@needs_compiler
@pytest.mark.parametrize("case", ALL, ids=variant_id)
def test_the_c_policy_matches_python_on_real_observations(case, tmp_path):
    spec, fixed = case
    lib = build(spec, tmp_path, fixed)
    policy = load_policy(spec)
    # the fixed-point networks on the 10,000 observations; the float exports, whose error is float32
    # rounding alone (1e-7 to 1e-5), on 3,000
    count = 10_000 if case in FIXED_NETWORKS else 3_000
    observations = episode_observations(policy, count)
    if spec in FRAMED:  # half of them driving backwards and faster, where the frames act
        half, quarter = count // 2, count // 4
        observations[half : half + quarter] = episode_observations(policy, quarter, reference="random_reverse")
        observations[half + quarter :] = episode_observations(policy, count - half - quarter, reference="random_fast")
    worst = float(np.abs(c_act_batch(lib, observations) - policy.predict(observations)[0]).max())
    # measured: float 2e-7 (SMC) to 4e-7 (PPO); fixed point 2e-7 (Kanayama) to 3e-6 (tuned SMC)
    residual = getattr(policy, "residual", None)
    in_speed_frame = residual is not None and residual.speed_frame
    if case in FIXED_NETWORKS:
        assert worst < FIXED_NETWORK_BOUND
    else:
        assert worst < (ACT_BOUND_SPEED_FRAME if in_speed_frame else ACT_BOUND)


@needs_compiler
def test_the_fixed_point_c_is_its_numpy_twin_bit_for_bit(tmp_path):
    """Plain PPO (no frames, no base law: the action is the network's output clipped): the compiled C's actions
    on real observations, some pushed beyond the normaliser's clip, equal wmr_gym.export.quantize's integers."""
    from wmr_gym.export.common import mlp_layers, normalizer_constants
    from wmr_gym.export.quantize import FixedPointNetwork

    spec = str(AGENTS / "ppo/seed_0")
    lib = build(spec, tmp_path, True)
    policy = load_policy(spec)
    observations = episode_observations(policy, 600).astype(np.float32)
    observations[::7] *= np.float32(1e3)  # far beyond the clip of every feature
    layers, activation, _, _ = mlp_layers(policy)
    mean, inv_std, clip_obs = normalizer_constants(policy)
    twin = FixedPointNetwork(layers, activation, clip_obs, mean=mean, inv_std=inv_std)
    expected = np.clip(twin.forward_observation(observations), np.float32(-1), np.float32(1))
    assert np.array_equal(c_act_batch(lib, observations).astype(np.float32), expected)


@needs_compiler
@pytest.mark.parametrize("case", [("smc", False), (str(AGENTS / "residual_ppo/seed_0"), False),
                                  ("smc", True), (IN_FRAMES[0], True), (IN_FRAMES[1], True), (ON_KANAYAMA, True),
                                  (ON_KANAYAMA_AHEAD, True)],
                         ids=variant_id)  # fmt: skip
def test_a_20_s_episode_driven_by_the_c_stays_within_1_mm_of_python(case, tmp_path):
    spec, fixed = case
    lib = build(spec, tmp_path, fixed)
    policy = load_policy(spec)
    runs = {}
    for driver in ("python", "c"):
        env = gym.make("WMRTrack-v0", **policy.env_kwargs)
        policy.bind(env)
        obs, info = env.reset(seed=0, options={"start": "paper"})
        poses = [info["pose"]]
        for _ in range(2000):
            action = policy.predict(obs)[0] if driver == "python" else c_act(lib, obs)
            obs, _, _, _, info = env.step(action)
            poses.append(info["pose"])
        runs[driver] = np.array(poses)
    # measured: 6e-9 m float, 3e-8 m the fixed-point SMC; fixed-point networks in the frames 0.02-0.07 mm (SAC's
    # 128-128 ReLU actor, with actions within 1.1e-3, drifts 1.5 mm, as 1e-6 of action noise does: docs/deployment.md)
    assert np.abs(runs["c"][:, :2] - runs["python"][:, :2]).max() < 1e-3


@needs_compiler
@pytest.mark.parametrize("case", [("smc", False), (str(AGENTS / "residual_ppo/seed_0"), False),
                                  (RESIDUAL_ON_TUNED, False), (IN_FRAMES[0], False), (IN_FRAMES[1], False)]
                         + FIXED_POINT, ids=variant_id)  # fmt: skip
def test_the_firmware_step_gives_the_envs_voltages(case, tmp_path):
    """wmr_controller_step from the pose, the reference sample and the measured wheel speeds: the error transform,
    the observation with its extra features, the policy, the limiter and the PI loops, as the env runs them. The
    robot turns through more than a whole turn, so the fixed point's binary angles wrap. The agents in the frames
    drive the reversed circle, so their travel frame acts."""
    spec, fixed = case
    lib = build(spec, tmp_path, fixed)
    policy = load_policy(spec)
    env = gym.make("WMRTrackReverse-v0" if spec in FRAMED else "WMRTrack-v0", **policy.env_kwargs)
    worst, info = firmware_voltage_error(lib, policy, env, 2000, seed=0, options={"start": "paper"})
    assert abs(info["pose"][2]) > 2 * np.pi
    # V, over 20 s of PI integration (measured: float 8e-5; fixed point 7e-6 Kanayama to 2.5e-4 tuned SMC)
    assert worst < 1e-3


@needs_compiler
@pytest.mark.parametrize("case", AHEAD_FIRMWARE, ids=variant_id)
def test_the_firmware_step_reads_the_reference_ahead_from_ref_5_and_6(case, tmp_path):
    """A law fed v_r and w_r 0.2 s ahead, on the figure-eight (whose speed and turn change): the firmware step
    takes the seven-float reference sample and gives the env's voltages."""
    spec, fixed = case
    lib = build(spec, tmp_path, fixed)
    policy = load_policy(spec)
    assert "#define WMR_REF_DIM 7" in (tmp_path / "wmr_policy.h").read_text()
    env = gym.make("WMRTrack-v0", reference="figure8", **policy.env_kwargs)
    worst, _ = firmware_voltage_error(lib, policy, env, 1000, seed=0, options={"start": "paper"})
    assert worst < 1e-3  # V (measured: float 4e-5, fixed point 9e-5 on the reversed circle)


def test_the_export_is_self_contained_c99(tmp_path):
    written = export(str(AGENTS / "residual_ppo/seed_0"), tmp_path)
    source = (tmp_path / "wmr_policy.c").read_text()
    assert [p.name for p in written] == ["wmr_policy.h", "wmr_policy.c"]
    assert "malloc" not in source and "double" not in source
    includes = {line.split()[1] for line in source.splitlines() if line.startswith("#include")}
    assert includes == {"<math.h>", "<stdint.h>", '"wmr_policy.h"'}  # libm only (stdint.h: types, no code)
    assert "static const float W0[704]" in source  # the 11 x 64 first layer, as a const array


def test_the_mpc_is_refused_with_a_reason(tmp_path):
    with pytest.raises(ValueError, match="cannot export"):
        export("mpc", tmp_path)


def test_the_fixed_point_export_refuses_gains_beyond_its_range(tmp_path):
    from wmr_gym.controllers import SlidingModeController
    from wmr_gym.export.c_fixed import generate_fixed_c
    from wmr_gym.rl.policies import ClassicalPolicy

    narrow = ClassicalPolicy("smc", SlidingModeController(delta2=0.001))  # 1 / delta2 = 1000, beyond Q24's 128
    with pytest.raises(ValueError, match="INV_DELTA2 = 1000.0 does not fit"):
        generate_fixed_c(narrow)
    source = generate_fixed_c(load_policy("smc"))[1]
    assert "<math.h>" not in source and "/ den" in source  # no libm; one (64-bit integer) division


def test_the_command_line(tmp_path):
    done = subprocess.run([sys.executable, "-m", "wmr_gym.export", "kanayama", "--out", str(tmp_path)],
                          capture_output=True, text=True, timeout=120)  # fmt: skip
    assert done.returncode == 0 and "wrote" in done.stdout and (tmp_path / "wmr_policy.c").exists()


ONNX_BOUND = 1e-4  # |ONNX - predict| per action component: the residual's base law in float32 against float64


@pytest.mark.parametrize("spec", [str(AGENTS / "ppo/seed_0"), str(AGENTS / "residual_ppo/seed_0"),
                                  RESIDUAL_ON_TUNED, *IN_FRAMES, ON_KANAYAMA, ON_KANAYAMA_AHEAD],
                         ids=lambda s: variant_id((s, False)))  # fmt: skip
def test_onnx_of_the_envs_observation_matches_predict_and_the_network_graph_its_view(spec, tmp_path):
    """policy.onnx takes the env's observation and gives the env's action (frames, network, residual composition);
    network.onnx takes the agent's view. Real observations, half of them backwards and fast for the agents in the
    frames (where the frames act)."""
    ort = pytest.importorskip("onnxruntime", reason="the export extra (onnx, onnxruntime) is not installed")
    from wmr_gym.rl.residual import agent_observation

    written = export(spec, tmp_path, onnx=True)
    assert {p.name for p in written} >= {"policy.onnx", "network.onnx"}
    policy = load_policy(spec)
    observations = episode_observations(policy, 2000)
    if spec in FRAMED:
        observations[1000:1500] = episode_observations(policy, 500, reference="random_reverse")
        observations[1500:] = episode_observations(policy, 500, reference="random_fast")
    whole = ort.InferenceSession(str(tmp_path / "policy.onnx")).run(None, {"obs": observations})[0]
    assert np.abs(whole - policy.predict(observations)[0]).max() < ONNX_BOUND
    view = agent_observation(observations, policy.observation_features, *policy._frames)
    normalised = policy.normalizer.normalize_obs(view) if policy.normalizer is not None else view
    network = ort.InferenceSession(str(tmp_path / "network.onnx")).run(None, {"obs": view.astype(np.float32)})[0]
    assert np.abs(network - policy._network_action(normalised, True)).max() < ACT_BOUND


@needs_compiler
@pytest.mark.slow
def test_the_export_computes_every_extra_feature_as_the_env_does(tmp_path):
    """A tiny run observing every extra (fine_error's tanh(e / 5 mm) among them, and the velocities ahead that the
    firmware step reads from ref): the C policy map on real observations and the firmware step, which builds the
    extras itself, against Python. Not residual, so that the action depends on every feature at full weight."""
    from tests.conftest import train_tiny
    from wmr_gym.envs.observation import feature_registry

    run = tmp_path / "run"
    extras = ["wheel_speeds", "last_action", "error_integral", "fine_error", "reference_preview", "reference_ahead"]
    assert sorted(extras) == sorted(feature_registry())  # every feature the C export has
    train_tiny(run, "ppo_fine.yml", eval_freq=0, hyperparameters={"env_kwargs": {"extra_observations": extras}})
    lib = build(str(run), tmp_path / "c")
    assert "#define WMR_REF_DIM 11" in (tmp_path / "c" / "wmr_policy.h").read_text()
    policy = load_policy(str(run))
    assert policy.observation_features[11:13] == ("fine_x_e", "fine_y_e")
    observations = episode_observations(policy, 2000)
    assert np.abs(c_act_batch(lib, observations) - policy.predict(observations)[0]).max() < ACT_BOUND
    env = gym.make("WMRTrack-v0", start="near", **policy.env_kwargs)  # near starts: the fine features unsaturated
    worst, _ = firmware_voltage_error(lib, policy, env, 500, seed=1)
    assert worst < 1e-3  # V


@needs_compiler
@pytest.mark.slow
@pytest.mark.xdist_group("tiny_runs")  # one worker trains the session's tiny runs once
def test_a_sac_actor_with_gsde_exports_with_its_clipped_mean(tiny_runs, tmp_path):
    """SAC with gSDE (the shipped config) keeps its actor's mean within +-2 (a Hardtanh) before the tanh. The mean
    layer's bias is shifted here so that the clip acts on most observations; the C must still match SB3."""
    import torch

    from wmr_gym.export import generate_c

    policy = load_policy(str(tiny_runs["sac"]))  # the shipped config, 2048 steps
    mu = policy.model.policy.actor.mu
    assert isinstance(mu[1], torch.nn.Hardtanh) and mu[1].max_val == 2.0
    with torch.no_grad():
        mu[0].bias.add_(torch.tensor([2.5, -2.5]))
    header, source = generate_c(policy)
    (tmp_path / "wmr_policy.h").write_text(header)
    (tmp_path / "wmr_policy.c").write_text(source)
    lib = compile_library(tmp_path)
    observations = episode_observations(policy, 1000)
    expected = policy.predict(observations)[0]
    assert np.mean(np.abs(expected) > np.tanh(2.0) - 1e-6) > 0.5  # the clip acts on most of them
    assert np.abs(c_act_batch(lib, observations) - expected).max() < ACT_BOUND


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (["mpc"], "cannot export 'mpc'"),
        (["smc", "--onnx"], "--onnx exports a trained run's network"),
        (["smc", "--out", ""], "--out must name a folder"),
        (["pid"], "unknown policy 'pid'"),
    ],
)
def test_the_command_line_refuses_in_one_line_and_writes_nothing(arguments, message, tmp_path, capsys, monkeypatch):
    """In-process (``python -m wmr_gym.export`` is ``wmr_gym.export.api.main``; test_the_command_line runs the real
    module): a user error is argparse's exit status 2 with one line, any other exception would escape the test."""
    from wmr_gym.export.api import main

    monkeypatch.chdir(tmp_path)  # an empty --out must not write here
    out = ["--out", str(tmp_path / "out")] if "--out" not in arguments else []
    with pytest.raises(SystemExit) as stop:
        main([*arguments, *out])
    err = capsys.readouterr().err
    assert stop.value.code == 2 and message in err.strip().splitlines()[-1]
    assert not (tmp_path / "out").exists() and not (tmp_path / "wmr_policy.c").exists()
