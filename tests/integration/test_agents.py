import json
import re
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from wmr_gym.experiments.rollouts import run_vector_episodes
from wmr_gym.rl.policies import load_policy

ROOT = Path(__file__).resolve().parents[2]
AGENTS = ROOT / "wmr_gym" / "agents"  # the shipped agents (the zoo)
SHIPPED_PPO = AGENTS / "ppo" / "seed_0"


@pytest.mark.slow
@pytest.mark.xdist_group("tiny_runs")  # one worker trains the session's tiny runs once
def test_tiny_pipeline_trains_and_evaluates(tiny_runs, tmp_path):
    """Tiny runs (plain, residual, SAC) write whole run folders; the comparison harness evaluates two of them."""
    from wmr_gym.experiments.runner import run
    from wmr_gym.experiments.testset import scenario_cells

    for name, folder in tiny_runs.items():
        manifest = json.loads((folder / "manifest.json").read_text())
        assert manifest["timesteps"] >= 2048 and manifest["seed"] == 0 and manifest["schema_version"] == 2
        assert manifest["packages"]["stable-baselines3"] and "git_commit" in manifest
        assert (folder / "vecnormalize.pkl").exists() and (folder / "progress.csv").exists()
        assert (manifest["residual"] is not None) == (name == "residual")
        assert manifest["algo"] == ("sac" if name == "sac" else "ppo")
    out = tmp_path / "compare"
    cells = scenario_cells(max_seconds=0.3)
    rows = run(["smc", str(tiny_runs["plain"]), str(tiny_runs["residual"])], 2, out, cells=cells, bootstrap_reps=50)
    for name in ("episodes.csv", "summary.csv", "aggregate.json", "table.md", "trajectories.png", "errors.png",
                 "boxplots.png", "profiles.png"):  # fmt: skip
        assert (out / name).stat().st_size > 100
    # policies x cells (the paper's 2, transient 5 x 3 + 4 x 2 out of distribution, steady state 9) x episodes
    assert len(cells) == 2 + 23 + 9 and len(rows) == 3 * len(cells) * 2
    assert len((out / "episodes.csv").read_text().splitlines()) == 1 + len(rows)


def test_residual_with_zero_correction_is_the_smc():
    import gymnasium as gym

    from wmr_gym.controllers import SlidingModeController
    from wmr_gym.rl.residual import ResidualControl

    env = ResidualControl(gym.make("WMRTrack-v0"), scale=0.3)
    plain = gym.make("WMRTrack-v0")
    smc = SlidingModeController.for_env(plain)
    obs, _ = env.reset(seed=0)
    plain_obs, _ = plain.reset(seed=0)
    for _ in range(300):
        obs, *_ = env.step(np.zeros(2, np.float32))
        plain_obs, *_ = plain.step(smc.predict(plain_obs)[0])
    assert np.array_equal(obs, plain_obs)


def test_a_base_fed_the_reference_ahead_reads_v_r_and_w_r_0_2_s_later():
    """base_ahead: the law's v_r and w_r are the reference_ahead entries; with the current ones it would differ."""
    from wmr_gym.controllers.registry import controller_entry
    from wmr_gym.rl.residual import ResidualControl, ResidualControlVector

    kwargs = {"extra_observations": ("wheel_speeds", "reference_ahead")}
    env = ResidualControl(gym.make("WMRTrackRandom-v0", **kwargs), controller="kanayama_tuned", base_ahead=True)
    vector = ResidualControlVector(gym.make_vec("WMRTrackRandom-v0", num_envs=1, **kwargs), controller="kanayama_tuned",
                                   base_ahead=True)  # fmt: skip
    law = controller_entry("kanayama_tuned").build()
    law.with_limits(env.unwrapped.max_linear_speed_m_per_s, env.unwrapped.max_angular_speed_rad_per_s)
    obs, _ = env.reset(seed=2)
    vector.reset(seed=2)
    differs = 0
    for _ in range(200):
        ahead = obs.copy()
        ahead[3:5] = obs[7:9]  # after x_e, y_e, theta_e, v_r, w_r and the two wheel speeds
        expected = law.predict(ahead)[0]
        differs += not np.array_equal(expected, law.predict(obs)[0])
        obs, *_, info = env.step(np.zeros(2, np.float32))
        assert np.array_equal(info["base_action"], expected)
        vector_obs, *_ = vector.step(np.zeros((1, 2), np.float32))
        assert vector_obs[0].tobytes() == obs.tobytes()
    assert differs > 100
    with pytest.raises(ValueError, match="base_ahead needs the env's reference_ahead feature"):
        ResidualControl(gym.make("WMRTrack-v0"), controller="kanayama_tuned", base_ahead=True)
    with pytest.raises(TypeError, match="base_ahead must be True or False"):
        ResidualControl(gym.make("WMRTrack-v0", **kwargs), base_ahead="yes")


