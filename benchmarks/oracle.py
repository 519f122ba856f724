"""The optimum as the yardstick: the oracle's bound on every test cell that has one, and every policy's gap to it.

    python benchmarks/oracle.py                          # every bounded cell, 10 episodes each (about 10 minutes)
    python benchmarks/oracle.py --episodes 2 --out /tmp/oracle

For each cell of the test set (``wmr_gym.experiments.testset``) whose episodes have a bound (no random pushes,
ideal sensors, no delay: the nominal cells; the randomized and hardware presets draw pushes and noise), the oracle
(``wmr_gym.experiments.optimal``) solves each episode's relaxation (voltages free within the supply: no controller
can do better) and set-point plan (set-points through unsaturated PI loops: achievable in the env), with the
reference known in full, and replays the plan in the env. The gaps read the comparison's episodes
(``--comparison``, default docs/comparison: the same cells and env seeds) and give each policy's gap to the
relaxation, (RMS - bound) / bound, as an IQM over its training seeds and the transient and paper cells with a 95 %
stratified-bootstrap interval (rliable), and the same against the set-point plan. Writes OUT/oracle.json (one row
an episode) and OUT/optimality_gap.json, and prints the table.
"""

from __future__ import annotations

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from wmr_gym.experiments.cli import folder_argument, fresh_out, path_argument, whole_number  # noqa: E402

COMPARISONS = [ROOT / "docs" / "comparison", ROOT / "benchmarks" / "results" / "deployment" / "comparison_ahead",
               ROOT / "benchmarks" / "results" / "deployment" / "comparison_envelope_top_faded"]  # fmt: skip


def bounded_cells(max_seconds: float | None = None) -> list:
    """The test cells whose episodes have a bound: the nominal ones."""
    from wmr_gym.experiments.testset import scenario_cells

    return [c for c in scenario_cells(max_seconds) if c.preset == "none"]


def _solve(task: tuple) -> dict | None:
    from wmr_gym.experiments.optimal import cell_optimum

    cell, seed = task
    return cell_optimum(cell, seed)


def gap_table(episode_rows: list[dict], bounds: list[dict]) -> dict[str, dict]:
    """policy -> the IQM of its gaps to both bounds with intervals (``optimality_gaps``, ``aggregate``), and the
    episodes of any policy below the relaxation (none, if the bound is one)."""
    from wmr_gym.experiments.optimal import optimality_gaps
    from wmr_gym.experiments.statistics import aggregate

    below = optimality_gaps(episode_rows, bounds, "relaxation_rms_m", per_episode=True)
    by_episode = {(b["reference"], b["start"], int(b["seed"])): b["relaxation_rms_m"] for b in bounds}
    def bound_of(r: dict) -> float:
        return by_episode.get((r["reference"], r["start"], int(r["seed"])), 0.0)

    rows_below = [f"{r['policy']} seed {r['training_seed']}: {r['reference']}/{r['start']} env seed {r['seed']}"
                  for r in episode_rows if r["disturbance"] == "none" and r["kind"] != "steady"
                  and float(r["rms_position_error_m"]) < bound_of(r)]  # fmt: skip
    table: dict[str, dict] = {"_episodes_below_the_relaxation": {"count": sum(g < 0 for g in below),
                                                                  "of": len(below), "rows": rows_below}}  # fmt: skip
    for bound in ("relaxation_rms_m", "setpoint_plan_rms_m"):
        gaps = optimality_gaps(episode_rows, bounds, bound)
        common = set.intersection(*(set(g["cells"]) for g in gaps.values()))
        matrices = {p: g["gaps"][:, [g["cells"].index(c) for c in sorted(common)]] for p, g in gaps.items()}
        for policy, entry in aggregate(matrices).items():
            table.setdefault(policy, {"cells": len(common)})[bound.removesuffix("_rms_m")] = {
                "iqm": entry["iqm"], "ci_low": entry["iqm_ci_low"], "ci_high": entry["iqm_ci_high"],
                "runs": entry["runs"]}  # fmt: skip
    return table


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=whole_number(1, 10), default=10, help="episodes a cell (default 10)")
    parser.add_argument("--workers", type=whole_number(1, 64), default=2, help="processes (default 2)")
    parser.add_argument("--comparison", type=path_argument, nargs="+", default=COMPARISONS,
                        help="the comparisons whose policies get a gap, a policy in several taken from the first "
                        "(default: docs/comparison and the deployment answer's, the README's)")  # fmt: skip
    parser.add_argument("--out", type=folder_argument, help="where the JSON goes (default out/oracle-<time>)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)
    from wmr_gym.experiments.progress import progress_bar
    from wmr_gym.experiments.report import episodes_file, read_episodes
    from wmr_gym.experiments.testset import BASE_SEED

    missing = [str(folder) for folder in args.comparison if episodes_file(folder) is None]
    if missing:
        parser.error(f"--comparison {' '.join(missing)} holds no episodes.csv: give compare.py --out folders")
    out = args.out or fresh_out("oracle", ROOT)
    tasks = [(cell, BASE_SEED + k) for cell in bounded_cells() for k in range(args.episodes)]
    bar = progress_bar(len(tasks), "oracle", enabled=not args.quiet, unit="episode")
    bounds = []
    with ProcessPoolExecutor(args.workers) as pool:
        for row in pool.map(_solve, tasks):
            bar.update()
            if row is not None:
                bounds.append(row)
    bar.close()
    rows: list[dict] = []
    for folder in args.comparison:  # a policy in several comparisons: the first's rows
        have = {r["policy"] for r in rows}
        rows += [r for r in read_episodes(folder) if r["policy"] not in have]
    table = gap_table(rows, bounds)
    out.mkdir(parents=True, exist_ok=True)
    (out / "oracle.json").write_text(json.dumps(bounds, indent=1) + "\n")
    (out / "optimality_gap.json").write_text(json.dumps(table, indent=1) + "\n")
    print(f"{len(bounds)} episodes bounded over {len({(b['reference'], b['start']) for b in bounds})} cells; "
          f"solves {sum(b['solve_s'] for b in bounds):.0f} s in all")  # fmt: skip
    print("| policy | gap to the relaxation, IQM [95 % CI] | gap to the set-point plan, IQM [95 % CI] |")
    print("|---|---|---|")
    policies = {k: v for k, v in table.items() if not k.startswith("_")}
    below = table["_episodes_below_the_relaxation"]
    print(f"recorded episodes of any policy below the relaxation: {below['count']} of {below['of']} {below['rows']}")
    for policy, entry in sorted(policies.items(), key=lambda kv: kv[1]["relaxation"]["iqm"]):
        r, s = entry["relaxation"], entry["setpoint_plan"]
        print(f"| {policy} | {100 * r['iqm']:.1f} % [{100 * r['ci_low']:.1f}, {100 * r['ci_high']:.1f}] | "
              f"{100 * s['iqm']:.1f} % [{100 * s['ci_low']:.1f}, {100 * s['ci_high']:.1f}] |")  # fmt: skip
    print(f"wrote {out / 'oracle.json'} and {out / 'optimality_gap.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
