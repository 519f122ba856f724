"""The comparison's figures: trajectories, errors and controls of the paper scenario, box plots, performance
profiles and learning curves (matplotlib, the ``plot`` extra)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from wmr_gym.experiments.report import SCORES, interval, selected
from wmr_gym.experiments.testset import groups


def plot_all(rows: list[dict], examples: dict, aggregates: dict, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    policies = list(dict.fromkeys(r["policy"] for r in rows))
    colors = policy_colours(policies)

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
        fig.tight_layout()
        legend_below(fig, *axes[0].get_legend_handles_labels())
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
        fig.tight_layout()
        legend_below(fig, *axes[0].get_legend_handles_labels())
        save_figure(fig, out / "errors.png", layout=False)

    labels = [label for label, *_ in groups()][2:]
    selectors = [rest for _, *rest in groups()][2:]
    fig, ax = plt.subplots(figsize=(14, 5.5))
    width = 0.8 / len(policies)
    for j, policy in enumerate(policies):
        key = "rms_position_error_m"
        data = [[1000 * (r["mean_position_error_last_5s_m"] if kind == "steady" else r[key])
                 for r in selected(rows, policy, kind, refs, preset)] or [np.nan]
                for kind, refs, preset in selectors]  # fmt: skip
        positions = np.arange(len(labels)) + (j - (len(policies) - 1) / 2) * width
        parts = ax.boxplot(data, positions=positions, widths=width * 0.9, patch_artist=True, showfliers=False)
        for box in parts["boxes"]:
            box.set_facecolor(colors[policy])
            box.set_alpha(0.6)
        ax.plot([], [], color=colors[policy], lw=6, alpha=0.6, label=policy)
    ax.set_xticks(np.arange(len(labels)))
    ax.set_xticklabels([label.replace(", ", ",\n").replace(" (", "\n(") for label in labels], fontsize=7,
                       rotation=25, ha="right", rotation_mode="anchor")  # fmt: skip
    ax.set_ylabel("RMS position error (mm);\nlast-5 s error for the steady state")
    ax.set_yscale("log")
    ax.set_title("Per scenario group: each box pools the episodes of every training seed")
    ax.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    legend_below(fig, *ax.get_legend_handles_labels())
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
        fig.tight_layout()
        legend_below(fig, *axes[0].get_legend_handles_labels())
        save_figure(fig, out / "profiles.png", layout=False)


def plot_learning_curves(agent_folders: dict[str, Path], path: Path) -> None:
    """Small multiples, one panel an agent: its validation return against training steps, the mean over seeds and
    its 95 % bootstrap interval (validation.csv of each seed's run folder), over the other agents' means in grey;
    the panels share their axes, so that the agents compare without a legend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    curves_of: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, int]] = {}
    for agent, folder in agent_folders.items():
        curves = [np.atleast_1d(np.genfromtxt(p, delimiter=",", names=True))
                  for p in sorted(folder.glob("seed_*/validation.csv"))]  # fmt: skip
        if not curves:
            continue
        length = min(len(c) for c in curves)
        values = np.stack([c["mean_return"][:length] for c in curves])
        low, high = np.transpose([interval([np.array([v]) for v in column]) for column in values.T])
        curves_of[agent] = (curves[0]["timesteps"][:length], values.mean(axis=0), low, high, len(curves))
    if not curves_of:
        return
    columns = min(4, len(curves_of))
    rows = -(-len(curves_of) // columns)
    fig, axes = plt.subplots(rows, columns, figsize=(3.2 * columns, 2.3 * rows), sharex=True, sharey=True,
                             squeeze=False)  # fmt: skip
    for ax, (agent, (steps, mean, low, high, seeds)) in zip(axes.flat, curves_of.items(), strict=False):
        for other, (o_steps, o_mean, *_rest) in curves_of.items():
            if other != agent:
                ax.plot(o_steps, o_mean, color="0.85", linewidth=0.8)
        ax.fill_between(steps, low, high, color="#0072B2", alpha=0.25)
        ax.plot(steps, mean, color="#0072B2", linewidth=1.5)
        ax.set_title(f"{agent} ({seeds} seeds)", fontsize=7)
        ax.grid(alpha=0.3)
    for ax in axes.flat[len(curves_of):]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel("training steps", fontsize=8)
    for ax in axes[:, 0]:
        ax.set_ylabel("validation return", fontsize=8)
    fig.suptitle("Validation return, mean over seeds and 95 % CI (grey: the other agents' means)", fontsize=9)
    fig.tight_layout()
    save_figure(fig, path)


def policy_colours(policies: list[str]) -> dict[str, tuple]:
    """A distinct colour for every policy: tab10 up to 10 of them, tab20 up to 20, evenly spaced on turbo beyond."""
    import matplotlib.pyplot as plt

    n = len(policies)
    if n <= 20:
        cmap = plt.get_cmap("tab10" if n <= 10 else "tab20")
        return {policy: cmap(k) for k, policy in enumerate(policies)}
    cmap = plt.get_cmap("turbo")
    return {policy: cmap(k / (n - 1)) for k, policy in enumerate(policies)}


def legend_below(fig, handles: list, labels: list, per_row: int = 5) -> None:
    """The figure's legend under its axes, in rows of at most ``per_row`` entries (the saved figure grows to hold
    it: save with bbox_inches="tight", as save_figure does)."""
    columns = min(per_row, max(len(labels), 1))
    fig.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, 0.0), ncol=columns, fontsize=8, frameon=False)


def save_figure(fig, path: Path, dpi: int = 110, layout: bool = True) -> None:
    """Lay out, write and close a matplotlib figure (cropped to everything drawn, a legend below the axes too)."""
    import matplotlib.pyplot as plt

    if layout:
        fig.tight_layout()
    fig.savefig(path, dpi=dpi, bbox_inches="tight")
    plt.close(fig)