def test_the_tuned_kanayama_law_fed_the_reference_ahead_holds_a_changing_reference_closer():
    """kanayama_tuned_ahead reads v_r and w_r 0.2 s ahead (its env observes them, by its env_kwargs): on the
    figure-eight from a near start it anticipates the motors' lag, so its error over the last 5 s is below the
    same law's fed the current velocities; on a circle (constant velocities) the two are the same law."""
    from wmr_gym.experiments.rollouts import evaluate

    ahead, plain = load_policy("kanayama_tuned_ahead"), load_policy("kanayama_tuned")
    assert ahead.env_kwargs == {"extra_observations": ("reference_ahead",)} and plain.env_kwargs == {}
    rows = {name: evaluate(name, "WMRTrack-v0", seeds=[0], max_steps=1000, reference="figure8", start="near")[0]
            for name in ("kanayama_tuned_ahead", "kanayama_tuned")}  # fmt: skip
    last = {name: row["mean_position_error_last_5s_m"] for name, row in rows.items()}
    assert last["kanayama_tuned_ahead"] < 0.7 * last["kanayama_tuned"]  # measured 0.90 mm against 2.23 mm
    circle = {name: evaluate(name, "WMRTrack-v0", seeds=[0], max_steps=300)[0]["rms_position_error_m"]
              for name in ("kanayama_tuned_ahead", "kanayama_tuned")}  # fmt: skip
    assert circle["kanayama_tuned_ahead"] == circle["kanayama_tuned"]
    with pytest.raises(ValueError, match="kanayama_tuned_ahead needs the env's reference_ahead feature"):
        ahead.bind(gym.make("WMRTrack-v0"))


def test_residual_on_the_tuned_smc_is_the_tuned_smc_with_zero_correction():
    """controller="smc_tuned": the base is the SMC with baselines/tune.py's gains, single and vector env alike."""
    from wmr_gym.controllers.registry import tuned_controller
    from wmr_gym.rl.residual import ResidualControl, ResidualControlVector

    env = ResidualControl(gym.make("WMRTrackRandom-v0"), controller="smc_tuned", fade_m=0.05, fade_start_m=0.01)
    plain = gym.make("WMRTrackRandom-v0")
    tuned = tuned_controller("smc").with_limits(plain.unwrapped.max_linear_speed_m_per_s,
                                                plain.unwrapped.max_angular_speed_rad_per_s)  # fmt: skip
    assert tuned.eta2 != 0.1  # the tuned gains differ from the paper's, so this checks which base is used
    vector = ResidualControlVector(gym.make_vec("WMRTrackRandom-v0", num_envs=2), controller="smc_tuned")
    obs, _ = env.reset(seed=5)
    plain_obs, _ = plain.reset(seed=5)
    vector_obs, _ = vector.reset(seed=[5, 6])
    for _ in range(300):
        obs, *_, info = env.step(np.zeros(2, np.float32))
        action = tuned.predict(plain_obs)[0]
        assert np.array_equal(info["base_action"], action)
        plain_obs, *_ = plain.step(action)
        vector_obs, *_ = vector.step(np.zeros((2, 2), np.float32))
    assert np.array_equal(obs, plain_obs) and np.array_equal(vector_obs[0], plain_obs)
    with pytest.raises(ValueError, match="controller must be a TrackingController or one of"):
        ResidualControl(gym.make("WMRTrack-v0"), controller="pid")


