"""Every input the public API takes either works or is refused clearly (hypothesis, plus a regression per case).

"Works": every observation lies in ``observation_space``, every reward and info value is finite. "Refused": a
ValueError or TypeError (or gymnasium's ResetNeeded for a call-order mistake) whose message names the input.
"""

from __future__ import annotations

import math
import sys

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import wmr_gym  # noqa: F401
from wmr_gym.controllers import KanayamaController, SlidingModeController
from wmr_gym.model.disturbances import DISTURBANCE_NAMES
from wmr_gym.model.params import PARAM_NAMES
from wmr_gym.model.references import ConstantVelocityReference, PathReference, RandomReference

REFUSALS = (ValueError, TypeError)
# derandomized: CI runs the same examples every time (a search that varies per run would make CI flaky); the
# examples still cover NaN, infinities, extremes, NumPy scalars, strings, None and wrong shapes
SETTINGS = settings(max_examples=150, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])

odd_numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, width=64),
    st.floats(min_value=-1e3, max_value=1e3),
    st.integers(min_value=-10**6, max_value=10**6),
    st.floats(min_value=1e-3, max_value=10.0).map(np.float32),
    st.integers(min_value=0, max_value=5000).map(np.int64),
    st.booleans(),
)
odd_values = st.one_of(
    odd_numbers,
    st.text(max_size=4),
    st.none(),
    st.tuples(odd_numbers, odd_numbers),
    st.tuples(odd_numbers),
    st.lists(odd_numbers, max_size=3),
)
ENV_ARGUMENTS = (*PARAM_NAMES, *DISTURBANCE_NAMES, "lost_distance_m", "start", "reward_weights", "disturbance",
                 "extra_observations", "reference")  # fmt: skip


def assert_works(env, steps: int = 5, seed: int = 0) -> None:
    obs, info = env.reset(seed=seed)
    assert env.observation_space.contains(obs), obs
    rng = np.random.default_rng(seed)
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        assert env.observation_space.contains(obs), obs
        assert math.isfinite(reward)
        for key, value in info.items():
            assert np.all(np.isfinite(np.asarray(value, dtype=np.float64))), key
        if terminated or truncated:
            break


def assert_names_one_of(exc: BaseException, names) -> None:
    message = str(exc)
    assert any(name in message for name in names), f"{message!r} names none of {names}"


@SETTINGS
@given(st.dictionaries(st.sampled_from(ENV_ARGUMENTS), odd_values, min_size=1, max_size=3))
def test_any_make_arguments_work_or_are_refused_by_name(kwargs):
    try:
        env = gym.make("WMRTrack-v0", **kwargs)
    except REFUSALS as exc:
        assert_names_one_of(exc, list(kwargs) + ["reference", "motors cannot follow", "wheel speed"])
        return
    assert_works(env)


@SETTINGS
@given(st.dictionaries(st.sampled_from(("start", "strat", "reset_mask", "seed", "Start")), odd_values, max_size=2))
def test_any_reset_options_work_or_are_refused_by_name(options):
    env = gym.make("WMRTrack-v0")
    try:
        env.reset(seed=0, options=options)
    except REFUSALS as exc:
        assert_names_one_of(exc, ["options", *options])
        return
    assert set(options) <= {"start"}


actions = st.one_of(
    st.lists(odd_numbers, min_size=0, max_size=4),
    st.tuples(st.floats(-5, 5), st.floats(-5, 5)),
    st.text(max_size=3),
    st.none(),
    st.lists(st.floats(-2, 2), min_size=2, max_size=2).map(lambda a: np.array(a, dtype=np.float32)),
    st.lists(st.integers(-3, 3), min_size=2, max_size=2).map(np.array),
)


@SETTINGS
@given(st.lists(actions, min_size=1, max_size=5))
def test_any_actions_work_or_are_refused(sequence):
    env = gym.make("WMRTrack-v0")
    env.reset(seed=0)
    for action in sequence:
        try:
            obs, reward, *_ = env.step(action)
        except REFUSALS as exc:
            assert "action" in str(exc)
            continue
        assert env.observation_space.contains(obs) and math.isfinite(reward)


observations = st.one_of(
    st.lists(odd_numbers, min_size=0, max_size=7),
    st.lists(st.floats(-3, 3), min_size=5, max_size=5),
    st.lists(st.floats(allow_nan=False, allow_infinity=False), min_size=5, max_size=5),
)


@SETTINGS
@given(observations, st.sampled_from((SlidingModeController, KanayamaController)))
def test_controllers_act_in_the_box_or_refuse(observation, controller):
    policy = controller().with_limits(0.387, 8.6)
    try:
        action, _ = policy.predict(observation)
    except REFUSALS as exc:
        assert "observation" in str(exc)
        return
    assert np.all(np.isfinite(action)) and np.all(np.abs(action) <= 1.0)


@SETTINGS
@given(st.dictionaries(st.sampled_from(("c1", "eta1", "eta2", "delta1", "delta2", "min_denominator")), odd_numbers,
                       min_size=1, max_size=2))  # fmt: skip
def test_smc_gains_work_or_are_refused_by_name(gains):
    try:
        controller = SlidingModeController(**gains).with_limits(0.387, 8.6)
    except REFUSALS as exc:
        assert_names_one_of(exc, list(gains))
        return
    action, _ = controller.predict(np.array([0.2, 0.3, 0.7, 0.25, 0.5]))
    assert np.all(np.isfinite(action))


@SETTINGS
@given(odd_numbers, odd_numbers, odd_values)
def test_reference_constructors_work_or_are_refused_by_name(a, b, reverse):
    for build, names in (
        (lambda: ConstantVelocityReference(a, b), ("v_r_m_per_s", "w_r_rad_per_s")),
        (lambda: RandomReference(a, b, reverse=reverse), ("v_mean_m_per_s", "v_ripple_m_per_s", "reverse")),
    ):
        try:
            reference = build()
        except REFUSALS as exc:
            assert_names_one_of(exc, names)
            continue
        rows = reference.tabulate(np.linspace(0.0, 20.0, 50))
        assert np.all(np.isfinite(rows))


