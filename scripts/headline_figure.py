"""The README's figure: the headline agents, the paper's and the tuned SMC, Kanayama and the MPC on the test set.

    python scripts/headline_figure.py       # reads the comparisons' aggregate.json, writes docs/figures/headline.png

Two panels, the RMS score on the transient cells and the steady-state score on the near starts (the paper's SMC
scores 1, higher is better), each the IQM over training seeds and cells with its 95 % stratified-bootstrap interval
(rliable, from benchmarks/compare.py); one colour per policy, the legend below the panels.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
POLICIES = {
    "smc": "the paper's SMC", "smc_tuned": "tuned SMC", "kanayama": "Kanayama", "kanayama_tuned": "tuned Kanayama",
    "mpc": "nonlinear MPC", "ppo_feedforward_speed": "PPO on the feedforward, in frames (10 seeds)",
    "residual_ppo_tuned_frames": "residual PPO on the tuned SMC, in frames (10 seeds)",
    "mpc_student_kanayama_faded": "the MPC distilled onto tuned Kanayama, faded (5 seeds)",
}  # fmt: skip
sys.path.insert(0, str(ROOT / "benchmarks"))
# the comparisons the deployment table joins (docs/comparison and the distilled students' among them): the same test
# set and the same SMC, so the scores compare
from deployment import DEFAULT_COMPARISONS as COMPARISONS  # noqa: E402


def main() -> None:
    argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter).parse_args()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    aggregate: dict = {"rms": {"aggregate": {}}, "steady_state": {"aggregate": {}}}
    for folder in COMPARISONS:
        found = json.loads((folder / "aggregate.json").read_text())
        for score in aggregate:
            aggregate[score]["aggregate"].update(found[score]["aggregate"])
    colours = plt.get_cmap("tab10")
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6))
    for ax, (score, title) in zip(axes, (("rms", "RMS error, 20 s from random starts"),
                                         ("steady_state", "last 5 s from near starts")), strict=True):  # fmt: skip
        data = aggregate[score]["aggregate"]
        for k, (name, label) in enumerate(POLICIES.items()):
            entry = data[name]
            error = [[entry["iqm"] - entry["iqm_ci_low"]], [entry["iqm_ci_high"] - entry["iqm"]]]
            ax.barh(k, entry["iqm"], color=colours(k), label=label, xerr=error, capsize=3)
            ax.text(entry["iqm_ci_high"] + 0.03, k, f"{entry['iqm']:.2f}", va="center", fontsize=8)
        ax.axvline(1.0, color="grey", linestyle=":", linewidth=1)
        ax.set_yticks([])
        ax.invert_yaxis()
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("score (the paper's SMC = 1; higher is better)", fontsize=8)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=3, fontsize=8, frameon=False, bbox_to_anchor=(0.5, -0.04))
    fig.tight_layout(rect=(0, 0.12, 1, 1))
    path = ROOT / "docs" / "figures" / "headline.png"
    fig.savefig(path, dpi=120, bbox_inches="tight")
    print(f"wrote {path.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
