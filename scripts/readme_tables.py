"""Print the README's tables from the files the scripts wrote (so the README quotes what the code produced).

python scripts/readme_tables.py metrics docs/figures/metrics.json
python scripts/readme_tables.py bench benchmarks/results/bench_env.json
"""

import json
import sys


def metrics_table(path: str) -> str:
    data = json.loads(open(path).read())
    rows = ["| metric | WMRTrack-v0 | ideal kinematic model (7) |", "|---|---|---|"]
    for key, value in data["wmrtrack"].items():
        ideal = data["ideal_kinematic"][key]
        cells = ["never" if v is None else f"{v:.4g}" for v in (value, ideal)]
        rows.append(f"| {key} | {cells[0]} | {cells[1]} |")
    return "\n".join(rows)


def bench_table(path: str) -> str:
    data = json.loads(open(path).read())
    return "\n".join(
        [
            "| env | steps/s |",
            "|---|---|",
            f"| WMRTrack-v0 (2 substeps of 5 ms) | {data['wmrtrack_v0_steps_per_s']:.0f} |",
            f"| Pendulum-v1 | {data['pendulum_v1_steps_per_s']:.0f} |",
            f"| ratio | {data['ratio']:.2f} |",
        ]
    )


if __name__ == "__main__":
    kind, path = sys.argv[1], sys.argv[2]
    print(metrics_table(path) if kind == "metrics" else bench_table(path))
