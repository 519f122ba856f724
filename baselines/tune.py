"""Tune the classical controllers' gains on the validation set, with Ray Tune and Optuna as its searcher.

    python baselines/tune.py                         # SMC and Kanayama, 32 trials each, on a local Ray
    python baselines/tune.py --controller smc --trials 64 --address HEAD_IP:6379
    python baselines/tune.py --write                 # also ship the best gains (wmr_gym/controllers/tuned_gains.json)

The objective is the one the agents are trained and validated on: the mean return of the validation episodes of
agents/train.py (WMRTrackRandom-v0, random references and starts, env seeds 20000..20007), so that the test set of
benchmarks/compare.py (env seeds 1000 and up, and references no training or tuning draws) stays untouched. The first
trial is the paper's gains (Table 2) or the shipped Kanayama gains; Optuna's TPE sampler (seeded) proposes the rest
within log-uniform ranges around them. With ``--write`` the best gains go to ``wmr_gym/controllers/tuned_gains.json``,
which ``load_policy("smc_tuned")`` and ``load_policy("kanayama_tuned")`` read. Writes ``OUT/<controller>.json``
(every trial; the shipped tuning is in benchmarks/results/tuning/) and prints the best.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from wmr_gym.controllers.registry import controller_entry, search_spaces
from wmr_gym.envs.splits import VALIDATION_ENV_ID, VALIDATION_EPISODES, VALIDATION_SEED

ROOT = Path(__file__).resolve().parents[1]

SEARCH_SPACES = search_spaces()  # law -> (default gains, {gain: (low, high)}): the registry's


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

    defaults, ranges = SEARCH_SPACES[controller]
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
    rows = []
    for result in grid:
        if result.error or not result.metrics:
            rows.append({"error": str(result.error)})
            continue
        rows.append({"gains": {name: float(result.config[name]) for name in ranges},
                     **{key: result.metrics[key] for key in ("validation_return", "rms_position_error_m",
                                                              "mean_position_error_last_5s_m")}})  # fmt: skip
    scored = [row for row in rows if "gains" in row]
    if not scored:
        raise SystemExit(f"every trial of {controller} failed: {rows[:3]}")
    best = max(scored, key=lambda row: row["validation_return"])
    default_row = validation_score(controller, defaults)
    return {"controller": controller, "trials": len(rows), "failed": len(rows) - len(scored), "wall_time_s": wall,
            "searcher": f"optuna TPE (seed {seed}) via Ray Tune", "objective": "mean validation return (max)",
            "validation": {"env_id": VALIDATION_ENV_ID, "start": "random",
                           "seeds": [VALIDATION_SEED + i for i in range(VALIDATION_EPISODES)]},
            "default": {"gains": defaults, **default_row}, "best": best, "all": rows}  # fmt: skip


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--controller", choices=sorted(SEARCH_SPACES), nargs="+", default=sorted(SEARCH_SPACES))
    parser.add_argument("--trials", type=int, default=32, help="trials per controller (default 32)")
    parser.add_argument("--seed", type=int, default=0, help="the searcher's seed")
    parser.add_argument("--concurrent", type=int, default=2, help="trials at once (default 2)")
    parser.add_argument("--address", default=None, help="join this Ray cluster (default: a local Ray)")
    parser.add_argument("--out", type=Path, default=ROOT / "out" / "tuning", help="folder (default out/tuning)")
    parser.add_argument("--write", action="store_true", help="ship the best gains in wmr_gym/controllers/")
    args = parser.parse_args(argv)
    if args.trials < 1 or args.concurrent < 1:
        parser.error("--trials and --concurrent must be >= 1")
    import ray

    if args.address:
        ray.init(address=args.address, log_to_driver=False)
    else:
        ray.init(log_to_driver=False, include_dashboard=False)
    args.out.mkdir(parents=True, exist_ok=True)
    shipped_path = ROOT / "wmr_gym" / "controllers" / "tuned_gains.json"
    shipped = json.loads(shipped_path.read_text()) if shipped_path.exists() else {}
    for controller in args.controller:
        result = tune_controller(controller, args.trials, args.seed, args.concurrent, args.out)
        (args.out / f"{controller}.json").write_text(json.dumps(result, indent=2))
        best, default = result["best"], result["default"]
        print(f"{controller}: {result['trials']} trials in {result['wall_time_s']:.0f} s; validation return "
              f"{default['validation_return']:.1f} (default gains) -> {best['validation_return']:.1f} (best), RMS "
              f"{1000 * default['rms_position_error_m']:.1f} -> {1000 * best['rms_position_error_m']:.1f} mm, "
              f"last 5 s {1000 * default['mean_position_error_last_5s_m']:.2f} -> "
              f"{1000 * best['mean_position_error_last_5s_m']:.2f} mm; gains {best['gains']}", flush=True)
        shipped[controller] = {key: result[key] for key in ("trials", "searcher", "objective", "validation")}
        command = " ".join(["python baselines/tune.py", *(sys.argv[1:] if argv is None else argv)])
        shipped[controller].update(gains=best["gains"], validation_return=best["validation_return"], command=command)
    ray.shutdown()
    if args.write:
        shipped_path.write_text(json.dumps(shipped, indent=2) + "\n")
        print(f"wrote {shipped_path}")


if __name__ == "__main__":
    main()
