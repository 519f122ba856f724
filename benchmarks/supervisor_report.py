"""The safety supervisor on the test set: each agent with and without it, episode for episode.

    python benchmarks/compare.py --supervised --policies smc AGENT ... --workers 2 \
        --out benchmarks/results/supervisor/comparison                    # the supervised runs (about an hour here)
    python benchmarks/supervisor_report.py                               # joins them with the unsupervised ones

Reads the supervised comparison's episodes.csv and the unsupervised ones (docs/comparison/ and
benchmarks/results/deployment/comparison/: the same test set, env seeds 1000-1009, the same code) and reports per
agent, over every training seed: lost episodes with and without the supervisor, takeovers per episode and time under
the fallback, and the scores on the (training seed, cell) pairs where the unsupervised agent lost no episode: the
RMS and steady-state scores' IQM over those pairs with and without the supervisor, and the largest change of one
pair's score. Writes benchmarks/results/supervisor/test_set.json and test_set.md.
"""

from __future__ import annotations

import argparse
import json
from collections import defaultdict
from pathlib import Path

import numpy as np
from deployment import DEFAULT_COMPARISONS

from wmr_gym.experiments.cli import check_distinct, folder_argument, fresh_out, path_argument
from wmr_gym.experiments.report import episodes_file, read_episodes

ROOT = Path(__file__).resolve().parents[1]
UNSUPERVISED = DEFAULT_COMPARISONS  # the unsupervised runs: the comparisons the deployment table joins
SUFFIX = "+supervisor"
SCORES = {"rms": ("transient", "rms_position_error_m"), "steady_state": ("steady", "mean_position_error_last_5s_m")}


def read_rows(folder: Path) -> list[dict]:
    return read_episodes(folder)


def cell_means(rows: list[dict], kind: str, metric: str) -> dict[tuple, float]:
    """(policy, training seed, cell) -> the mean of ``metric`` over the cell's episodes."""
    values: dict[tuple, list[float]] = defaultdict(list)
    for r in rows:
        if r["kind"] == kind and r[metric] not in ("", "None"):
            values[(r["policy"], r["training_seed"], (r["reference"], r["disturbance"], r["start"]))].append(
                float(r[metric]))
    return {key: float(np.mean(v)) for key, v in values.items()}


def iqm(values: list[float]) -> float:
    from scipy.stats import trim_mean

    return float(trim_mean(np.asarray(values), 0.25)) if values else float("nan")


def main(argv: list[str] | None = None) -> int:
    from wmr_gym.experiments.statistics import normalised_score

    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--supervised", type=path_argument, nargs="+",
                        default=[ROOT / "benchmarks" / "results" / "supervisor" / name
                                 for name in ("comparison", "comparison_rest", "comparison_students", "comparison_e3",
                                              "comparison_ahead", "comparison_sac_gs4", "comparison_envelope",
                                              "comparison_envelope_faded", "comparison_envelope_top",
                                              "comparison_envelope_top_faded", "comparison_preview_top",
                                              "comparison_preview_top_faded")],
                        help="the supervised comparisons' folders (default: those of docs/safety.md)")  # fmt: skip
    parser.add_argument("--out", type=folder_argument, default=None)
    args = parser.parse_args(argv)
    if args.out is None:  # a new folder: never over a tracked result
        args.out = fresh_out("supervisor_report", ROOT)
    check_distinct(parser, "--supervised", args.supervised)
    missing = [str(p / "episodes.csv") for p in args.supervised if episodes_file(p) is None]
    if missing:
        parser.error(f"missing {', '.join(missing)}: run benchmarks/compare.py first (see --help)")
    supervised = [r for folder in args.supervised for r in read_rows(folder)]
    agents = sorted({r["policy"].removesuffix(SUFFIX) for r in supervised if r["policy"].endswith(SUFFIX)})
    plain: list[dict] = []
    for folder in (f for f in UNSUPERVISED if episodes_file(f) is not None):  # the later one wins, as deployment's
        rows = read_rows(folder)
        have = {r["policy"] for r in rows}
        plain = [r for r in plain if r["policy"] not in have] + rows
    lost_cells = {(r["policy"], r["training_seed"], (r["reference"], r["disturbance"], r["start"]))
                  for r in plain if r["terminated"] == "True"}  # fmt: skip
    report = {}
    for agent in agents:
        mine = [r for r in supervised if r["policy"] == agent + SUFFIX]
        before = [r for r in plain if r["policy"] == agent]
        if not before:
            parser.error(f"no unsupervised episodes of {agent} in {', '.join(str(f) for f in UNSUPERVISED)}: run "
                         "benchmarks/compare.py on it without --supervised first")  # fmt: skip
        entry = {"episodes": len(mine), "training_seeds": len({r["training_seed"] for r in mine}),
                 "lost_unsupervised": sum(r["terminated"] == "True" for r in before),
                 "lost_supervised": sum(r["terminated"] == "True" for r in mine),
                 "takeovers_per_episode": float(np.mean([float(r["interventions"]) for r in mine])),
                 "episodes_with_a_takeover": sum(float(r["interventions"]) > 0 for r in mine),
                 "time_under_fallback_s_per_episode":
                     float(np.mean([float(r["time_under_fallback_s"]) for r in mine]))}  # fmt: skip
        for name, (kind, metric) in SCORES.items():
            smc = cell_means([r for r in plain if r["policy"] == "smc"], kind, metric)
            alone, guarded = cell_means(before, kind, metric), cell_means(mine, kind, metric)
            pairs = [(a, g, cell) for (p, s, cell), a in alone.items() if (p, s, cell) not in lost_cells
                     for g in [guarded.get((agent + SUFFIX, s, cell))] if g is not None]  # fmt: skip
            score_alone = [float(normalised_score(smc[("smc", "", c)], a)) for a, _, c in pairs]
            score_guarded = [float(normalised_score(smc[("smc", "", c)], g)) for _, g, c in pairs]
            changes = np.abs(np.array(score_guarded) - np.array(score_alone))
            entry[name] = {"pairs_without_a_loss": len(pairs), "iqm_unsupervised": iqm(score_alone),
                           "iqm_supervised": iqm(score_guarded),
                           "iqm_change": iqm(score_guarded) - iqm(score_alone),
                           "largest_pair_change": float(changes.max()) if len(changes) else 0.0,
                           "pairs_changed": int(np.sum(changes > 0))}  # fmt: skip
        report[agent] = entry
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "test_set.json").write_text(json.dumps(report, indent=2))
    lines = ["| agent | seeds | lost, alone | lost, supervised | takeovers / episode | time under the fallback (s / "
             "episode) | RMS score IQM, alone / supervised (cells without a loss) | steady-state score IQM, alone / "
             "supervised | largest change of a (seed, cell) score |",
             "|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
    for agent, e in report.items():
        r, s = e["rms"], e["steady_state"]
        lines.append(f"| {agent} | {e['training_seeds']} | {e['lost_unsupervised']}/{e['episodes']} | "
                     f"{e['lost_supervised']}/{e['episodes']} | {e['takeovers_per_episode']:.3f} | "
                     f"{e['time_under_fallback_s_per_episode']:.2f} | {r['iqm_unsupervised']:.3f} / "
                     f"{r['iqm_supervised']:.3f} | {s['iqm_unsupervised']:.3f} / {s['iqm_supervised']:.3f} | "
                     f"{max(r['largest_pair_change'], s['largest_pair_change']):.3f} |")  # fmt: skip
    (args.out / "test_set.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    print(f"wrote {args.out / 'test_set.json'} and test_set.md")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
