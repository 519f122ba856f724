"""Compare controllers and trained agents on one seed-matched scenario set.

    python benchmarks/compare.py                                   # SMC, Kanayama, MPC and the shipped agents
    python benchmarks/compare.py --policies smc mpc agents/runs/ppo --seeds 10 --out out/compare
    python benchmarks/compare.py --docs                            # regenerate docs/comparison/ (the README's)

Every policy runs the same episodes: references (circle, line, figure-eight, sinusoid: none of them in the
random training set; and random references like the training set's) x disturbance presets (none, hardware,
randomized) x starts (the paper's, random) x seeds. Episode k of a cell has env seed ``base + k`` for every
policy, so the same robot, reference and start are met by each. The MPC alone sees the reference ahead (its 1.5 s
horizon); the others see the current sample only. ``--workers K`` runs the scenario cells in K processes, with
results identical to the serial run. Writes, under ``--out`` (default out/comparison):
  episodes.csv   one row per episode with the metrics of wmr_gym.metrics
  summary.csv    per policy and scenario group: mean and 95 % bootstrap interval of each headline metric
  table.md       the markdown table of the README
  trajectories.png, errors.png, boxplots.png, controls.png
"""

from __future__ import annotations

import argparse
import csv
import functools
import json
import math
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

import wmr_gym  # noqa: F401
from wmr_gym.evaluation import run_vector_episodes
from wmr_gym.metrics import tracking_metrics
from wmr_gym.params import RobotParams
from wmr_gym.policies import load_policy

ROOT = Path(__file__).resolve().parents[1]
PRETRAINED = ROOT / "agents" / "pretrained"
REFERENCE_IDS = {
    "circle": "WMRTrack-v0",
    "line": "WMRTrackLine-v0",
    "figure8": "WMRTrackFigure8-v0",
    "sinusoid": "WMRTrackSinusoid-v0",
    "random": "WMRTrackRandom-v0",
}
HELD_OUT = ("circle", "line", "figure8", "sinusoid")
PRESETS = ("none", "hardware", "randomized")
STARTS = ("paper", "random")
HEADLINE = (
    "rms_position_error_m",
    "mean_position_error_last_5s_m",
    "final_position_error_m",
    "settling_time_2cm_s",
    "chattering_voltage_v",
    "control_effort_right_v2s",
)
BASE_SEED = 1000


def default_policies() -> list[str]:
    shipped = [
        str(PRETRAINED / name)
        for name in ("ppo", "ppo_small", "residual_ppo", "residual_ppo_small", "residual_ppo_nofade")
        if (PRETRAINED / name / "model.zip").exists()
    ]
    return ["smc", "kanayama", "mpc", *shipped]


def bootstrap_interval(values: np.ndarray, confidence: float = 0.95, resamples: int = 2000) -> tuple[float, float]:
    """Percentile bootstrap interval of the mean (scipy.stats.bootstrap); a point when the values are all equal."""
    from scipy.stats import bootstrap

    values = np.asarray(values, dtype=np.float64)
    values = values[np.isfinite(values)]
    if len(values) == 0:
        return (float("nan"), float("nan"))
    if np.all(values == values[0]) or len(values) < 2:
        return (float(values[0]), float(values[0]))
    result = bootstrap((values,), np.mean, confidence_level=confidence, n_resamples=resamples, method="percentile",
                       random_state=np.random.default_rng(0))  # fmt: skip
    return (float(result.confidence_interval.low), float(result.confidence_interval.high))


def _one_thread() -> None:
    """A worker's torch uses one thread: the workers already share the cores between them."""
    import torch

    torch.set_num_threads(1)


@functools.cache
def _policy(spec: str):
    return load_policy(spec)