@SETTINGS
@given(st.one_of(st.integers(-3, 10), st.floats(-1, 10), st.lists(st.integers(0, 5), max_size=4), st.text(max_size=2),
                 st.none()))  # fmt: skip
def test_vector_seeds_work_or_are_refused_by_name(seed):
    venv = gym.make_vec("WMRTrack-v0", num_envs=3)
    try:
        obs, _ = venv.reset(seed=seed)
    except REFUSALS as exc:
        assert "seed" in str(exc)
        return
    assert venv.observation_space.contains(obs)


# Regressions: each case the battery of issue 12 found -------------------------------------------------------
@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"physics_dt_s": 1e-9}, "physics_dt_s"),
        ({"control_dt_s": 1e9}, "control_dt_s"),
        ({"com_offset_m": (1e9, 0.0)}, "com_offset_m"),
        ({"actuation_delay_steps": 10**7}, "actuation_delay_steps"),
        ({"setpoint_limit_fraction": "0.5"}, "setpoint_limit_fraction"),
        ({"reward_weights": ("a", 0, 0)}, "reward_weights"),
        ({"wheel_separation_scale": 1e9}, "wheel_separation_scale"),
        ({"payload_offset_m": 0.1}, "payload_offset_m"),
        ({"com_offset_m": 0.1}, "com_offset_m"),
        ({"supply_voltage_v": 6.0, "reference": "random"}, "motors cannot follow"),
    ],
)
def test_regressions_refused_with_the_name(kwargs, name):
    with pytest.raises(REFUSALS, match=name):
        gym.make("WMRTrack-v0", **kwargs)


@pytest.mark.parametrize("name", ["motor_gain_scale", "motor_time_constant_scale", "wheel_radius_scale"])
def test_one_number_stands_for_both_wheels(name):
    env = gym.make("WMRTrack-v0", **{name: 1.02})
    assert getattr(env.unwrapped.disturbance_model.fixed, name) == (1.02, 1.02)
    assert_works(env)


def test_numpy_scalars_are_accepted_where_numbers_are():
    env = gym.make("WMRTrack-v0", mass_kg=np.float32(0.5), lost_distance_m=np.float64(1.0), friction=np.int64(1))
    assert env.unwrapped.params.mass_kg == 0.5 and type(env.unwrapped.params.mass_kg) is float
    assert_works(env)
    ConstantVelocityReference(np.float32(0.25), np.float64(0.5))
    RandomReference(np.float32(0.2), np.float32(0.1), np.float32(1.0))


def test_call_order_mistakes_say_to_reset_first():
    env = gym.make("WMRTrack-v0").unwrapped
    with pytest.raises(gym.error.ResetNeeded, match="reset"):
        env.step(np.zeros(2, np.float32))
    venv = gym.make_vec("WMRTrack-v0", num_envs=2)
    with pytest.raises(gym.error.ResetNeeded, match="reset"):
        venv.step(np.zeros((2, 2), np.float32))
    with pytest.raises(ValueError, match="first reset must reset every robot"):
        venv.reset(seed=0, options={"reset_mask": np.array([True, False])})


def test_reset_options_typos_and_types():
    env = gym.make("WMRTrack-v0")
    with pytest.raises(ValueError, match="'strat'.*allowed: start"):
        env.reset(options={"strat": "paper"})
    with pytest.raises(TypeError, match="options must be a dict"):
        env.reset(options="paper")
    venv = gym.make_vec("WMRTrack-v0", num_envs=3)
    with pytest.raises(TypeError, match="seed must be"):
        venv.reset(seed="3")
    venv.reset(seed=3.0)  # a whole number as a float: robot i gets seed 3 + i


def test_controllers_refuse_what_would_give_nan_or_zero():
    with pytest.raises(ValueError, match="min_denominator"):
        SlidingModeController(min_denominator=math.inf)
    with pytest.raises(ValueError, match="max_linear_speed_m_per_s"):
        SlidingModeController().with_limits(math.inf, math.inf)
    controller = SlidingModeController().with_limits(0.387, 8.6)
    for bad in ([math.nan, 0, 0, 0.25, 0.5], [0, math.inf, 0, 0.25, 0.5], [0, 1e200, 0, 0.25, 0.5]):
        with pytest.raises(ValueError, match="observation"):
            controller.predict(np.array(bad))


def test_references_refuse_what_is_not_a_path():
    for path in ("x", None):
        with pytest.raises(TypeError, match="path"):
            PathReference(path)

    def standing(t):
        zeros = np.zeros((len(t), 2))
        return zeros, zeros, zeros

    with pytest.raises(ValueError, match="p'\\(t\\) != 0"):
        PathReference(standing)
    with pytest.raises(TypeError, match="reverse"):
        RandomReference(reverse="no")


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"policy": None}, "policy must be a name or run folder"),
        ({"policy": lambda obs: obs}, "policy must be a name or run folder"),
        ({"env_id": "CartPole-v1"}, "env_id must be a WMRTrack id"),
        ({"seeds": "012"}, "seeds must be a sequence"),
        ({"seeds": 3}, "seeds must be a sequence"),
        ({"seeds": [1.5]}, r"seeds\[0\] must be a whole number >= 0"),
        ({"seeds": [-1]}, r"seeds\[0\] must be a whole number >= 0"),
        ({"max_steps": -1}, "max_steps must be a whole number in \\[1, 1000000\\]"),
        ({"max_steps": 0}, "max_steps must be a whole number in \\[1, 1000000\\]"),
        ({"max_steps": 10**9}, "max_steps must be a whole number in \\[1, 1000000\\], got 1000000000"),  # ran days
        ({"seeds": []}, "seeds must hold at least one seed"),
    ],
)
def test_evaluate_refuses_bad_arguments_by_name(kwargs, message):
    from wmr_gym.experiments.rollouts import evaluate

    arguments = {"policy": "smc", "env_id": "WMRTrack-v0", "seeds": [0], "max_steps": 5, **kwargs}
    with pytest.raises((ValueError, TypeError), match=message):
        evaluate(**arguments)


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"env_id": "CartPole-v1"}, "env_id must be a WMRTrack id"),
    ({"states_per_round": 10**12}, "states_per_round must be a whole number in \\[1, 10000000\\]"),
    ({"n_envs": 10**6}, "n_envs must be a whole number in \\[1, 65536\\]"),
    ({"name": ""}, "name must be None or a run name"), ({"name": "a/b"}, "name must be None or a run name"),
    ({"name": ".."}, "name must be None or a run name"),
])  # fmt: skip
def test_a_distillation_and_a_run_refuse_what_would_never_finish_or_write_elsewhere(kwargs, message):
    """DistillConfig: a foreign env, 1e12 labels a round or a million robots (accepted, then days or all the memory),
    a name that is no folder name (an empty one wrote into agents/runs/ under the default name); TrainConfig's name
    alike."""
    from wmr_gym.rl.distill import DistillConfig
    from wmr_gym.rl.training import TrainConfig

    with pytest.raises(ValueError, match=message):
        DistillConfig(config_file="agents/configs/distill_mpc.yml", **kwargs)
    if "name" in kwargs:
        with pytest.raises(ValueError, match=message):
            TrainConfig(config_file="agents/configs/ppo.yml", name=kwargs["name"])


