"""Compare controllers and trained agents, every training seed of every agent, on one seed-matched test set.

    python benchmarks/compare.py                                   # the classical side and every shipped seed
    python benchmarks/compare.py --policies smc mpc agents/pretrained/ppo --episodes 4 --out out/compare
    python benchmarks/compare.py --docs --workers 2                # regenerate docs/comparison/ (the README's)
    python benchmarks/compare.py --ray [--address HEAD_IP:6379]    # the cells as Ray tasks (bit for bit the same)

The test set, fixed before any result was seen and never trained or tuned on (training draws random references
from env seeds below 1000 and validation uses env seeds 20000-20007; the test episodes have env seeds 1000 and up):
  references   held out: circle (the paper's), line, figure8, sinusoid; in distribution: random (unseen seeds);
               out of distribution: circle_reverse and random_reverse (driving backwards, never trained),
               random_fast (|v_r| 0.32-0.36 m/s, above every training draw), circle_tight (a 10 cm radius at
               w_r = 1.5 rad/s; training draws |w_r| <= 1 rad/s)
  transient    every reference from random starts, 20 s, under the presets none and randomized, and hardware on
               the held-out and in-distribution references: RMS error, IAE, settling time
  steady state every reference from "near" starts (1 mm to 30 cm off, log-uniform), 10 s, nominal robot: the mean
               error over the last 5 s
  paper        the paper's scenario (circle, paper start), nominal and hardware
Episode k of a cell has env seed ``1000 + k`` for every policy, so each meets the same robot, reference and start.
A policy is "smc", "smc_tuned", "kanayama", "kanayama_tuned", "mpc", a run folder, or an agent folder holding
``seed_<k>/`` run folders (each seed is evaluated, and the agent's rows pool them; a run at the folder's top, as
agents/pretrained/ppo's single-seed 5 M-step agent, is then not compared). The MPC alone sees the reference ahead.
``--workers K`` or ``--ray`` spread the (policy, cell) tasks; every result is bit for bit the serial run's (torch
runs one thread everywhere). ``--cache DIR`` keeps each (policy, cell) result and reuses it on the next run
(keyed by the policy's manifest or tuned gains, the cell and the episodes).

Aggregation over training seeds (wmr_gym.experiments.statistics, rliable): per (seed, cell) a normalised score, the
SMC's (paper
gains) mean error over the cell's episodes divided by the policy's (errors floored at 0.1 mm), so that the SMC
scores 1 and a score of 2 is half its error; the RMS score on the transient cells and the steady-state score on the
near-start cells; IQM, mean and optimality gap with 95 % stratified-bootstrap intervals, the probability of
improvement over the SMC, performance profiles. Writes, under ``--out`` (default out/comparison):
  episodes.csv     one row per episode (policy, training_seed, cell, the metrics of wmr_gym.experiments.metrics)
  summary.csv      per policy and scenario group: mean, 95 % interval (over training seeds where there are
                   several, else over episodes), best and worst seed
  aggregate.json   the rliable statistics; table.md, the markdown tables of the README
  trajectories.png, errors.png, controls.png (the paper scenario), boxplots.png, profiles.png, learning_curves.png
"""

from __future__ import annotations

import argparse
import csv
import functools
import json
import math
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import wmr_gym  # noqa: F401
from wmr_gym.controllers.registry import controller_names
from wmr_gym.experiments.metrics import tracking_metrics
from wmr_gym.experiments.rollouts import TEST_SEED, run_vector_episodes
from wmr_gym.model.params import RobotParams
from wmr_gym.rl.policies import load_policy

ROOT = Path(__file__).resolve().parents[1]
PRETRAINED = ROOT / "agents" / "pretrained"
CLASSICAL = controller_names(in_comparison=True)  # the registry's classical side: smc, smc_tuned, kanayama, ...
REFERENCE = "smc"  # the normalised scores' reference: the paper's gains
# name -> (env id, keyword arguments)
REFERENCES: dict[str, tuple[str, dict]] = {
    "circle": ("WMRTrack-v0", {}),
    "line": ("WMRTrackLine-v0", {}),
    "figure8": ("WMRTrackFigure8-v0", {}),
    "sinusoid": ("WMRTrackSinusoid-v0", {}),
    "random": ("WMRTrackRandom-v0", {}),
    "circle_reverse": ("WMRTrackReverse-v0", {}),
    "random_reverse": ("WMRTrackRandom-v0", {"reference": "random_reverse"}),
    "random_fast": ("WMRTrackRandom-v0", {"reference": "random_fast"}),
    "circle_tight": ("WMRTrack-v0", {"reference": "circle_tight"}),
}
HELD_OUT = ("circle", "line", "figure8", "sinusoid")
IN_DISTRIBUTION = ("random",)
OUT_OF_DISTRIBUTION = ("circle_reverse", "random_reverse", "random_fast", "circle_tight")
HEADLINE = (
    "rms_position_error_m",
    "iae_position_error_m_s",
    "settling_time_2cm_s",
    "mean_position_error_last_5s_m",
    "chattering_voltage_v",
)
BASE_SEED = TEST_SEED


