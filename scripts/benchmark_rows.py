"""Write the shipped rows of the benchmark (wmr_gym/experiments/data/test_set_cells.json) from the committed
comparisons: every policy's per-cell means, so that ``wmr-gym compare`` scores a new policy beside them without
re-running them.

    python scripts/benchmark_rows.py            # after benchmarks/compare.py --docs and the deployment comparisons

The sources are docs/comparison/episodes.csv.gz (the comparison of every classical law and agent) and the deployment
comparisons of the README's last two rows; a policy in several is taken from the first.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
SOURCES = [ROOT / "docs" / "comparison", ROOT / "benchmarks" / "results" / "deployment" / "comparison_ahead",
           ROOT / "benchmarks" / "results" / "deployment" / "comparison_envelope_top_faded"]  # fmt: skip
NUMBERS = ("rms_position_error_m", "mean_position_error_last_5s_m")


def main(argv: list[str] | None = None) -> int:
    from wmr_gym.experiments.benchmark import SHIPPED_ROWS, cell_means
    from wmr_gym.experiments.report import read_episodes

    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.parse_args(argv)
    policies: dict[str, dict] = {}
    for folder in SOURCES:
        rows = read_episodes(folder)
        by_policy: dict[tuple[str, str], list[dict]] = {}
        for row in rows:
            parsed = {**row, "terminated": row["terminated"] == "True"}
            for key in NUMBERS:
                parsed[key] = float(row[key]) if row[key] not in ("", "nan") else float("nan")
            seed = row["training_seed"] or "none"
            by_policy.setdefault((row["policy"], seed), []).append(parsed)
        for (policy, seed), mine in by_policy.items():
            if policy in policies and seed in policies[policy] and folder != SOURCES[0]:
                continue  # a policy of an earlier source
            means = cell_means(mine)
            policies.setdefault(policy, {})[seed] = {
                label: {k: (float(f"{v:.10g}") if isinstance(v, float) else v) for k, v in entry.items()}
                for label, entry in means.items()
            }
    SHIPPED_ROWS.parent.mkdir(parents=True, exist_ok=True)
    SHIPPED_ROWS.write_text(json.dumps({"sources": [str(p.relative_to(ROOT)) for p in SOURCES],
                                        "policies": policies}, separators=(",", ":")) + "\n")  # fmt: skip
    print(f"wrote {SHIPPED_ROWS.relative_to(ROOT)}: {len(policies)} policies, "
          f"{sum(len(s) for s in policies.values())} training seeds ({SHIPPED_ROWS.stat().st_size / 1e3:.0f} kB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