def test_seed_spread_names_a_metric_the_rows_do_not_hold():
    from wmr_gym.experiments.rollouts import seed_spread

    rows = [{"training_seed": 0, "rms_position_error_m": 0.1}, {"training_seed": 1, "rms_position_error_m": 0.2}]
    assert seed_spread(rows)["mean"] == pytest.approx(0.15)
    with pytest.raises(ValueError, match="metric 'nope' is not in the rows .* hold \\['rms_position_error_m'"):
        seed_spread(rows, metric="nope")


def test_run_episode_refuses_a_negative_or_unbounded_max_steps():
    from wmr_gym.experiments.rollouts import run_episode
    from wmr_gym.rl.policies import load_policy

    env = gym.make("WMRTrack-v0")
    for bad in (-1, 10**9, 2.5):
        with pytest.raises(ValueError, match="max_steps must be a whole number in \\[0, 1000000\\]"):
            run_episode(env, load_policy("smc"), 0, max_steps=bad)
    env.close()


def test_evaluate_takes_whole_valued_seeds_of_any_sequence():
    import numpy as np

    from wmr_gym.experiments.rollouts import evaluate

    results = evaluate("smc", "WMRTrack-v0", seeds=np.arange(2), max_steps=3.0)
    assert [r["seed"] for r in results] == [0, 1] and evaluate("smc", seeds=[2.0], max_steps=3)[0]["seed"] == 2


JSON_VALUES = st.recursive(
    st.none() | st.booleans() | st.integers(-10**6, 10**6) | st.floats(allow_nan=False) | st.text(max_size=8),
    lambda children: st.lists(children, max_size=3) | st.dictionaries(st.text(max_size=6), children, max_size=3),
    max_leaves=6,
)


@SETTINGS
@given(changes=st.dictionaries(st.sampled_from(["name", "algo", "env_kwargs", "residual", "observation",
                                                "observation_features", "normalized", "files", "timesteps",
                                                "seed", "schema_version", "wall_time_s", "unknown_field"]),
                               JSON_VALUES, max_size=4))  # fmt: skip
def test_any_manifest_reads_or_is_refused_by_field(changes):
    """RunManifest.from_dict on a valid manifest with random fields replaced: it reads, or a ValueError names the
    field; never another exception (which would surface later, at predict)."""
    from wmr_gym.rl.manifest import RunManifest

    data = {"name": "run", "algo": "ppo", **changes}
    try:
        manifest = RunManifest.from_dict(data, "manifest.json")
    except ValueError as exc:
        assert "manifest" in str(exc)
        named = [key for key in changes if f"'{key}'" in str(exc) or key in str(exc)]
        assert named or "schema_version" in str(exc), str(exc)
    else:
        assert manifest.algo in ("ppo", "sac") and isinstance(manifest.name, str)


@SETTINGS
@given(cells=st.dictionaries(st.sampled_from(["random/none", "circle_tight/randomized", "other"]),
                             st.one_of(JSON_VALUES, st.fixed_dictionaries(
                                 {"rms_m": JSON_VALUES, "last_5s_m": JSON_VALUES}, optional={"lost": JSON_VALUES})),
                             max_size=3))  # fmt: skip
def test_any_validation_cells_score_or_are_refused_by_policy_cell_and_field(cells):
    """studies/validation_scores.py on a candidate's cells drawn at random (as a validation.json might hold them):
    finite scores, or a ValueError naming the candidate; never another exception."""
    validation_scores = _script("studies", "validation_scores").validation_scores
    reference = {c: {"rms_m": 0.1, "last_5s_m": 0.002} for c in ("random/none", "circle_tight/randomized")}
    try:
        scores = validation_scores(reference, {"cand:0": cells})
    except ValueError as exc:
        assert str(exc).startswith("cand:0"), str(exc)
    else:
        assert all(np.isfinite(scores["cand"][k]) and scores["cand"][k] > 0 for k in ("rms", "steady_state"))


def _script(folder: str, name: str):
    """A script's module, imported in-process from its folder (its own parser, without running it)."""
    import importlib
    import sys
    from pathlib import Path

    path = str(Path(__file__).resolve().parents[2] / folder)
    if path not in sys.path:
        sys.path.insert(0, path)
    return importlib.import_module(name)


