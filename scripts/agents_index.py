"""The index of shipped agents, and what is generated from it: the docs table and the agents the wheel carries.

    python scripts/agents_index.py            # writes agents/pretrained/index.json, docs/agents.md, wmr_gym/agents/
    python scripts/agents_index.py --check    # exits 1 if any of them is out of date (CI runs this as a test)

For every agent folder under agents/pretrained/ (seed_<k>/ run folders) the index records its one-line
description, its seeds, its training budget (environment steps, or DAgger labels), its algorithm and config, and
its headline test-set scores from docs/deployment/deployment.json (benchmarks/deployment.py): the RMS and
steady-state score IQMs and the lost episodes. ``load_policy``'s message for an unknown name is read from it.

The agents in ``PACKAGED`` travel in the wheel as package data (``wmr_gym/agents/<name>/seed_<k>/``): each seed's
manifest and its data files (policy.pt: the policy's state dict, which holds the critic too because SB3's policy
class is rebuilt whole; policy.json; normalizer.npz), byte for byte the repository's, without model.zip and
vecnormalize.pkl (the optimiser state and pickles, needed only to continue training). ``load_policy(name)`` takes
them when no clone is around.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

from _generated import write_or_check

ROOT = Path(__file__).resolve().parents[1]
PRETRAINED = ROOT / "agents" / "pretrained"
INDEX = PRETRAINED / "index.json"
DOCS = ROOT / "docs" / "agents.md"
PACKAGE = ROOT / "wmr_gym" / "agents"
SCORES = ROOT / "docs" / "deployment" / "deployment.json"
DATA_FILES = ("manifest.json", "policy.json", "policy.pt", "normalizer.npz")
PACKAGED = ("residual_ppo_tuned_frames", "ppo_feedforward_speed", "mpc_student", "mpc_student_kanayama_faded",
            "mpc_student_kanayama_ahead_faded", "mpc_student_kanayama_ahead_envelope_faded",
            "mpc_student_kanayama_ahead_envelope_top_faded")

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
    "(chosen on validation: benchmarks/student_fade.py)",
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
        "packaged": folder.name in PACKAGED,
        "scores": None if score is None else {
            "rms_score_iqm": round(score["rms"][0], 3), "steady_state_score_iqm": round(score["steady_state"][0], 3),
            "lost_episodes": score["lost"], "episodes": score["episodes"], "source": score["source"],
        },
    }  # fmt: skip


def build_index() -> dict:
    scores = {row["controller"]: row for row in json.loads(SCORES.read_text())} if SCORES.exists() else {}
    folders = sorted(p for p in PRETRAINED.iterdir() if p.is_dir() and any(p.glob("seed_*/manifest.json")))
    return {"agents": [agent_entry(f, scores) for f in folders],
            "scores_from": str(SCORES.relative_to(ROOT)), "generated_by": "python scripts/agents_index.py"}  # fmt: skip


def docs_table(index: dict) -> str:
    lines = ["# The shipped agents", "",
             "Generated from `agents/pretrained/index.json` by `python scripts/agents_index.py`. Load any of them by "
             "name: `load_policy(\"<name>\")` (its default seed) or `load_policy(\"<name>\", "
             "seed=k)`; `evaluate(\"<name>\", ...)` runs every seed. The wheel carries the agents marked *packaged*; "
             "the rest load from a clone.", "",
             "Scores are the test set's (`docs/comparison/`, `docs/deployment.md`): normalised so that the paper's SMC"
             " scores 1 (higher is better), IQM over the training seeds and the cells; *lost* counts the episodes in "
             "which the robot ended more than 1 m from the reference.", "",
             "| agent | what it is | seeds | budget (steps) | RMS score | steady-state score | lost | packaged |",
             "|---|---|---|---|---|---|---|---|"]  # fmt: skip
    for agent in index["agents"]:
        s = agent["scores"]
        scores = (f"{s['rms_score_iqm']:.2f} | {s['steady_state_score_iqm']:.2f} | {s['lost_episodes']}/{s['episodes']}"
                  if s else "- | - | -")  # fmt: skip
        lines.append(f"| `{agent['name']}` | {agent['description']} | {len(agent['seeds'])} | "
                     f"{agent['budget_steps']:,} | {scores} | {'yes' if agent['packaged'] else ''} |")  # fmt: skip
    return "\n".join(lines) + "\n"


def package_files(index: dict) -> dict[Path, bytes]:
    """The wheel's agent files: relative path under wmr_gym/agents/ -> content."""
    files: dict[Path, bytes] = {}
    packaged = {
        "agents": [a for a in index["agents"] if a["packaged"]], "scores_from": index["scores_from"],
        "clone_only": [a["name"] for a in index["agents"] if not a["packaged"]],  # named in load_policy's error
    }  # fmt: skip
    files[Path("index.json")] = (json.dumps(packaged, indent=2) + "\n").encode()
    for agent in packaged["agents"]:
        for seed in agent["seeds"]:
            for name in DATA_FILES:
                source = PRETRAINED / agent["name"] / f"seed_{seed}" / name
                if source.exists():
                    files[Path(agent["name"]) / f"seed_{seed}" / name] = source.read_bytes()
    return files


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--check", action="store_true", help="exit 1 if the generated files are out of date")
    args = parser.parse_args(argv)
    index = build_index()
    expected = {INDEX: (json.dumps(index, indent=2) + "\n").encode(), DOCS: docs_table(index).encode()}
    expected |= {PACKAGE / path: content for path, content in package_files(index).items()}
    present = {p for p in PACKAGE.rglob("*") if p.is_file()} if PACKAGE.exists() else set()
    if not args.check and PACKAGE.exists():
        shutil.rmtree(PACKAGE)
    status = write_or_check(expected, ROOT, "python scripts/agents_index.py", args.check, present)
    if args.check:
        return status
    print(f"wrote {INDEX.relative_to(ROOT)}, {DOCS.relative_to(ROOT)} and {len(expected) - 2} files under "
          f"{PACKAGE.relative_to(ROOT)}/")
    return 0


if __name__ == "__main__":
    sys.exit(main())
