"""Rebuild a retired agent's seed from its recorded recipe and compare it with the weights that were retired.

    python scripts/rebuild_retired.py ppo_feedforward_speed_e3 --seed 0      # about 1 min here
    python scripts/rebuild_retired.py ppo_feedforward_speed_e3 --run DIR     # compare a rebuild already made

A retired agent (agents/retired.json) keeps its config, the command of every seed and the SHA-256 of its policy.pt;
its weights stay in the repository's history at the commit named there. This script reruns the recorded command
(the output folder replaced), reads the retired weights back from git (``git show``; no file is unpickled: the
state dicts load with ``weights_only``) and reports:

- whether the rebuilt policy.pt is the retired one bit for bit (its SHA-256);
- the largest weight difference, and the first PPO update's statistics of both (approx_kl, value_loss), which
  show whether the two runs compute the same thing until float32 rounding takes them apart;
- both policies' RMS position error on the paper's scenario (WMRTrack-v0, start="paper", seed 0) and on the
  validation seeds 1000-1009 of WMRTrackRandom-v0, 20 s each.

It writes the figures to OUT/rebuild.json (default docs/history/retired-rebuild.json).
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import io
import json
import shlex
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
RETIRED = ROOT / "agents" / "retired.json"


def retired_record(name: str) -> dict:
    records = {r["name"]: r for r in json.loads(RETIRED.read_text())["retired"]}
    if name not in records:
        raise SystemExit(f"error: agent must be a retired agent of agents/retired.json {sorted(records)}, got {name!r}")
    return records[name]


def retired_file(record: dict, seed: int, file: str) -> bytes:
    """A file of the retired seed, read from the commit that holds it."""
    folder, commit = record["weights"].split(" at commit ")
    return subprocess.run(["git", "show", f"{commit}:{folder}seed_{seed}/{file}"], cwd=ROOT, check=True,
                          capture_output=True).stdout  # fmt: skip


def rebuild(record: dict, seed: int, out: Path) -> None:
    """Rerun the seed's recorded command with its --out replaced by ``out``."""
    argv = shlex.split(record["seeds"][str(seed)]["command"])
    argv[argv.index("--out") + 1] = str(out)
    print("rebuilding:", " ".join(argv[1:]), flush=True)
    subprocess.run([sys.executable, *argv[1:]], cwd=ROOT, check=True)


def first_update(progress_csv: str) -> dict[str, float]:
    rows = [r for r in csv.DictReader(io.StringIO(progress_csv)) if r.get("train/approx_kl")]
    return {k: float(rows[0][f"train/{k}"]) for k in ("approx_kl", "value_loss")}


def rms_errors(run: Path) -> dict[str, float]:
    from wmr_gym.experiments.rollouts import evaluate

    paper = evaluate(str(run), "WMRTrack-v0", seeds=[0], start="paper")[0]["rms_position_error_m"]
    random = [r["rms_position_error_m"] for r in evaluate(str(run), "WMRTrackRandom-v0", seeds=range(1000, 1010))]
    return {"paper_mm": 1e3 * paper, "validation_mean_mm": 1e3 * float(np.mean(random))}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("agent", help="a retired agent's name (agents/retired.json)")
    parser.add_argument("--seed", type=int, default=0, help="its training seed to rebuild (default 0)")
    parser.add_argument("--run", type=Path, help="a rebuild already made (its run folder): skip the training")
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "history", help="where rebuild.json goes")
    args = parser.parse_args(argv)
    import torch

    record = retired_record(args.agent)
    if str(args.seed) not in record["seeds"]:
        parser.error(f"--seed must be one of {args.agent}'s seeds {sorted(record['seeds'])}, got {args.seed}")
    with tempfile.TemporaryDirectory() as tmp:
        retired_dir = Path(tmp) / "retired" / f"seed_{args.seed}"
        retired_dir.mkdir(parents=True)
        for file in ("manifest.json", "policy.json", "policy.pt", "normalizer.npz", "progress.csv"):
            (retired_dir / file).write_bytes(retired_file(record, args.seed, file))
        run = args.run or Path(tmp) / "rebuilt" / f"seed_{args.seed}"
        if args.run is None:
            rebuild(record, args.seed, run)
        old = torch.load(retired_dir / "policy.pt", weights_only=True)
        new = torch.load(run / "policy.pt", weights_only=True)
        result = {
            "agent": args.agent, "seed": args.seed, "command": record["seeds"][str(args.seed)]["command"],
            "retired_sha256": hashlib.sha256((retired_dir / "policy.pt").read_bytes()).hexdigest(),
            "rebuilt_sha256": hashlib.sha256((run / "policy.pt").read_bytes()).hexdigest(),
            "max_abs_weight_difference": max(float((old[k].float() - new[k].float()).abs().max()) for k in old),
            "first_update": {"retired": first_update((retired_dir / "progress.csv").read_text()),
                             "rebuilt": first_update((run / "progress.csv").read_text())},
            "rms_position_error": {"retired": rms_errors(retired_dir), "rebuilt": rms_errors(run)},
        }  # fmt: skip
    result["bit_exact"] = result["retired_sha256"] == result["rebuilt_sha256"]
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "retired-rebuild.json").write_text(json.dumps(result, indent=1) + "\n")
    print(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
