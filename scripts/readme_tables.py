"""Print the tables of docs/results.md from the files the scripts wrote (so the docs quote what the code produced).

    python scripts/readme_tables.py metrics docs/figures/metrics.json
    python scripts/readme_tables.py bench benchmarks/results/bench_env.json
"""

import argparse
import json


def metrics_table(path: str) -> str:
    data = json.loads(open(path).read())
    rows = ["| metric | WMRTrack-v0 | ideal kinematic model (7) |", "|---|---|---|"]
    for key, value in data["wmrtrack"].items():
        ideal = (data["ideal_kinematic"] or {}).get(key)
        cells = ["never" if v is None else f"{v:.4g}" for v in (value, ideal)]
        rows.append(f"| {key} | {cells[0]} | {cells[1]} |")
    return "\n".join(rows)


def bench_table(path: str) -> str:
    data = json.loads(open(path).read())
    lines = [
        "| single env (gym.make, random actions), fastest of the rounds | steps/s |",
        "|---|---|",
        f"| WMRTrack-v0 (physics substep {1000 * data['physics_dt_s']:g} ms) | {data['wmrtrack_v0_steps_per_s']:.0f} |",
        f"| Pendulum-v1 | {data['pendulum_v1_steps_per_s']:.0f} |",
        f"| ratio (fastest round against fastest round) | {data['ratio']:.2f} |",
        f"| ratio (median of the rounds' ratios) | {data['ratio_median_of_rounds']:.2f} |",
    ]
    if "vector_robot_steps_per_s" in data:
        rates = data["vector_robot_steps_per_s"]
        sizes = list(rates["native"])
        lines += ["", "| robot-steps/s | " + " | ".join(f"N = {n}" for n in sizes) + " |",
                  "|---|" + "---|" * len(sizes)]  # fmt: skip
        for mode, label in (
            ("native", "native WMRTrackVectorEnv"),
            ("sync", "SyncVectorEnv"),
            ("async", "AsyncVectorEnv"),
        ):
            cells = [f"{rates[mode][n]:.0f}" if n in rates[mode] else "-" for n in sizes]
            lines.append(f"| {label} | " + " | ".join(cells) + " |")
        ppo = data["ppo_timesteps_per_s"]
        lines += [
            "",
            f"- native N = 256: {data['native_256_over_pendulum']:.1f} x Pendulum-v1's best single-env round "
            "(target 20), "
            f"{data['native_256_over_sync_256']:.1f} x SyncVectorEnv at N = 256 (target 5);",
            f"- PPO training, 16 robots: {ppo['dummy_vec_env_16']:.0f} timesteps/s with DummyVecEnv, "
            f"{ppo['native_adapter_16']:.0f} with the native adapter ({ppo['speed_up']:.2f} x);",
            f"- peak memory: {data['memory']['per_robot_kib']:.0f} KiB per robot (VmHWM, N = 1024 against N = 1).",
        ]
    return "\n".join(lines)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("kind", choices=("metrics", "bench"), help="which table")
    parser.add_argument("path", help="the JSON file baselines/smc.py or benchmarks/bench_env.py wrote")
    args = parser.parse_args()
    print(metrics_table(args.path) if args.kind == "metrics" else bench_table(args.path))