@dataclass(frozen=True)
class Cell:
    """One scenario of the test set: a reference, a disturbance preset, a start and a duration."""

    kind: str  # "transient", "steady" or "paper"
    reference: str
    preset: str
    start: str
    seconds: float

    @property
    def label(self) -> str:
        return f"{self.reference}/{self.preset}/{self.start}"


def scenario_cells(max_seconds: float | None = None) -> list[Cell]:
    cells = [Cell("paper", "circle", preset, "paper", 20.0) for preset in ("none", "hardware")]
    for reference in REFERENCES:
        presets = ("none", "hardware", "randomized") if reference not in OUT_OF_DISTRIBUTION else ("none", "randomized")
        cells += [Cell("transient", reference, preset, "random", 20.0) for preset in presets]
    cells += [Cell("steady", reference, "none", "near", 10.0) for reference in REFERENCES]
    if max_seconds is not None:  # short smoke runs
        cells = [Cell(c.kind, c.reference, c.preset, c.start, min(c.seconds, max_seconds)) for c in cells]
    return cells


def expand_policies(specs: list[str]) -> list[tuple[str, int | None, str]]:
    """(agent, training seed or None, spec to load) for each policy to run: an agent folder of seed_<k>/ run
    folders gives one entry per seed; a run folder seed_<k>/ is that agent's seed k."""
    entries = []
    for spec in specs:
        path = Path(spec)
        seeds = sorted(path.glob("seed_*/model.zip"), key=lambda p: int(p.parent.name.split("_")[1]))
        if seeds:  # an agent folder: its seeds (a run at its top, such as a single-seed shipped agent, is not one)
            entries += [(path.name, int(p.parent.name.split("_")[1]), str(p.parent)) for p in seeds]
        elif path.name.startswith("seed_") and (path / "model.zip").exists():
            entries.append((path.parent.name, int(path.name.split("_")[1]), spec))
        elif path.is_dir():
            entries.append((path.name, None, spec))
        else:
            entries.append((spec, None, spec))
    return entries


def default_policies() -> list[str]:
    """The classical side and every agent folder under agents/pretrained/ that holds training seeds."""
    agents = sorted(p.parent.parent for p in PRETRAINED.glob("*/seed_*/model.zip"))
    return [*controller_names(in_comparison=True), *(str(p) for p in dict.fromkeys(agents))]


def _one_thread() -> None:
    """torch on one thread in every process: the workers share the cores, and the serial run must compute the
    networks with the same arithmetic as the workers for their results to agree bit for bit."""
    import torch

    torch.set_num_threads(1)


@functools.cache
def _policy(spec: str):
    return load_policy(spec)


def run_cell(agent: str, training_seed: int | None, spec: str, cell: Cell, episodes: int):
    """The episodes of one cell for one policy: (metric rows, the first episode's record for the paper scenario)."""
    _one_thread()
    policy = _policy(spec)
    env_id, kwargs = REFERENCES[cell.reference]
    steps = int(round(cell.seconds / RobotParams().control_dt_s))
    records = run_vector_episodes(env_id, policy, BASE_SEED, episodes, start=cell.start, max_steps=steps,
                                  disturbance=cell.preset, **kwargs, **policy.env_kwargs)  # fmt: skip
    fallbacks = getattr(getattr(policy, "controller", None), "episode_fallbacks", None) or [0] * len(records)
    rows = [
        {"policy": agent, "training_seed": training_seed, "kind": cell.kind, "reference": cell.reference,
         "disturbance": cell.preset, "start": cell.start, "seed": BASE_SEED + k, "terminated": record.terminated,
         "solver_fallbacks": fallbacks[k], **tracking_metrics(record)}
        for k, record in enumerate(records)
    ]  # fmt: skip
    example = records[0] if cell.kind == "paper" and training_seed in (None, 0) else None
    return rows, example