NUMBERS = st.one_of(st.integers(-5, 10**7).map(str), st.sampled_from(["", "x", "1e3", "2.5", "-0", "nan", "inf"]))
# script -> (folder, module, the options drawn, arguments always given, a check of what it accepted)
CLIS = {
    "train": ("agents", "train", ("--timesteps", "--n-envs", "--eval-freq", "--seed"), [],
              lambda a: a.timesteps >= 1 and a.n_envs >= 1 and a.eval_freq >= 0 and a.seed >= 0),
    "sweep": ("agents", "sweep", ("--timesteps", "--eval-freq", "--num-cpus", "--cpus-per-trial"),
              ["--config", "agents/configs/ppo.yml"],
              lambda a: a.timesteps >= 1 and a.eval_freq >= 0 and a.num_cpus >= a.cpus_per_trial >= 1),
    "distill": ("agents", "distill", ("--rounds", "--states-per-round", "--epochs", "--holdout"),
                ["--out", "/nonexistent/wmr-test-run"],
                lambda a: a.rounds >= 1 and a.states_per_round >= 1 and a.epochs >= 1 and 0 <= a.holdout <= 0.5),
    "smc": ("baselines", "smc", ("--seconds", "--seed", "--video-every", "--video-shrink"), [],
            lambda a: 0 < a.seconds <= 3600 and a.seed >= 0 and 1 <= a.video_every and 1 <= a.video_shrink),
    "compare": ("benchmarks", "compare", ("--episodes", "--workers", "--seconds"), ["--policies", "smc"],
                lambda a: 1 <= a.episodes <= 1000 and 1 <= a.workers and 0 < a.seconds <= 3600),
    # the scripts whose parser lives inside main(argv): read by _parsed, which stops main after parsing
    "tune": ("baselines", "tune", ("--trials", "--seed", "--concurrent"), [],
             lambda a: 1 <= a.trials <= 100_000 and a.seed >= 0 and 1 <= a.concurrent <= 256),
    "bench_env": ("benchmarks", "bench_env", ("--seconds", "--rounds", "--round-seconds"), [],
                  lambda a: 0 < a.seconds <= 3600 and 1 <= a.rounds and 0 < a.round_seconds <= 600),
    "bench_training": ("benchmarks", "bench_training", ("--steps", "--threads"), [],
                       lambda a: a.steps >= 1 and 1 <= a.threads <= 256),
    "bench_sweep": ("benchmarks", "bench_sweep", ("--timesteps",), [], lambda a: a.timesteps >= 1),
    "bench_trees": ("benchmarks", "bench_trees", ("--rounds", "--seconds"), [".", "."],
                    lambda a: 1 <= a.rounds and 0 < a.seconds <= 3600),
    "supervisor": ("studies", "supervisor", ("--seeds", "--episodes"), [],
                   lambda a: 1 <= a.seeds <= 100 and 1 <= a.episodes),
    "student_fade": ("studies", "student_fade", ("--episodes", "--fades", "--fade-start-m", "--seeds"), [],
                     lambda a: 1 <= a.episodes <= 256 and all(0 < f <= 1 for f in a.fades)
                     and 0 <= a.fade_start_m <= 0.5 and all(0 <= k <= 99 for k in a.seeds)),
    "student_validation": ("studies", "student_validation", ("--episodes",), [],
                           lambda a: 1 <= a.episodes <= 100),
}  # fmt: skip


def _parsed(script, argv: list[str]):
    """The namespace ``script``'s parser makes of ``argv``: its parse_args(argv), or its main(argv) stopped right
    after its parser accepted them (SystemExit 2 where the parser refuses)."""
    from tests.docs_commands import Parsed, stopping_after_parsing

    if hasattr(script, "parse_args"):
        return script.parse_args(argv)
    program = sys.argv[0]
    sys.argv[0] = script.__file__  # the parser's prog, as ``python script.py`` gives it
    try:
        with stopping_after_parsing():
            script.main(argv)
    except Parsed as parsed:
        return parsed.namespace
    finally:
        sys.argv[0] = program
    raise AssertionError(f"{script.__name__}.main returned without parsing its arguments")


@pytest.mark.parametrize("cli", list(CLIS))
@SETTINGS
@given(data=st.data())
def test_every_clis_numbers_parse_or_exit_2_in_one_line(cli, data):
    import contextlib
    import io

    folder, module, options, fixed, accepted = CLIS[cli]
    script = _script(folder, module)
    values = data.draw(st.lists(NUMBERS, min_size=len(options), max_size=len(options)))
    argv = fixed + [item for name, value in zip(options, values, strict=True) for item in (name, value)]
    stderr = io.StringIO()
    try:
        with contextlib.redirect_stderr(stderr):
            args = _parsed(script, argv)
    except SystemExit as stop:
        assert stop.code == 2
        lines = stderr.getvalue().strip().splitlines()
        assert lines[-1].startswith(f"{module}.py: error: ") and "Traceback" not in stderr.getvalue()
    else:
        assert accepted(args)


# every folder a script writes into: (folder, module, option, the other arguments it needs)
FOLDER_OPTIONS = [
    ("agents", "distill", "--out", []), ("agents", "distill", "--out-dir", []),
    ("agents", "sweep", "--out", ["--config", "agents/configs/ppo.yml"]), ("agents", "train", "--out", []),
    ("baselines", "smc", "--out", []), ("baselines", "tune", "--out", []),
    ("benchmarks", "bench_controllers", "--out", []), ("benchmarks", "bench_env", "--out", []),
    ("benchmarks", "bench_sweep", "--out", []), ("benchmarks", "bench_training", "--out", []),
    ("benchmarks", "compare", "--out", []), ("benchmarks", "compare", "--cache", []),
    ("benchmarks", "deployment", "--out", []), ("benchmarks", "mcu_cost", "--out", []),
    ("studies", "student_fade", "--out", []), ("studies", "student_fade", "--write-agent", []),
    ("studies", "student_validation", "--out", ["--policies", "smc"]), ("studies", "supervisor", "--out", []),
    ("benchmarks", "supervisor_report", "--out", []),
]


@pytest.mark.parametrize(("folder", "module", "option", "fixed"), FOLDER_OPTIONS)
def test_every_output_folder_refuses_an_existing_file_in_one_line(folder, module, option, fixed, tmp_path, capsys):
    """A folder option given a file: refused by argparse before any work (it was a FileExistsError traceback when
    the work was done and its results were to be written); the file is untouched."""
    afile = tmp_path / "afile"
    afile.write_text("mine")
    with pytest.raises(SystemExit) as stop:
        _parsed(_script(folder, module), [*fixed, option, str(afile)])
    err = capsys.readouterr().err.strip().splitlines()
    assert stop.value.code == 2 and err[-1] == (f"{module}.py: error: argument {option}: must name a folder (new or "
                                                f"existing), got the file {str(afile)!r}")  # fmt: skip
    assert afile.read_text() == "mine"


