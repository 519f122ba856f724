"""The README's figure and its table's numbers, from one file: the benchmark's shipped rows.

    python scripts/headline_figure.py       # writes docs/figures/headline.json and docs/figures/headline.png

The rows are the README's table (``README_ROWS``), scored from ``wmr_gym/experiments/data/test_set_cells.json``
(the comparisons' per-cell means; ``wmr_gym.experiments.benchmark``): the RMS score on the transient cells and the
steady-state score on the near starts (the paper's SMC scores 1, higher is better), each the IQM over training
seeds and cells with its 95 % stratified-bootstrap interval, and each seed's mean error over the last 5 s of the
near starts (IQM over seeds). ``tests/integration/test_commands.py`` checks that every row of the README's table
is in headline.json with the same values. The figure labels its bars directly (no legend) in the Okabe-Ito
colour-blind-safe palette.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
README_ROWS = {  # the README's table, in its order: policy -> the figure's label
    "smc": "the paper's SMC", "smc_tuned": "tuned SMC", "kanayama_tuned": "tuned Kanayama", "mpc": "nonlinear MPC",
    "ppo_feedforward_speed": "PPO on the feedforward (10 seeds)",
    "residual_ppo_tuned_frames": "residual PPO on the tuned SMC (10 seeds)",
    "kanayama_tuned_ahead": "tuned Kanayama, reference 0.2 s ahead",
    "mpc_student_kanayama_ahead_envelope_top_faded": "the MPC distilled onto it (5 seeds)",
}  # fmt: skip
OKABE_ITO = ("#000000", "#E69F00", "#56B4E9", "#009E73", "#F0E442", "#0072B2", "#D55E00", "#CC79A7")
HEADLINE = ROOT / "docs" / "figures" / "headline.json"


def headline_rows() -> list[dict]:
    """The README's rows: scores with intervals and the last-5 s millimetres, from the shipped rows."""
    from wmr_gym.experiments.benchmark import score_table, shipped_rows
    from wmr_gym.experiments.statistics import aggregate

    entries = {name: seeds for name, seeds in shipped_rows().items() if name in README_ROWS}
    table = {row["policy"]: row for row in score_table(entries)}
    steady_mm = {name: np.array([[np.mean([c["mean_position_error_last_5s_m"] for c in seed.values()
                                           if c["kind"] == "steady"])] for seed in seeds.values()])
                 for name, seeds in entries.items()}  # fmt: skip
    millimetres = aggregate(steady_mm)
    return [{"policy": name, "label": label, "seeds": table[name]["seeds"], "rms": table[name]["rms"],
             "steady_state": table[name]["steady_state"], "last_5s_mm": 1000 * millimetres[name]["iqm"],
             "lost": table[name]["lost"], "episodes": table[name]["episodes"]}
            for name, label in README_ROWS.items()]  # fmt: skip


def plot(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8), sharey=True)
    for ax, (score, title) in zip(axes, (("rms", "RMS error, 20 s from random starts"),
                                         ("steady_state", "last 5 s from near starts")), strict=True):  # fmt: skip
        for k, row in enumerate(rows):
            iqm, low, high = row[score]
            ax.barh(k, iqm, color=OKABE_ITO[k % len(OKABE_ITO)], xerr=[[iqm - low], [high - iqm]], capsize=3)
            ax.text(high + 0.03, k, f"{iqm:.2f}", va="center", fontsize=8)
        ax.axvline(1.0, color="grey", linestyle=":", linewidth=1)
        ax.set_yticks(range(len(rows)), [row["label"] for row in rows], fontsize=8)
        if ax is axes[0]:  # shared: once
            ax.invert_yaxis()
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("score (the paper's SMC = 1; higher is better)", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)


def main(argv: list[str] | None = None) -> None:
    argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter).parse_args(argv)
    rows = headline_rows()
    HEADLINE.write_text(json.dumps(rows, indent=1) + "\n")
    plot(rows, HEADLINE.with_suffix(".png"))
    print(f"wrote {HEADLINE.relative_to(ROOT)} and headline.png")


if __name__ == "__main__":
    main()
