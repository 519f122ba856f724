"""The aggregation over training seeds (wmr_gym.experiments.statistics, rliable) against hand-worked values."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("rliable", reason="the aggregation needs the stats extra (rliable)")

from wmr_gym.experiments.statistics import (  # noqa: E402
    aggregate,
    improvement_probability,
    normalised_score,
    performance_profiles,
    probability_of_improvement,
)

# two training seeds x four cells; IQM by hand: the middle half of the 8 pooled scores, {3, 4, 5, 6}, mean 4.5
TWO_SEEDS = np.array([[1.0, 2.0, 3.0, 4.0], [5.0, 6.0, 7.0, 8.0]])
BASELINE = np.ones((1, 4))
HALF = np.array([[0.5, 2.0, 0.5, 2.0]])


def test_iqm_mean_and_optimality_gap_by_hand():
    result = aggregate({"agent": TWO_SEEDS, "smc": BASELINE, "half": HALF}, reps=500)
    assert result["agent"]["iqm"] == pytest.approx(4.5)
    assert result["agent"]["mean"] == pytest.approx(4.5)
    assert result["agent"]["optimality_gap"] == 0.0  # never below the reference's score of 1
    assert result["half"]["optimality_gap"] == pytest.approx(0.25)  # (0.5 + 0 + 0.5 + 0) / 4
    assert result["half"]["iqm"] == pytest.approx(1.25)  # middle two of {0.5, 0.5, 2, 2}
    assert result["smc"]["iqm"] == result["smc"]["iqm_ci_low"] == result["smc"]["iqm_ci_high"] == 1.0
    low, high = result["agent"]["iqm_ci_low"], result["agent"]["iqm_ci_high"]
    assert 1.0 <= low < 4.5 < high <= 8.0  # resampling the two seeds: an interval around the point
    again = aggregate({"agent": TWO_SEEDS, "smc": BASELINE, "half": HALF}, reps=500)
    assert again == result  # the bootstrap is seeded


def test_probability_of_improvement_by_hand():
    result = probability_of_improvement({"agent": TWO_SEEDS, "smc": BASELINE, "half": HALF}, "smc", reps=200)
    # cell 0: scores 1 (a tie, 1/2) and 5 (above): 3/4; cells 1-3: 1; mean 15/16
    assert result["agent"]["probability"] == pytest.approx(0.9375)
    assert result["half"]["probability"] == pytest.approx(0.5)  # above on two cells of four
    assert "smc" not in result


def test_the_vectorised_improvement_probability_is_rliables_bit_for_bit():
    """improvement_probability replaces rliable's per-task SciPy loop: on random score matrices with ties (scores
    rounded to one place), identical columns, unequal run counts and NaN (handed to rliable), every value is the
    same float."""
    from rliable import metrics

    rng = np.random.default_rng(0)
    for trial in range(300):
        runs_x, runs_y, tasks = (int(k) for k in rng.integers(1, 9, size=3))
        runs_y = runs_x if trial % 3 == 0 else runs_y
        x = np.round(rng.normal(size=(runs_x, tasks)), 1)
        y = np.round(rng.normal(size=(runs_y, tasks)), 1)
        if trial % 3 == 0:
            y[:, : tasks // 2] = x[:, : tasks // 2]  # identical columns: 0.5 by rliable's rule
        if trial % 50 == 7:
            x[0, 0] = np.nan
        expected, got = metrics.probability_of_improvement(x, y), improvement_probability(x, y)
        assert (np.isnan(expected) and np.isnan(got)) or expected == got, (trial, expected, got)


def test_performance_profile_counts_scores_above_tau():
    profiles, intervals = performance_profiles({"agent": TWO_SEEDS, "smc": BASELINE}, [0.5, 2.0, 5.0], reps=100)
    np.testing.assert_allclose(profiles["agent"], [1.0, 6 / 8, 3 / 8])
    np.testing.assert_allclose(profiles["smc"], [1.0, 0.0, 0.0])
    assert intervals["agent"].shape == (2, 3)


def test_normalised_score_floors_the_errors():
    np.testing.assert_allclose(normalised_score([0.02, 0.01, 1e-6], [0.01, 0.02, 1e-7]), [2.0, 0.5, 1.0])
    assert normalised_score(0.01, 0.0) == pytest.approx(100.0)  # a perfect policy scores reference / 0.1 mm


@pytest.mark.parametrize(
    ("scores", "message"),
    [
        ({"a": np.array([1.0, 2.0])}, "non-empty \\(runs, tasks\\)"),
        ({"a": np.array([[1.0, np.nan]])}, "NaN"),
        ({"a": np.ones((1, 2)), "b": np.ones((1, 3))}, "same tasks"),
    ],
)
def test_bad_score_matrices_are_refused(scores, message):
    with pytest.raises(ValueError, match=message):
        aggregate(scores, reps=10)


def test_the_optimality_gap_is_the_rms_over_the_bound_hand_worked():
    """Two cells with bounds of 100 mm and 50 mm; a policy at 120 and 60 mm is 20 % above both; a second seed at
    150 and 50 mm is 50 % and 0 %. The steady-state cells and the episodes without a bound are left out."""
    from wmr_gym.experiments.optimal import episode_gaps, optimality_gaps

    bounds = [{"reference": "circle", "disturbance": "none", "start": "random", "seed": 1000, "relaxation_rms_m": 0.1},
              {"reference": "line", "disturbance": "none", "start": "random", "seed": 1000, "relaxation_rms_m": 0.05}]
    rows = [
        {"policy": "p", "training_seed": 0, "kind": "transient", "reference": "circle", "disturbance": "none",
         "start": "random", "seed": "1000", "rms_position_error_m": "0.12"},
        {"policy": "p", "training_seed": 0, "kind": "transient", "reference": "line", "disturbance": "none",
         "start": "random", "seed": "1000", "rms_position_error_m": "0.06"},
        {"policy": "p", "training_seed": 1, "kind": "transient", "reference": "circle", "disturbance": "none",
         "start": "random", "seed": "1000", "rms_position_error_m": "0.15"},
        {"policy": "p", "training_seed": 1, "kind": "transient", "reference": "line", "disturbance": "none",
         "start": "random", "seed": "1000", "rms_position_error_m": "0.05"},
        {"policy": "p", "training_seed": 0, "kind": "transient", "reference": "circle", "disturbance": "randomized",
         "start": "random", "seed": "1000", "rms_position_error_m": "0.01"},  # no bound: left out
        {"policy": "p", "training_seed": 0, "kind": "steady", "reference": "circle", "disturbance": "none",
         "start": "random", "seed": "1000", "rms_position_error_m": "0.5"},  # a steady-state cell: left out
    ]  # fmt: skip
    gaps = optimality_gaps(rows, bounds)["p"]
    assert gaps["cells"] == ["circle/none/random", "line/none/random"] and gaps["seeds"] == ["0", "1"]
    assert np.allclose(gaps["gaps"], [[0.2, 0.2], [0.5, 0.0]])
    assert sum(len(v) for by_cell in episode_gaps(rows, bounds).values() for v in by_cell.values()) == 4
