"""Shipped agents by name: load_policy and evaluate take an agent's name or folder, and a seed."""

from __future__ import annotations

from pathlib import Path

import pytest

from wmr_gym.rl.policies import AGENTS, agent_seeds, load_policy, shipped_agents

ROOT = Path(__file__).resolve().parents[2]


def test_every_shipped_agent_loads_by_name_at_its_default_seed():
    agents = shipped_agents()
    assert {"residual_ppo_tuned_frames", "ppo_feedforward_speed", "ppo", "sac"} <= set(agents)
    for name in agents:
        policy = load_policy(name)
        # the faded students were written by student_fade.py when it lived in benchmarks/ (now studies/)
        sources = ("agents/train.py", "agents/distill.py", "studies/student_fade.py", "benchmarks/student_fade.py")
        assert policy.manifest.seed == 0 and policy.manifest.source in sources, name


def test_a_seed_and_an_agent_folder():
    assert load_policy("ppo_feedforward_speed", seed=3).manifest.seed == 3
    folder = AGENTS / "residual_ppo_tuned_frames"  # no run at its top: its seed 0
    assert load_policy(folder).manifest.seed == 0 and load_policy(folder, seed=9).manifest.seed == 9
    assert agent_seeds(AGENTS / "sac") == [0, 1, 2, 3, 4]
    assert load_policy(AGENTS / "ppo" / "seed_3").manifest.seed == 3
    assert load_policy("ppo").manifest.timesteps == 1_003_520


def test_bad_names_and_seeds_are_refused_by_name():
    with pytest.raises(ValueError, match=r"seed must be one of the agent ppo's training seeds \[0, 1, .*got 42"):
        load_policy("ppo", seed=42)
    with pytest.raises(ValueError, match="seed is for an agent"):
        load_policy("smc", seed=1)
    with pytest.raises(ValueError, match=r"^unknown policy 'residual_ppo_tuned_frame' \(did you mean "
                                         r"'residual_ppo_tuned_frames'\?\); .*wmr-gym list agents"):
        load_policy("residual_ppo_tuned_frame")


def test_evaluate_takes_an_agents_name_and_runs_every_seed_with_its_spread():
    from wmr_gym.experiments.rollouts import evaluate, seed_spread

    results = evaluate("residual_ppo_tuned_frames", "WMRTrack-v0", seeds=[0, 1], start="paper", max_steps=200)
    seeds = agent_seeds(AGENTS / "residual_ppo_tuned_frames")
    assert [r["training_seed"] for r in results] == [s for s in seeds for _ in (0, 1)]
    assert not any(r["terminated"] for r in results)
    spread = seed_spread(results)
    assert list(spread["per_seed"]) == seeds and spread["min"] <= spread["mean"] <= spread["max"]
    # each seed's rows are that seed's policy's
    [alone] = evaluate(load_policy("residual_ppo_tuned_frames", seed=seeds[-1]), "WMRTrack-v0", seeds=[1],
                       start="paper", max_steps=200)  # fmt: skip
    assert alone["rms_position_error_m"] == results[-1]["rms_position_error_m"]