def test_a_residual_run_records_and_reloads_its_base(tmp_path):
    """The manifest of a residual run on the tuned SMC records the base's gains; load_policy rebuilds that base
    from them (not from whatever tuned_gains.json holds later), and refuses a manifest naming an unknown base. The C
    export composes the base the manifest names (here the feedforward, in the travel frame)."""
    from tests.conftest import train_tiny

    train_tiny(tmp_path / "run", "residual_ppo_tuned.yml", timesteps=512, eval_freq=0)
    manifest_path = tmp_path / "run" / "manifest.json"
    manifest = json.loads(manifest_path.read_text())
    assert manifest["residual"]["controller"] == "smc_tuned" and manifest["residual"]["fade_start_m"] == 0.01
    shipped = json.loads((ROOT / "wmr_gym" / "controllers" / "tuned_gains.json").read_text())["smc"]["gains"]
    assert {k: manifest["residual_base_gains"][k] for k in shipped} == shipped
    policy = load_policy(tmp_path / "run")
    assert policy.base.eta2 == shipped["eta2"] and "tuned SMC" in policy.observed
    manifest["residual_base_gains"]["eta2"] = 0.3  # the recorded gains, not the file's, make the base
    manifest_path.write_text(json.dumps(manifest))
    assert load_policy(tmp_path / "run").base.eta2 == 0.3
    manifest["residual"].update(controller="feedforward", travel_frame=True)
    manifest["residual_base_gains"] = {}
    manifest_path.write_text(json.dumps(manifest))
    from wmr_gym.export import export

    source = (export(str(tmp_path / "run"), tmp_path / "c")[1]).read_text()  # the C composes it as recorded
    assert "feedforward_act(obs, base);" in source and "agent_view(obs, view);" in source and "smc_act" not in source
    manifest["residual"]["controller"] = "kanayama_tuned"  # Kanayama's law, its recorded gains
    manifest["residual_base_gains"] = {"kx": 2.0, "ky": 30.0, "ktheta": 9.0}
    manifest_path.write_text(json.dumps(manifest))
    assert load_policy(tmp_path / "run").base.ky == 30.0
    source = (export(str(tmp_path / "run"), tmp_path / "c")[1]).read_text()
    assert "kanayama_act(obs, base);" in source and "smc_act" not in source
    assert re.search(r"#define KAN_KY 30\.0*f", source), "the recorded gains, not the tuned file's"
    manifest["residual"]["controller"] = "mpc"  # a planner, not a base a residual corrects
    manifest_path.write_text(json.dumps(manifest))
    with pytest.raises(ValueError, match="bad residual base.*controller must be"):
        load_policy(tmp_path / "run")


def test_residual_fade_is_linear_in_the_position_error():
    from wmr_gym.rl.residual import compose

    base = np.array([[0.1, -0.2]] * 4, dtype=np.float32)
    residual = np.ones((4, 2), dtype=np.float32)
    # x_e, y_e of the observations: d = 0, 2.5 cm, 5 cm, 10 cm against a 5 cm fade
    obs = np.array([[0.0, 0.0], [0.015, 0.02], [0.03, 0.04], [0.1, 0.0]], dtype=np.float32)
    applied = compose(base, residual, (0.5, 0.05), obs, fade_m=0.05)
    gains = np.array([0.0, 0.5, 1.0, 1.0])
    expected = base + gains[:, None] * np.array([0.5, 0.05])
    assert applied == pytest.approx(expected, abs=1e-6)
    assert compose(base[0], residual[0], 0.5, obs[1], fade_m=None) == pytest.approx([0.6, 0.3])
    assert compose(base[0], 10 * residual[0], 0.5, obs[1], fade_m=None) == pytest.approx([1.0, 1.0])  # clipped
    # with the fade reaching zero at 1 cm: nothing below it, (d - 1 cm) / 4 cm above
    started = compose(base, residual, (0.5, 0.05), obs, fade_m=0.05, fade_start_m=0.01)
    gains = np.array([0.0, 0.375, 1.0, 1.0])
    assert started == pytest.approx(base + gains[:, None] * np.array([0.5, 0.05]), abs=1e-6)


