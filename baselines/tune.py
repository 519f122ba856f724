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
from pathlib import Path

from wmr_gym.controllers.registry import search_spaces
from wmr_gym.experiments.cli import check_distinct, folder_argument, whole_number
from wmr_gym.experiments.cluster import ray_address
from wmr_gym.experiments.tuning import tune_controller

ROOT = Path(__file__).resolve().parents[1]

SEARCH_SPACES = search_spaces()  # law -> (default gains, {gain: (low, high)}): the registry's


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--controller", choices=sorted(SEARCH_SPACES), nargs="+", default=sorted(SEARCH_SPACES))
    parser.add_argument("--trials", type=whole_number(1, 100_000), default=32,
                        help="trials per controller (default 32)")
    parser.add_argument("--seed", type=whole_number(0, 2**32 - 1), default=0, help="the searcher's seed")
    parser.add_argument("--concurrent", type=whole_number(1, 256), default=2, help="trials at once (default 2)")
    parser.add_argument("--address", default=None, type=ray_address,
                        help="join this Ray cluster, HOST:PORT (default: a local Ray)")
    parser.add_argument("--out", type=folder_argument,
                        default=ROOT / "out" / "tuning", help="folder (default out/tuning)")
    parser.add_argument("--write", action="store_true", help="ship the best gains in wmr_gym/controllers/")
    args = parser.parse_args(argv)
    check_distinct(parser, "--controller", args.controller)
    import ray

    if args.address:
        try:
            ray.init(address=args.address, log_to_driver=False)
        except ConnectionError as exc:  # the address answers but is no Ray head
            parser.error(f"--address {args.address}: {exc}")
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
