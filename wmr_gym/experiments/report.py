"""The comparison's aggregation and tables: per-episode rows to summaries with bootstrap intervals, normalised
scores against the paper's SMC aggregated over seeds and cells with rliable, markdown tables, the training costs.

Per (seed, cell) a normalised score: the SMC's (paper gains) mean error over the cell's episodes divided by the
policy's (errors floored at 0.1 mm), so that the SMC scores 1 and a score of 2 is half its error; the RMS score on
the transient cells and the steady-state score on the near-start cells; IQM, mean and optimality gap with 95 %
stratified-bootstrap intervals, the probability of improvement over the SMC, performance profiles.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

from wmr_gym.experiments.testset import (
    HEADLINE,
    SCORE_REFERENCE,
    groups,
)


def episodes_file(folder: Path) -> Path | None:
    """A comparison folder's per-episode rows: episodes.csv as the runner writes it, or episodes.csv.gz as the
    repository keeps its recorded comparisons; None if it has neither."""
    for name in ("episodes.csv", "episodes.csv.gz"):
        if (Path(folder) / name).is_file():
            return Path(folder) / name
    return None


def read_episodes(folder: Path) -> list[dict]:
    """The per-episode rows of a comparison folder (``episodes_file``), as CSV strings by column."""
    import gzip

    path = episodes_file(folder)
    if path is None:
        raise FileNotFoundError(f"{folder} holds no episodes.csv (nor episodes.csv.gz): give a benchmarks/compare.py "
                                "--out folder")  # fmt: skip
    with (gzip.open(path, "rt", newline="") if path.suffix == ".gz" else open(path, newline="")) as f:
        return list(csv.DictReader(f))


def write_csv(path: Path, rows: list[dict]) -> None:
    """The rows as CSV, with every key any row has (in order of first appearance; empty where a row lacks it)."""
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(dict.fromkeys(k for row in rows for k in row)))
        writer.writeheader()
        writer.writerows(rows)


def selected(rows: list[dict], policy: str, kind: str, references: tuple, preset: str) -> list[dict]:
    return [r for r in rows if r["policy"] == policy and r["kind"] == kind and r["reference"] in references
            and r["disturbance"] == preset]  # fmt: skip


def _same_episode(a: dict, b: dict) -> bool:
    """Whether two episodes have the same headline metrics, to 1e-9 relative (a deterministic scenario)."""
    for key in HEADLINE:
        x, y = a[key], b[key]
        if (x is None) != (y is None) or (x is not None and not math.isclose(x, y, rel_tol=1e-9, abs_tol=1e-12)):
            return False
    return True


def interval(groups_of_values: list[np.ndarray], confidence: float = 0.95) -> tuple[float, float]:
    """95 % percentile-bootstrap interval of the mean (scipy.stats.bootstrap, seeded): over the groups' means when
    there are several groups (training seeds), else over the one group's values (episodes)."""
    from scipy.stats import bootstrap

    if len(groups_of_values) > 1:
        values = np.array([np.mean(g) for g in groups_of_values if len(g)])
    else:
        values = np.asarray(groups_of_values[0], dtype=np.float64)
    if len(values) == 0:
        return (float("nan"), float("nan"))
    if len(values) < 2 or np.all(values == values[0]):
        return (float(values[0]), float(values[0]))
    result = bootstrap((values,), np.mean, confidence_level=confidence, n_resamples=2000, method="percentile",
                       random_state=np.random.default_rng(0))  # fmt: skip
    return (float(result.confidence_interval.low), float(result.confidence_interval.high))