def test_residual_fade_arguments_are_checked():
    import gymnasium as gym

    from wmr_gym.rl.residual import ResidualControl

    for kwargs, name in (({"fade_m": -1.0}, "fade_m"), ({"fade_m": 0.05, "fade_start_m": 0.05}, "fade_start_m"),
                         ({"fade_start_m": 0.01}, "fade_start_m"), ({"scale": 0.0}, "scale"),
                         ({"travel_frame": "yes"}, "travel_frame"), ({"speed_frame": 2}, "speed_frame"),
                         ({"controller": "mpc"}, "controller")):  # fmt: skip
        with pytest.raises((ValueError, TypeError), match=name):
            ResidualControl(gym.make("WMRTrack-v0"), **kwargs)


@pytest.mark.parametrize(("name", "bound_m"), [("ppo", 0.05), ("residual_ppo", 0.02)])
def test_shipped_agent_tracks_the_paper_circle(name, bound_m):
    """Seed 0 of plain PPO and of residual PPO on the SMC hold the paper's circle over the last 5 s (measured:
    32 mm and 0.8 mm; plain PPO's 1 M steps leave a steady offset, which its steady-state score shows)."""
    path = AGENTS / name / "seed_0"
    if not (path / "policy.pt").exists():
        pytest.fail(f"{path} has no policy.pt: the shipped agent is missing")
    policy = load_policy(path)
    (record,) = run_vector_episodes("WMRTrack-v0", policy, 0, 1, start="paper", **policy.env_kwargs)
    assert not record.terminated and record.time[-1] == pytest.approx(20.0)
    assert record.position_error[record.time > 15.0].mean() < bound_m
    assert json.loads((path / "manifest.json").read_text())["command"].startswith("python agents/train.py")


@pytest.mark.parametrize("env_id", ["WMRTrack-v0", "WMRTrackReverse-v0"])
def test_the_residual_on_the_tuned_smc_in_its_frames_holds_millimetres_forwards_and_backwards(env_id):
    """The shipped residual agent in the travel and speed frames (seed 0) never trained driving backwards: on the
    paper's circle and on it reversed, from the paper's start, it keeps the last 5 s within 2 mm (measured: 0.28 and
    0.41 mm; the tuned SMC alone 0.31 mm forwards)."""
    policy = load_policy(AGENTS / "residual_ppo_tuned_frames" / "seed_0")
    (record,) = run_vector_episodes(env_id, policy, 0, 1, start="paper", **policy.env_kwargs)
    assert not record.terminated and record.time[-1] == pytest.approx(20.0)
    assert record.position_error[record.time > 15.0].mean() < 0.002


def test_evaluate_takes_any_policy_and_fits_the_env_to_it():
    from wmr_gym.experiments.rollouts import evaluate

    ppo = evaluate(SHIPPED_PPO, "WMRTrack-v0", seeds=[0], start="paper", max_steps=300)
    smc = evaluate("smc", "WMRTrack-v0", seeds=[0, 1], start="paper", max_steps=300)
    assert len(ppo) == 1 and len(smc) == 2 and smc[0]["seed"] == 0
    assert smc[0]["rms_position_error_m"] == smc[1]["rms_position_error_m"]  # the paper's start: deterministic
    assert 0.0 < ppo[0]["rms_position_error_m"] < 0.5 and not ppo[0]["terminated"]  # 3 s: the transient
    # the same episode run by hand, with the env made to the agent's needs, gives the same number
    from wmr_gym.experiments.metrics import tracking_metrics
    from wmr_gym.experiments.rollouts import run_episode

    policy = load_policy(SHIPPED_PPO)
    env = gym.make("WMRTrack-v0", max_episode_steps=300, **policy.env_kwargs)
    by_hand = tracking_metrics(run_episode(env, policy, seed=0, options={"start": "paper"}))
    assert by_hand["rms_position_error_m"] == ppo[0]["rms_position_error_m"]