def _ray_cell(*args):
    return run_cell(*args)


def fingerprint(spec: str) -> str:
    """What a cached result depends on besides the cell: the run folder's manifest (its checksums), or the tuned
    gains file for the tuned controllers, or the name."""
    import hashlib

    from wmr_gym.controllers.registry import REGISTRY
    from wmr_gym.controllers.tuned import TUNED_GAINS

    path = Path(spec) / "manifest.json"
    if path.exists():
        content = path.read_bytes()
    elif spec in REGISTRY and REGISTRY[spec].gains == "tuned" and TUNED_GAINS.exists():
        content = TUNED_GAINS.read_bytes()
    else:
        content = spec.encode()
    return hashlib.sha256(content).hexdigest()


def cached(task: tuple, cache: Path | None):
    """run_cell(*task), read from ``cache`` when a run of the same policy, cell and episodes is there."""
    if cache is None:
        return run_cell(*task)
    import dataclasses
    import hashlib
    import pickle

    agent, seed, spec, cell, episodes = task
    key = json.dumps([agent, seed, fingerprint(spec), dataclasses.asdict(cell), episodes, BASE_SEED])
    path = cache / f"{hashlib.sha256(key.encode()).hexdigest()}.pkl"
    if path.exists():
        return pickle.loads(path.read_bytes())
    result = run_cell(*task)
    cache.mkdir(parents=True, exist_ok=True)
    path.write_bytes(pickle.dumps(result))
    return result


def run(specs: list[str], episodes: int, out: Path, workers: int = 1, use_ray: bool = False,
        address: str | None = None, max_seconds: float | None = None, cells: list[Cell] | None = None,
        cache: Path | None = None) -> list[dict]:  # fmt: skip
    """Evaluate every policy (every seed of every agent) on the test set, or on ``cells``, and write the outputs."""
    _one_thread()
    entries = expand_policies(specs)
    cells = cells if cells is not None else scenario_cells(max_seconds)
    tasks = [(agent, seed, spec, cell, episodes) for agent, seed, spec in entries for cell in cells]
    print(f"{len(entries)} policies x {len(cells)} cells x {episodes} episodes", flush=True)
    started = time.perf_counter()
    if use_ray:
        import os

        import ray

        # the workers import this module as "compare" (the tests do) or get its functions by value (the script)
        path = os.pathsep.join(p for p in (str(ROOT / "benchmarks"), os.environ.get("PYTHONPATH")) if p)
        ray.init(address=address, log_to_driver=False, runtime_env={"env_vars": {"PYTHONPATH": path}},
                 **({} if address else {"include_dashboard": False}))  # fmt: skip
        remote = ray.remote(num_cpus=1)(_ray_cell)
        results = ray.get([remote.remote(*task) for task in tasks])
        ray.shutdown()
    elif workers > 1:
        with ProcessPoolExecutor(workers, initializer=_one_thread) as pool:
            results = list(pool.map(cached, tasks, [cache] * len(tasks), chunksize=1))
    else:
        results = []
        for k, task in enumerate(tasks, 1):
            results.append(cached(task, cache))
            if k % len(cells) == 0:
                print(f"  {task[0]} seed {task[1]}: {time.perf_counter() - started:.0f} s", flush=True)
    print(f"evaluated in {time.perf_counter() - started:.0f} s", flush=True)
    rows = [row for cell_rows, _ in results for row in cell_rows]
    examples = {(task[0], task[3].preset): example for task, (_, example) in zip(tasks, results, strict=True)
                if example is not None}  # fmt: skip
    write_outputs(rows, examples, entries, out)
    return rows