@pytest.mark.parametrize("script", ["train", "distill", "sweep"])
@pytest.mark.parametrize(("content", "message"), [
    ("[1, 2]\n", "an rl-zoo3 config is a mapping of env ids to sections, got list"),
    ("a: [\n", "cannot read the config .*: while parsing a flow node"),
    (b"\xd0\xff\x00", "cannot read the config .*: 'utf-8' codec can't decode"),
    ("WMRTrackRandom-v0: [1]\n", "the section 'WMRTrackRandom-v0' must be a mapping of hyperparameters, got list"),
])  # fmt: skip
def test_a_config_that_is_not_an_rl_zoo3_mapping_is_one_line(script, content, message, tmp_path, capsys, monkeypatch):
    """train, distill and sweep on a YAML list, broken YAML, a binary file or a section that is not a mapping: one
    line (the broken YAML's error was several lines, the sweep's a traceback), exit status 2, nothing run."""
    import re

    config = tmp_path / "config.yml"
    (config.write_bytes if isinstance(content, bytes) else config.write_text)(content)
    argv = ["--config", str(config), "--out", str(tmp_path / "out")]
    module = _script("agents", script)
    if script == "sweep":  # its trials' checks, before Ray: the sections are read there
        import ray

        def no_ray(*args, **kwargs):
            raise AssertionError("Ray was started")

        monkeypatch.setattr(ray, "init", no_ray)
        argv += ["--seeds", "0"]
    try:
        code = module.main(argv)
    except SystemExit as stop:
        code = stop.code
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and re.search(message, err[-1]) and err[-1].startswith(f"{script}.py: error: "), err
    assert not (tmp_path / "out").exists()


POLICY_TEXT = st.one_of(st.text(max_size=12), st.sampled_from(["", " ", "smc ", "SMC", "mpc", "ppo/seed_99", "/",
                                                                "agents", "../x", "smc\x00", "residual_ppo:9"]))


@SETTINGS
@given(policy=POLICY_TEXT, fixed=st.booleans(), onnx=st.booleans())
def test_the_exports_command_line_refuses_any_odd_policy_in_one_line(policy, fixed, onnx, tmp_path_factory):
    """python -m wmr_gym.export with a policy that is not one: exit status 2, one line naming it, nothing written."""
    import contextlib
    import io

    from wmr_gym.export.api import main
    from wmr_gym.rl.policies import shipped_agents

    if policy in ("smc", "kanayama", "smc_tuned", "kanayama_tuned", "kanayama_tuned_ahead", "feedforward",
                  *shipped_agents()):  # fmt: skip
        return  # real policies (exported elsewhere): a generated "sac" is one
    out = tmp_path_factory.mktemp("export") / "out"
    argv = ["--out", str(out), *(["--fixed-point"] if fixed else []), *(["--onnx"] if onnx else []), "--", policy]
    stderr = io.StringIO()
    with contextlib.redirect_stderr(stderr), contextlib.redirect_stdout(io.StringIO()):
        try:
            main(argv)
        except SystemExit as stop:
            assert stop.code == 2, stderr.getvalue()
        else:
            raise AssertionError(f"accepted {policy!r}")
    lines = stderr.getvalue().strip().splitlines()
    assert lines[-1].startswith("python -m wmr_gym.export: error: ") and "Traceback" not in stderr.getvalue()
    assert not out.exists() or not any(out.iterdir())


def test_the_exports_out_must_be_a_folder_it_can_write(tmp_path, capsys):
    """--out naming a file, or a folder that cannot be made: one line naming --out, exit status 2 (they were a
    FileExistsError and a FileNotFoundError traceback); the file is left as it was."""
    from wmr_gym.export.api import main

    afile = tmp_path / "afile"
    afile.write_text("mine")
    for out, message in ((afile, "--out must name a folder (new or existing), got the file"),
                         ("/proc/wmr-gym-cannot-make-this", "--out '/proc/wmr-gym-cannot-make-this': ")):
        with pytest.raises(SystemExit) as stop:
            main(["smc", "--out", str(out)])
        err = capsys.readouterr().err
        assert stop.value.code == 2 and message in err and "Traceback" not in err
    assert afile.read_text() == "mine"


def test_an_agents_seed_is_a_whole_number_named_as_such():
    from wmr_gym.rl.policies import load_policy

    one = load_policy("residual_ppo_tuned_frames", seed=1)
    assert load_policy("residual_ppo_tuned_frames", seed=1.0).name == one.name
    with pytest.raises(TypeError, match="seed must be a whole number >= 0"):
        load_policy("residual_ppo_tuned_frames", seed=True)
    with pytest.raises(ValueError, match="seed must be a whole number >= 0, got 1.5"):
        load_policy("residual_ppo_tuned_frames", seed=1.5)


@pytest.mark.parametrize("config_file", [None, 3, "agents/configs/no_such.yml"])
def test_a_distillation_or_training_without_a_config_file_is_refused_by_name(config_file):
    from wmr_gym.rl.distill import DistillConfig
    from wmr_gym.rl.training import TrainConfig, resolve

    with pytest.raises(ValueError, match="config_file must be the path of an rl-zoo3 YAML file"):
        DistillConfig(config_file=config_file)
    with pytest.raises(REFUSALS, match="config_file must be|cannot read the config"):
        resolve(TrainConfig(config_file=config_file))


