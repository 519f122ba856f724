"""The data splits: near starts, the out-of-distribution test references, the validation set of train.py, and the
comparison's Ray path against its serial one."""

from __future__ import annotations

import math
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import wmr_gym  # noqa: F401
from wmr_gym.experiments.report import rms_by_preset, seed_means
from wmr_gym.experiments.runner import run
from wmr_gym.experiments.testset import Cell
from wmr_gym.model.references import make_reference

ROOT = Path(__file__).resolve().parents[2]


def test_near_starts_are_log_uniform_between_1mm_and_30cm():
    from scipy.stats import kstest

    env = gym.make("WMRTrack-v0", start="near")
    distances, headings = [], []
    for seed in range(1000):
        obs, info = env.reset(seed=seed)
        distances.append(math.hypot(obs[0], obs[1]))
        headings.append(abs(obs[2]))
    distances, headings = np.array(distances), np.array(headings)
    assert distances.min() >= 1e-3 - 1e-9 and distances.max() <= 0.3 + 1e-9
    # log-uniform: log(d / 1 mm) / log(300) uniform on [0, 1] (Kolmogorov-Smirnov at 1000 draws: D < 0.05)
    assert kstest(np.log(distances / 1e-3) / math.log(300.0), "uniform").statistic < 0.05
    assert np.all(headings <= math.pi / 8 * distances / 0.3 + 1e-6)  # heading error scales with the distance


def test_the_out_of_distribution_references_leave_the_training_range():
    times = np.arange(0, 60, 0.05)
    rng = np.random.default_rng(0)
    training = make_reference("random")
    fast, tight, reverse = (make_reference(name) for name in ("random_fast", "circle_tight", "random_reverse"))
    for reference in (training, fast, reverse):
        reference.reset(rng)
    v_train, w_train = training.tabulate(times)[:, 3], training.tabulate(times)[:, 4]
    assert 0.1 <= v_train.min() and v_train.max() <= 0.3 and np.abs(w_train).max() <= 1.0
    assert fast.tabulate(times)[:, 3].min() >= 0.32  # faster than any training draw, all the time
    assert np.all(tight.tabulate(times)[:, 4] == 1.5)  # turns tighter than any training draw (1 rad/s at most)
    assert reverse.tabulate(times)[:, 3].max() < 0  # backwards: never trained
    for name in ("random_fast", "circle_tight", "random_reverse"):
        env = gym.make("WMRTrackRandom-v0", reference=name)  # feasible on the nominal robot
        env.reset(seed=0)


# (reference, draws, the expected count of each kind, |v_r| bounds (m/s) of the kinds that have them)
ENVELOPES = [
    ("random_envelope", 200, {"random": 50, "random_reverse": 50, "random_wide": 50, "random_wide_reverse": 50},
     {"random_wide": (0.10, 0.34)}),
    ("random_envelope_top", 300, {"random": 60, "random_reverse": 60, "random_wide": 60, "random_wide_reverse": 60,
                                  "random_top": 30, "random_top_reverse": 30},
     {"random_wide": (0.10, 0.34), "random_top": (0.30, 0.36)}),
]


@pytest.mark.parametrize(("name", "draws", "expected", "speeds"), ENVELOPES, ids=[e[0] for e in ENVELOPES])
def test_the_envelopes_mix_both_directions_and_their_speed_ranges(name, draws, expected, speeds):
    """random_envelope: a quarter each of random and random_wide, forwards and backwards; random_envelope_top: a
    fifth each of those and a tenth each of random_top (the fast test references' speeds) forwards and backwards.
    A draw's direction is its kind's, its speeds within the kind's range, and every draw is one a nominal robot can
    follow."""
    envelope = make_reference(name)
    rng = np.random.default_rng(0)
    times = np.arange(0, 20, 0.1)
    kinds: dict[str, int] = {}
    for _ in range(draws):
        envelope.reset(rng)
        v = envelope.tabulate(times)[:, 3]
        assert envelope.reverse == bool(v[0] < 0) and (np.all(v < 0) or np.all(v > 0))
        kind = envelope.active.name
        kinds[kind] = kinds.get(kind, 0) + 1
        low, high = speeds.get(kind.removesuffix("_reverse"), (0.0, np.inf))
        assert low - 1e-9 <= np.abs(v).min() and np.abs(v).max() <= high + 1e-9
    assert set(kinds) == set(expected)
    assert all(abs(kinds[k] - n) <= 3 * np.sqrt(n) for k, n in expected.items())  # within 3 binomial sigmas
    env = gym.make("WMRTrackRandom-v0", reference=name, disturbance="none")
    for seed in range(8):
        env.reset(seed=seed)


