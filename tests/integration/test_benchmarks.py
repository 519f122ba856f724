"""Benchmarks never administer the machine: a missing tool is a one-line error naming the command to install it."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def test_mcu_cost_without_its_tools_says_what_to_install_and_installs_nothing(tmp_path):
    env = {**os.environ, "PATH": str(Path(sys.executable).parent)}  # python, and no ARM compiler or QEMU
    done = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "mcu_cost.py"), "--out", str(tmp_path)],
                          env=env, capture_output=True, text=True, timeout=120)  # fmt: skip
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert "sudo apt-get install gcc-arm-none-eabi qemu-system-arm libnewlib-arm-none-eabi" in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1 and done.stdout == "" and not any(tmp_path.iterdir())


def test_the_validation_cells_table_measures_a_cell_and_ranks_the_tuned_law_above_the_papers(tmp_path, capsys):
    """studies/student_validation.py on one episode of one cell from both starts: the cell measured, finite and
    positive, the tuned SMC's RMS error below the paper's gains', and a bad policy name one line."""
    import json

    sys.path[:0] = [str(ROOT / "studies"), str(ROOT / "benchmarks")]
    from student_validation import main

    cells = ["circle_tight/randomized"]
    assert main(["--policies", "smc", "smc_tuned", "--episodes", "1", "--cells", *cells, "--out", str(tmp_path)]) == 0
    result = json.loads((tmp_path / "validation.json").read_text())
    assert result["validation_seed"] == 20_000 and result["cells"] == cells
    means = {}
    for name in ("smc", "smc_tuned"):
        cells = result["policies"][name]
        assert list(cells) == result["cells"]
        values = [v for cell in cells.values() for v in (cell["rms_m"], cell["last_5s_m"])]
        assert all(0.0 < v < 1.0 for v in values)
        means[name] = sum(cell["rms_m"] for cell in cells.values())
    assert means["smc_tuned"] < means["smc"]
    assert "| mean |" in (tmp_path / "validation.md").read_text()
    with pytest.raises(SystemExit) as stop:  # in-process: any exception but argparse's exit would escape
        main(["--policies", "nope", "--out", str(tmp_path / "x")])
    assert stop.value.code == 2 and "--policies 'nope'" in capsys.readouterr().err


def test_validation_scores_are_the_smcs_error_over_the_candidates_with_seeds_grouped(tmp_path, capsys):
    """studies/validation_scores.py, hand-worked: the SMC's errors 0.2 and 0.1 m over a candidate's 0.1 and 0.1 m
    score 2 and 1 (each floored at 0.1 mm: an error of 0 scores the SMC's over 1e-4); two seeds NAME:0 and
    NAME/seed_1 are one agent, its IQM over seeds and cells; a reference without the SMC is one line."""
    import json

    sys.path[:0] = [str(ROOT / "studies"), str(ROOT / "benchmarks")]
    from validation_scores import agent_and_seed, main, validation_scores

    assert agent_and_seed("a:3") == ("a", 3) and agent_and_seed("/tmp/x/seed_2") == ("/tmp/x", 2)
    assert agent_and_seed("mpc") == ("mpc", None)
    smc = {"c1": {"rms_m": 0.2, "last_5s_m": 0.01}, "c2": {"rms_m": 0.1, "last_5s_m": 0.002}}
    candidate = {"c1": {"rms_m": 0.1, "last_5s_m": 0.0, "lost": 1}, "c2": {"rms_m": 0.1, "last_5s_m": 0.004}}
    scores = validation_scores(smc, {"a:0": candidate, "a/seed_1": candidate})
    assert list(scores) == ["a"] and scores["a"]["lost"] == 2
    assert scores["a"]["seeds"][0]["rms"] == 1.5 and scores["a"]["rms"] == 1.5  # the IQM of 2, 1, 2, 1
    assert scores["a"]["seeds"][1]["steady_state"] == (0.01 / 1e-4 + 0.5) / 2
    reference, candidates = tmp_path / "smc.json", tmp_path / "c.json"
    reference.write_text(json.dumps({"policies": {"smc": smc}}))
    candidates.write_text(json.dumps({"policies": {"a:0": candidate}}))
    assert main([str(reference), str(candidates), "--out", str(tmp_path / "s.json")]) == 0
    assert "| a | 1 | 1.500 |" in capsys.readouterr().out
    with pytest.raises(SystemExit) as stop:
        main([str(candidates), str(candidates)])
    assert stop.value.code == 2 and "holds no smc" in capsys.readouterr().err
    with pytest.raises(ValueError, match="seed 0 of a is given twice"):
        validation_scores(smc, {"a:0": candidate, "a/seed_0": candidate})


@pytest.mark.parametrize(("script", "argv", "message"), [
    ("student_validation", ["--policies", "smc", "smc"], "--policies must be distinct, got smc more than once"),
    ("student_validation", ["--policies", "smc", "--cells", "random/none", "random/none"],
     "--cells must be distinct, got random/none more than once"),
    ("student_fade", ["--fades", "0.3", "0.3"], "--fades must be distinct, got 0.3 more than once"),
    ("student_fade", ["--seeds", "1", "1"], "--seeds must be distinct, got 1 more than once"),
    ("deployment", ["--comparison", str(ROOT / "docs/comparison"), f"{ROOT}/docs/comparison/"],
     "--comparison must be distinct"),
    ("fixed_point_loops", ["--agents", "smc", "smc"], "--agents must be distinct, got smc more than once"),
    ("mcu_cost", ["--policies", "smc", "smc"], "--policies must be distinct, got smc more than once"),
    ("seed_scores", [str(ROOT / "docs/comparison"), "--policies", "ppo", "ppo"], "--policies must be distinct"),
    ("supervisor", ["--agents", "ppo", "ppo"], "--agents must be distinct, got ppo more than once"),
    ("time_to_beat", [str(ROOT / "wmr_gym/agents/ppo"), f"{ROOT}/./wmr_gym/agents/ppo"],
     "agents must be distinct"),
])  # fmt: skip
def test_the_scripts_refuse_a_repeated_candidate_before_running(script, argv, message, tmp_path, capsys):
    """A policy, cell, fade, seed or folder given twice would run twice and count twice: one line, exit status 2,
    nothing written."""
    import importlib

    sys.path[:0] = [str(ROOT / "studies"), str(ROOT / "benchmarks")]
    with pytest.raises(SystemExit) as stop:
        out = [] if script == "seed_scores" else ["--out", str(tmp_path / "out")]  # seed_scores only prints
        importlib.import_module(script).main([*argv, *out])
    assert stop.value.code == 2 and message in capsys.readouterr().err and not (tmp_path / "out").exists()


def test_the_deployment_table_names_an_input_of_another_kind_in_one_line(tmp_path, capsys):
    """--mcu given a JSON file that is not mcu_cost.py's (it was a TypeError traceback): one line, exit status 2."""
    sys.path[:0] = [str(ROOT / "studies"), str(ROOT / "benchmarks")]
    from deployment import main

    other = tmp_path / "other.json"
    other.write_text('{"threshold": 1}')
    with pytest.raises(SystemExit) as stop:
        main(["--comparison", str(ROOT / "docs" / "comparison"), "--mcu", str(other), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip().splitlines()
    assert stop.value.code == 2 and "--comparison or --mcu holds a file of another kind" in err[-1]
    assert not (tmp_path / "o").exists()
