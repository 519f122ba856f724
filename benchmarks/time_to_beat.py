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

from wmr_gym.experiments.cli import check_distinct, path_argument

RESULTS = Path(__file__).resolve().parent / "results"


def first_pass(curve_path: Path, threshold: float) -> dict:
    """The first evaluation of a run whose mean return exceeds ``threshold``: its steps and elapsed seconds."""
    curve = np.atleast_1d(np.genfromtxt(curve_path, delimiter=",", names=True))
    passed = np.flatnonzero(curve["mean_return"] > threshold)
    if not len(passed):
        return {"passed": False, "steps": None, "seconds": None, "evaluations": int(len(curve))}
    k = int(passed[0])
    return {"passed": True, "steps": int(curve["timesteps"][k]), "seconds": float(curve["elapsed_s"][k]),
            "evaluations": int(len(curve))}  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("agents", type=path_argument, nargs="+", help="agent folders holding seed_<k>/validation.csv")
    parser.add_argument("--out", type=path_argument, default=RESULTS / "time_to_beat.json")
    args = parser.parse_args(argv)
    check_distinct(parser, "agents", args.agents)
    from wmr_gym.controllers.tuned import TUNED_GAINS

    threshold = float(json.loads(TUNED_GAINS.read_text())["smc"]["validation_return"])
    result: dict = {"threshold_validation_return": threshold, "agents": {}}
    for agent in args.agents:
        curves = sorted(agent.glob("seed_*/validation.csv"), key=lambda p: int(p.parent.name.split("_")[1]))
        if not curves:
            parser.error(f"{agent} holds no seed_<k>/validation.csv")
        seeds = {int(p.parent.name.split("_")[1]): first_pass(p, threshold) for p in curves}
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