def test_no_training_rollout_meets_the_held_out_seeds():
    """The distillation's rounds draw env seeds past both held-out blocks; the rule it replaced (1000 seed + 100
    round) put seed 1's first round on the test seeds 1000-1015, whose first episodes are the test cells' own."""
    from wmr_gym.envs.splits import TEST_SEEDS, VALIDATION_SEEDS, check_training_seeds
    from wmr_gym.rl.distill import distill_round_seed
    from wmr_gym.rl.training import TrainConfig, build_model

    first = gym.make("WMRTrackRandom-v0").reset(seed=1000)[0]
    test_episode = gym.make("WMRTrackRandom-v0", disturbance="randomized").reset(seed=TEST_SEEDS.start)[0]
    assert np.array_equal(first, test_episode)  # why the rule matters: the same seed is the same episode
    used: set[int] = set()
    for n_envs, rounds in ((16, 4), (128, 6)):
        for seed in range(10):
            for k in range(rounds):
                first = distill_round_seed(seed, k, rounds, n_envs)
                block = set(range(first, first + n_envs))
                assert not block & set(TEST_SEEDS) and not block & set(VALIDATION_SEEDS)
                assert not block & used  # every round of every seed its own episodes
                used |= block
        used.clear()
    with pytest.raises(ValueError, match="test seeds 1000 to 1999"):
        check_training_seeds("the distillation's rollout", 1 * 1000 + 0 * 100, 16)  # the old rule's seed 1
    check_training_seeds("a run", 1000 - 16, 16)  # the last robots just below the block
    with pytest.raises(ValueError, match="validation seeds"):
        check_training_seeds("a run", 19_990, 16)
    config = TrainConfig(config_file=ROOT / "agents" / "configs" / "ppo.yml", seed=990, n_envs=16, timesteps=64,
                         eval_freq=0, out=Path("/nonexistent"), verbose=False)  # fmt: skip
    with pytest.raises(ValueError, match="the run's seed would train on env seeds 990 to 1005"):
        build_model(config)


@pytest.mark.slow
@pytest.mark.xdist_group("tiny_runs")  # one worker trains the session's tiny runs once
def test_training_writes_its_validation_curve(tiny_runs):
    import json

    out = tiny_runs["plain"]
    curve = np.genfromtxt(out / "validation.csv", delimiter=",", names=True)
    assert list(curve["timesteps"]) == [1024, 2048]
    assert np.all(np.isfinite(curve["mean_return"])) and np.all(curve["mean_position_error_m"] > 0)
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["checkpoint"] == "final"
    assert manifest["validation"]["seeds"] == list(range(20_000, 20_008))  # disjoint from the test seeds (1000+)


@pytest.mark.slow
@pytest.mark.ray
@pytest.mark.xdist_group("tiny_runs")  # one worker trains the session's tiny runs once
def test_compare_on_ray_equals_the_serial_run(tiny_runs, tmp_path):
    pytest.importorskip("ray")
    pytest.importorskip("rliable")

    import shutil

    agent = tmp_path / "agent"
    shutil.copytree(tiny_runs["plain"], agent / "seed_0")
    cells = [Cell("paper", "circle", "none", "paper", 0.5),
             Cell("transient", "random_fast", "randomized", "random", 0.5),
             Cell("steady", "line", "none", "near", 0.5)]  # fmt: skip
    policies = ["smc", str(agent)]
    # the serial run fills the cache as it goes (the tables alone: no figures)
    serial = run(policies, 3, tmp_path / "serial", cells=cells, cache=tmp_path / "cache", bootstrap_reps=20,
                 figures=False)  # fmt: skip
    distributed = run(policies, 3, tmp_path / "ray", use_ray=True, cells=cells, bootstrap_reps=20, figures=False)
    assert len(serial) == 2 * 3 * 3
    assert serial == distributed  # bit for bit: every metric of every episode
    assert (tmp_path / "ray" / "episodes.csv").read_text() == (tmp_path / "serial" / "episodes.csv").read_text()
    assert {r["training_seed"] for r in serial if r["policy"] == "agent"} == {0}
    assert len(list((tmp_path / "cache").glob("*.npz"))) == 2 * 3  # one result per (policy, cell), as data
    again = run(policies, 3, tmp_path / "cached", cells=cells, cache=tmp_path / "cache", bootstrap_reps=20,
                figures=False)
    assert again == serial == distributed  # reused from the cache: what the fresh runs gave
    assert (tmp_path / "cached" / "episodes.csv").read_text() == (tmp_path / "serial" / "episodes.csv").read_text()