def run_cell(spec: str, reference: str, preset: str, start: str, seeds: int, steps: int):
    """The episodes of one scenario cell for one policy: (metric rows, the first episode's record)."""
    policy = _policy(spec)
    records = run_vector_episodes(
        REFERENCE_IDS[reference], policy, BASE_SEED, seeds, start=start, max_steps=steps, disturbance=preset,
        **policy.env_kwargs,
    )  # fmt: skip
    fallbacks = getattr(getattr(policy, "controller", None), "episode_fallbacks", None) or [0] * len(records)
    rows = [
        {"policy": policy.name, "reference": reference, "held_out": reference in HELD_OUT, "disturbance": preset,
         "start": start, "seed": BASE_SEED + k, "terminated": record.terminated, "solver_fallbacks": fallbacks[k],
         **tracking_metrics(record)}
        for k, record in enumerate(records)
    ]  # fmt: skip
    return rows, records[0]


def run(policies: list[str], seeds: int, out: Path, seconds: float, workers: int = 1) -> list[dict]:
    rows, examples = [], {}
    steps = int(round(seconds / RobotParams().control_dt_s))
    cells = [(r, p, s) for r in REFERENCE_IDS for p in PRESETS for s in STARTS]
    pool = ProcessPoolExecutor(workers, initializer=_one_thread) if workers > 1 else None
    try:
        for spec in policies:
            name = _policy(spec).name
            started = time.perf_counter()
            tasks = [(spec, *cell, seeds, steps) for cell in cells]
            results = pool.map(run_cell, *zip(*tasks, strict=True)) if pool else (run_cell(*t) for t in tasks)
            for done, (cell, (cell_rows, example)) in enumerate(zip(cells, results, strict=True), 1):
                reference, preset, start = cell
                rows += cell_rows
                if (reference, start) == ("circle", "paper") and preset in ("none", "hardware"):
                    examples[(name, preset)] = example
                if done % 6 == 0 or done == len(cells):
                    print(f"  {name}: {done}/{len(cells)} cells, {time.perf_counter() - started:.0f} s", flush=True)
            print(f"{name}: {time.perf_counter() - started:.0f} s ({_policy(spec).observed})", flush=True)
    finally:
        if pool:
            pool.shutdown()
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "episodes.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    summary = summarise(rows)
    with open(out / "summary.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(summary[0]))
        writer.writeheader()
        writer.writerows(summary)
    observed = {_policy(spec).name: _policy(spec).observed for spec in policies}
    (out / "table.md").write_text(markdown_table(summary, observed))
    (out / "policies.json").write_text(json.dumps(observed, indent=2))
    plot_all(rows, examples, out)
    print(f"wrote episodes.csv, summary.csv, table.md, policies.json and the figures to {out}/")
    return rows


def groups(rows: list[dict]):
    """Scenario groups of the table: the paper's scenario, then each preset on held-out and training references."""
    yield (
        "paper scenario (circle, paper start, nominal)",
        lambda r: r["reference"] == "circle" and r["start"] == "paper" and r["disturbance"] == "none",
    )
    for preset in PRESETS:
        yield f"held-out references, {preset}", lambda r, p=preset: r["held_out"] and r["disturbance"] == p
        yield f"random references, {preset}", lambda r, p=preset: (not r["held_out"]) and r["disturbance"] == p


def _same_episode(a: dict, b: dict) -> bool:
    """Whether two episodes have the same headline metrics, to 1e-9 relative: a batched network's output can
    differ in the last bit from one row of the batch to another, so exact equality would miss a deterministic
    scenario."""
    for key in HEADLINE:
        x, y = a[key], b[key]
        if (x is None) != (y is None) or (x is not None and not math.isclose(x, y, rel_tol=1e-9, abs_tol=1e-12)):
            return False
    return True


def summarise(rows: list[dict]) -> list[dict]:
    summary = []
    for policy in dict.fromkeys(r["policy"] for r in rows):
        for label, select in groups(rows):
            chosen = [r for r in rows if r["policy"] == policy and select(r)]
            if chosen and all(_same_episode(chosen[0], r) for r in chosen[1:]):
                chosen = chosen[:1]  # a deterministic scenario: one episode, however many seeds ran it
            entry = {"policy": policy, "scenario": label, "episodes": len(chosen),
                     "lost": sum(r["terminated"] for r in chosen),
                     "solver_fallbacks": sum(r.get("solver_fallbacks", 0) for r in chosen)}  # fmt: skip
            for key in HEADLINE:
                values = np.array([np.nan if r[key] is None else r[key] for r in chosen], dtype=np.float64)
                low, high = bootstrap_interval(values)
                entry[key] = float(np.nanmean(values)) if np.isfinite(values).any() else float("nan")
                entry[f"{key}_ci_low"], entry[f"{key}_ci_high"] = low, high
                entry[f"{key}_missing"] = int(np.sum(~np.isfinite(values)))
            summary.append(entry)
    return summary


def _cell(entry: dict, key: str, scale: float, digits: int) -> str:
    mean, low, high = entry[key], entry[f"{key}_ci_low"], entry[f"{key}_ci_high"]
    if not np.isfinite(mean):
        return "never"
    if entry["episodes"] == 1:
        return f"{mean * scale:.{digits}f}"
    text = f"{mean * scale:.{digits}f} [{low * scale:.{digits}f}, {high * scale:.{digits}f}]"
    missing = entry.get(f"{key}_missing", 0)
    return text + (f" ({missing} never)" if missing else "")


def markdown_table(summary: list[dict], observed: dict[str, str]) -> str:
    lines = [
        "| scenario | policy | RMS error (mm) | mean error, last 5 s (mm) | settling to 2 cm (s) | voltage TV (V) "
        "| lost |",
        "|---|---|---|---|---|---|---|",
    ]
    for label in dict.fromkeys(e["scenario"] for e in summary):
        for entry in (e for e in summary if e["scenario"] == label):
            lines.append(
                f"| {label} | {entry['policy']} | {_cell(entry, 'rms_position_error_m', 1000, 1)} | "
                f"{_cell(entry, 'mean_position_error_last_5s_m', 1000, 2)} | "
                f"{_cell(entry, 'settling_time_2cm_s', 1, 2)} | {_cell(entry, 'chattering_voltage_v', 1, 0)} | "
                f"{entry['lost']}/{entry['episodes']} |"
            )
    lines += [
        "",
        "Mean over the episodes of each group, [95 % bootstrap interval of the mean]; the paper's scenario is "
        "deterministic, so it is one episode. What each policy observed:",
        "",
    ]
    lines += [f"- **{name}**: {inputs}" for name, inputs in observed.items()]
    fallbacks = {e["policy"]: 0 for e in summary if "mpc" in e["policy"]}
    for entry in summary:
        if entry["policy"] in fallbacks and not entry["scenario"].startswith("paper"):
            fallbacks[entry["policy"]] += entry["solver_fallbacks"]
    lines += [f"\nSolver fallbacks of **{name}** over all episodes: {count}." for name, count in fallbacks.items()]
    return "\n".join(lines) + "\n"


def plot_all(rows: list[dict], examples: dict, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    policies = list(dict.fromkeys(r["policy"] for r in rows))
    colors = dict(zip(policies, plt.rcParams["axes.prop_cycle"].by_key()["color"], strict=False))

    fig, axes = plt.subplots(1, 2, figsize=(12, 6))
    for ax, preset in zip(axes, ("none", "hardware"), strict=True):
        first = next(r for (p, d), r in examples.items() if d == preset)
        ax.plot(first.reference_pose[:, 0], first.reference_pose[:, 1], "k--", lw=1.5, label="reference")
        for (policy, d), record in examples.items():
            if d == preset:
                ax.plot(record.pose[:, 0], record.pose[:, 1], color=colors[policy], lw=1.3, label=policy)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        ax.set_title(f"Paper's circle and start, disturbance '{preset}'")
    save_figure(fig, out / "trajectories.png")

    fig, ax = plt.subplots(figsize=(8, 4.5))
    for (policy, d), record in examples.items():
        if d == "none":
            ax.semilogy(record.time, np.maximum(record.position_error, 1e-9), color=colors[policy], label=policy)
    ax.axhline(0.02, color="k", lw=0.6, ls=":")
    ax.axhline(0.01, color="k", lw=0.6, ls="--")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("position error (m)")
    ax.set_title("Position error on the paper's scenario (nominal robot; errors below 1 nm drawn at 1 nm)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    save_figure(fig, out / "errors.png")

    labels = [label for label, _ in groups(rows)][1:]
    selectors = [select for _, select in groups(rows)][1:]
    fig, ax = plt.subplots(figsize=(13, 5))
    width = 0.8 / len(policies)
    for j, policy in enumerate(policies):
        data = [[1000 * r["rms_position_error_m"] for r in rows if r["policy"] == policy and s(r)] for s in selectors]
        positions = np.arange(len(labels)) + (j - (len(policies) - 1) / 2) * width
        parts = ax.boxplot(data, positions=positions, widths=width * 0.9, patch_artist=True, showfliers=False)
        for box in parts["boxes"]:
            box.set_facecolor(colors[policy])
            box.set_alpha(0.6)
        ax.plot([], [], color=colors[policy], lw=6, alpha=0.6, label=policy)
    ax.set_xticks(np.arange(len(labels)))
    ax.set_xticklabels([label.replace(", ", "\n") for label in labels], fontsize=8)
    ax.set_ylabel("RMS position error (mm)")
    ax.set_yscale("log")
    ax.set_title("RMS position error per scenario group (each box: episodes of all references, starts and seeds)")
    ax.grid(alpha=0.3, axis="y")
    ax.legend(fontsize=8)
    save_figure(fig, out / "boxplots.png")

    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    for (policy, d), record in examples.items():
        if d == "none":
            axes[0].plot(record.time[1:], record.voltages[1:, 0], color=colors[policy], lw=1.0, label=policy)
            axes[0].plot(record.time[1:], record.voltages[1:, 1], color=colors[policy], lw=0.8, ls="--")
            axes[1].plot(record.time[1:], record.command[1:, 0], color=colors[policy], lw=1.0)
            axes[2].plot(record.time[1:], record.command[1:, 1], color=colors[policy], lw=1.0)
    axes[0].set_ylabel("voltage (V)\nright solid, left dashed")
    axes[1].set_ylabel("commanded v (m/s)")
    axes[2].set_ylabel("commanded w (rad/s)")
    axes[2].set_xlabel("time (s)")
    axes[0].legend(fontsize=8, ncol=len(policies))
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.suptitle("Control signals on the paper's scenario: chattering shows here")
    save_figure(fig, out / "controls.png")


def save_figure(fig, path: Path, dpi: int = 110) -> None:
    """Lay out, write and close a matplotlib figure."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--policies", nargs="+", default=None, help="smc, kanayama, mpc or run folders")
    parser.add_argument("--seeds", type=int, default=10, help="episodes per scenario cell (default 10)")
    parser.add_argument("--seconds", type=float, default=20.0)
    parser.add_argument("--out", type=Path, default=Path("out/comparison"), help="folder (default out/comparison)")
    parser.add_argument("--docs", action="store_true", help="write to docs/comparison/, the README's tables")
    parser.add_argument("--workers", type=int, default=1, help="processes for the scenario cells (default 1)")
    args = parser.parse_args()
    if args.seeds < 1:
        parser.error("--seeds must be >= 1")
    if args.workers < 1:
        parser.error("--workers must be >= 1")
    if args.docs:
        args.out = ROOT / "docs" / "comparison"
    run(args.policies or default_policies(), args.seeds, args.out, args.seconds, args.workers)
    print((args.out / "table.md").read_text())


if __name__ == "__main__":
    main()
