"""What the distillation's old seed rule cost: each training seed's test score on the cells its rollout touched.

    python benchmarks/seed_leak.py

Before ``wmr_gym.envs.splits.check_training_seeds``, the distillation's round k of seed s rolled out from env seed
``1000 s + 100 k``: seed 1's first round began on env seeds 1000-1015 of ``WMRTrackRandom-v0``, whose first
episodes are the test cells' own (random references, random starts; the randomized robots exactly, the nominal
and hardware ones with the same references). This reads the comparisons' episodes (docs/comparison and
benchmarks/results/deployment) and prints, for every distilled agent of that rule, each training seed's mean RMS
position error on those cells: had the leak helped, seed 1 would stand out of its siblings there.
"""

from __future__ import annotations

import argparse
import csv
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
EPISODES = [ROOT / "docs" / "comparison" / "episodes.csv",
            *sorted((ROOT / "benchmarks" / "results" / "deployment").glob("*/episodes.csv"))]  # fmt: skip
AGENTS = ("mpc_student", "mpc_student_kanayama", "mpc_student_kanayama_faded", "mpc_student_kanayama_ahead",
          "mpc_student_kanayama_ahead_faded")  # fmt: skip
LEAKED_SEED = 1


def per_seed_errors(paths: list[Path]) -> dict[str, dict[str, dict[str, float]]]:
    """{agent: {preset: {training seed: mean RMS error (m)}}} on the transient random-reference cells."""
    errors: dict = defaultdict(lambda: defaultdict(lambda: defaultdict(dict)))
    for path in paths:
        with open(path) as f:
            for row in csv.DictReader(f):
                if row["policy"] in AGENTS and row["kind"] == "transient" and row["reference"] == "random":
                    cell = errors[row["policy"]][row["disturbance"]][row["training_seed"]]
                    cell[row["seed"]] = float(row["rms_position_error_m"])  # one episode once, whichever file
    return {agent: {preset: {seed: float(np.mean(list(episodes.values()))) for seed, episodes in sorted(seeds.items())}
                    for preset, seeds in presets.items()} for agent, presets in errors.items()}  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter).parse_args(argv)
    missing = [str(p) for p in EPISODES if not p.is_file()]
    if missing:
        print(f"seed_leak.py: error: missing {', '.join(missing)}: run the comparisons of docs/deployment.md first",
              file=sys.stderr)  # fmt: skip
        return 2
    for agent, presets in per_seed_errors(EPISODES).items():
        for preset, seeds in presets.items():
            others = [v for s, v in seeds.items() if s != str(LEAKED_SEED)]
            print(f"{agent}, random/{preset}: seed {LEAKED_SEED} {1000 * seeds[str(LEAKED_SEED)]:.2f} mm, the other "
                  f"seeds {1000 * min(others):.2f} to {1000 * max(others):.2f} mm")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