def test_the_millimetre_target_is_each_seeds_mean_then_the_iqm_over_seeds():
    """report.seed_means pools a seed's near-start episodes (every cell) into one mean; the aggregate's IQM over
    five seeds is then the mean of the middle three (rliable trims a quarter from each end), by hand."""
    pytest.importorskip("rliable")

    from wmr_gym.experiments.statistics import aggregate

    metric = "mean_position_error_last_5s_m"
    rows = [{"policy": "smc", "training_seed": None, "kind": "steady", metric: 0.002}]
    per_seed = [0.001, 0.004, 0.002, 0.5, 0.003]  # one seed lost
    for seed, value in enumerate(per_seed):
        rows += [{"policy": "agent", "training_seed": seed, "kind": "steady", metric: value - 0.0005},
                 {"policy": "agent", "training_seed": seed, "kind": "steady", metric: value + 0.0005},
                 {"policy": "agent", "training_seed": seed, "kind": "transient", metric: 9.0}]  # fmt: skip
    means = seed_means(rows, "steady", metric)
    assert means["agent"][:, 0] == pytest.approx(per_seed) and means["smc"].shape == (1, 1)
    result = aggregate(means)["agent"]
    assert result["iqm"] == pytest.approx((0.002 + 0.003 + 0.004) / 3)
    assert result["mean"] == pytest.approx(sum(per_seed) / 5)


def test_the_preset_scores_take_each_presets_transient_cells_alone():
    """report.rms_by_preset: per disturbance preset, the SMC's RMS error over the policy's on that preset's
    transient cells only; a policy twice as good under "hardware" and equal under "none" scores 2 and 1 there."""
    pytest.importorskip("rliable")

    metric = "rms_position_error_m"
    rows = []
    for preset, agent_error in (("none", 0.1), ("hardware", 0.05)):
        for reference in ("circle", "line"):
            cell = {"kind": "transient", "reference": reference, "disturbance": preset, "start": "random"}
            rows.append({**cell, "policy": "smc", "training_seed": None, metric: 0.1})
            rows += [{**cell, "policy": "agent", "training_seed": seed, metric: agent_error} for seed in range(4)]
    rows.append({"kind": "paper", "reference": "circle", "disturbance": "hardware", "start": "paper",
                 "policy": "agent", "training_seed": 0, metric: 9.0})  # not a transient cell: left out
    result = rms_by_preset(rows)
    assert list(result) == ["none", "hardware"] and result["hardware"]["cells"] == ["circle/hardware/random",
                                                                                    "line/hardware/random"]
    assert result["none"]["aggregate"]["agent"]["iqm"] == pytest.approx(1.0)
    assert result["hardware"]["aggregate"]["agent"]["iqm"] == pytest.approx(2.0)
    assert result["hardware"]["aggregate"]["smc"]["iqm"] == pytest.approx(1.0)


def test_a_cached_result_is_data_that_round_trips_bit_for_bit_and_a_pickle_is_refused(tmp_path):
    """The comparison's cache keeps (rows, example record) as an .npz of plain arrays and JSON: read back, every
    row and every array of the record is the same, bit for bit; a file holding a pickle (which could run code when
    loaded) is refused rather than unpickled."""
    import pickle

    from wmr_gym.experiments.runner import PolicyRun, load_result, run_cell, save_result

    result = run_cell(PolicyRun("smc", None, "smc"), Cell("paper", "circle", "none", "paper", 0.3), 2)
    path = tmp_path / "result.npz"
    save_result(path, result)
    rows, example = load_result(path)
    assert rows == result[0] and example is not None and result[1] is not None
    for name, value in vars(result[1]).items():
        if name == "extra":
            assert example.extra.keys() == value.keys()
        else:
            assert np.array_equal(getattr(example, name), value, equal_nan=True), name
    crafted = tmp_path / "crafted.npz"
    crafted.write_bytes(pickle.dumps({"rows": []}))
    with pytest.raises(ValueError, match="is not a cached result .* read without pickle.*pickled"):
        load_result(crafted)
