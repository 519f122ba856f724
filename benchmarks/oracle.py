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
an episode), OUT/optimality_gap.json and OUT/optimality.png (each headline policy's RMS against both bounds, per
group of cells), and prints the table. ``--bounds oracle.json`` reads the bounds of an earlier run instead of
solving (seconds: a new comparison's gaps).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from wmr_gym.experiments.cli import folder_argument, fresh_out, path_argument, whole_number  # noqa: E402

# the policies the figure shows (the README's table), with the groups of cells it pools
HEADLINE = ("smc", "smc_tuned", "kanayama_tuned", "kanayama_tuned_ahead", "ppo_feedforward_speed",
            "residual_ppo_tuned_frames", "mpc_student_kanayama_ahead_envelope_top_faded", "mpc",
            "oracle plan, tracked (privileged)")  # fmt: skip
GROUPS = {"paper's scenario": ("circle",), "held-out references": ("circle", "line", "figure8", "sinusoid"),
          "random references": ("random",),
          "out of distribution": ("circle_reverse", "random_reverse", "random_fast", "circle_tight")}  # fmt: skip
OKABE_ITO = ("#000000", "#E69F00", "#56B4E9", "#009E73", "#CC79A7", "#0072B2", "#D55E00", "#999999", "#882255")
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
    from wmr_gym.experiments.optimal import matched_gaps, optimality_gaps
    from wmr_gym.experiments.statistics import aggregate

    matched = matched_gaps(episode_rows, bounds)
    rows_below = [f"{r['policy']} seed {r['training_seed']}: {r['reference']}/{r['start']} env seed {r['seed']}"
                  for r, gap in matched if gap < 0]  # fmt: skip
    table: dict[str, dict] = {"_episodes_below_the_relaxation": {"count": len(rows_below), "of": len(matched),
                                                                  "rows": rows_below}}  # fmt: skip
    for bound in ("relaxation_rms_m", "setpoint_plan_rms_m"):
        gaps = optimality_gaps(episode_rows, bounds, bound)
        common = set.intersection(*(set(g["cells"]) for g in gaps.values()))
        matrices = {p: g["gaps"][:, [g["cells"].index(c) for c in sorted(common)]] for p, g in gaps.items()}
        for policy, entry in aggregate(matrices).items():
            table.setdefault(policy, {"cells": len(common)})[bound.removesuffix("_rms_m")] = {
                "iqm": entry["iqm"], "ci_low": entry["iqm_ci_low"], "ci_high": entry["iqm_ci_high"],
                "runs": entry["runs"]}  # fmt: skip
    return table


PLAN_ROWS = {"setpoint_plan_replayed_rms_m": "oracle plan, open loop (privileged)",
             "setpoint_plan_tracked_rms_m": "oracle plan, tracked (privileged)"}  # fmt: skip


def plan_rows(bounds: list[dict]) -> list[dict]:
    """The set-point plan as the env ran it, open loop and tracked by the tuned Kanayama law, as comparison rows:
    a slow teacher that knows the episode's whole reference (one solve an episode)."""
    return [{"policy": name, "training_seed": "", "kind": b["kind"], "reference": b["reference"],
             "disturbance": b["disturbance"], "start": b["start"], "seed": b["seed"], "rms_position_error_m": b[key]}
            for b in bounds for key, name in PLAN_ROWS.items() if key in b]  # fmt: skip


def group_means(rows: list[dict], bounds: list[dict]) -> dict[str, dict[str, float]]:
    """group -> {"relaxation", "setpoint_plan", policy...: the mean RMS (m) over the group's bounded episodes}
    (the paper's scenario is its own start; the others pool the random starts)."""
    out: dict[str, dict[str, float]] = {}
    for group, references in GROUPS.items():
        start = "paper" if group == "paper's scenario" else "random"
        mine = [b for b in bounds if b["reference"] in references and b["start"] == start]
        keys = {(b["reference"], int(b["seed"])) for b in mine}
        entry = {"relaxation": float(np.mean([b["relaxation_rms_m"] for b in mine])),
                 "setpoint_plan": float(np.mean([b["setpoint_plan_rms_m"] for b in mine]))}  # fmt: skip
        for policy in HEADLINE:
            values = [float(r["rms_position_error_m"]) for r in rows if r["policy"] == policy
                      and r["disturbance"] == "none" and r["start"] == start
                      and (r["reference"], int(r["seed"])) in keys]  # fmt: skip
            if values:
                entry[policy] = float(np.mean(values))
        out[group] = entry
    return out


def plot(groups: dict[str, dict[str, float]], path: Path) -> None:
    """Small multiples, one a group: each headline policy's mean RMS as a dot, the relaxation (no controller can
    go below it) and the set-point plan (achievable in the env) as lines."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(groups), figsize=(4.2 * len(groups), 3.8), sharey=True)
    for ax, (group, entry) in zip(axes, groups.items(), strict=True):
        policies = [p for p in HEADLINE if p in entry]
        for k, policy in enumerate(policies):
            ax.plot(1000 * entry[policy], k, "o", color=OKABE_ITO[k % len(OKABE_ITO)])
        ax.axvline(1000 * entry["relaxation"], color="#000000", linestyle="-", linewidth=1.2)
        ax.axvline(1000 * entry["setpoint_plan"], color="#000000", linestyle="--", linewidth=1.0)
        ax.set_title(group, fontsize=10)
        ax.set_xlabel("mean RMS position error (mm)")
        ax.grid(axis="x", alpha=0.3)
    axes[0].set_yticks(range(len(HEADLINE)), HEADLINE, fontsize=8)
    axes[0].invert_yaxis()
    title = ("Every controller against the optimum: solid line the relaxation (voltages free: the bound), dashed the "
             "set-point plan (achievable in the env); nominal robot, random starts")
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=whole_number(1, 10), default=10, help="episodes a cell (default 10)")
    parser.add_argument("--workers", type=whole_number(1, 64), default=2, help="processes (default 2)")
    parser.add_argument("--comparison", type=path_argument, nargs="+", default=COMPARISONS,
                        help="the comparisons whose policies get a gap, a policy in several taken from the first "
                        "(default: docs/comparison and the deployment answer's, the README's)")  # fmt: skip
    parser.add_argument("--out", type=folder_argument, help="where the JSON goes (default out/oracle-<time>)")
    parser.add_argument("--bounds", type=path_argument, help="an earlier run's oracle.json: no solve")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)
    from wmr_gym.experiments.progress import map_in_processes
    from wmr_gym.experiments.report import episodes_file, read_episodes
    from wmr_gym.experiments.testset import BASE_SEED
    from wmr_gym.rl.run_files import read_json

    missing = [str(folder) for folder in args.comparison if episodes_file(folder) is None]
    if missing:
        parser.error(f"--comparison {' '.join(missing)} holds no episodes.csv: give compare.py --out folders")
    out = args.out or fresh_out("oracle", ROOT)
    if args.bounds is not None:
        bounds = read_json(args.bounds, "--bounds")
    else:
        tasks = [(cell, BASE_SEED + k) for cell in bounded_cells() for k in range(args.episodes)]
        solved = map_in_processes(_solve, tasks, args.workers, "oracle", not args.quiet, unit="episode")
        bounds = [row for row in solved if row is not None]
    rows: list[dict] = []
    for folder in args.comparison:  # a policy in several comparisons: the first's rows
        have = {r["policy"] for r in rows}
        rows += [r for r in read_episodes(folder) if r["policy"] not in have]
    rows += plan_rows(bounds)
    table = gap_table(rows, bounds)
    groups = group_means(rows, bounds)
    table["_group_means_m"] = groups
    out.mkdir(parents=True, exist_ok=True)
    if args.bounds is None or args.bounds.resolve() != (out / "oracle.json").resolve():
        (out / "oracle.json").write_text(json.dumps(bounds, indent=1) + "\n")
    (out / "optimality_gap.json").write_text(json.dumps(table, indent=1) + "\n")
    plot(groups, out / "optimality.png")
    print(f"{len(bounds)} episodes bounded over {len({(b['reference'], b['start']) for b in bounds})} cells; "
          f"solves {sum(b['solve_s'] for b in bounds):.0f} s in all")  # fmt: skip
    print("| policy | gap to the relaxation, IQM [95 % CI] | gap to the set-point plan, IQM [95 % CI] |")
    print("|---|---|---|")
    policies = {k: v for k, v in table.items() if not k.startswith("_")}
    for group, entry in groups.items():
        print(f"{group}: relaxation {1000 * entry['relaxation']:.1f} mm, set-point plan "
              f"{1000 * entry['setpoint_plan']:.1f} mm, the MPC {1000 * entry.get('mpc', float('nan')):.1f} mm")
    below = table["_episodes_below_the_relaxation"]
    print(f"recorded episodes of any policy below the relaxation: {below['count']} of {below['of']} {below['rows']}")
    for policy, entry in sorted(policies.items(), key=lambda kv: kv[1]["relaxation"]["iqm"]):
        r, s = entry["relaxation"], entry["setpoint_plan"]
        print(f"| {policy} | {100 * r['iqm']:.1f} % [{100 * r['ci_low']:.1f}, {100 * r['ci_high']:.1f}] | "
              f"{100 * s['iqm']:.1f} % [{100 * s['ci_low']:.1f}, {100 * s['ci_high']:.1f}] |")  # fmt: skip
    print(f"wrote {out / 'oracle.json'}, {out / 'optimality_gap.json'} and {out / 'optimality.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
