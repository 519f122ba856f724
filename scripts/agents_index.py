"""The index of shipped agents, and the docs table generated from it.

    python scripts/agents_index.py            # writes wmr_gym/agents/index.json and docs/agents.md
    python scripts/agents_index.py --check    # exits 1 if either is out of date (CI runs this as a test)

The shipped agents (the zoo) live in one place, wmr_gym/agents/<name>/seed_<k>/, which is package data: the wheel
carries each seed's manifest and data files (policy.pt: the policy's state dict, which holds the critic too because
SB3's policy class is rebuilt whole; policy.json; normalizer.npz), the clone its training logs too, and seed 0's
model.zip and vecnormalize.pkl (the optimiser state and pickles, needed only to continue training).

For every agent the index records its one-line description, its seeds, its training budget (environment steps, or
DAgger labels), its algorithm and config, and its headline test-set scores from docs/deployment/deployment.json
(benchmarks/deployment.py): the RMS and steady-state score IQMs and the lost episodes. It also carries the retired
agents of agents/retired.json (their config, the command of every seed, the SHA-256 of their weights, their scores
and the commit that holds the weights), which ``load_policy``'s message for a retired name reads.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from _generated import write_or_check

ROOT = Path(__file__).resolve().parents[1]
AGENTS = ROOT / "wmr_gym" / "agents"
INDEX = AGENTS / "index.json"
RETIRED = ROOT / "agents" / "retired.json"
DOCS = ROOT / "docs" / "agents.md"
SCORES = ROOT / "docs" / "deployment" / "deployment.json"

DESCRIPTIONS = {
    "residual_ppo_tuned_frames": "PPO correcting the tuned SMC, in the travel and speed frames (a headline agent)",
    "ppo_feedforward_speed": "PPO correcting the kinematic feedforward, in the travel and speed frames (a headline "
    "agent)",
    "ppo_feedforward": "PPO correcting the kinematic feedforward, in the travel frame",
    "ppo": "plain PPO on the error state and the extra features",
    "ppo_fine": "plain PPO with the fine-error features",
    "residual_ppo": "PPO correcting the paper's SMC",
    "residual_ppo_fine": "PPO correcting the paper's SMC, with the fine-error features",
    "residual_ppo_tuned": "PPO correcting the tuned SMC",
    "sac": "SAC on the error state and the extra features",
    "sac_gs4": "sac at four times the update ratio (a gradient step per 4 transitions, fused Adam)",
    "mpc_student": "the MPC distilled by DAgger: the feedforward plus a 64-64 correction, in the frames",
    "mpc_student_ppo": "mpc_student fine-tuned by PPO on the simulated plant",
    "mpc_student_kanayama": "the MPC distilled by DAgger onto the tuned Kanayama law: the law plus a 64-64 "
    "correction, in the frames",
    "mpc_student_kanayama_ppo": "mpc_student_kanayama fine-tuned by PPO on the simulated plant",
    "mpc_student_kanayama_ppo_warmup": "mpc_student_kanayama fine-tuned by PPO after a critic warm-up (200k steps)",
    "mpc_student_kanayama_faded": "mpc_student_kanayama with its correction faded out within 0.7 m of the reference "
    "(chosen on validation: studies/student_fade.py)",
    "mpc_student_kanayama_ahead": "the MPC distilled by DAgger onto the tuned Kanayama law fed the reference 0.2 s "
    "ahead (reference_ahead, base_ahead): the law plus a 64-64 correction, in the frames",
    "mpc_student_kanayama_ahead_faded": "mpc_student_kanayama_ahead with its correction faded out within 0.7 m of the "
    "reference",
    "mpc_student_kanayama_ahead_envelope": "mpc_student_kanayama_ahead distilled over the robot's whole envelope of "
    "smooth references (random_envelope: both directions, |v_r| to 0.34 m/s)",
    "mpc_student_kanayama_ahead_envelope_faded": "mpc_student_kanayama_ahead_envelope with its correction faded out "
    "within 0.7 m of the reference",
    "mpc_student_kanayama_ahead_envelope_top": "mpc_student_kanayama_ahead_envelope with the top of the robot's "
    "speed range in training (random_envelope_top: a tenth each way at |v_r| 0.30 to 0.36 m/s)",
    "mpc_student_kanayama_ahead_envelope_top_faded": "mpc_student_kanayama_ahead_envelope_top with its correction "
    "faded out within 0.7 m of the reference",
    "mpc_student_kanayama_preview_envelope_top": "mpc_student_kanayama_ahead_envelope_top fed the reference 0.5 s and "
    "1 s ahead as well (reference_preview)",
    "mpc_student_kanayama_preview_envelope_top_faded": "mpc_student_kanayama_preview_envelope_top with its correction "
    "faded out within 0.7 m of the reference",
    "ppo_fast_3m": "plain PPO in the fast configuration at 3 M steps",
    "residual_ppo_tuned_frames_fast": "residual_ppo_tuned_frames trained with the fast configuration (1 M steps)",
    "residual_ppo_tuned_frames_fast_3m": "residual_ppo_tuned_frames trained with the fast configuration (3 M steps)",
    "residual_ppo_tuned_frames_fast_wide": "residual_ppo_tuned_frames_fast trained on wider references (random_wide: "
    "|v_r| to 0.34 m/s), the supervisor's training-time mechanism",
    "ppo_feedforward_speed_fast": "ppo_feedforward_speed trained with the fast configuration (1 M steps)",
    "ppo_feedforward_speed_fast_3m": "ppo_feedforward_speed trained with the fast configuration (3 M steps)",
    "ppo_feedforward_speed_e3": "ppo_feedforward_speed with 128 robots and 3 epochs at lr 6e-4 (1 M steps, 3.1-3.9 x "
                                "the shipped steps/s)",
}


def _relative(path: str | None) -> str | None:
    """A config path as the repository names it (a run may have recorded it absolute, from its clone)."""
    if path is None:
        return None
    parts = Path(path).parts
    return str(Path(*parts[parts.index("agents"):])) if Path(path).is_absolute() and "agents" in parts else path


def agent_entry(folder: Path, scores: dict[str, dict]) -> dict:
    seeds = sorted(int(p.parent.name.split("_")[1]) for p in folder.glob("seed_*/manifest.json"))
    manifest = json.loads((folder / f"seed_{seeds[0]}" / "manifest.json").read_text())
    score = scores.get(folder.name)
    return {
        "name": folder.name,
        "description": DESCRIPTIONS.get(folder.name, ""),
        "seeds": seeds,
        "default_seed": 0 if 0 in seeds else seeds[0],
        "algo": manifest.get("algo"),
        "budget_steps": manifest.get("timesteps"),
        "config_file": _relative(manifest.get("config_file")),
        "scores": None if score is None else {
            "rms_score_iqm": round(score["rms"][0], 3), "steady_state_score_iqm": round(score["steady_state"][0], 3),
            "lost_episodes": score["lost"], "episodes": score["episodes"], "source": score["source"],
        },
    }  # fmt: skip


def build_index() -> dict:
    scores = {row["controller"]: row for row in json.loads(SCORES.read_text())} if SCORES.exists() else {}
    folders = sorted(p for p in AGENTS.iterdir() if p.is_dir() and any(p.glob("seed_*/manifest.json")))
    return {"agents": [agent_entry(f, scores) for f in folders], "retired": json.loads(RETIRED.read_text())["retired"],
            "scores_from": str(SCORES.relative_to(ROOT)), "generated_by": "python scripts/agents_index.py"}  # fmt: skip


def _scores(score: dict | None) -> str:
    if not score:
        return "- | - | -"
    lost = f"{score['lost_episodes']}/{score['episodes']}"
    return f"{score['rms_score_iqm']:.2f} | {score['steady_state_score_iqm']:.2f} | {lost}"


def docs_table(index: dict) -> str:
    lines = ["# The shipped agents", "",
             "Generated from `wmr_gym/agents/index.json` by `python scripts/agents_index.py`. Load any of them by "
             "name, from a clone or the wheel: `load_policy(\"<name>\")` (its default seed) or "
             "`load_policy(\"<name>\", seed=k)`; `evaluate(\"<name>\", ...)` runs every seed.", "",
             "Scores are the test set's (`docs/comparison/`, `docs/deployment.md`): normalised so that the paper's SMC"
             " scores 1 (higher is better), IQM over the training seeds and the cells; *lost* counts the episodes in "
             "which the robot ended more than 1 m from the reference.", "",
             "| agent | what it is | seeds | budget (steps) | RMS score | steady-state score | lost |",
             "|---|---|---|---|---|---|---|"]  # fmt: skip
    for agent in index["agents"]:
        lines.append(f"| `{agent['name']}` | {agent['description']} | {len(agent['seeds'])} | "
                     f"{agent['budget_steps']:,} | {_scores(agent['scores'])} |")  # fmt: skip
    lines += ["", "## Retired agents", "",
              "Their weights left the tree (issue 41); each keeps its config, the command and the SHA-256 of the "
              "weights of every seed (`agents/retired.json`) and its scores. The weights are in the repository's "
              "history at the commit named there (`git show <commit>:<path>`); the recorded command rebuilds them, "
              "to the spread across CPUs that `docs/results.md` states (bit for bit only on the CPU that trained "
              "them).", "",
              "| agent | what it was | config | seeds | RMS score | steady-state score | lost |",
              "|---|---|---|---|---|---|---|"]  # fmt: skip
    for agent in index["retired"]:
        lines.append(f"| `{agent['name']}` | {agent['description']} | `{agent['config_file']}` | {len(agent['seeds'])}"
                     f" | {_scores(agent['scores'])} |")  # fmt: skip
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--check", action="store_true", help="exit 1 if the generated files are out of date")
    args = parser.parse_args(argv)
    index = build_index()
    expected = {INDEX: (json.dumps(index, indent=2) + "\n").encode(), DOCS: docs_table(index).encode()}
    status = write_or_check(expected, ROOT, "python scripts/agents_index.py", args.check)
    if not args.check:
        print(f"wrote {INDEX.relative_to(ROOT)} and {DOCS.relative_to(ROOT)}")
    return status


if __name__ == "__main__":
    sys.exit(main())
