"""Each training seed's test-set scores: the targets of the distillation issue hold "for every seed".

    python benchmarks/seed_scores.py benchmarks/results/deployment/comparison_envelope_faded
    python benchmarks/seed_scores.py benchmarks/results/deployment/comparison_ahead --policies kanayama_tuned_ahead

Reads a comparison's episodes.csv (benchmarks/compare.py) and prints, for every policy but the scores' reference
(the SMC) and every training seed, the RMS score and the steady-state score as the comparison defines them (the
SMC's error over the policy's, per cell; docs/results.md), each the IQM over that seed's cells alone, with the seed's
lost episodes. The comparison's own table gives the IQM over seeds and cells together.
"""

from __future__ import annotations

import argparse

import numpy as np
from supervisor_report import SCORES, cell_means, iqm, read_rows

from wmr_gym.experiments.cli import check_distinct, path_argument
from wmr_gym.experiments.report import episodes_file
from wmr_gym.experiments.statistics import normalised_score
from wmr_gym.experiments.testset import SCORE_REFERENCE


def seed_scores(rows: list[dict]) -> dict[str, dict[str, dict[str, float]]]:
    """{policy: {training seed: {"rms": IQM over cells, "steady_state": IQM over cells, "lost": episodes}}}."""
    result: dict[str, dict[str, dict[str, float]]] = {}
    for score, (kind, metric) in SCORES.items():
        means = cell_means(rows, kind, metric)
        reference = {cell: v for (policy, _, cell), v in means.items() if policy == SCORE_REFERENCE}
        for (policy, seed, cell), value in sorted(means.items()):
            if policy == SCORE_REFERENCE:
                continue
            entry = result.setdefault(policy, {}).setdefault(seed, {"cells": {}})
            entry["cells"].setdefault(score, []).append(
                float(normalised_score(np.array([reference[cell]]), np.array([value]))[0]))
    for policy, seeds in result.items():
        for seed, entry in seeds.items():
            cells = entry.pop("cells")
            for score in SCORES:
                entry[score] = iqm(cells[score])
            entry["lost"] = sum(r["terminated"] == "True" for r in rows
                                if r["policy"] == policy and r["training_seed"] == seed)  # fmt: skip
    return result


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("comparison", type=path_argument, help="a comparison's folder (benchmarks/compare.py --out)")
    parser.add_argument("--policies", nargs="+", help="only these policies (default: all but the SMC)")
    args = parser.parse_args(argv)
    check_distinct(parser, "--policies", args.policies)
    if episodes_file(args.comparison) is None:
        parser.error(f"{args.comparison} holds no episodes.csv: give the --out folder of benchmarks/compare.py")
    rows = read_rows(args.comparison)
    if not any(r["policy"] == SCORE_REFERENCE for r in rows):
        parser.error(f"{args.comparison} has no {SCORE_REFERENCE} rows: the scores' reference must be compared too")
    scores = seed_scores(rows)
    unknown = sorted(set(args.policies or ()) - set(scores))
    if unknown:
        parser.error(f"--policies {' '.join(unknown)}: not in {args.comparison} (it holds {', '.join(scores)})")
    print("| policy | training seed | RMS score (IQM over cells) | steady-state score (IQM over cells) | lost |")
    print("|---|---|---|---|---|")
    for policy, seeds in scores.items():
        if args.policies and policy not in args.policies:
            continue
        for seed, entry in seeds.items():
            print(f"| {policy} | {seed} | {entry['rms']:.3f} | {entry['steady_state']:.3f} | {entry['lost']} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
