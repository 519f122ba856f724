"""Print the tables of docs/results.md from the files the scripts wrote (so the docs quote what the code produced).

    python scripts/readme_tables.py metrics docs/figures/metrics.json
    python scripts/readme_tables.py bench benchmarks/results/bench_env.json
    python scripts/readme_tables.py comparison docs/comparison
"""

import argparse
import csv
import json
from pathlib import Path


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


def comparison_tables(folder: str) -> str:
    """The README's headline tables from what benchmarks/compare.py wrote: the aggregate scores, then the key
    scenario groups per policy (means over seeds, [95 % interval]), then each agent's best and worst seed."""
    aggregates = json.loads((Path(folder) / "aggregate.json").read_text())
    with open(Path(folder) / "summary.csv") as f:
        summary = list(csv.DictReader(f))
    rms, steady = aggregates["rms"], aggregates["steady_state"]
    lines = ["| policy | seeds | RMS score, IQM | P(RMS better than SMC) | steady-state score, IQM | "
             "P(steady state better than SMC) |", "|---|---|---|---|---|---|"]  # fmt: skip

    def interval(entry: dict, key: str) -> str:
        return f"{entry[key]:.2f} [{entry[key + '_ci_low']:.2f}, {entry[key + '_ci_high']:.2f}]"

    def probability(data: dict, policy: str) -> str:
        entry = data["probability_of_improvement"].get(policy)
        return "-" if entry is None else f"{entry['probability']:.2f} [{entry['ci_low']:.2f}, {entry['ci_high']:.2f}]"

    for policy, entry in rms["aggregate"].items():
        lines.append(f"| {policy} | {entry['runs']} | {interval(entry, 'iqm')} | {probability(rms, policy)} | "
                     f"{interval(steady['aggregate'][policy], 'iqm')} | {probability(steady, policy)} |")  # fmt: skip
    if "rms_by_preset" in aggregates:
        presets = aggregates["rms_by_preset"]
        lines += ["", "| policy | seeds | " + " | ".join(f"RMS score IQM, {name}" for name in presets) + " |",
                  "|---|---|" + "---|" * len(presets)]  # fmt: skip
        for policy in rms["aggregate"]:
            entries = [data["aggregate"][policy] for data in presets.values()]
            scores = " | ".join(interval(e, "iqm") for e in entries)
            lines.append(f"| {policy} | {entries[0]['runs']} | {scores} |")
    if "steady_state_error" in aggregates:
        data = aggregates["steady_state_error"]
        lines += ["", "| policy | seeds | last 5 s from near starts, whole test set: IQM over seeds (mm) | mean (mm) |",
                  "|---|---|---|---|"]  # fmt: skip
        for policy, entry in data["aggregate"].items():
            scaled = {key: 1000 * value for key, value in entry.items() if key != "runs" and key != "tasks"}
            lines.append(f"| {policy} | {entry['runs']} | {interval(scaled, 'iqm')} | {interval(scaled, 'mean')} |")
    groups = [("paper scenario (circle, paper start, nominal)", "rms_position_error_m", "paper: RMS"),
              ("paper scenario (circle, paper start, nominal)", "mean_position_error_last_5s_m", "paper: last 5 s"),
              ("held-out references, none", "rms_position_error_m", "held-out refs: RMS"),
              ("held-out references, randomized", "rms_position_error_m", "held-out, randomized robots: RMS"),
              ("out of distribution, none", "rms_position_error_m", "out of distribution: RMS"),
              ("steady state (near starts), held-out and random references", "mean_position_error_last_5s_m",
               "near starts: last 5 s"),
              ("steady state (near starts), out of distribution", "mean_position_error_last_5s_m",
               "near starts, out of distribution: last 5 s")]  # fmt: skip
    policies = list(dict.fromkeys(row["policy"] for row in summary))
    lines += ["", "| mm | " + " | ".join(policies) + " |", "|---|" + "---|" * len(policies)]
    for scenario, key, label in groups:
        cells = []
        for policy in policies:
            row = next((r for r in summary if r["policy"] == policy and r["scenario"] == scenario), None)
            if row is None or not row[key]:
                cells.append("-")
                continue
            mean, low, high = (1000 * float(row[k]) for k in (key, key + "_ci_low", key + "_ci_high"))
            digits = 1 if "rms" in key else 2
            cells.append(f"{mean:.{digits}f}" if int(row["episodes"]) == 1 or low == high
                         else f"{mean:.{digits}f} [{low:.{digits}f}, {high:.{digits}f}]")  # fmt: skip
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    lines += ["", "| agent | scenario | best seed (mm) | worst seed (mm) |", "|---|---|---|---|"]
    for scenario, key, label in groups[:2] + groups[-2:]:
        for row in summary:
            if row["scenario"] == scenario and row.get(key + "_best_seed"):
                lines.append(f"| {row['policy']} | {label} | seed {row[key + '_best_seed']}: "
                             f"{1000 * float(row[key + '_best']):.2f} | seed {row[key + '_worst_seed']}: "
                             f"{1000 * float(row[key + '_worst']):.2f} |")  # fmt: skip
    return "\n".join(lines)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("kind", choices=("metrics", "bench", "comparison"), help="which table")
    parser.add_argument("path", help="what baselines/smc.py, benchmarks/bench_env.py or compare.py (a folder) wrote")
    args = parser.parse_args()
    tables = {"metrics": metrics_table, "bench": bench_table, "comparison": comparison_tables}
    print(tables[args.kind](args.path))