@pytest.mark.parametrize(("entries", "message"), [
    ({"stagger_episodes": "maybe"}, "stagger_episodes must be true or false"),
    ({"critic_warmup_steps": -1}, "critic_warmup_steps must be a whole number >= 0"),
    ({"critic_warmup_steps": "x"}, "critic_warmup_steps must be a whole number >= 0"),
    ({"critic_warmup_steps": True}, "critic_warmup_steps must be a whole number >= 0"),
    ({"log_std_schedule": -1.0}, "log_std_schedule must be \\[start, end\\], two log"),
    ({"log_std_schedule": [-1.0, "x"]}, "log_std_schedule must be \\[start, end\\], numbers in \\[-5, 1\\]"),
    ({"log_std_schedule": [-1.0, float("nan")]}, "log_std_schedule must be \\[start, end\\], numbers in"),
    ({"log_std_schedule": [-1.0, -9.0]}, "log_std_schedule must be \\[start, end\\], numbers in"),
    ({"n_envs": None}, "n_envs must be a whole number in \\[1, 65536\\]"),
    ({"n_timesteps": 2.5}, "n_timesteps must be a whole number"),
    ({"policy": "CnnPolicy"}, "policy must be 'MlpPolicy'"),
    ({"normalize": {"nosuch": 1}}, "normalize takes VecNormalize's options"),
    ({"normalize": 3}, "normalize must be true, false or a mapping"),
    ({"env_kwargs": [1]}, "env_kwargs must be a mapping"),
    ({"env_wrapper": 1}, "env_wrapper must be rl-zoo3's list"),
    ({"env_wrapper": [{"wmr_gym.rl.residual.ResidualControl": {"scale": "x"}}]}, "env_wrapper: the ResidualControl"),
    ({"env_wrapper": [{"wmr_gym.rl.residual.ResidualControl": {"fade_m": "a"}}]},
     "env_wrapper: the ResidualControl .* fade_m must be a real number > 0 m"),
    ({"env_wrapper": [{"wmr_gym.rl.residual.ResidualControl": {"fade_m": 0.3, "fade_start_m": 0.5}}]},
     "fade_start_m must be in \\[0, 0.3\\) m, got 0.5"),
    ({"policy_kwargs": {"net_arc": [64]}}, "policy_kwargs takes ActorCriticPolicy's arguments"),
])  # fmt: skip
def test_wmr_gyms_own_config_keys_are_checked_by_name_before_training(entries, message):
    from wmr_gym.rl.training import TrainConfig, resolve

    with pytest.raises(ValueError, match=message):
        resolve(TrainConfig(config_file="agents/configs/ppo.yml", hyperparameters=entries))


@pytest.mark.parametrize(("algo", "config", "entries", "message"), [
    ("ppo", "ppo", {"nosuchkey": 1}, "'nosuchkey' is not a PPO argument; PPO takes"),
    ("ppo", "ppo", {"n_step": 64}, "did you mean 'n_steps'"),
    ("sac", "ppo", {}, "'gae_lambda' is not a SAC argument \\(it is a PPO one: .* pass --algo ppo"),
    ("ppo", "ppo", {"seed": 3}, "seed is set by train.py"),
    ("ppo", "ppo", {"n_steps": -1}, "n_steps must be a whole number >= 1, got -1"),
    ("ppo", "ppo", {"batch_size": 1}, "batch_size must be a whole number >= 2"),
    ("ppo", "ppo", {"n_epochs": 0}, "n_epochs must be a whole number >= 1"),
    ("ppo", "ppo", {"gamma": 1.5}, "gamma must be in \\(0, 1\\], got 1.5"),
    ("ppo", "ppo", {"gamma": "0.9"}, "gamma must be a real number"),
    ("ppo", "ppo", {"clip_range": 0}, "clip_range must be in \\(0, 10\\]"),
    ("ppo", "ppo", {"ent_coef": float("nan")}, "ent_coef must be a finite number"),
    ("ppo", "ppo", {"target_kl": -0.01}, "target_kl must be in \\(0, 10\\]"),
    ("sac", "sac", {"gradient_steps": 0}, "gradient_steps must be a whole number >= 1"),
    ("sac", "sac", {"tau": 0}, "tau must be in \\(0, 1\\]"),
    ("sac", "sac", {"ent_coef": "auto_x"}, "ent_coef must be a number >= 0, 'auto' or 'auto_<positive number>'"),
])  # fmt: skip
def test_the_algorithms_arguments_are_checked_by_name_before_sb3_sees_them(algo, config, entries, message):
    """Unknown keys and values SB3 would meet with an assertion, a hang or NaN (a discount above 1) are refused
    when the run is resolved, one ValueError naming the key (train.py's one-line error)."""
    from wmr_gym.rl.training import TrainConfig, resolve

    with pytest.raises(ValueError, match=message):
        resolve(TrainConfig(config_file=f"agents/configs/{config}.yml", algo=algo, hyperparameters=entries))


def test_whole_valued_arguments_become_ints_and_the_shipped_configs_all_resolve():
    from pathlib import Path

    from wmr_gym.rl.training import TrainConfig, resolve

    plan = resolve(TrainConfig(config_file="agents/configs/ppo.yml", hyperparameters={"n_steps": 128.0}))
    assert plan["algo_kwargs"]["n_steps"] == 128 and type(plan["algo_kwargs"]["n_steps"]) is int
    for config in sorted(Path("agents/configs").glob("*.yml")):
        algo = "sac" if config.stem.startswith("sac") else "ppo"
        resolve(TrainConfig(config_file=config, algo=algo))  # every shipped config passes the checks


def test_the_sweep_benchmark_refuses_a_missing_config_before_starting_ray(capsys):
    script = _script("benchmarks", "bench_sweep")
    with pytest.raises(SystemExit) as stop:
        script.main(["--config", "/nonexistent/wmr.yml"])
    assert stop.value.code == 2 and "--config /nonexistent/wmr.yml does not exist" in capsys.readouterr().err


PATH_OPTIONS = [("agents", "train", "--out"), ("agents", "distill", "--out-dir"), ("agents", "sweep", "--out"),
                ("baselines", "smc", "--out"), ("baselines", "tune", "--out"), ("benchmarks", "compare", "--cache"),
                ("studies", "student_fade", "--write-agent"),
                ("benchmarks", "deployment", "--comparison"), ("benchmarks", "mcu_cost", "--out"),
                ("benchmarks", "bench_trees", "--out"), ("benchmarks", "time_to_beat", "--out")]  # fmt: skip


