"""Throughput of WMRTrack-v0: the single env against Pendulum-v1, and the vector envs against each other.

    python benchmarks/bench_env.py              # everything; prints the figures, writes results/bench_env.json
    python benchmarks/bench_env.py --quick      # the single-env comparison only
    python benchmarks/bench_env.py --profile    # also profiles the single env's step (cProfile)

Figures, all measured in this one run:
* single env: ``gym.make`` (its default wrappers) stepped with random actions by
  ``gymnasium.utils.performance.benchmark_step``, alternating with Pendulum-v1 in short rounds (20 of 0.5 s each);
  the ratio compares the fastest round of each (as timeit's documentation advises on a noisy machine: slower
  rounds measure the machine's other load, not the code), and the median of the rounds' ratios is reported too.
* vector envs: robot-steps per second of SyncVectorEnv, AsyncVectorEnv and the native WMRTrackVectorEnv at
  N = 1, 16, 64, 256, 1024, each stepped with random batched actions, best of three rounds; the native env's
  ratio to Pendulum-v1 compares best with best. AsyncVectorEnv needs one worker process per
  robot: on this 2-core machine it is measured up to N = 16 only.
* PPO training throughput (timesteps per second of ``model.learn``) with a DummyVecEnv of 16 single envs against
  the native adapter with 16 robots.
* memory: peak resident memory of a process holding the native env, per robot (N = 1024 against N = 1).
Writes results/bench_env.json and results/bench_env.png (steps/s against N).
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import platform
import pstats
import statistics
import subprocess
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
from gymnasium.utils.performance import benchmark_step

import wmr_gym
from wmr_gym.experiments.cli import folder_argument, fresh_out, real_number, whole_number

ROOT = Path(__file__).resolve().parents[1]
SIZES = (1, 16, 64, 256, 1024)
ASYNC_MAX = 16


def single_env_rate(env_id: str, seconds: float) -> float:
    env = gym.make(env_id)
    env.reset(seed=0)
    rate = benchmark_step(env, target_duration=seconds, seed=0)
    env.close()
    return rate


def vector_rate(mode: str, n: int, seconds: float) -> float:
    """Robot-steps per second of ``gym.make_vec("WMRTrack-v0", n, vectorization_mode=mode)``."""
    venv = gym.make_vec("WMRTrack-v0", num_envs=n, vectorization_mode=mode)
    venv.reset(seed=0)
    venv.action_space.seed(0)
    actions = [venv.action_space.sample() for _ in range(64)]
    venv.step(actions[0])  # warm up (worker start-up, first-step checks)
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        venv.step(actions[steps % 64])
        steps += 1
    elapsed = time.perf_counter() - start
    venv.close()
    return n * steps / elapsed


def ppo_rate(adapter: str, n_envs: int = 16, timesteps: int = 16384) -> float:
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env

    from wmr_gym.rl.sb3 import make_sb3_vec_env

    if adapter == "native":
        venv = make_sb3_vec_env("WMRTrack-v0", n_envs=n_envs, seed=0)
    else:
        venv = make_vec_env("WMRTrack-v0", n_envs=n_envs, seed=0)
    model = PPO("MlpPolicy", venv, n_steps=256, batch_size=1024, n_epochs=2, seed=0, verbose=0, device="cpu")
    start = time.perf_counter()
    model.learn(timesteps)
    return timesteps / (time.perf_counter() - start)


def peak_memory_kib(n: int) -> int:
    """Peak resident memory (VmHWM, KiB) of a fresh process that builds and steps a native env of n robots."""
    code = (
        "import numpy as np, gymnasium as gym, wmr_gym\n"
        f"v = gym.make_vec('WMRTrack-v0', num_envs={n}); v.reset(seed=0)\n"
        f"for _ in range(50): v.step(np.zeros(({n}, 2), np.float32))\n"
        "print([l.split()[1] for l in open('/proc/self/status') if l.startswith('VmHWM')][0])\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return int(out.stdout.strip())


def profile_step(steps: int = 20000) -> str:
    env = gym.make("WMRTrack-v0")
    env.reset(seed=0)
    actions = np.random.default_rng(0).uniform(-1, 1, (steps, 2)).astype(np.float32)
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


def plot(result: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5))
    for mode, style in (("native", "o-"), ("sync", "s--"), ("async", "^:")):
        rates = result["vector_robot_steps_per_s"][mode]
        sizes = [int(n) for n in rates]
        ax.plot(sizes, [rates[str(n)] for n in sizes], style, label=f"{mode}")
    ax.axhline(result["pendulum_v1_steps_per_s"], color="k", lw=0.8, ls=":", label="Pendulum-v1, single env")
    ax.axhline(result["wmrtrack_v0_steps_per_s"], color="tab:gray", lw=0.8, ls="-.", label="WMRTrack-v0, single env")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("robots per vector env, N")
    ax.set_ylabel("robot-steps per second")
    ax.set_title("WMRTrack-v0 throughput (this machine, one run)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seconds", type=real_number(0.0, 3600.0, low_open=True, unit="s"), default=2.0,
                        help="duration of each vector-env measurement (x 1/2)")
    parser.add_argument("--rounds", type=whole_number(1, 10_000), default=20,
                        help="rounds of the single-env comparison")
    parser.add_argument("--round-seconds", type=real_number(0.0, 600.0, low_open=True, unit="s"), default=0.5,
                        help="duration of each single-env round")
    parser.add_argument("--quick", action="store_true", help="the single-env comparison only")
    parser.add_argument("--profile", action="store_true")
    parser.add_argument("--out", type=folder_argument,
                        default=None, help="folder for bench_env.json and bench_env.png "
                        "(default: a new out/bench_env-<time>)")  # fmt: skip
    args = parser.parse_args(argv)
    if args.out is None:  # a new folder: never over a tracked result
        args.out = fresh_out("bench_env", ROOT)

    wmr, pendulum = [], []
    for _ in range(args.rounds):
        wmr.append(single_env_rate("WMRTrack-v0", args.round_seconds))
        pendulum.append(single_env_rate("Pendulum-v1", args.round_seconds))
    result: dict = {
        "wmrtrack_v0_steps_per_s": max(wmr),  # the fastest round of each
        "pendulum_v1_steps_per_s": max(pendulum),
        "ratio": max(wmr) / max(pendulum),
        "ratio_median_of_rounds": statistics.median(w / p for w, p in zip(wmr, pendulum, strict=True)),
        "wmrtrack_v0_median_steps_per_s": statistics.median(wmr),
        "pendulum_v1_median_steps_per_s": statistics.median(pendulum),
        "rounds": {"wmrtrack_v0": wmr, "pendulum_v1": pendulum},
        "physics_dt_s": wmr_gym.model.params.RobotParams().physics_dt_s,
        "machine": {"python": platform.python_version(), "processor": platform.processor() or platform.machine()},
        "date": time.strftime("%Y-%m-%d %H:%M:%S"),
    }
    print(f"WMRTrack-v0 single env : {result['wmrtrack_v0_steps_per_s']:10.0f} steps/s (fastest of {args.rounds})")
    print(f"Pendulum-v1 single env : {result['pendulum_v1_steps_per_s']:10.0f} steps/s")
    print(
        f"ratio                  : {result['ratio']:10.2f}  (target >= 0.75; median of the rounds' ratios: "
        f"{result['ratio_median_of_rounds']:.2f})"
    )

    if not args.quick:
        rates: dict = {"native": {}, "sync": {}, "async": {}}
        for n in SIZES:  # best of three rounds each: the machine's speed drifts while it runs
            rates["native"][str(n)] = max(vector_rate("vector_entry_point", n, args.seconds / 2) for _ in range(3))
            rates["sync"][str(n)] = max(vector_rate("sync", n, args.seconds / 2) for _ in range(3))
            if n <= ASYNC_MAX:
                rates["async"][str(n)] = vector_rate("async", n, args.seconds)
            line = " ".join(f"{mode} {rates[mode].get(str(n), float('nan')):10.0f}" for mode in rates)
            print(f"N = {n:5d} robot-steps/s: {line}")
        result["vector_robot_steps_per_s"] = rates
        native_256 = rates["native"]["256"]
        result["pendulum_v1_best_steps_per_s"] = max(pendulum)  # the same as pendulum_v1_steps_per_s
        result["native_256_over_pendulum"] = native_256 / max(pendulum)  # best against best
        result["native_256_over_sync_256"] = native_256 / rates["sync"]["256"]
        print(f"native N=256 / Pendulum-v1 single: {result['native_256_over_pendulum']:.1f}  (target >= 15)")
        print(f"native N=256 / SyncVectorEnv N=256: {result['native_256_over_sync_256']:.1f}  (target >= 5)")

        ppo = {"dummy_vec_env_16": ppo_rate("dummy"), "native_adapter_16": ppo_rate("native")}
        ppo["speed_up"] = ppo["native_adapter_16"] / ppo["dummy_vec_env_16"]
        result["ppo_timesteps_per_s"] = ppo
        print(
            f"PPO timesteps/s, 16 robots: DummyVecEnv {ppo['dummy_vec_env_16']:.0f}, native adapter "
            f"{ppo['native_adapter_16']:.0f} ({ppo['speed_up']:.2f}x)"
        )

        small, large = peak_memory_kib(1), peak_memory_kib(1024)
        result["memory"] = {
            "peak_rss_kib_n1": small,
            "peak_rss_kib_n1024": large,
            "per_robot_kib": (large - small) / 1023,
        }
        print(f"peak memory per robot (native): {(large - small) / 1023:.1f} KiB")
        args.out.mkdir(parents=True, exist_ok=True)
        plot(result, args.out / "bench_env.png")

    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "bench_env.json").write_text(json.dumps(result, indent=2))
    print(f"wrote {args.out / 'bench_env.json'}" + ("" if args.quick else " and bench_env.png"))
    if args.profile:
        print(profile_step())


if __name__ == "__main__":
    main()
