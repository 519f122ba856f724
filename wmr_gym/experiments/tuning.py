"""Tuning the classical controllers' gains on the validation split with Ray Tune and Optuna (baselines/tune.py is
its command line): the objective is the agents' validation objective, the mean return of the validation episodes."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from wmr_gym.controllers.registry import controller_entry, search_spaces
from wmr_gym.envs.splits import VALIDATION_ENV_ID, VALIDATION_EPISODES, VALIDATION_SEED


def validation_score(controller: str, gains: dict[str, float]) -> dict[str, float]:
    """The mean return, RMS position error and last-5 s error of the validation episodes under these gains."""
    import wmr_gym  # noqa: F401  (registers the ids)
    from wmr_gym.experiments.metrics import tracking_metrics
    from wmr_gym.experiments.rollouts import run_vector_episodes
    from wmr_gym.rl.policies import ClassicalPolicy

    policy = ClassicalPolicy(controller, controller_entry(controller).build(**gains))
    records = run_vector_episodes(VALIDATION_ENV_ID, policy, VALIDATION_SEED, VALIDATION_EPISODES, start="random")
    metrics = [tracking_metrics(record) for record in records]
    return {
        "validation_return": float(np.mean([np.nansum(record.reward) for record in records])),
        "rms_position_error_m": float(np.mean([m["rms_position_error_m"] for m in metrics])),
        "mean_position_error_last_5s_m": float(np.mean([m["mean_position_error_last_5s_m"] for m in metrics])),
    }


def tune_controller(controller: str, trials: int, seed: int, concurrent: int, out: Path) -> dict[str, Any]:
    from ray import tune
    from ray.tune.search.optuna import OptunaSearch

    space_of = search_spaces()[controller]
    defaults, ranges = dict(space_of[0]), dict(space_of[1])
    space = {name: tune.loguniform(low, high) for name, (low, high) in ranges.items()}

    def trial(config: dict[str, float]) -> dict[str, float]:
        return validation_score(controller, {name: float(config[name]) for name in ranges})

    searcher = OptunaSearch(points_to_evaluate=[defaults], seed=seed)
    tuner = tune.Tuner(
        tune.with_resources(trial, {"cpu": 1}),
        param_space=space,
        tune_config=tune.TuneConfig(search_alg=searcher, metric="validation_return", mode="max",
                                    num_samples=trials, max_concurrent_trials=concurrent),  # fmt: skip
        run_config=tune.RunConfig(name=f"tune_{controller}", storage_path=str((out / "ray").resolve()), verbose=0),
    )
    started = time.perf_counter()
    grid = tuner.fit()
    wall = time.perf_counter() - started
    rows: list[dict[str, Any]] = []
    for k in range(len(grid)):
        result = grid[k]
        if result.error or not result.metrics:
            rows.append({"error": str(result.error)})
            continue
        config = result.config or {}
        rows.append({"gains": {name: float(config[name]) for name in ranges},
                     **{key: result.metrics[key] for key in ("validation_return", "rms_position_error_m",
                                                              "mean_position_error_last_5s_m")}})  # fmt: skip
    scored = [row for row in rows if "gains" in row]
    if not scored:
        raise RuntimeError(f"every trial of {controller} failed: {rows[:3]}")
    best = max(scored, key=lambda row: row["validation_return"])
    default_row = validation_score(controller, defaults)
    return {"controller": controller, "trials": len(rows), "failed": len(rows) - len(scored), "wall_time_s": wall,
            "searcher": f"optuna TPE (seed {seed}) via Ray Tune", "objective": "mean validation return (max)",
            "validation": {"env_id": VALIDATION_ENV_ID, "start": "random",
                           "seeds": [VALIDATION_SEED + i for i in range(VALIDATION_EPISODES)]},
            "default": {"gains": defaults, **default_row}, "best": best, "all": rows}  # fmt: skip