@pytest.mark.parametrize(("folder", "name", "option"), PATH_OPTIONS)
@pytest.mark.parametrize("value", ["", "  "])
def test_an_empty_path_is_refused_by_name_rather_than_read_as_the_current_folder(folder, name, option, value, capsys):
    """Path("") is ".": an empty --out would write into (and an empty input path read from) wherever the script
    was started. Every path argument of the scripts refuses it in one line, with exit status 2."""
    script = _script(folder, name)
    with pytest.raises(SystemExit) as stop:
        script.main([option, value])
    err = capsys.readouterr().err
    assert stop.value.code == 2 and f"argument {option}: must name a file or folder, got an empty path" in err


def test_the_path_type_refuses_a_nul_byte_and_keeps_a_real_path():
    import argparse
    from pathlib import Path

    from wmr_gym.experiments.cli import path_argument

    assert path_argument("out/x") == Path("out/x")
    with pytest.raises(argparse.ArgumentTypeError, match="without NUL bytes"):
        path_argument("a\0b")


def test_complex_actions_and_observations_are_refused_rather_than_cut_to_their_real_part():
    env = gym.make("WMRTrack-v0")
    env.reset(seed=0)
    with pytest.raises(TypeError, match="action must hold real numbers, got complex"):
        env.step(np.array([0.5 + 1j, 0.0]))
    vector = gym.make_vec("WMRTrack-v0", num_envs=2, vectorization_mode="vector_entry_point")
    vector.reset(seed=0)
    with pytest.raises(TypeError, match="actions must hold real numbers"):
        vector.step(np.zeros((2, 2), dtype=complex))
    with pytest.raises(TypeError, match="observation must hold real numbers"):
        SlidingModeController().command_from_observation(np.zeros(5, dtype=complex))


def test_a_supervisor_is_not_supervised_twice_and_load_policy_and_export_name_a_wrong_type():
    from wmr_gym.export import export
    from wmr_gym.rl.policies import load_policy
    from wmr_gym.rl.supervisor import Supervised

    with pytest.raises(ValueError, match="policy is already Supervised"):
        Supervised(Supervised("residual_ppo_tuned_frames"))
    with pytest.raises(TypeError, match="policy must be a name or a run folder .* got 3 of type int"):
        load_policy(3)
    with pytest.raises(TypeError, match="fixed_point must be True or False, got 'yes'"):
        export("ppo", "/tmp/never_written", fixed_point="yes")


@pytest.mark.parametrize(("argv", "message"), [
    (["--seeds", "0", "0"], "--seeds must be distinct, got 0 more than once"),
    (["--set", "nosuch=1"], "ppo-nosuch=1: 'nosuch' is not a PPO argument"),
    (["--set", "gamma=2"], "ppo-gamma=2: gamma must be in (0, 1], got 2"),
])  # fmt: skip
def test_the_sweep_checks_every_trial_before_it_starts_ray(argv, message, tmp_path, capsys, monkeypatch):
    import ray

    def no_ray(*args, **kwargs):
        raise AssertionError("Ray was started")

    monkeypatch.setattr(ray, "init", no_ray)
    script = _script("agents", "sweep")
    try:
        status = script.main(["--config", "agents/configs/ppo.yml", "--timesteps", "100", "--out", str(tmp_path),
                              *argv])  # fmt: skip
    except SystemExit as stop:
        status = stop.code
    assert status == 2 and message in capsys.readouterr().err


@pytest.mark.parametrize(("argv", "message"), [
    (["--policies", "smc", "smc"], "smc comes twice"),
    (["--policies", "ppo", "wmr_gym/agents/ppo/seed_0"], "ppo seed 0 comes twice"),
    (["--policies", "smc", "kanayama", "--supervised"], "--supervised runs the learned agents among --policies"),
])  # fmt: skip
def test_the_comparison_refuses_a_policy_given_twice_and_a_supervisor_with_nothing_to_supervise(argv, message, capsys):
    script = _script("benchmarks", "compare")
    with pytest.raises(SystemExit) as stop:
        script.parse_args([*argv, "--out", "/tmp/never_compared"])
    assert stop.value.code == 2 and message in capsys.readouterr().err


def test_a_reference_time_a_robot_and_reward_weights_of_the_wrong_kind_are_refused_by_name():
    from wmr_gym.model.references import paper_circle

    circle = paper_circle()
    for bad, error in (("a", TypeError), (np.array([1.0, math.nan]), TypeError), (1j, TypeError), (-1.0, ValueError)):
        with pytest.raises(error, match="t_s must be"):
            circle.sample(bad)
    with pytest.raises(TypeError, match="times_s must hold real numbers"):
        circle.tabulate(np.array([1j]))
    with pytest.raises(TypeError, match="times_s must be a number or an array of numbers"):
        circle.tabulate(["a"])
    assert circle.sample(np.float32(2.0)) == circle.sample(2.0)
    for make in (lambda **kw: gym.make("WMRTrack-v0", **kw),
                 lambda **kw: gym.make_vec("WMRTrack-v0", num_envs=2, vectorization_mode="vector_entry_point", **kw)):
        with pytest.raises(TypeError, match="params must be a wmr_gym.model.params.RobotParams"):
            make(params=3)
        with pytest.raises(ValueError, match="reward_weights must weigh at least one cost"):
            make(reward_weights=(0, 0, 0))


HYPERPARAMETER_KEYS = st.sampled_from(["n_steps", "batch_size", "n_epochs", "gamma", "gae_lambda", "clip_range",
                                       "ent_coef", "vf_coef", "max_grad_norm", "target_kl", "learning_rate",
                                       "n_envs", "log_std_schedule", "stagger_episodes", "critic_warmup_steps",
                                       "nosuch", "seed", "tau", "n_timesteps", "normalize", "policy_kwargs",
                                       "env_kwargs", "policy", "fused_optimizer", "env_wrapper"])  # fmt: skip
HYPERPARAMETER_VALUES = st.one_of(st.integers(-3, 5000), st.floats(allow_nan=True, allow_infinity=True), st.booleans(),
                                  st.none(), st.text(max_size=8), st.lists(st.floats(-6, 2), max_size=3))  # fmt: skip