@pytest.mark.slow
def test_training_prints_each_evaluation_and_stops_cleanly_on_ctrl_c(tmp_path):
    import signal
    import time

    out = tmp_path / "interrupted"
    # SIGINT's default action in the child, so that Python installs its KeyboardInterrupt handler even where the
    # suite runs in a shell's background job (which ignores SIGINT, and a child inherits that)
    process = subprocess.Popen(
        [sys.executable, "-u", str(ROOT / "agents" / "train.py"), "--timesteps", "1000000", "--n-envs", "4",
         "--eval-freq", "1024", "--no-progress-bar", "--out", str(out)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )  # fmt: skip
    try:
        lines = []
        deadline = time.monotonic() + 300
        while time.monotonic() < deadline:
            line = process.stdout.readline()
            lines.append(line)
            if "eval return" in line:
                break
        assert "mean position error" in lines[-1] and "steps/s" in lines[-1], lines  # visible in a file or a pipe
        process.send_signal(signal.SIGINT)
        stdout, stderr = process.communicate(timeout=300)
    finally:  # a failed run must not go on training beside the rest of the suite
        if process.poll() is None:
            process.kill()
            process.wait()
    assert process.returncode == 0, stderr
    assert "Traceback" not in stderr and "interrupted at" in stdout
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["interrupted"] is True and manifest["timesteps"] < 1_000_000
    policy = load_policy(out)  # the folder is whole: checksums, statistics, model
    action, _ = policy.predict(np.zeros(len(policy.observation_features), np.float32))
    assert action.shape == (2,)


def test_residual_sac_without_a_config_is_refused_clearly(capsys):
    sys.path.insert(0, str(ROOT / "agents"))
    import train

    with pytest.raises(SystemExit) as stop:
        train.parse_args(["--algo", "sac", "--residual"])
    assert stop.value.code == 2 and "no configuration residual_sac.yml" in capsys.readouterr().err


def _rl_zoo3(module: str, args: list[str], monkeypatch) -> None:
    """``python -m rl_zoo3.<module> ARGS`` run in this process: its entry point reads sys.argv as the command line
    does, and this process has SB3 and torch imported already (a fresh one takes 5 s to import rl-zoo3)."""
    import importlib

    entry = importlib.import_module(f"rl_zoo3.{module}")
    monkeypatch.setattr(sys, "argv", [f"rl_zoo3.{module}", *args])
    getattr(entry, module)()


@pytest.mark.slow
def test_an_rl_zoo3_run_folder_loads_and_enjoys(tmp_path, monkeypatch):
    import gymnasium
    import torch

    # importing rl-zoo3 replaces Gymnasium's TimeLimit with its own (rl_zoo3/gym_patches.py, which adds a
    # "TimeLimit.truncated" info key): the originals are put back when the test ends, for the worker's other tests
    assert "rl_zoo3" not in sys.modules, "rl-zoo3 was imported before this test could keep Gymnasium's TimeLimit"
    for owner in (gymnasium.wrappers, gymnasium.wrappers.common, gymnasium.envs.registration):
        monkeypatch.setattr(owner, "TimeLimit", getattr(owner, "TimeLimit", None), raising=False)
    pytest.importorskip("rl_zoo3")

    monkeypatch.chdir(tmp_path)
    threads = torch.get_num_threads()
    train = ["--algo", "ppo", "--env", "WMRTrackRandom-v0", "--gym-packages", "wmr_gym", "--conf-file",
             str(ROOT / "agents" / "configs" / "ppo.yml"), "-n", "256", "-f", str(tmp_path), "--eval-freq", "-1",
             "--seed", "0", "-params", "n_steps:16", "batch_size:64", "n_epochs:1"]  # fmt: skip
    # one tiny rollout and update (16 robots x 16 steps): the run folder's layout, not its training, is under test
    _rl_zoo3("train", train, monkeypatch)
    folder = tmp_path / "ppo" / "WMRTrackRandom-v0_1"
    with pytest.raises(ValueError, match="trusted=True"):
        load_policy(folder)  # rl-zoo3 writes pickles only: refused unless trusted
    policy = load_policy(folder, trusted=True)  # the model, its VecNormalize statistics and the env_kwargs
    assert policy.env_kwargs == {"extra_observations": ["wheel_speeds", "last_action", "error_integral"]}
    assert policy.normalizer is not None and policy.observed.startswith("x_e")
    from wmr_gym.experiments.rollouts import evaluate

    (result,) = evaluate(policy, "WMRTrack-v0", seeds=[0], max_steps=50)  # the env made to fit it
    assert result["rms_position_error_m"] > 0
    _rl_zoo3("enjoy", ["--algo", "ppo", "--env", "WMRTrackRandom-v0", "--gym-packages", "wmr_gym", "-f", str(tmp_path),
                       "--no-render", "-n", "100"], monkeypatch)  # fmt: skip
    torch.set_num_threads(threads)  # as the other tests of this worker expect it


def test_the_travel_frame_exchanges_front_and_back_where_v_r_is_negative():
    """Hand-worked: every entry of the agents' 13-feature observation, for v_r < 0 and v_r >= 0."""
    from wmr_gym.envs.observation import feature_names, travel_frame_action, travel_frame_observation

    features = feature_names(("wheel_speeds", "last_action", "error_integral", "fine_error"))
    # x_e, y_e, theta_e, v_r, w_r, wheel R, wheel L, last v, last w, int x_e, int y_e, fine x_e, fine y_e
    backwards = np.array([0.1, -0.2, 0.3, -0.25, 0.5, -0.6, -0.7, -0.8, 0.9, 0.01, -0.02, 0.4, -0.5], np.float32)
    expected = np.array([-0.1, 0.2, 0.3, 0.25, 0.5, 0.7, 0.6, 0.8, 0.9, -0.01, 0.02, -0.4, 0.5], np.float32)
    forwards = backwards.copy()
    forwards[3] = 0.25
    batch = travel_frame_observation(np.stack([backwards, forwards]), features)
    assert np.array_equal(batch[0], expected) and np.array_equal(batch[1], forwards)
    actions = travel_frame_action(np.array([[0.3, -0.4], [0.3, -0.4]], np.float32), np.stack([backwards, forwards]))
    assert np.array_equal(actions, np.array([[-0.3, -0.4], [0.3, -0.4]], np.float32))


def test_a_forward_law_in_the_travel_frame_drives_backwards():
    """The physics has the symmetry the travel frame assumes: Kanayama's forward law (v_r > 0 only, here with
    v_r in place of |v_r|), applied to the travel-frame observation and its action mapped back, tracks the reversed
    paper circle; applied in the env's own frame, it does not."""
    from wmr_gym.controllers import KanayamaController
    from wmr_gym.envs.observation import travel_frame_action, travel_frame_observation

    class Forward(KanayamaController):
        def command(self, error, v_r, w_r):
            e, v_r = np.asarray(error, dtype=np.float64), np.asarray(v_r, dtype=np.float64)
            v = v_r * np.cos(e[..., 2]) + self.kx * e[..., 0]
            w = np.asarray(w_r) + v_r * (self.ky * e[..., 1] + self.ktheta * np.sin(e[..., 2]))
            return np.stack([v, w], axis=-1)

    final = {}
    for frame in ("travel", "env"):
        env = gym.make("WMRTrackReverse-v0")
        law = Forward.for_env(env)
        obs, info = env.reset(seed=0, options={"start": "paper"})
        for _ in range(1500):
            if frame == "travel":
                seen = travel_frame_observation(obs, env.unwrapped.observation_features)
                action = travel_frame_action(law.predict(seen)[0], obs)
            else:
                action = law.predict(obs)[0]
            obs, _, terminated, _, info = env.step(action)
            if terminated:
                break
        final[frame] = info["position_error"]
    assert final["travel"] < 0.01 and final["env"] > 0.1


def test_the_feedforward_base_and_the_frames_agree_single_and_vector():
    """FeedforwardController by hand; the residual wrappers with the feedforward base in both frames give the
    single and the vector env the same observations, final observations included, on reversed references."""
    from wmr_gym.controllers import FeedforwardController
    from wmr_gym.rl.residual import ResidualControl, ResidualControlVector

    command = FeedforwardController().command(np.array([[0.1, 0.2, np.pi / 3]]), np.array([-0.3]), np.array([0.7]))
    assert command == pytest.approx(np.array([[-0.15, 0.7]]))
    extras = ("wheel_speeds", "last_action", "error_integral", "fine_error")
    kwargs = {"controller": "feedforward", "scale": 1.0, "travel_frame": True, "speed_frame": True}
    make = {"reference": "random_reverse", "extra_observations": extras, "max_episode_steps": 60}
    same_step = gym.vector.AutoresetMode.SAME_STEP
    vector = ResidualControlVector(gym.make_vec("WMRTrackRandom-v0", num_envs=2, autoreset_mode=same_step, **make),
                                   **kwargs)  # fmt: skip
    single = ResidualControl(gym.make("WMRTrackRandom-v0", **make), **kwargs)
    obs, _ = vector.reset(seed=3)
    one, _ = single.reset(seed=3)
    assert np.array_equal(obs[0], one) and obs[0, 3] == pytest.approx(0.2)  # backwards at any speed: forwards at 0.2
    rng = np.random.default_rng(1)
    for step in range(60):
        actions = rng.uniform(-0.2, 0.2, (2, 2)).astype(np.float32)
        obs, _, _, truncated, info = vector.step(actions)
        one, *_ = single.step(actions[0])
        if step < 59:
            assert np.array_equal(obs[0], one)
    assert truncated.all() and np.array_equal(info["final_obs"][0], one) and one[3] == pytest.approx(0.2)
    assert not np.isfinite(vector.single_observation_space.high).any() and single.observation_space.shape == (13,)


def test_the_speed_frame_rescales_speeds_and_integrals_by_hand():
    """k = |v_r| / 0.2 m/s (at least 0.25): speeds divided by k, integrals multiplied, errors kept; actions times k."""
    from wmr_gym.envs.observation import feature_names, speed_frame_action, speed_frame_observation

    features = feature_names(("wheel_speeds", "last_action", "error_integral", "fine_error"))
    obs = np.array([0.1, -0.2, 0.3, -0.3, 0.6, -0.6, -0.9, -0.75, 0.3, 0.02, -0.04, 0.4, -0.5], np.float32)  # k 1.5
    expected = np.array([0.1, -0.2, 0.3, -0.2, 0.4, -0.4, -0.6, -0.5, 0.2, 0.03, -0.06, 0.4, -0.5], np.float32)
    assert speed_frame_observation(obs, features) == pytest.approx(expected, rel=1e-6)
    assert speed_frame_action(np.array([0.2, -0.4], np.float32), obs) == pytest.approx([0.3, -0.6], rel=1e-6)
    stopped = obs.copy()
    stopped[3] = 0.0  # a reference that stops: k is held at its floor, 0.05 / 0.2
    assert speed_frame_observation(stopped, features)[4] == pytest.approx(0.6 / 0.25)


@pytest.mark.slow
def test_a_short_run_evaluates_five_times_and_trains_the_budget_its_bar_shows(tmp_path):
    """Without --eval-freq a run evaluates every fifth of its budget (at most every 100,000 steps), and the budget
    is rounded up to whole rollouts, which is what SB3 trains and so what the progress bar counts to."""
    from tests.conftest import CONFIGS, train_tiny
    from wmr_gym.rl.training import TrainConfig, resolve

    plan = resolve(TrainConfig(config_file=CONFIGS / "ppo.yml", timesteps=1500, n_envs=4))
    assert plan["timesteps"] == 2048 and plan["eval_freq"] == 300  # 4 robots x 256 steps a rollout
    assert resolve(TrainConfig(config_file=CONFIGS / "ppo.yml", timesteps=10**6))["eval_freq"] == 100_000
    manifest = train_tiny(tmp_path / "run", timesteps=1500, eval_freq=None)
    assert manifest.timesteps == plan["timesteps"]
    curve = np.genfromtxt(tmp_path / "run" / "validation.csv", delimiter=",", names=True)
    assert len(curve) >= 5


@pytest.mark.parametrize("config", sorted(p.name for p in (ROOT / "agents" / "configs").glob("*.yml")
                                          if p.name != "distill_mpc.yml"))  # fmt: skip
def test_every_shipped_config_resolves_and_makes_its_training_env(config):
    """Each config's section, residual options and budget resolve, and its env (with its env_kwargs: the wide
    references of the supervisor's training-time mechanism among them) is made and steps."""
    from wmr_gym.rl.training import TrainConfig, resolve

    algo = "sac" if config.startswith("sac") else "ppo"
    plan = resolve(TrainConfig(config_file=ROOT / "agents" / "configs" / config, algo=algo))
    assert plan["timesteps"] >= 1_000_000 and plan["n_envs"] >= 1
    env = gym.make("WMRTrackRandom-v0", **dict(plan["run"].get("env_kwargs") or {}))
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(env.step(env.action_space.sample())[0])


def test_rl_zoos_linear_schedules_decay_to_zero_and_bad_ones_are_refused():
    """``learning_rate: lin_6e-4`` (rl-zoo3's format) falls linearly from 6e-4 at the start to 0 at the end."""
    from wmr_gym.rl.training import split_config

    _, algo = split_config({"learning_rate": "lin_6e-4", "clip_range": "lin_0.2", "n_steps": 32})
    assert algo["learning_rate"](1.0) == pytest.approx(6e-4) and algo["learning_rate"](0.25) == pytest.approx(1.5e-4)
    assert algo["clip_range"](0.0) == 0.0 and algo["n_steps"] == 32
    for text in ("lin_", "lin_-1", "lin_nan", "cos_3e-4", "3e-4x"):
        with pytest.raises(ValueError, match="learning_rate must be a positive number or 'lin_<positive number>'"):
            split_config({"learning_rate": text})


def test_a_fused_optimizer_takes_the_same_steps_as_sb3s_adam():
    """``fused_optimizer: true`` fuses Adam into one kernel: the same update (SB3's eps = 1e-5 for PPO kept), to
    float rounding, after a few gradient steps; a value that is not a boolean is refused by name."""
    import torch

    from tests.conftest import CONFIGS
    from wmr_gym.rl.training import TrainConfig, build_model, resolve

    weights = {}
    for fused in (False, True):
        config = TrainConfig(config_file=CONFIGS / "ppo.yml", timesteps=256, eval_freq=0, verbose=False,
                             hyperparameters={"n_envs": 2, "n_steps": 64, "batch_size": 64, "n_epochs": 2,
                                              "fused_optimizer": fused})  # fmt: skip
        model, train_env, eval_env = build_model(config, resolve(config))
        assert model.policy.optimizer.defaults["eps"] == 1e-5
        assert bool(model.policy.optimizer.defaults.get("fused")) is fused
        model.learn(256)
        weights[fused] = torch.cat([p.detach().flatten() for p in model.policy.parameters()])
        train_env.close()
        eval_env.close()
    assert (weights[True] - weights[False]).abs().max() < 1e-6
    from wmr_gym.rl.training import fused_policy_kwargs

    # SB3's own defaults where none are given (PPO's eps, SAC's none), a config's own arguments kept
    assert fused_policy_kwargs("sac", None) == {"optimizer_kwargs": {"fused": True}}
    assert fused_policy_kwargs("ppo", {"net_arch": [8], "optimizer_kwargs": {"eps": 1e-7}}) == {
        "net_arch": [8], "optimizer_kwargs": {"eps": 1e-7, "fused": True}}
    with pytest.raises(ValueError, match="fused_optimizer must be true or false"):
        resolve(TrainConfig(config_file=CONFIGS / "ppo.yml", hyperparameters={"fused_optimizer": "yes"}))