def summarise(rows: list[dict]) -> list[dict]:
    summary = []
    for policy in dict.fromkeys(r["policy"] for r in rows):
        for label, kind, references, preset in groups():
            chosen = selected(rows, policy, kind, references, preset)
            if not chosen:
                continue
            seeds = list(dict.fromkeys(r["training_seed"] for r in chosen))
            deduplicated = []
            for seed in seeds:  # a deterministic scenario: one episode per training seed, however many env seeds
                mine = [r for r in chosen if r["training_seed"] == seed]
                deduplicated += mine[:1] if all(_same_episode(mine[0], r) for r in mine[1:]) else mine
            chosen = deduplicated
            entry = {"policy": policy, "scenario": label, "training_seeds": len(seeds), "episodes": len(chosen),
                     "lost": sum(bool(r["terminated"]) for r in chosen),
                     "solver_fallbacks": sum(int(r.get("solver_fallbacks") or 0) for r in chosen)}  # fmt: skip
            if any(r.get("interventions") not in (None, "") for r in chosen):  # a supervised policy
                entry["interventions_per_episode"] = float(np.mean([float(r["interventions"]) for r in chosen]))
                entry["time_under_fallback_s"] = float(np.mean([float(r["time_under_fallback_s"]) for r in chosen]))
            for key in HEADLINE:
                per_seed = [np.array([r[key] for r in chosen if r["training_seed"] == s and r[key] is not None],
                                     dtype=np.float64) for s in seeds]  # fmt: skip
                pooled = np.concatenate(per_seed)
                entry[key] = float(np.mean(pooled)) if len(pooled) else float("nan")
                entry[f"{key}_ci_low"], entry[f"{key}_ci_high"] = interval(per_seed)
                entry[f"{key}_missing"] = len(chosen) - len(pooled)
                means = [float(np.mean(v)) if len(v) else float("nan") for v in per_seed]
                if len(seeds) > 1 and np.isfinite(means).all():
                    best, worst = int(np.argmin(means)), int(np.argmax(means))
                    entry[f"{key}_best_seed"], entry[f"{key}_best"] = seeds[best], means[best]
                    entry[f"{key}_worst_seed"], entry[f"{key}_worst"] = seeds[worst], means[worst]
            summary.append(entry)
    keys = list(dict.fromkeys(k for e in summary for k in e))
    return [{k: e.get(k) for k in keys} for e in summary]


def score_matrices(rows: list[dict], kind: str, metric: str) -> tuple[dict[str, np.ndarray], list[str]]:
    """Per policy, the (training seeds, cells) matrix of normalised scores against SCORE_REFERENCE on the cells of
    ``kind``."""
    from wmr_gym.experiments.statistics import normalised_score

    cells = list(dict.fromkeys((r["reference"], r["disturbance"], r["start"]) for r in rows if r["kind"] == kind))

    def cell_means(policy: str, seed) -> np.ndarray:
        means = []
        for cell in cells:
            values = [r[metric] for r in rows if r["policy"] == policy and r["training_seed"] == seed
                      and (r["reference"], r["disturbance"], r["start"]) == cell and r["kind"] == kind]  # fmt: skip
            means.append(np.mean(values))
        return np.array(means)

    reference = cell_means(SCORE_REFERENCE, None)
    matrices = {}
    for policy in dict.fromkeys(r["policy"] for r in rows):
        seeds = list(dict.fromkeys(r["training_seed"] for r in rows if r["policy"] == policy))
        matrices[policy] = np.stack([normalised_score(reference, cell_means(policy, s)) for s in seeds])
    return matrices, ["/".join(c) for c in cells]


def seed_means(rows: list[dict], kind: str, metric: str) -> dict[str, np.ndarray]:
    """Per policy, a (training seeds, 1) matrix: each seed's mean of ``metric`` over every episode of the cells of
    ``kind`` (the whole steady-state test set, in and out of distribution, for kind "steady")."""
    out = {}
    for policy in dict.fromkeys(r["policy"] for r in rows):
        seeds = list(dict.fromkeys(r["training_seed"] for r in rows if r["policy"] == policy))
        out[policy] = np.array([[np.mean([r[metric] for r in rows if r["policy"] == policy and r["kind"] == kind
                                          and r["training_seed"] == s])] for s in seeds])  # fmt: skip
    return out


