"""Write a trusted run folder's data files (policy.pt, policy.json, normalizer.npz) from its pickled ones.

    python -m wmr_gym.rl.convert agents/pretrained/ppo/seed_0 ...     # only for run folders you trust

The pickled model.zip and vecnormalize.pkl are read (``trusted=True``: that can run code), the policy is written as
data (``wmr_gym.rl.run_files``) and the manifest records the new files' checksums, so that ``load_policy`` reads the
folder without unpickling anything from then on.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from wmr_gym.rl.manifest import file_sha256
from wmr_gym.rl.policies import SB3Policy, is_zoo_run
from wmr_gym.rl.run_files import write_safe_files


def convert(run_dir: Path) -> list[Path]:
    """Write the data files of a run folder from its pickled ones (``trusted``: run only on folders you trust) and
    record their checksums in its manifest."""
    run_dir = Path(run_dir)
    if not ((run_dir / "manifest.json").is_file() and (run_dir / "model.zip").is_file()) and not is_zoo_run(run_dir):
        raise ValueError(f"{run_dir} is not a run folder: it needs model.zip and manifest.json (agents/train.py's) "
                         f"or rl-zoo3's <env_id>.zip and <env_id>/config.yml")  # fmt: skip
    policy = SB3Policy(run_dir, trusted=True)
    written = write_safe_files(run_dir, policy.model.policy, policy.normalizer)
    path = run_dir / "manifest.json"
    if path.exists():  # the checksums added, every other byte of the manifest's content kept
        data = json.loads(path.read_text())
        data["files"] = {**(data.get("files") or {}), **{p.name: file_sha256(p) for p in written}}
        path.write_text(json.dumps(data, indent=2, default=str))
    return written


def main(argv: list[str] | None = None) -> int:
    import argparse

    parser = argparse.ArgumentParser(prog="python -m wmr_gym.rl.convert", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    parser.add_argument("runs", type=Path, nargs="+", help="run folders (model.zip and manifest.json) you trust")
    args = parser.parse_args(argv)
    for run in args.runs:
        try:
            for path in convert(run):
                print(f"wrote {path}")
        except ValueError as exc:
            parser.error(str(exc))
    return 0


if __name__ == "__main__":
    sys.exit(main())