@SETTINGS
@given(overrides=st.dictionaries(HYPERPARAMETER_KEYS, HYPERPARAMETER_VALUES, max_size=4))
def test_any_hyperparameter_overrides_resolve_or_are_refused_in_one_valueerror(overrides):
    """train.py's --hyperparameter values, whatever they are: the run resolves (and then SB3 takes the algorithm's
    arguments), or resolve raises ValueError, train.py's one-line error; never another exception."""
    from wmr_gym.rl.training import TrainConfig, resolve

    try:
        plan = resolve(TrainConfig(config_file="agents/configs/ppo.yml", hyperparameters=overrides))
    except ValueError:
        return
    kwargs = plan["algo_kwargs"]
    assert kwargs.get("n_steps", 2048) * plan["n_envs"] >= 2 and 0 < kwargs.get("gamma", 0.99) <= 1


@pytest.mark.parametrize(("argv", "message"), [
    (["--config", "agents/configs/ppo.yml", "--out", "/tmp/never_distilled"], "configures no residual wrapper"),
    (["--config", "agents/configs/distill_mpc.yml", "--seeds", "0", "0", "--out-dir", "/tmp/never_distilled"],
     "--seeds must be distinct, got 0 more than once"),
    (["--config", "agents/configs/distill_mpc.yml", "--out", "/tmp/a", "--out-dir", "/tmp/b"],
     "give --out (one run folder) or --out-dir"),
])  # fmt: skip
def test_the_distillation_checks_every_seed_before_it_starts(argv, message, capsys):
    script = _script("agents", "distill")
    with pytest.raises(SystemExit) as stop:
        script.parse_args(argv)
    assert stop.value.code == 2 and message in capsys.readouterr().err


def test_the_deployment_table_names_a_folder_that_is_not_a_comparison(capsys):
    script = _script("benchmarks", "deployment")
    with pytest.raises(SystemExit) as stop:
        script.main(["--comparison", "docs", "--out", "/tmp/never_deployed"])
    assert stop.value.code == 2 and "docs" in capsys.readouterr().err


def test_a_policy_without_sb3s_predict_and_a_residual_on_the_wrong_env_are_refused_by_name():
    from wmr_gym.experiments.rollouts import evaluate
    from wmr_gym.rl.residual import ResidualControl
    from wmr_gym.rl.sb3 import make_sb3_vec_env
    from wmr_gym.rl.supervisor import Supervised

    class ObservationOnly:
        def predict(self, observation):
            return np.zeros(2), None

    class ActionAlone:
        def predict(self, observation, state=None, episode_start=None, deterministic=True):
            return np.zeros(2)

    for make in (lambda p: evaluate(p, seeds=[0], max_steps=5), Supervised):
        with pytest.raises(ValueError, match="policy.predict must take SB3's arguments .* its signature is"):
            make(ObservationOnly())
    with pytest.raises(TypeError, match="policy.predict must return \\(action, state\\)"):
        evaluate(ActionAlone(), seeds=[0], max_steps=5)
    with pytest.raises(TypeError, match="env must be a WMRTrack env"):
        ResidualControl(gym.make("CartPole-v1"))
    with pytest.raises(ValueError, match="env is a residual env already"):
        ResidualControl(ResidualControl(gym.make("WMRTrack-v0")))
    with pytest.raises(ValueError, match="scale must be a number > 0 or a \\(v, w\\) pair of them, got 'a'"):
        ResidualControl(gym.make("WMRTrack-v0"), scale="a")
    for fade, message in ((True, "fade_m must be a real number > 0 m .* got True of type bool"),
                          ([0.3], "fade_m must be a real number > 0 m .* got \\[0.3\\] of type list")):
        with pytest.raises(TypeError, match=message):  # True was a fade of 1 m
            ResidualControl(gym.make("WMRTrack-v0"), fade_m=fade)
    from wmr_gym.rl.residual import compose, fade_gain

    with pytest.raises(ValueError, match="fade_m must be > 0 m"):  # a fade of 0 was a factor of 1, silently
        compose(np.zeros(2), np.zeros(2), 1.0, np.ones(13), 0.0)
    with pytest.raises(ValueError, match="x_e and y_e must be finite"):  # a NaN factor, and a NaN action
        fade_gain(np.full(13, np.nan), 0.3)
    assert fade_gain(np.array([[0.15, 0.0, 0, 0, 0], [0.3, 0.4, 0, 0, 0]]), 0.3).tolist() == [0.5, 1.0]
    with pytest.raises(ValueError, match="env_id must be a WMRTrack id"):
        make_sb3_vec_env("CartPole-v1", n_envs=2)
    with pytest.raises(ValueError, match="seed must be a whole number >= 0"):
        make_sb3_vec_env("WMRTrack-v0", n_envs=2, seed=-1)


def test_trusted_is_a_boolean_a_network_takes_one_or_a_batch_and_run_files_names_a_non_run(tmp_path, capsys):
    """``trusted="yes"`` must not opt into unpickling; a (2, 3, d) array is neither one observation nor a batch;
    the converter names a folder that is not a run rather than a missing rl-zoo3 file."""
    from wmr_gym.rl.convert import main
    from wmr_gym.rl.policies import load_policy

    with pytest.raises(TypeError, match="trusted must be True or False, got 'yes'"):
        load_policy("ppo", trusted="yes")
    policy = load_policy("ppo")
    width = len(policy.observation_features)
    with pytest.raises(ValueError, match="one \\(d,\\) or a batch \\(N, d\\), got shape \\(2, 3, 11\\)"):
        policy.predict(np.zeros((2, 3, width), np.float32))
    with pytest.raises(TypeError, match="observation must be a plain array, got a masked array"):
        policy.predict(np.ma.masked_array(np.zeros(width), mask=[True] + [False] * (width - 1)))
    with pytest.raises(SystemExit) as stop:
        main([str(tmp_path)])
    assert stop.value.code == 2 and f"{tmp_path} is not a run folder" in capsys.readouterr().err
