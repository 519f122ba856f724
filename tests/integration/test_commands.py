"""The ``wmr-gym`` command line: each subcommand from a folder outside the clone, your own policy scored on a tiny
test set beside the SMC, and the shipped rows' scores equal to the comparison's."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def wmr_gym_command(*args: str, cwd: Path, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "wmr_gym.commands", *args], cwd=cwd, capture_output=True, text=True,
                          env={**os.environ, **(env or {})}, timeout=600)  # fmt: skip


def test_list_evaluate_and_export_run_from_any_folder(tmp_path):
    listed = wmr_gym_command("list", cwd=tmp_path)
    assert listed.returncode == 0 and "WMRTrack-v0" in listed.stdout and "residual_ppo_tuned_frames" in listed.stdout
    assert "ppo_feedforward_speed_e3" in listed.stdout.split("configs:")[1]  # the shipped configs, by name
    evaluated = wmr_gym_command("evaluate", "smc", "--start", "paper", cwd=tmp_path)
    assert evaluated.returncode == 0 and "| 0 | - | False | 153.2 | 0.87 |" in evaluated.stdout
    exported = wmr_gym_command("export", "smc", "--out", str(tmp_path / "c"), cwd=tmp_path)
    assert exported.returncode == 0 and (tmp_path / "c" / "wmr_policy.c").is_file()


def test_a_typo_names_the_closest_match_on_its_first_line_and_exits_2(tmp_path):
    done = wmr_gym_command("evaluate", "residual_ppo_tuned_frame", cwd=tmp_path)
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1 and len(lines[0]) < 400
    assert "unknown policy 'residual_ppo_tuned_frame' (did you mean 'residual_ppo_tuned_frames'?)" in lines[0]
    assert "wmr-gym list" in lines[0]


def test_your_own_factory_is_scored_on_a_tiny_test_set_beside_the_smc(tmp_path):
    """A factory in a temporary module (the SMC with Table 2's gains under another name): imported because it is
    named, run on every cell of the test set, shortened, and it scores 1 as the SMC does."""
    (tmp_path / "my_controllers.py").write_text(textwrap.dedent('''
        from wmr_gym.rl.policies import load_policy

        def make_policy():
            return load_policy("smc")
    '''))
    done = wmr_gym_command("compare", "--policies", "my_controllers:make_policy", "--seconds", "0.2", "--episodes",
                           "1", "--no-shipped", "--reps", "10", "--quiet", "--out", str(tmp_path / "out"),
                           cwd=tmp_path, env={"PYTHONPATH": str(tmp_path)})  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    assert "**make_policy** (yours) | 1 | 1.00 [1.00, 1.00] | 1.00 [1.00, 1.00] | 0/34 |" in done.stdout
    rows = json.loads((tmp_path / "out" / "scores.json").read_text())
    assert {r["policy"] for r in rows} == {"smc", "make_policy"} and [r["new"] for r in rows].count(True) == 1
    assert "cells in" not in done.stderr  # --quiet: no progress at all


def test_progress_shows_a_bar_on_a_terminal_and_a_line_elsewhere(capsys, monkeypatch):
    from wmr_gym.experiments import benchmark
    from wmr_gym.rl.policies import load_policy

    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)
    benchmark.run_policy(load_policy("smc"), "smc", episodes=1, max_seconds=0.05)
    err = capsys.readouterr().err
    assert "smc: test-set cells" in err and "34/34" in err  # tqdm's count
    monkeypatch.setattr(sys.stderr, "isatty", lambda: False)
    benchmark.run_policy(load_policy("smc"), "smc", episodes=1, max_seconds=0.05)
    assert "smc: 34 cells in" in capsys.readouterr().err
    benchmark.run_policy(load_policy("smc"), "smc", episodes=1, max_seconds=0.05, progress=False)
    assert capsys.readouterr().err == ""


def test_the_shipped_rows_give_the_comparisons_scores():
    """The benchmark's packaged rows (per-cell means) and the comparison's own aggregate agree: the same scores
    whether a row is re-run or read."""
    from wmr_gym.experiments.benchmark import score_table, shipped_rows

    aggregate = json.loads((ROOT / "docs" / "comparison" / "aggregate.json").read_text())
    rows = {row["policy"]: row for row in score_table(shipped_rows(), reps=10)}
    for policy, entry in aggregate["rms"]["aggregate"].items():
        assert rows[policy]["rms"][0] == pytest.approx(entry["iqm"], abs=1e-8), policy
        steady = aggregate["steady_state"]["aggregate"][policy]["iqm"]
        assert rows[policy]["steady_state"][0] == pytest.approx(steady, abs=1e-8), policy


def test_an_sb3_zip_needs_trusted_and_a_bad_factory_is_one_line(tmp_path):
    from wmr_gym.experiments.benchmark import load_user_policy

    (tmp_path / "model.zip").write_bytes(b"PK")
    with pytest.raises(ValueError, match="is an SB3 zip, which unpickles"):
        load_user_policy(str(tmp_path / "model.zip"))
    with pytest.raises(ValueError, match="cannot import 'no_such_module_here'"):
        load_user_policy("no_such_module_here:make")
    with pytest.raises(ValueError, match="'json' has no attribute 'nothing'"):
        load_user_policy("json:nothing")
    with pytest.raises(ValueError, match="'json:dumps' must be callable with no arguments"):
        load_user_policy("json:dumps")
    with pytest.raises(ValueError, match="must be a name or run folder load_policy takes, or an object"):
        load_user_policy("json:JSONDecoder")  # a class: its instance has no predict


def test_the_readmes_table_and_figure_come_from_one_file_and_agree():
    """Every row of the README's comparison table is in docs/figures/headline.json (what headline.png plots) with
    the same RMS score, steady-state score and millimetres, in the same order, and headline.json is what the
    shipped rows give today (python scripts/headline_figure.py)."""
    sys.path.insert(0, str(ROOT / "scripts"))
    from headline_figure import headline_rows

    recorded = json.loads((ROOT / "docs" / "figures" / "headline.json").read_text())
    table = [line for line in (ROOT / "README.md").read_text().split("| policy | training seeds |")[1].splitlines()
             if line.startswith("| ") and not line.startswith("|---")]  # fmt: skip
    assert len(table) == len(recorded)
    for line, row in zip(table, recorded, strict=True):
        cells = [c.strip() for c in line.strip("|").split("|")]
        assert cells[0].split(" ")[0] == row["policy"], (cells[0], row["policy"])
        assert cells[1:] == [str(row["seeds"]), f"{row['rms'][0]:.2f}", f"{row['steady_state'][0]:.2f}",
                             f"{row['last_5s_mm']:.2f}"], (cells, row)  # fmt: skip
    now = headline_rows()
    assert [r["policy"] for r in now] == [r["policy"] for r in recorded]
    for a, b in zip(now, recorded, strict=True):
        assert a["rms"] == pytest.approx(b["rms"]) and a["steady_state"] == pytest.approx(b["steady_state"])


def test_a_missing_extra_names_the_one_to_install(monkeypatch):
    import builtins

    from wmr_gym.controllers import mpc

    real_import = builtins.__import__

    def without_casadi(name, *args, **kwargs):
        if name == "casadi":
            raise ModuleNotFoundError("No module named 'casadi'", name="casadi")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", without_casadi)
    with pytest.raises(ModuleNotFoundError, match=r'pip install "wmr-gym\[mpc\]"'):
        mpc._casadi()


def test_distill_and_train_take_a_shipped_config_by_name(tmp_path):
    """A tiny DAgger round from the tuned SMC onto the shipped distill config's student, and an unknown config's
    one-line refusal."""
    done = wmr_gym_command("distill", "distill_mpc_kanayama", "--expert", "smc_tuned", "--rounds", "1",
                           "--states-per-round", "256", "--n-envs", "4", "--epochs", "1", "--no-validate", "--quiet",
                           "--out", str(tmp_path / "student"), cwd=tmp_path)  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    assert (tmp_path / "student" / "policy.pt").is_file() and (tmp_path / "student" / "manifest.json").is_file()
    refused = wmr_gym_command("train", "no_such_config", cwd=tmp_path)
    assert refused.returncode == 2 and "neither a YAML file nor a shipped config" in refused.stderr
