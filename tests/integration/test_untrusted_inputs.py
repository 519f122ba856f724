"""Issue 40's configs and command lines: each case a clear one-line refusal naming what is wrong, before any work.

The run folders' cases are in test_run_files.py, the supervisor's in test_supervisor.py."""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
CONFIGS = ROOT / "agents" / "configs"


def _config(tmp_path: Path, section: str) -> Path:
    path = tmp_path / "config.yml"
    path.write_text(f"WMRTrackRandom-v0:\n  n_envs: 4\n  n_timesteps: 1000\n{section}")
    return path


@pytest.mark.parametrize(
    ("section", "message"),
    [("  env_wrapper:\n    - os.system\n", "'os.system' is not one of the suite's wrappers"),
     ("  env_wrapper:\n    - evil.module.ResidualControl: {scale: 0.3}\n",
      "'evil.module.ResidualControl' is not one of the suite's wrappers"),
     ("  env_wrapper:\n    - gymnasium.wrappers.TimeLimit: {max_episode_steps: 10}\n",
      "'gymnasium.wrappers.TimeLimit' is not one of the suite's wrappers"),
     ("  normalize: \"{'norm_obs': 'maybe'}\"\n", "normalize: norm_obs must be true or false, got 'maybe'"),
     ("  normalize: \"{'clip_obs': -1}\"\n", "normalize: clip_obs must be a positive number"),
     ("  learning_rate: [1, 2]\n", "learning_rate must be a real number"),
     ("  policy_kwargs: \"dict(net_arch=[-1])\"\n", "policy_kwargs: net_arch must be a list of at most 16"),
     ("  policy_kwargs: \"dict(net_arch=[200000, 200000])\"\n", r"each a whole number in \[1, 4096\]")],
    ids=["os.system", "a module named like ours", "another wrapper", "norm_obs maybe", "clip_obs negative",
         "learning_rate a list", "net_arch -1", "net_arch 160 GB"],
)  # fmt: skip
def test_a_config_is_checked_when_it_is_read(tmp_path, section, message):
    from wmr_gym.rl.training import TrainConfig, resolve

    with pytest.raises(ValueError, match=message):
        resolve(TrainConfig(config_file=_config(tmp_path, section), out=tmp_path / "run"))
    assert "evil" not in sys.modules


