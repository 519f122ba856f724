"""Compare controllers and trained agents, every training seed of every agent, on one seed-matched test set.

    python benchmarks/compare.py                                   # the classical side and every shipped seed
    python benchmarks/compare.py --policies smc mpc ppo --episodes 4 --out out/compare
    python benchmarks/compare.py --docs --workers 2                # regenerate docs/comparison/ (the README's)
    python benchmarks/compare.py --ray [--address HEAD_IP:6379]    # the cells as Ray tasks (bit for bit the same)

The test set (``wmr_gym.experiments.testset`` describes it), fixed before any result was seen and never trained or
tuned on: held-out, in-distribution and out-of-distribution references, transient cells from random starts (20 s),
steady-state cells from near starts (10 s) and the paper's scenario, 34 cells in all.
Episode k of a cell has env seed ``1000 + k`` for every policy, so each meets the same robot, reference and start.
A policy is "smc", "smc_tuned", "kanayama", "kanayama_tuned", "mpc", a run folder, an agent folder holding
``seed_<k>/`` run folders (each seed is evaluated, and the agent's rows pool them) or a shipped agent by name.
The MPC alone sees the reference ahead.
``--workers K`` or ``--ray`` spread the (policy, cell) tasks; every result is bit for bit the serial run's (torch
runs one thread everywhere). ``--cache DIR`` keeps each (policy, cell) result and reuses it on the next run
(keyed by the policy's manifest or tuned gains, the cell and the episodes), as .npz data read without pickle, so a
cache folder from elsewhere cannot run code.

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
from wmr_gym.controllers.registry import REGISTRY
from wmr_gym.experiments.cli import folder_argument, real_number, whole_number
from wmr_gym.experiments.cluster import ray_address
from wmr_gym.experiments.runner import SUPERVISED, check_distinct, default_policies, run
from wmr_gym.rl.policies import AGENTS, shipped_agents

ROOT = Path(__file__).resolve().parents[1]


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="compare.py", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    parser.add_argument("--policies", nargs="+", default=None,
                        help="smc, smc_tuned, kanayama, kanayama_tuned, mpc, run folders, agent folders of seeds; "
                             "supervised:<one of those> runs it under the safety supervisor")  # fmt: skip
    parser.add_argument("--supervised", action="store_true",
                        help="run every learned policy under the safety supervisor (wmr_gym.rl.supervisor)")
    parser.add_argument("--quiet", action="store_true", help="no progress (a bar on a terminal, else a line a policy)")
    parser.add_argument("--episodes", type=whole_number(1, 1000), default=10, help="episodes per cell (default 10)")
    parser.add_argument("--seconds", type=real_number(0.0, 3600.0, low_open=True, unit="s"), default=None,
                        help="cap every cell's duration (smoke runs)")
    parser.add_argument("--out", type=folder_argument,
                        default=Path("out/comparison"), help="folder (default out/comparison)")
    parser.add_argument("--docs", action="store_true", help="write to docs/comparison/, the README's tables")
    parser.add_argument("--workers", type=whole_number(1, 256), default=1,
                        help="processes for the (policy, cell) tasks (default 1)")
    parser.add_argument("--ray", action="store_true", help="run the tasks on Ray (a local one, or --address)")
    parser.add_argument("--address", default=None, type=ray_address, help="with --ray: join this cluster (HOST:PORT)")
    parser.add_argument("--cache", type=folder_argument, default=None,
                        help="keep each (policy, cell) result in this folder and reuse it on the next run")  # fmt: skip
    args = parser.parse_args(argv)
    if args.address and not args.ray:
        parser.error("--address needs --ray")
    if args.docs:
        args.out = ROOT / "docs" / "comparison"
    specs = args.policies or default_policies(AGENTS)
    for spec in specs:
        inner = spec.removeprefix(SUPERVISED)
        if not inner.strip() or (inner not in REGISTRY and inner not in shipped_agents() and not Path(inner).is_dir()):
            parser.error(f"--policies: {spec!r} is neither a controller {list(REGISTRY)}, a shipped agent nor a folder")
        if args.policies and inner not in REGISTRY and inner not in shipped_agents():  # a folder: readable?
            from wmr_gym.rl.policies import load_policy

            try:
                load_policy(inner)
            except (ValueError, TypeError, FileNotFoundError) as exc:
                parser.error(f"--policies: {spec!r}: {str(exc).splitlines()[0]}")
    if args.supervised:  # the classical laws stay as they are: they are the fallbacks
        if all(s in REGISTRY for s in specs):
            parser.error("--supervised runs the learned agents among --policies under the supervisor, and "
                         f"{specs} has none")  # fmt: skip
        specs = [s if s in REGISTRY or s.startswith(SUPERVISED) else SUPERVISED + s for s in specs]
    try:
        check_distinct(specs)
    except ValueError as exc:
        parser.error(f"--policies: {exc}")
    args.specs = specs
    args.parser = parser
    return args


def main(argv: list[str] | None = None) -> None:
    args = parse_args(argv)
    try:
        run(args.specs, args.episodes, args.out, args.workers, args.ray, args.address, args.seconds, cache=args.cache,
            progress=not args.quiet)
    except ConnectionError as exc:  # ray.init on an address that answers but is no Ray head
        args.parser.error(f"--address {args.address}: {exc}")
    print((args.out / "table.md").read_text())


if __name__ == "__main__":
    main()