def rms_by_preset(rows: list[dict], reps: int = 2000) -> dict:
    """The RMS score on the transient cells of each disturbance preset alone (the targets "better under the hardware
    and randomized presets"): per preset, its cells and the IQM and mean over seeds and cells (rliable)."""
    from wmr_gym.experiments.statistics import aggregate

    out = {}
    for preset in dict.fromkeys(r["disturbance"] for r in rows if r["kind"] == "transient"):
        matrices, tasks = score_matrices([r for r in rows if r["disturbance"] == preset], "transient",
                                         "rms_position_error_m")  # fmt: skip
        out[preset] = {"cells": tasks, "aggregate": aggregate(matrices, reps=reps)}
    return out


SCORES = {  # name -> (cells' kind, metric)
    "rms": ("transient", "rms_position_error_m"),
    "steady_state": ("steady", "mean_position_error_last_5s_m"),
}


PROFILE_TAUS = np.geomspace(0.1, 100.0, 61)


POI_RESAMPLES = 500


def aggregate_scores(rows: list[dict], reps: int = 2000, poi_reps: int = POI_RESAMPLES) -> dict:
    """The rliable statistics of the rows (aggregate.json): ``reps`` bootstrap resamples for the intervals and
    profiles, ``poi_reps`` for the probabilities of improvement (fewer only for smoke runs)."""
    from wmr_gym.experiments.statistics import aggregate, performance_profiles, probability_of_improvement

    if not any(r["policy"] == SCORE_REFERENCE for r in rows):
        return {}
    result = {}
    for name, (kind, metric) in SCORES.items():
        matrices, tasks = score_matrices(rows, kind, metric)
        profiles, profile_cis = performance_profiles(matrices, PROFILE_TAUS, reps=reps)  # type: ignore[arg-type]  # an array of taus is a sequence
        result[name] = {
            "metric": metric, "cells": tasks, "aggregate": aggregate(matrices, reps=reps),
            # 500 resamples: each runs a Mann-Whitney test per cell and policy in Python (minutes at 2000)
            "probability_of_improvement": probability_of_improvement(matrices, SCORE_REFERENCE, reps=poi_reps),
            "profiles": {"taus": PROFILE_TAUS.tolist(), **{k: v.tolist() for k, v in profiles.items()}},
            "profile_intervals": {k: v.tolist() for k, v in profile_cis.items()},
            "scores": {k: v.tolist() for k, v in matrices.items()},
        }  # fmt: skip
    result["rms_by_preset"] = rms_by_preset(rows, reps)
    # the RL targets in millimetres: each seed's mean last-5 s error over the whole steady-state test set, then the
    # IQM (and mean) over seeds; rliable's bootstrap over seeds (one task)
    steady_mm = seed_means(rows, "steady", "mean_position_error_last_5s_m")
    result["steady_state_error"] = {
        "metric": "mean_position_error_last_5s_m: each training seed's mean over every near-start episode (m)",
        "aggregate": aggregate(steady_mm, reps=reps),
        "per_seed": {k: v[:, 0].tolist() for k, v in steady_mm.items()},
    }
    return result


def _cell(entry: dict, key: str, scale: float, digits: int) -> str:
    mean, low, high = entry[key], entry[f"{key}_ci_low"], entry[f"{key}_ci_high"]
    if mean is None or not np.isfinite(mean):
        return "never"
    if entry["episodes"] == 1:
        return f"{mean * scale:.{digits}f}"
    text = f"{mean * scale:.{digits}f} [{low * scale:.{digits}f}, {high * scale:.{digits}f}]"
    missing = entry.get(f"{key}_missing", 0)
    return text + (f" ({missing} never)" if missing else "")