def test_a_billion_laughs_yaml_is_refused_before_it_expands(tmp_path):
    from wmr_gym.rl.training import read_configs

    lines = ['a: &a ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    for previous, name in zip("abcdef", "bcdefg", strict=True):
        lines.append(f"{name}: &{name} [{', '.join([f'*{previous}'] * 9)}]")
    path = tmp_path / "laughs.yml"
    path.write_text("\n".join(lines) + "\nWMRTrackRandom-v0: {x: *g}\n")
    with pytest.raises(ValueError, match=r"uses 55 aliases and expands to \d+ nodes .*refused before it is read"):
        read_configs(path)
    # the shipped configs' own anchors and aliases are well inside the bounds
    for shipped in sorted(CONFIGS.glob("*.yml")):
        assert isinstance(read_configs(shipped), dict)


@pytest.mark.parametrize(
    ("changes", "message"),
    [({"out": ""}, "out must be None or the path of a new or empty folder"),
     ({"out": 3}, "out must be None or the path"), ({"out": ROOT / "README.md"}, "which is a file"),
     ({"out": ROOT / "docs"}, "which holds files"), ({"validate": "no"}, "validate must be True or False"),
     ({"validate": 2}, "validate must be True or False"), ({"verbose": "no"}, "verbose must be True or False"),
     ({"threads": 10**6}, r"threads must be a whole number in \[1, 256\]"),
     ({"seed": 2.5}, "seed must be a whole number")],
    ids=["out empty", "out a number", "out a file", "out a full folder", "validate a string", "validate 2",
         "verbose a string", "threads a million", "seed 2.5"],
)  # fmt: skip
def test_a_distill_config_is_checked_whole(changes, message):
    from wmr_gym.rl.distill import DistillConfig

    with pytest.raises((TypeError, ValueError), match=message):
        DistillConfig(config_file=CONFIGS / "distill_mpc.yml", **changes)
    assert DistillConfig(config_file=CONFIGS / "distill_mpc.yml", seed=2.0).seed == 2  # a whole float is a seed


def _main(script: str, argv: list[str]):
    import importlib

    sys.path[:0] = [str(ROOT / "studies"), str(ROOT / "benchmarks")]
    return importlib.import_module(script).main(argv)


def _refused(capsys, script: str, argv: list[str]) -> str:
    with pytest.raises(SystemExit) as stop:
        _main(script, argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert stop.value.code == 2 and err, err
    return err[-1]


def test_a_seed_an_agent_lacks_and_a_budget_of_days_are_refused_at_once(capsys, tmp_path):
    assert "--seeds 11: ppo has 10" in _refused(capsys, "supervisor", ["--agents", "ppo", "--seeds", "11"])
    assert "must be a whole number in [1, 10000000]" in _refused(capsys, "bench_training",
                                                                 ["--steps", str(10**12), "--small"])  # fmt: skip


def _validation(agent: Path, seed: str, text: str) -> None:
    (agent / seed).mkdir(parents=True)
    (agent / seed / "validation.csv").write_text(text)


@pytest.mark.parametrize(
    ("seed", "text", "message"),
    [("seed_0", "timesteps,elapsed_s,mean_return\n1000,5.0,abc\n", "mean_return must be a finite number, got 'abc'"),
     ("seed_0", "timesteps,elapsed_s,mean_return\n1000,5.0,inf\n", "mean_return must be a finite number"),
     ("seed_0", "timesteps,elapsed_s,mean_return\n1000,-5.0,10\n", "elapsed_s must be a finite number >= 0"),
     ("seed_-1", "timesteps,elapsed_s,mean_return\n1000,5.0,10\n", "a seed folder is seed_<k>"),
     ("seed_0", "", "no evaluations"), ("seed_0", "a,b\n1,2\n", "the columns .* are missing")],
    ids=["abc", "inf", "negative time", "seed_-1", "empty", "garbled"],
)  # fmt: skip
def test_time_to_beat_validates_its_csvs_by_file_and_field(capsys, tmp_path, seed, text, message):
    agent = tmp_path / "agent"
    _validation(agent, seed, text)
    line = _refused(capsys, "time_to_beat", [str(agent), "--out", str(tmp_path / "t.json")])
    assert re.search(message, line), line
    assert not (tmp_path / "t.json").exists()
    assert "--out must name a file" in _refused(capsys, "time_to_beat", [str(agent), "--out", str(tmp_path)])


def test_the_deployment_table_refuses_non_finite_metrics(capsys, tmp_path):
    source = ROOT / "docs" / "comparison"
    folder = tmp_path / "comparison"
    folder.mkdir()
    aggregate = json.loads((source / "aggregate.json").read_text())
    first = next(iter(aggregate["rms"]["aggregate"]))
    aggregate["rms"]["aggregate"][first]["iqm"] = float("nan")
    (folder / "aggregate.json").write_text(json.dumps(aggregate))
    (folder / "episodes.csv.gz").write_bytes((source / "episodes.csv.gz").read_bytes())
    mcu = ROOT / "benchmarks" / "results" / "mcu_cost.json"
    argv = ["--comparison", str(folder), "--mcu", str(mcu), "--out", str(tmp_path / "o")]
    line = _refused(capsys, "deployment", argv)
    assert f"{first}'s rms iqm must be a finite number, got nan" in line and not (tmp_path / "o").exists()


@pytest.mark.parametrize("spec", ["", "supervised:"])
def test_compare_refuses_an_empty_policy_in_one_line(capsys, spec):
    assert "is neither a controller" in _refused(capsys, "compare", ["--policies", spec])


def test_a_benchmark_without_out_writes_a_new_folder_never_a_tracked_one(tmp_path, monkeypatch):
    from wmr_gym.experiments.cli import fresh_out

    first, second = fresh_out("bench", tmp_path), fresh_out("bench", tmp_path)
    assert first != second and first.parent == tmp_path / "out" and first.name.startswith("bench-")
    tracked = {"benchmarks/results", "docs/deployment", "docs/safety"}
    for script in sorted([*(ROOT / "benchmarks").glob("*.py"), *(ROOT / "studies").glob("*.py")]):
        text = script.read_text()
        for line in (line for line in text.splitlines() if '"--out"' in line or "'--out'" in line):
            assert not any(t.replace("/", '" / "') in line for t in tracked), (script.name, line)


def test_load_policy_refuses_an_env_given_as_a_string_and_an_overlong_name():
    from wmr_gym.rl.policies import load_policy

    with pytest.raises(TypeError, match=r"env must be an environment \(gym.make\('WMRTrack-v0'"):
        load_policy("smc", env="WMRTrack-v0")
    with pytest.raises(ValueError, match="a name of 300 characters"):
        load_policy("p" * 300)


def test_a_ragged_list_is_refused_clearly_by_a_controller_and_the_vector_env():
    import gymnasium as gym

    import wmr_gym  # noqa: F401
    from wmr_gym.controllers import SlidingModeController

    controller = SlidingModeController.for_env(gym.make("WMRTrack-v0"))
    with pytest.raises(TypeError, match="observation must be a numeric array of one shape, got a ragged sequence"):
        controller.predict([[0.0, 0.0, 0.0, 0.2, 0.0], [0.0, 0.0]])
    venv = gym.make_vec("WMRTrack-v0", num_envs=2)
    venv.reset(seed=0)
    with pytest.raises(TypeError, match="actions must be a numeric array of one shape"):
        venv.step([[0.0, 0.0], [0.0]])
    assert np.isfinite(venv.step(np.zeros((2, 2)))[0]).all()
