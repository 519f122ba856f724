"""Aggregate results across training seeds with rliable (Agarwal et al. 2021): normalised scores, IQM, mean and
optimality gap with stratified-bootstrap intervals, probability of improvement, performance profiles.

Shapes follow rliable: a score matrix is (runs, tasks), one row per training seed (one row for a deterministic
controller) and one column per test scenario. Scores are normalised so that higher is better and the reference
controller (the SMC with the paper's gains) scores exactly 1:

    score = reference's error / policy's error          (both floored at ``floor_m``)

on the same seed-matched episodes. Needs the ``stats`` extra (rliable, with arch < 8).
"""

from __future__ import annotations

import warnings
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager

import numpy as np

ERROR_FLOOR_M = 1e-4  # errors below 0.1 mm count as 0.1 mm: below what the comparison's scenarios resolve


def normalised_score(reference_error_m: np.ndarray, error_m: np.ndarray, floor_m: float = ERROR_FLOOR_M) -> np.ndarray:
    """reference / policy error, elementwise, both floored at ``floor_m`` (a policy at the floor scores at most
    reference / floor). NaN where either error is missing (an episode that never reached the metric's window)."""
    reference = np.maximum(np.asarray(reference_error_m, dtype=np.float64), floor_m)
    error = np.maximum(np.asarray(error_m, dtype=np.float64), floor_m)
    return reference / error


@contextmanager
def _seeded(seed: int) -> Iterator[np.random.RandomState]:
    """A RandomState for rliable's ``random_state``, with NumPy's global generator seeded alongside and restored
    afterwards: rliable 1.2's StratifiedBootstrap draws its resampling indices from ``np.random.choice`` (the global
    generator), not from the RandomState it is given, so without this the intervals change from call to call."""
    # rliable 1.2 hands arch 7 a legacy RandomState as random_state, which arch deprecates (a FutureWarning per call)
    warnings.filterwarnings("ignore", message="random_state is deprecated", category=FutureWarning)
    saved = np.random.get_state()  # noqa: NPY002 (rliable reads the legacy global generator)
    np.random.seed(seed)  # noqa: NPY002
    try:
        yield np.random.RandomState(seed)
    finally:
        np.random.set_state(saved)  # noqa: NPY002


def aggregate(
    scores: Mapping[str, np.ndarray], reps: int = 2000, seed: int = 0, confidence: float = 0.95
) -> dict[str, dict[str, float]]:
    """Per policy: IQM, mean and optimality gap (gamma = 1, the reference's score) of its (runs, tasks) score
    matrix, each with its stratified-bootstrap interval (``reps`` resamples, seeded: the same result every call)."""
    from rliable import library, metrics

    def three(matrix: np.ndarray) -> np.ndarray:
        return np.array(
            [metrics.aggregate_iqm(matrix), metrics.aggregate_mean(matrix), metrics.aggregate_optimality_gap(matrix)]
        )

    _check(scores)
    with _seeded(seed) as random_state:
        points, intervals = library.get_interval_estimates(
            dict(scores), three, reps=reps, confidence_interval_size=confidence, random_state=random_state
        )
    out = {}
    for name in scores:
        entry: dict[str, float] = {"runs": int(scores[name].shape[0]), "tasks": int(scores[name].shape[1])}
        for k, key in enumerate(("iqm", "mean", "optimality_gap")):
            entry[key] = float(points[name][k])
            entry[f"{key}_ci_low"], entry[f"{key}_ci_high"] = (float(v) for v in intervals[name][:, k])
        out[name] = entry
    return out


def improvement_probability(scores_x: np.ndarray, scores_y: np.ndarray) -> float:
    """rliable's ``metrics.probability_of_improvement``, bit for bit, without a SciPy call per task: for each task
    (column) the Mann-Whitney U of X over Y divided by the number of pairs, that is P(x > y) + P(x = y) / 2 over all
    (run of X, run of Y) pairs, or 0.5 where the two columns are identical; then the mean over tasks. U is a
    half-integer, computed exactly here as in SciPy (a sum of ranks), so the one division rounds the same way.
    Scores with NaN go to rliable's own function (SciPy propagates NaN)."""
    x, y = np.asarray(scores_x, dtype=np.float64), np.asarray(scores_y, dtype=np.float64)
    if np.isnan(x).any() or np.isnan(y).any():
        from rliable import metrics

        return metrics.probability_of_improvement(x, y)
    above = (x[:, None, :] > y[None, :, :]).sum(axis=(0, 1))
    ties = (x[:, None, :] == y[None, :, :]).sum(axis=(0, 1))
    probabilities = (above + 0.5 * ties) / (x.shape[0] * y.shape[0])
    if x.shape == y.shape:
        probabilities[np.all(x == y, axis=0)] = 0.5
    return np.mean(list(probabilities))


def probability_of_improvement(
    scores: Mapping[str, np.ndarray], baseline: str, reps: int = 2000, seed: int = 0, confidence: float = 0.95
) -> dict[str, dict[str, float]]:
    """P(policy > baseline) per policy (the average over tasks of the Mann-Whitney probability that a run of the
    policy scores above a run of the baseline), with its stratified-bootstrap interval (rliable's; the metric as
    ``improvement_probability``, its values bit for bit and a SciPy call per task fewer)."""
    from rliable import library

    _check(scores)
    pairs = {name: (scores[name], scores[baseline]) for name in scores if name != baseline}
    with _seeded(seed) as random_state:
        points, intervals = library.get_interval_estimates(
            pairs, improvement_probability, reps=reps, confidence_interval_size=confidence,
            random_state=random_state,
        )  # fmt: skip
    return {name: {"probability": float(np.ravel(points[name])[0]), "ci_low": float(np.ravel(intervals[name])[0]),
                   "ci_high": float(np.ravel(intervals[name])[1])} for name in pairs}  # fmt: skip


def performance_profiles(
    scores: Mapping[str, np.ndarray], taus: Sequence[float], reps: int = 2000, seed: int = 0
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """The fraction of (run, task) scores above each tau, per policy, with stratified-bootstrap intervals:
    rliable's score-distribution profile (create_performance_profile's), seeded."""
    from rliable import library

    tau_values = np.asarray(taus, dtype=np.float64)
    _check(scores)
    with _seeded(seed) as random_state:
        return library.get_interval_estimates(
            dict(scores), lambda m: np.array([np.mean(m > tau) for tau in tau_values]), reps=reps,
            random_state=random_state,
        )  # fmt: skip


def _check(scores: Mapping[str, np.ndarray]) -> None:
    tasks = None
    for name, matrix in scores.items():
        if not isinstance(matrix, np.ndarray) or matrix.ndim != 2 or matrix.size == 0:
            raise ValueError(f"scores[{name!r}] must be a non-empty (runs, tasks) array, got {np.shape(matrix)}")
        if not np.isfinite(matrix).all():
            raise ValueError(f"scores[{name!r}] holds NaN or infinite scores: drop or fill the missing tasks first")
        if tasks is not None and matrix.shape[1] != tasks:
            raise ValueError(f"every score matrix needs the same tasks: {name!r} has {matrix.shape[1]}, not {tasks}")
        tasks = matrix.shape[1]


__all__ = ["ERROR_FLOOR_M", "aggregate", "normalised_score", "performance_profiles", "probability_of_improvement"]
