"""Time per control step of each controller's ``predict``, on the paper's scenario (one robot, 20 s).

    python benchmarks/bench_controllers.py                 # MPC (RTI and IPOPT), SMC, Kanayama, the shipped PPO
    python benchmarks/bench_controllers.py --out out/bench # another folder for controllers.json, controllers.md

Each controller drives a whole episode of WMRTrack-v0 from the paper's start; every ``predict`` call is timed with
``time.perf_counter`` (the env's step is not). Reports the median, the 99th percentile and the maximum per call,
and the share of the 10 ms control period the median takes. For the MPC, also its tracking result and fallbacks.
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import wmr_gym  # noqa: F401
from wmr_gym.experiments.cli import folder_argument, fresh_out
from wmr_gym.rl.policies import MPCPolicy, load_policy

ROOT = Path(__file__).resolve().parents[1]
CONTROL_PERIOD_S = 0.01


def time_controller(name: str, policy) -> dict:
    """One paper-scenario episode driven by ``policy`` (of wmr_gym.rl.policies); the time of each predict call."""
    env = gym.make("WMRTrack-v0", start="paper", **policy.env_kwargs)
    policy.bind(env)
    obs, info = env.reset(seed=0)
    times, errors = [], [info["position_error"]]
    terminated = truncated = False
    while not (terminated or truncated):
        started = time.perf_counter()
        action, _ = policy.predict(obs, deterministic=True)
        times.append(time.perf_counter() - started)
        obs, _, terminated, truncated, info = env.step(action)
        errors.append(info["position_error"])
    t = np.array(times) * 1e3
    errors = np.array(errors)
    result = {
        "controller": name,
        "steps": len(t),
        "median_ms": float(np.median(t)),
        "p99_ms": float(np.percentile(t, 99)),
        "max_ms": float(t.max()),
        "median_share_of_period": float(np.median(t) / (CONTROL_PERIOD_S * 1e3)),
        "rms_position_error_mm": float(1e3 * np.sqrt(np.mean(errors[1:] ** 2))),
        "mean_error_last_5s_mm": float(1e3 * np.mean(errors[-500:])),
    }
    controller = getattr(policy, "controller", None)
    if hasattr(controller, "stats"):
        result["fallbacks"] = controller.stats["fallbacks"]
    return result


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=folder_argument, default=None,
                        help="folder for controllers.json and controllers.md (default benchmarks/results)")  # fmt: skip
    parser.add_argument("--no-ipopt", action="store_true", help="skip the IPOPT variant (about a minute)")
    args = parser.parse_args(argv)
    if args.out is None:  # a new folder: never over a tracked result
        args.out = fresh_out("bench_controllers", ROOT)
    runs = [("mpc (RTI, qrqp)", MPCPolicy())]
    if not args.no_ipopt:
        runs.append(("mpc (IPOPT)", MPCPolicy(solver="ipopt")))
    runs += [("smc", load_policy("smc")), ("kanayama", load_policy("kanayama"))]
    ppo = ROOT / "agents" / "legacy" / "ppo"
    if (ppo / "model.zip").exists():
        runs.append(("ppo (shipped)", load_policy(ppo)))
    results = []
    for name, policy in runs:
        results.append(time_controller(name, policy))
        r = results[-1]
        print(
            f"{name:18s} median {r['median_ms']:7.3f} ms  p99 {r['p99_ms']:7.3f} ms  max {r['max_ms']:7.2f} ms  "
            f"RMS {r['rms_position_error_mm']:6.1f} mm  last 5 s {r['mean_error_last_5s_mm']:.4f} mm",
            flush=True,
        )
    lines = ["| controller | median (ms) | 99th percentile (ms) | max (ms) | median / 10 ms period | RMS error (mm) "
             "| mean error, last 5 s (mm) |", "|---|---|---|---|---|---|---|"]  # fmt: skip
    for r in results:
        lines.append(
            f"| {r['controller']} | {r['median_ms']:.3f} | {r['p99_ms']:.3f} | {r['max_ms']:.2f} | "
            f"{100 * r['median_share_of_period']:.1f} % | {r['rms_position_error_mm']:.1f} | "
            f"{r['mean_error_last_5s_mm']:.4f} |"
        )
    args.out.mkdir(parents=True, exist_ok=True)
    machine = {"python": platform.python_version(), "machine": platform.machine(), "processor": platform.processor()}
    (args.out / "controllers.json").write_text(json.dumps({"machine": machine, "results": results}, indent=2))
    (args.out / "controllers.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    print(f"wrote {args.out}/controllers.json and controllers.md")


if __name__ == "__main__":
    main()
