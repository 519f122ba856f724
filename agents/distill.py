"""Distil the MPC into a network by DAgger (approximate MPC): the command line of ``wmr_gym.rl.distill.distill``.

    python agents/distill.py                                     # seed 0, agents/configs/distill_mpc.yml
    python agents/distill.py --seeds 0 1 2 3 4 --workers 2 --out-dir agents/pretrained/mpc_student
    python agents/distill.py --expert smc_tuned --rounds 2 --states-per-round 4096 --out /tmp/student  # tiny

Round 0 labels the expert's own rollouts (behaviour cloning), every later round the current student's (DAgger),
each state with the expert's action; the student (the config's network, a residual on its base law in its frames)
is fitted to all labels so far. The result is an ordinary run folder (load_policy, evaluate, compare.py, the C
export; ``train.py --init-from`` fine-tunes it). Each round prints one line and appends to distill.csv. The MPC
labels about 1,400 states a second on one core: the defaults (4 rounds of 40,000 states) take about 5 minutes a seed
here; ``--workers`` runs seeds side by side, one process and one torch thread each.
"""

from __future__ import annotations

import argparse
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "agents"))

from wmr_gym.experiments.cli import check_distinct, folder_argument, path_argument, real_number, whole_number  # noqa: E402

_whole = whole_number


_fraction = real_number(0.0, 0.5)
_rate = real_number(0.0, 1.0, low_open=True)


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    from wmr_gym.rl.distill import EXPERTS

    parser = argparse.ArgumentParser(prog="distill.py", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    parser.add_argument("--config", type=path_argument, default=ROOT / "agents" / "configs" / "distill_mpc.yml")
    parser.add_argument("--expert", choices=EXPERTS, default="mpc")
    parser.add_argument("--seeds", type=_whole(0), nargs="+", default=[0])
    parser.add_argument("--rounds", type=_whole(1), default=4, help="DAgger rounds (1: behaviour cloning)")
    parser.add_argument("--states-per-round", type=_whole(1), default=40_000)
    parser.add_argument("--n-envs", type=_whole(1), default=16)
    parser.add_argument("--epochs", type=_whole(1), default=20)
    parser.add_argument("--batch-size", type=_whole(1), default=1024)
    parser.add_argument("--learning-rate", type=_rate, default=1e-3)
    parser.add_argument("--learning-rate-decay", action="store_true",
                        help="the fit's rate falls linearly to 0 over each round (default: constant)")
    parser.add_argument("--holdout", type=_fraction, default=0.05, help="share of states held out (default 0.05)")
    parser.add_argument("--workers", type=_whole(1), default=1, help="seeds run side by side (default 1)")
    parser.add_argument("--out", type=folder_argument, default=None, help="the run folder (one seed only)")
    parser.add_argument("--out-dir", type=folder_argument, default=None,
                        help="an agent folder: seed_<k>/ for each seed")
    parser.add_argument("--force", action="store_true", help="distil into a folder that holds a run already")
    args = parser.parse_args(argv)
    if not args.config.exists():
        parser.error(f"--config {args.config} does not exist")
    check_distinct(parser, "--seeds", args.seeds)  # two seeds of one number would distil into one folder
    if args.out is not None and args.out_dir is not None:
        parser.error("give --out (one run folder) or --out-dir (an agent folder of seed_<k>/), not both")
    if args.out is not None and len(args.seeds) > 1:
        parser.error("--out names one run folder: with several --seeds pass --out-dir")
    if args.out is not None and not str(args.out).strip():
        parser.error("--out must name a folder, got an empty path")
    args.folders = [args.out if args.out is not None else
                    (args.out_dir / f"seed_{seed}" if args.out_dir is not None else
                     Path("agents") / "runs" / f"{args.config.stem}_seed{seed}") for seed in args.seeds]  # fmt: skip
    taken = [str(f) for f in args.folders if (f / "manifest.json").exists()]
    if taken and not args.force:
        parser.error(f"{', '.join(taken)} holds a run already: pass --force to overwrite it")
    from wmr_gym.rl.distill import student_plan

    for seed, folder in zip(args.seeds, args.folders, strict=True):  # every seed's config checked before any runs
        try:
            student_plan(_config(args, seed, folder))
        except ValueError as exc:
            parser.error(str(exc))
    return args


def _config(args: argparse.Namespace, seed: int, folder: Path):
    from wmr_gym.rl.distill import DistillConfig

    return DistillConfig(config_file=args.config, expert=args.expert, seed=seed, rounds=args.rounds,
                         states_per_round=args.states_per_round, n_envs=args.n_envs, epochs=args.epochs,
                         batch_size=args.batch_size, learning_rate=args.learning_rate,
                         learning_rate_decay=args.learning_rate_decay, holdout_fraction=args.holdout,
                         out=folder)  # fmt: skip


def _one(args: argparse.Namespace, seed: int, folder: Path) -> str:
    from wmr_gym.rl.distill import distill

    manifest = distill(_config(args, seed, folder))
    return f"seed {seed}: {manifest.timesteps} labels in {manifest.wall_time_s:.0f} s -> {folder}"


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    from wmr_gym.experiments.progress import progress_bar

    bar = progress_bar(len(args.seeds), "distill", unit="seed")  # on a terminal only; a line per seed as well
    try:  # a config's error met once the envs are built (a seed block on the test seeds, say): one line
        if args.workers == 1 or len(args.seeds) == 1:
            for seed, folder in zip(args.seeds, args.folders, strict=True):
                print(_one(args, seed, folder), flush=True)
                bar.update()
            return 0
        with ProcessPoolExecutor(max_workers=args.workers) as pool:
            for line in pool.map(_one, [args] * len(args.seeds), args.seeds, args.folders):
                print(line, flush=True)
                bar.update()
    except ValueError as exc:
        print(f"distill.py: error: {exc}", file=sys.stderr)
        return 2
    finally:
        bar.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