def markdown_tables(summary: list[dict], aggregates: dict, observed: dict[str, str]) -> str:
    lines = []
    titles = (("rms", "RMS error on the transient cells"), ("steady_state", "last-5 s error from near starts"))
    for name, title in titles:
        if name not in aggregates:
            continue
        data = aggregates[name]
        lines += [f"**Normalised score, {title}** (the SMC's error / the policy's, per cell; "
                  f"{len(data['cells'])} cells; 95 % stratified-bootstrap intervals over training seeds)", "",
                  "| policy | seeds | IQM | mean | optimality gap | P(better than SMC) |",
                  "|---|---|---|---|---|---|"]  # fmt: skip
        for policy, entry in data["aggregate"].items():
            poi = data["probability_of_improvement"].get(policy)
            poi_text = f"{poi['probability']:.2f} [{poi['ci_low']:.2f}, {poi['ci_high']:.2f}]" if poi else "-"
            lines.append(
                f"| {policy} | {entry['runs']} | {entry['iqm']:.2f} [{entry['iqm_ci_low']:.2f}, "
                f"{entry['iqm_ci_high']:.2f}] | {entry['mean']:.2f} [{entry['mean_ci_low']:.2f}, "
                f"{entry['mean_ci_high']:.2f}] | {entry['optimality_gap']:.2f} [{entry['optimality_gap_ci_low']:.2f}, "
                f"{entry['optimality_gap_ci_high']:.2f}] | {poi_text} |"
            )
        lines.append("")
    if "rms_by_preset" in aggregates:
        presets = aggregates["rms_by_preset"]
        lines += ["**Normalised RMS score by disturbance preset** (the transient cells of each preset alone: "
                  + ", ".join(f"{name} {len(data['cells'])}" for name, data in presets.items())
                  + " cells; IQM over training seeds and cells, 95 % stratified-bootstrap intervals)", "",
                  "| policy | seeds | " + " | ".join(presets) + " |", "|---|---|" + "---|" * len(presets)]  # fmt: skip
        for policy in next(iter(presets.values()))["aggregate"]:
            entries = [data["aggregate"][policy] for data in presets.values()]
            lines.append(f"| {policy} | {entries[0]['runs']} | " + " | ".join(
                f"{e['iqm']:.2f} [{e['iqm_ci_low']:.2f}, {e['iqm_ci_high']:.2f}]" for e in entries) + " |")  # fmt: skip
        lines.append("")
    if "steady_state_error" in aggregates:
        lines += ["**Last-5 s error from near starts, the whole test set** (each training seed's mean over every "
                  "near-start episode, in and out of distribution; IQM and mean over seeds, 95 % bootstrap intervals)",
                  "", "| policy | seeds | IQM (mm) | mean (mm) | per seed (mm) |", "|---|---|---|---|---|"]  # fmt: skip
        data = aggregates["steady_state_error"]
        for policy, entry in data["aggregate"].items():
            per_seed = ", ".join(f"{1000 * v:.2f}" for v in data["per_seed"][policy])
            mm = {key: 1000 * value for key, value in entry.items() if key not in ("runs", "tasks")}
            lines.append(f"| {policy} | {entry['runs']} | {mm['iqm']:.2f} [{mm['iqm_ci_low']:.2f}, "
                         f"{mm['iqm_ci_high']:.2f}] | {mm['mean']:.2f} [{mm['mean_ci_low']:.2f}, "
                         f"{mm['mean_ci_high']:.2f}] | {per_seed} |")  # fmt: skip
        lines.append("")
    lines += [
        "| scenario | policy | seeds | RMS error (mm) | IAE (mm s) | settling to 2 cm (s) | mean error, last 5 s (mm) "
        "| voltage TV (V) | lost |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for label in dict.fromkeys(e["scenario"] for e in summary):
        for entry in (e for e in summary if e["scenario"] == label):
            lines.append(
                f"| {label} | {entry['policy']} | {entry['training_seeds']} | "
                f"{_cell(entry, 'rms_position_error_m', 1000, 1)} | "
                f"{_cell(entry, 'iae_position_error_m_s', 1000, 0)} | {_cell(entry, 'settling_time_2cm_s', 1, 2)} | "
                f"{_cell(entry, 'mean_position_error_last_5s_m', 1000, 2)} | "
                f"{_cell(entry, 'chattering_voltage_v', 1, 0)} | {entry['lost']}/{entry['episodes']} |"
            )
    lines += ["", "Means over every episode of the group (all training seeds pooled), [95 % bootstrap interval: over "
              "the training seeds' means where there are several, else over episodes]; a deterministic scenario is "
              "one episode per training seed.", "", "| agent | scenario | best seed (mm) | worst seed (mm) |",
              "|---|---|---|---|"]  # fmt: skip
    for entry in summary:
        for key, unit in (("rms_position_error_m", "RMS"), ("mean_position_error_last_5s_m", "last 5 s")):
            if entry.get(f"{key}_best_seed") is not None and (
                entry["scenario"].startswith(("paper scenario (", "steady", "held-out references, none"))
            ):
                lines.append(f"| {entry['policy']} | {entry['scenario']}, {unit} | seed {entry[f'{key}_best_seed']}: "
                             f"{1000 * entry[f'{key}_best']:.2f} | seed {entry[f'{key}_worst_seed']}: "
                             f"{1000 * entry[f'{key}_worst']:.2f} |")  # fmt: skip
    lines += ["", "What each policy observed:", ""]
    lines += [f"- **{name}**: {inputs}" for name, inputs in observed.items()]
    fallbacks = {e["policy"]: 0 for e in summary if "mpc" in e["policy"]}
    for entry in summary:
        if entry["policy"] in fallbacks and not entry["scenario"].startswith("paper"):
            fallbacks[entry["policy"]] += entry["solver_fallbacks"]
    lines += [f"\nSolver fallbacks of **{name}** over all episodes: {count}." for name, count in fallbacks.items()]
    supervised = [e for e in summary if e.get("interventions_per_episode") is not None]
    if supervised:
        lines += ["", "**The safety supervisor** (wmr_gym.rl.supervisor): takeovers by the fallback per episode and "
                  "time under it (s per episode), means over the group's episodes", "",
                  "| scenario | policy | takeovers / episode | time under fallback (s) | lost |",
                  "|---|---|---|---|---|"]
        lines += [f"| {e['scenario']} | {e['policy']} | {e['interventions_per_episode']:.2f} | "
                  f"{e['time_under_fallback_s']:.2f} | {e['lost']}/{e['episodes']} |" for e in supervised]  # fmt: skip
    return "\n".join(lines) + "\n"


def training_costs(agent_folders: dict[str, Path]) -> dict[str, dict]:
    """Per agent, from its seeds' manifests: the training steps and wall time of each seed."""
    costs = {}
    for agent, folder in agent_folders.items():
        seeds = {}
        for manifest_path in sorted(folder.glob("seed_*/manifest.json")):
            manifest = json.loads(manifest_path.read_text())
            seeds[manifest["seed"]] = {"timesteps": manifest["timesteps"], "wall_time_s": manifest["wall_time_s"],
                                       "interrupted": manifest.get("interrupted", False)}  # fmt: skip
        curves = [np.atleast_1d(np.genfromtxt(p, delimiter=",", names=True))
                  for p in sorted(folder.glob("seed_*/validation.csv"))]  # fmt: skip
        curve = {}
        for step in sorted({int(t) for c in curves for t in c["timesteps"]}):
            at = [c[c["timesteps"] == step] for c in curves if np.any(c["timesteps"] == step)]
            curve[step] = {"seeds": len(at), "mean_return": float(np.mean([a["mean_return"][0] for a in at])),
                           "mean_position_error_m": float(np.mean([a["mean_position_error_m"][0] for a in at]))}
        costs[agent] = {"seeds": seeds, "total_wall_time_s": sum(s["wall_time_s"] for s in seeds.values()),
                        "validation_curve": curve}  # fmt: skip
    return costs


def training_table(costs: dict[str, dict]) -> str:
    lines = ["| agent | seeds | steps per seed | wall time per seed (min to max) | summed over seeds |",
             "|---|---|---|---|---|"]  # fmt: skip
    for agent, cost in costs.items():
        walls = [s["wall_time_s"] for s in cost["seeds"].values()]
        steps = sorted({s["timesteps"] for s in cost["seeds"].values()})
        if walls:
            lines.append(f"| {agent} | {len(walls)} | {', '.join(f'{n:,}' for n in steps)} | {min(walls) / 60:.1f} "
                         f"to {max(walls) / 60:.1f} min | {sum(walls) / 3600:.2f} h |")  # fmt: skip
    return "\n".join(lines) + "\n"