def write_outputs(rows: list[dict], examples: dict, entries: list, out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    write_csv(out / "episodes.csv", rows)
    summary = summarise(rows)
    write_csv(out / "summary.csv", summary)
    aggregates = aggregate_scores(rows)
    (out / "aggregate.json").write_text(json.dumps(aggregates, indent=2))
    observed = {agent: _policy(spec).observed for agent, _, spec in entries}
    (out / "table.md").write_text(markdown_tables(summary, aggregates, observed))
    plot_all(rows, examples, aggregates, out)
    agent_folders = {agent: Path(spec).parent for agent, seed, spec in entries if seed is not None}
    if agent_folders:
        plot_learning_curves(agent_folders, out / "learning_curves.png")
        costs = training_costs(agent_folders)
        (out / "training.json").write_text(json.dumps(costs, indent=2))
        with open(out / "table.md", "a") as f:
            f.write("\n" + training_table(costs))
    print(f"wrote episodes.csv, summary.csv, aggregate.json, table.md and the figures to {out}/")


def write_csv(path: Path, rows: list[dict]) -> None:
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


def groups():
    """The table's scenario groups: (label, the cells' kind, the references it pools, the preset or None)."""
    yield "paper scenario (circle, paper start, nominal)", "paper", ("circle",), "none"
    yield "paper scenario on the hardware preset", "paper", ("circle",), "hardware"
    for preset in ("none", "hardware", "randomized"):
        yield f"held-out references, {preset}", "transient", HELD_OUT, preset
    for preset in ("none", "hardware", "randomized"):
        yield f"random references (test seeds), {preset}", "transient", IN_DISTRIBUTION, preset
    for preset in ("none", "randomized"):
        yield f"out of distribution, {preset}", "transient", OUT_OF_DISTRIBUTION, preset
    yield "steady state (near starts), held-out and random references", "steady", HELD_OUT + IN_DISTRIBUTION, "none"
    yield "steady state (near starts), out of distribution", "steady", OUT_OF_DISTRIBUTION, "none"


def _selected(rows: list[dict], policy: str, kind: str, references: tuple, preset: str) -> list[dict]:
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
            chosen = _selected(rows, policy, kind, references, preset)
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
    """Per policy, the (training seeds, cells) matrix of normalised scores against REFERENCE on ``kind``'s cells."""
    from wmr_gym.experiments.statistics import normalised_score

    cells = list(dict.fromkeys((r["reference"], r["disturbance"], r["start"]) for r in rows if r["kind"] == kind))

    def cell_means(policy: str, seed) -> np.ndarray:
        means = []
        for cell in cells:
            values = [r[metric] for r in rows if r["policy"] == policy and r["training_seed"] == seed
                      and (r["reference"], r["disturbance"], r["start"]) == cell and r["kind"] == kind]  # fmt: skip
            means.append(np.mean(values))
        return np.array(means)

    reference = cell_means(REFERENCE, None)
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


def rms_by_preset(rows: list[dict]) -> dict:
    """The RMS score on the transient cells of each disturbance preset alone (the targets "better under the hardware
    and randomized presets"): per preset, its cells and the IQM and mean over seeds and cells (rliable)."""
    from wmr_gym.experiments.statistics import aggregate

    out = {}
    for preset in dict.fromkeys(r["disturbance"] for r in rows if r["kind"] == "transient"):
        matrices, tasks = score_matrices([r for r in rows if r["disturbance"] == preset], "transient",
                                         "rms_position_error_m")  # fmt: skip
        out[preset] = {"cells": tasks, "aggregate": aggregate(matrices)}
    return out


SCORES = {  # name -> (cells' kind, metric)
    "rms": ("transient", "rms_position_error_m"),
    "steady_state": ("steady", "mean_position_error_last_5s_m"),
}
PROFILE_TAUS = np.geomspace(0.1, 100.0, 61)
POI_RESAMPLES = 500


def aggregate_scores(rows: list[dict]) -> dict:
    from wmr_gym.experiments.statistics import aggregate, performance_profiles, probability_of_improvement

    if not any(r["policy"] == REFERENCE for r in rows):
        return {}
    result = {}
    for name, (kind, metric) in SCORES.items():
        matrices, tasks = score_matrices(rows, kind, metric)
        profiles, profile_cis = performance_profiles(matrices, PROFILE_TAUS)
        result[name] = {
            "metric": metric, "cells": tasks, "aggregate": aggregate(matrices),
            # 500 resamples: each runs a Mann-Whitney test per cell and policy in Python (minutes at 2000)
            "probability_of_improvement": probability_of_improvement(matrices, REFERENCE, reps=POI_RESAMPLES),
            "profiles": {"taus": PROFILE_TAUS.tolist(), **{k: v.tolist() for k, v in profiles.items()}},
            "profile_intervals": {k: v.tolist() for k, v in profile_cis.items()},
            "scores": {k: v.tolist() for k, v in matrices.items()},
        }  # fmt: skip
    result["rms_by_preset"] = rms_by_preset(rows)
    # the RL targets in millimetres: each seed's mean last-5 s error over the whole steady-state test set, then the
    # IQM (and mean) over seeds; rliable's bootstrap over seeds (one task)
    steady_mm = seed_means(rows, "steady", "mean_position_error_last_5s_m")
    result["steady_state_error"] = {
        "metric": "mean_position_error_last_5s_m: each training seed's mean over every near-start episode (m)",
        "aggregate": aggregate(steady_mm),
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
    return "\n".join(lines) + "\n"


def plot_all(rows: list[dict], examples: dict, aggregates: dict, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    policies = list(dict.fromkeys(r["policy"] for r in rows))
    colors = dict(zip(policies, plt.rcParams["axes.prop_cycle"].by_key()["color"] * 3, strict=False))

    if examples:
        fig, axes = plt.subplots(1, 2, figsize=(12, 6.5))
        for ax, preset in zip(axes, ("none", "hardware"), strict=True):
            chosen = {p: r for (p, d), r in examples.items() if d == preset}
            if not chosen:
                continue
            first = next(iter(chosen.values()))
            ax.plot(first.reference_pose[:, 0], first.reference_pose[:, 1], "k--", lw=1.5, label="reference")
            for policy, record in chosen.items():
                ax.plot(record.pose[:, 0], record.pose[:, 1], color=colors[policy], lw=1.3, label=policy)
            ax.set_aspect("equal")
            ax.set(xlabel="x (m)", ylabel="y (m)", title=f"Paper's circle and start,\ndisturbance '{preset}'")
            ax.grid(alpha=0.3)
        fig.legend(*axes[0].get_legend_handles_labels(), loc="lower center", ncol=5, fontsize=8)
        fig.tight_layout(rect=(0, 0.08, 1, 1))
        save_figure(fig, out / "trajectories.png", layout=False)

        fig, axes = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
        for (policy, d), record in examples.items():
            if d != "none":
                continue
            axes[0].semilogy(record.time, np.maximum(record.position_error, 1e-9), color=colors[policy], label=policy)
            axes[1].plot(record.time[1:], record.voltages[1:, 0], color=colors[policy], lw=1.0)
            axes[1].plot(record.time[1:], record.voltages[1:, 1], color=colors[policy], lw=0.8, ls="--")
            axes[2].plot(record.time[1:], record.command[1:, 0], color=colors[policy], lw=1.0)
            axes[3].plot(record.time[1:], record.command[1:, 1], color=colors[policy], lw=1.0)
        axes[0].set_ylabel("position error (m)\n(1 nm floor)")
        axes[1].set_ylabel("voltage (V)\nright solid, left dashed")
        axes[2].set_ylabel("commanded v (m/s)")
        axes[3].set_ylabel("commanded w (rad/s)")
        axes[3].set_xlabel("time (s)")
        for ax in axes:
            ax.grid(alpha=0.3, which="both")
        fig.suptitle("The paper's scenario (nominal robot; the agents' seed 0)")
        fig.legend(*axes[0].get_legend_handles_labels(), loc="lower center", ncol=5, fontsize=8)
        fig.tight_layout(rect=(0, 0.05, 1, 1))
        save_figure(fig, out / "errors.png", layout=False)

    labels = [label for label, *_ in groups()][2:]
    selectors = [rest for _, *rest in groups()][2:]
    fig, ax = plt.subplots(figsize=(14, 5.5))
    width = 0.8 / len(policies)
    for j, policy in enumerate(policies):
        key = "rms_position_error_m"
        data = [[1000 * (r["mean_position_error_last_5s_m"] if kind == "steady" else r[key])
                 for r in _selected(rows, policy, kind, refs, preset)] or [np.nan]
                for kind, refs, preset in selectors]  # fmt: skip
        positions = np.arange(len(labels)) + (j - (len(policies) - 1) / 2) * width
        parts = ax.boxplot(data, positions=positions, widths=width * 0.9, patch_artist=True, showfliers=False)
        for box in parts["boxes"]:
            box.set_facecolor(colors[policy])
            box.set_alpha(0.6)
        ax.plot([], [], color=colors[policy], lw=6, alpha=0.6, label=policy)
    ax.set_xticks(np.arange(len(labels)))
    ax.set_xticklabels([label.replace(", ", ",\n").replace(" (", "\n(") for label in labels], fontsize=7)
    ax.set_ylabel("RMS position error (mm);\nlast-5 s error for the steady state")
    ax.set_yscale("log")
    ax.set_title("Per scenario group: each box pools the episodes of every training seed")
    ax.grid(alpha=0.3, axis="y")
    fig.legend(loc="lower center", ncol=len(policies), fontsize=8)
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    save_figure(fig, out / "boxplots.png", layout=False)

    if aggregates:
        fig, axes = plt.subplots(1, 2, figsize=(13, 5))
        for ax, name in zip(axes, SCORES, strict=True):
            data = aggregates[name]
            taus = np.array(data["profiles"]["taus"])
            for policy in data["aggregate"]:
                low, high = np.array(data["profile_intervals"][policy])
                ax.plot(taus, data["profiles"][policy], color=colors[policy], label=policy)
                ax.fill_between(taus, low, high, color=colors[policy], alpha=0.15)
            ax.set_xscale("log")
            ax.axvline(1.0, color="k", lw=0.6, ls=":")
            ax.set(xlabel="normalised score tau (the SMC = 1; 2 = half its error)",
                   ylabel="fraction of (seed, cell) scores > tau",
                   title=f"Performance profile: {name} score")  # fmt: skip
            ax.grid(alpha=0.3, which="both")
        fig.legend(*axes[0].get_legend_handles_labels(), loc="lower center", ncol=len(policies), fontsize=8)
        fig.tight_layout(rect=(0, 0.08, 1, 1))
        save_figure(fig, out / "profiles.png", layout=False)


def plot_learning_curves(agent_folders: dict[str, Path], path: Path) -> None:
    """Validation return and mean position error against training steps: the mean over seeds and its 95 %
    bootstrap interval (validation.csv of each seed's run folder)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(13, 4.8))
    for agent, folder in agent_folders.items():
        curves = []
        for csv_path in sorted(folder.glob("seed_*/validation.csv")):
            data = np.genfromtxt(csv_path, delimiter=",", names=True)
            curves.append(np.atleast_1d(data))
        if not curves:
            continue
        length = min(len(c) for c in curves)
        steps = curves[0]["timesteps"][:length]
        for ax, key, scale in ((axes[0], "mean_return", 1.0), (axes[1], "mean_position_error_m", 1000.0)):
            values = np.stack([c[key][:length] for c in curves]) * scale
            mean = values.mean(axis=0)
            low, high = np.transpose([interval([np.array([v]) for v in column]) for column in values.T])
            line, = ax.plot(steps, mean, label=f"{agent} ({len(curves)} seeds)")
            ax.fill_between(steps, low, high, color=line.get_color(), alpha=0.2)
    axes[0].set(xlabel="training steps", ylabel="validation return",
                title="Validation return (mean over seeds, 95 % CI)")  # fmt: skip
    axes[1].set(xlabel="training steps", ylabel="mean position error (mm)", yscale="log",
                title="Validation position error (mean over seeds, 95 % CI)")  # fmt: skip
    for ax in axes:
        ax.grid(alpha=0.3, which="both")
    axes[0].legend(fontsize=8)
    save_figure(fig, path)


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


def save_figure(fig, path: Path, dpi: int = 110, layout: bool = True) -> None:
    """Lay out, write and close a matplotlib figure."""
    import matplotlib.pyplot as plt

    if layout:
        fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--policies", nargs="+", default=None,
                        help="smc, smc_tuned, kanayama, kanayama_tuned, mpc, run folders, agent folders of seeds")
    parser.add_argument("--episodes", type=int, default=10, help="episodes per cell (default 10)")
    parser.add_argument("--seconds", type=float, default=None, help="cap every cell's duration (smoke runs)")
    parser.add_argument("--out", type=Path, default=Path("out/comparison"), help="folder (default out/comparison)")
    parser.add_argument("--docs", action="store_true", help="write to docs/comparison/, the README's tables")
    parser.add_argument("--workers", type=int, default=1, help="processes for the (policy, cell) tasks (default 1)")
    parser.add_argument("--ray", action="store_true", help="run the tasks on Ray (a local one, or --address)")
    parser.add_argument("--address", default=None, help="with --ray: join this cluster")
    parser.add_argument("--cache", type=Path, default=None,
                        help="keep each (policy, cell) result in this folder and reuse it on the next run")  # fmt: skip
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error("--episodes must be >= 1")
    if args.workers < 1:
        parser.error("--workers must be >= 1")
    if args.seconds is not None and not args.seconds > 0:
        parser.error("--seconds must be > 0")
    if args.address and not args.ray:
        parser.error("--address needs --ray")
    if args.docs:
        args.out = ROOT / "docs" / "comparison"
    run(args.policies or default_policies(), args.episodes, args.out, args.workers, args.ray, args.address,
        args.seconds, cache=args.cache)
    print((args.out / "table.md").read_text())


if __name__ == "__main__":
    main()
