"""Time to a controller that beats the tuned SMC: for each seed of each agent folder, the training steps and wall
seconds until its validation return first passes the tuned SMC's on the same validation episodes.

    python benchmarks/time_to_beat.py agents/pretrained/ppo_feedforward_speed \
        agents/pretrained/ppo_feedforward_speed_fast

The tuned SMC's validation return is the one baselines/tune.py recorded (``wmr_gym/controllers/tuned_gains.json``:
the mean return of the validation episodes, env seeds 20000-20007, the agents' own validation objective). A seed's
time is read off its run folder's validation.csv (the evaluation lines train.py prints: steps, return, the elapsed
seconds since training started), so it is resolved to the evaluation interval. Writes results/time_to_beat.json.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path

import numpy as np

from wmr_gym.experiments.cli import check_distinct, fresh_out, path_argument

ROOT = Path(__file__).resolve().parents[1]


COLUMNS = ("timesteps", "elapsed_s", "mean_return")  # what a validation.csv must hold, each finite


def read_curve(curve_path: Path) -> np.ndarray:
    """A run's validation.csv (agents/train.py's), checked: the columns ``COLUMNS``, finite, steps and elapsed
    seconds non-negative. ValueError naming the file and the field otherwise."""
    import csv

    try:
        with open(curve_path, newline="") as f:
            rows = list(csv.DictReader(f))
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise ValueError(f"{curve_path}: cannot read it as CSV: {exc}") from None
    if not rows:
        raise ValueError(f"{curve_path}: no evaluations (a header of {list(COLUMNS)} and one row an evaluation)")
    missing = [c for c in COLUMNS if c not in rows[0]]
    if missing:
        raise ValueError(f"{curve_path}: the columns {missing} are missing (it has {list(rows[0])})")
    table = np.zeros(len(rows), dtype=[(c, np.float64) for c in COLUMNS])
    for k, row in enumerate(rows, 2):
        for column in COLUMNS:
            try:
                value = float(row[column])
            except (TypeError, ValueError):
                value = float("nan")
            if not np.isfinite(value) or (column != "mean_return" and value < 0):
                raise ValueError(f"{curve_path}, line {k}: {column} must be a finite number"
                                 f"{'' if column == 'mean_return' else ' >= 0'}, got {row[column]!r}")  # fmt: skip
            table[column][k - 2] = value
    return table


def seed_of(curve_path: Path) -> int:
    """The training seed of ``<agent>/seed_<k>/validation.csv``; ValueError for a folder that is not seed_<k>."""
    suffix = curve_path.parent.name.removeprefix("seed_")
    if not suffix.isdigit():
        raise ValueError(f"{curve_path.parent}: a seed folder is seed_<k> with k a whole number >= 0")
    return int(suffix)


def first_pass(curve_path: Path, threshold: float) -> dict:
    """The first evaluation of a run whose mean return exceeds ``threshold``: its steps and elapsed seconds."""
    curve = read_curve(curve_path)
    passed = np.flatnonzero(curve["mean_return"] > threshold)
    if not len(passed):
        return {"passed": False, "steps": None, "seconds": None, "evaluations": int(len(curve))}
    k = int(passed[0])
    return {"passed": True, "steps": int(curve["timesteps"][k]), "seconds": float(curve["elapsed_s"][k]),
            "evaluations": int(len(curve))}  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("agents", type=path_argument, nargs="+", help="agent folders holding seed_<k>/validation.csv")
    parser.add_argument("--out", type=path_argument, default=None, help="the JSON file (default: in a new out/ folder)")
    args = parser.parse_args(argv)
    if args.out is not None and args.out.is_dir():
        parser.error(f"--out must name a file (the JSON), got the folder {str(args.out)!r}")
    if args.out is None:  # a new folder: never over a tracked result
        args.out = fresh_out("time_to_beat", ROOT) / "time_to_beat.json"
    check_distinct(parser, "agents", args.agents)
    from wmr_gym.controllers.tuned import TUNED_GAINS

    threshold = float(json.loads(TUNED_GAINS.read_text())["smc"]["validation_return"])
    result: dict = {"threshold_validation_return": threshold, "agents": {}}
    for agent in args.agents:
        try:
            curves = sorted(agent.glob("seed_*/validation.csv"), key=seed_of)
            if not curves:
                parser.error(f"{agent} holds no seed_<k>/validation.csv")
            seeds = {seed_of(p): first_pass(p, threshold) for p in curves}
        except ValueError as exc:
            parser.error(str(exc))
        times = [s["seconds"] for s in seeds.values() if s["passed"]]
        result["agents"][agent.name] = {
            "seeds": seeds, "passed": len(times), "of": len(seeds),
            "median_seconds": statistics.median(times) if times else None,
            "min_seconds": min(times) if times else None, "max_seconds": max(times) if times else None,
        }  # fmt: skip
        summary = result["agents"][agent.name]
        span = (f"median {summary['median_seconds']:.0f} s (min {summary['min_seconds']:.0f}, max "
                f"{summary['max_seconds']:.0f})") if times else "never"  # fmt: skip
        print(f"{agent.name:32s} {len(times)} of {len(seeds)} seeds pass {threshold:.1f}: {span}")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
