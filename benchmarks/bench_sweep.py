"""Sweep throughput: training steps per second of one trial alone against two trials at once (agents/sweep.py).

    python benchmarks/bench_sweep.py                       # PPO, 300k steps per trial, writes benchmarks/results
    python benchmarks/bench_sweep.py --config agents/configs/residual_ppo.yml --timesteps 200000

Runs the sweep twice on a local Ray with 2 CPUs, in a temporary folder: first one seed alone, then two seeds at once,
each trial holding one CPU. The throughput of each is the steps trained divided by the sweep's wall time (Ray's
start included), and per trial the steps divided by its own training time (model.learn, from its manifest). The
issue's target is a ratio of at least 1.6 between the two. Writes ``OUT/bench_sweep.json``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from wmr_gym.experiments.cli import folder_argument, fresh_out, path_argument, whole_number

ROOT = Path(__file__).resolve().parents[1]
SWEEP = ROOT / "agents" / "sweep.py"


def run_sweep(config: Path, seeds: list[int], timesteps: int, folder: Path) -> dict:
    started = time.perf_counter()
    command = [sys.executable, str(SWEEP), "--config", str(config), "--seeds", *map(str, seeds), "--timesteps",
               str(timesteps), "--eval-freq", str(10 * timesteps), "--num-cpus", "2", "--out", str(folder)]  # fmt: skip
    status = subprocess.run(command, cwd=ROOT).returncode
    wall = time.perf_counter() - started
    if status != 0:
        raise SystemExit(f"the sweep of seeds {seeds} failed: see {folder}")
    trials = []
    for seed in seeds:
        manifest = json.loads((folder / config.stem / f"seed_{seed}" / "manifest.json").read_text())
        trials.append({"seed": seed, "timesteps": manifest["timesteps"], "train_s": manifest["wall_time_s"],
                       "steps_per_s": manifest["timesteps"] / manifest["wall_time_s"]})  # fmt: skip
    total = sum(t["timesteps"] for t in trials)
    return {"seeds": seeds, "wall_s": wall, "steps_per_s": total / wall, "trials": trials,
            "learn_steps_per_s": total / max(t["train_s"] for t in trials)}  # fmt: skip


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--config", type=path_argument, default=ROOT / "agents" / "configs" / "ppo.yml")
    parser.add_argument("--timesteps", type=whole_number(1), default=300_000, help="training steps per trial")
    parser.add_argument("--out", type=folder_argument, default=None,
                        help="output folder (default: a new out/bench_sweep-<time>)")
    args = parser.parse_args(argv)
    if args.out is None:  # a new folder: never over a tracked result
        args.out = fresh_out("bench_sweep", ROOT)
    if not args.config.is_file():
        parser.error(f"--config {args.config} does not exist")
    with tempfile.TemporaryDirectory() as tmp:
        one = run_sweep(args.config, [0], args.timesteps, Path(tmp) / "one")
        two = run_sweep(args.config, [1, 2], args.timesteps, Path(tmp) / "two")
    result = {"config": str(args.config), "timesteps_per_trial": args.timesteps, "one_trial": one, "two_trials": two,
              "ratio_wall": two["steps_per_s"] / one["steps_per_s"],
              "ratio_learn": two["learn_steps_per_s"] / one["learn_steps_per_s"]}  # fmt: skip
    print(f"one trial : {one['steps_per_s']:7.0f} steps/s over the sweep's wall time ({one['wall_s']:.0f} s), "
          f"{one['learn_steps_per_s']:7.0f} in training")
    print(f"two trials: {two['steps_per_s']:7.0f} steps/s over the sweep's wall time ({two['wall_s']:.0f} s), "
          f"{two['learn_steps_per_s']:7.0f} in training")
    print(f"ratio: {result['ratio_wall']:.2f} x (wall), {result['ratio_learn']:.2f} x (training)")
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "bench_sweep.json").write_text(json.dumps(result, indent=2))
    print(f"wrote {args.out / 'bench_sweep.json'}")


if __name__ == "__main__":
    main()
