"""Compare controllers and trained agents, every training seed of every agent, on one seed-matched test set.

    python benchmarks/compare.py                                   # the classical side and every shipped seed
    python benchmarks/compare.py --policies smc mpc agents/pretrained/ppo --episodes 4 --out out/compare
    python benchmarks/compare.py --docs --workers 2                # regenerate docs/comparison/ (the README's)
    python benchmarks/compare.py --ray [--address HEAD_IP:6379]    # the cells as Ray tasks (bit for bit the same)

The test set (``wmr_gym.experiments.testset`` describes it), fixed before any result was seen and never trained or
tuned on: held-out, in-distribution and out-of-distribution references, transient cells from random starts (20 s),
steady-state cells from near starts (10 s) and the paper's scenario, 34 cells in all.
Episode k of a cell has env seed ``1000 + k`` for every policy, so each meets the same robot, reference and start.
A policy is "smc", "smc_tuned", "kanayama", "kanayama_tuned", "mpc", a run folder, or an agent folder holding
``seed_<k>/`` run folders (each seed is evaluated, and the agent's rows pool them; a run at the folder's top, as
agents/pretrained/ppo's single-seed 5 M-step agent, is then not compared). The MPC alone sees the reference ahead.
``--workers K`` or ``--ray`` spread the (policy, cell) tasks; every result is bit for bit the serial run's (torch
runs one thread everywhere). ``--cache DIR`` keeps each (policy, cell) result and reuses it on the next run
(keyed by the policy's manifest or tuned gains, the cell and the episodes).

Aggregation over training seeds (wmr_gym.experiments.statistics, rliable): per (seed, cell) a normalised score, the
SMC's (paper
gains) mean error over the cell's episodes divided by the policy's (errors floored at 0.1 mm), so that the SMC
scores 1 and a score of 2 is half its error; the RMS score on the transient cells and the steady-state score on the
near-start cells; IQM, mean and optimality gap with 95 % stratified-bootstrap intervals, the probability of
improvement over the SMC, performance profiles. Writes, under ``--out`` (default out/comparison):
  episodes.csv     one row per episode (policy, training_seed, cell, the metrics of wmr_gym.experiments.metrics)
  summary.csv      per policy and scenario group: mean, 95 % interval (over training seeds where there are
                   several, else over episodes), best and worst seed
  aggregate.json   the rliable statistics; table.md, the markdown tables of the README
  trajectories.png, errors.png, controls.png (the paper scenario), boxplots.png, profiles.png, learning_curves.png
"""

from __future__ import annotations

import argparse
from pathlib import Path

import wmr_gym  # noqa: F401
from wmr_gym.experiments.runner import default_policies, run

ROOT = Path(__file__).resolve().parents[1]
PRETRAINED = ROOT / "agents" / "pretrained"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--policies", nargs="+", default=None,
                        help="smc, smc_tuned, kanayama, kanayama_tuned, mpc, run folders, agent folders of seeds")
    parser.add_argument("--episodes", type=int, default=10, help="episodes per cell (default 10)")
    parser.add_argument("--seconds", type=float, default=None, help="cap every cell's duration (smoke runs)")
    parser.add_argument("--out", type=Path, default=Path("out/comparison"), help="folder (default out/comparison)")
    parser.add_argument("--docs", action="store_true", help="write to docs/comparison/, the README's tables")
    parser.add_argument("--workers", type=int, default=1, help="processes for the (policy, cell) tasks (default 1)")
    parser.add_argument("--ray", action="store_true", help="run the tasks on Ray (a local one, or --address)")
    parser.add_argument("--address", default=None, help="with --ray: join this cluster")
    parser.add_argument("--cache", type=Path, default=None,
                        help="keep each (policy, cell) result in this folder and reuse it on the next run")  # fmt: skip
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error("--episodes must be >= 1")
    if args.workers < 1:
        parser.error("--workers must be >= 1")
    if args.seconds is not None and not args.seconds > 0:
        parser.error("--seconds must be > 0")
    if args.address and not args.ray:
        parser.error("--address needs --ray")
    if args.docs:
        args.out = ROOT / "docs" / "comparison"
    run(args.policies or default_policies(PRETRAINED), args.episodes, args.out, args.workers, args.ray, args.address,
        args.seconds, cache=args.cache)
    print((args.out / "table.md").read_text())


if __name__ == "__main__":
    main()
