"""Steps per second of WMRTrack-v0 against Pendulum-v1, measured in the same run.

    python benchmarks/bench_env.py                 # prints the figures, writes benchmarks/results/bench_env.json
    python benchmarks/bench_env.py --profile       # also profiles the step (cProfile, top functions)

Both envs are made with gym.make (their default wrappers) and stepped with random actions through
gymnasium.utils.performance.benchmark_step, which samples the action space on each step. The two are measured
alternately, several rounds each, and the median is reported, since this machine's speed drifts.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import platform
import pstats
import statistics
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
from gymnasium.utils.performance import benchmark_step

import wmr_gym


def measure(env_id: str, seconds: float, **kwargs) -> float:
    env = gym.make(env_id, **kwargs)
    env.reset(seed=0)
    rate = benchmark_step(env, target_duration=seconds, seed=0)
    env.close()
    return rate


def profile_step(steps: int = 20000) -> str:
    env = gym.make("WMRTrack-v0")
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (steps, 2)).astype(np.float32)
    profiler = cProfile.Profile()
    profiler.enable()
    for a in actions:
        _, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            env.reset()
    profiler.disable()
    out = io.StringIO()
    pstats.Stats(profiler, stream=out).sort_stats("tottime").print_stats(15)
    return out.getvalue()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seconds", type=float, default=2.0, help="duration of each measurement")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--out", type=Path, default=Path(__file__).parent / "results" / "bench_env.json")
    parser.add_argument("--profile", action="store_true")
    args = parser.parse_args()

    wmr, pendulum = [], []
    for _ in range(args.rounds):
        wmr.append(measure("WMRTrack-v0", args.seconds))
        pendulum.append(measure("Pendulum-v1", args.seconds))
    result = {
        "wmrtrack_v0_steps_per_s": statistics.median(wmr),
        "pendulum_v1_steps_per_s": statistics.median(pendulum),
        "ratio": statistics.median(w / p for w, p in zip(wmr, pendulum, strict=True)),
        "rounds": {"wmrtrack_v0": wmr, "pendulum_v1": pendulum},
        "physics_dt_s": wmr_gym.params.RobotParams().physics_dt_s,
        "machine": {"python": platform.python_version(), "processor": platform.processor() or platform.machine()},
        "date": time.strftime("%Y-%m-%d %H:%M:%S"),
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2))
    print(f"WMRTrack-v0 : {result['wmrtrack_v0_steps_per_s']:9.0f} steps/s (median of {args.rounds})")
    print(f"Pendulum-v1 : {result['pendulum_v1_steps_per_s']:9.0f} steps/s")
    print(f"ratio       : {result['ratio']:9.2f}  (target >= 0.75)")
    print(f"written to {args.out}")
    if args.profile:
        print(profile_step())


if __name__ == "__main__":
    main()
