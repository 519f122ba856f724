"""Train an SB3 agent (PPO or SAC, optionally residual) on a WMRTrack env: the command line of
``wmr_gym.rl.training.train``.

    python agents/train.py                                   # PPO on WMRTrackRandom-v0, agents/configs/ppo.yml
    python agents/train.py --config agents/configs/residual_ppo_tuned_frames.yml   # residual: the config says so
    python agents/train.py --residual                        # residual PPO (configs/residual_ppo.yml)
    python agents/train.py --algo sac --timesteps 200000
    python agents/train.py --timesteps 4096 --out /tmp/run   # a tiny run
    python agents/train.py --config agents/configs/distill_mpc.yml --init-from agents/pretrained/mpc_student/seed_0
                                                             # fine-tune a distilled student with PPO

Hyperparameters come from a YAML file in rl-zoo3's format (``agents/configs/<algo>.yml``, the env id's section;
``--hyperparameter KEY=VALUE`` overrides an entry). The evaluation env is the validation split: random references
and random starts like the training env's, from env seeds 20000..20007, the same eight episodes at every
evaluation, five or more per run (``--eval-freq 0``: none). The run's result is its final model (model.zip); best/
is kept for reference only. Writes to ``--out`` (default agents/runs/<config>_<env>_seed<k>; an existing run
folder is only overwritten with ``--force``): model.zip, vecnormalize.pkl, manifest.json, progress.csv, validation.csv,
evaluations.npz and best/ once an evaluation has run, checkpoints/ every ten evaluations.

Each evaluation prints one line (steps, mean return, mean position error, elapsed time, steps/s). Ctrl-C stops
a run cleanly: the model and statistics reached so far are saved, with ``"interrupted": true`` in the manifest.
The default PPO run (5 M steps) took 800 s on this project's 2-core machine.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from wmr_gym.experiments.cli import folder_argument, path_argument, whole_number
from wmr_gym.rl.manifest import ALGORITHMS

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "agents" / "configs"


_whole = whole_number  # the argument types every script shares (wmr_gym.experiments.cli)


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="train.py", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    parser.add_argument("--algo", choices=ALGORITHMS, default="ppo")
    parser.add_argument("--env", default="WMRTrackRandom-v0", help="training env id (default WMRTrackRandom-v0)")
    parser.add_argument("--residual", action="store_true", default=None,
                        help="residual RL (the default config then is configs/residual_<algo>.yml)")  # fmt: skip
    parser.add_argument("--config", type=path_argument, default=None, help="rl-zoo3 YAML (default agents/configs/...)")
    parser.add_argument("--timesteps", type=_whole(1), default=None, help="override n_timesteps (>= 1)")
    parser.add_argument("--n-envs", type=_whole(1), default=None, help="override n_envs (>= 1)")
    parser.add_argument("--seed", type=_whole(0), default=0)
    parser.add_argument("--eval-freq", type=_whole(0), default=None,
                        help="timesteps between evaluations (default: a fifth of the budget, at most 100000; "
                             "0: none)")  # fmt: skip
    parser.add_argument("--threads", type=_whole(1), default=1, help="torch threads (default 1)")
    parser.add_argument("--hyperparameter", action="append", default=[], metavar="KEY=VALUE",
                        help="override an entry of the config's section, e.g. learning_rate=1e-4 (repeatable)")
    parser.add_argument("--name", default=None)
    parser.add_argument("--out", type=folder_argument, default=None)
    parser.add_argument("--force", action="store_true", help="train into an --out that holds a run already")
    parser.add_argument("--init-from", type=path_argument, default=None,
                        help="start from this run folder's policy and statistics (a distilled student, say)")
    parser.add_argument("--no-progress-bar", dest="progress_bar", action="store_false")
    args = parser.parse_args(argv)
    if args.config is None:
        args.config = CONFIGS / (f"residual_{args.algo}.yml" if args.residual else f"{args.algo}.yml")
        if not args.config.exists():
            available = ", ".join(sorted(p.name for p in CONFIGS.glob("*.yml")))
            parser.error(f"no configuration {args.config.name} for {'residual ' if args.residual else ''}"
                         f"{args.algo.upper()}: pass --config FILE; shipped: {available}")  # fmt: skip
    elif not args.config.exists():
        parser.error(f"--config {args.config} does not exist")
    if args.init_from is not None and not (args.init_from / "policy.pt").exists():
        parser.error(f"--init-from {args.init_from} is not a run folder with data files (policy.pt, policy.json)")
    import yaml

    overrides = {}
    for override in args.hyperparameter:  # KEY=VALUE, the value read as YAML (1e-4, [64, 64], true, ...)
        key, sep, value = override.partition("=")
        if not sep or not key:
            parser.error(f"--hyperparameter must be KEY=VALUE, got {override!r}")
        try:
            overrides[key] = yaml.safe_load(value)
        except yaml.YAMLError:
            parser.error(f"--hyperparameter {key}: cannot read {value!r} as a value")
        if isinstance(overrides[key], str):  # YAML 1.1 reads 6e-4 (no dot) as text; a number is meant
            try:
                overrides[key] = float(value)
            except ValueError:
                pass
        if isinstance(overrides[key], float) and not math.isfinite(overrides[key]):
            parser.error(f"--hyperparameter {key}: must be a finite number, got {value!r}")
    args.overrides = overrides
    return args


def train_config(args: argparse.Namespace):
    """The ``TrainConfig`` of parsed arguments."""
    from wmr_gym.rl.training import TrainConfig

    return TrainConfig(config_file=args.config, algo=args.algo, env_id=args.env, residual=args.residual,
                       timesteps=args.timesteps, n_envs=args.n_envs, seed=args.seed, eval_freq=args.eval_freq,
                       threads=args.threads, hyperparameters=args.overrides, name=args.name, out=args.out,
                       progress_bar=args.progress_bar, init_from=args.init_from)  # fmt: skip


def check(argv: list[str]) -> None:
    """What a run of ``argv`` would check before training, without training: the arguments (SystemExit 2 with
    argparse's message) and the config and plan (ValueError). agents/sweep.py calls it on every trial before it
    starts Ray, so that a bad override fails at once, in one line, rather than in every trial's log."""
    from wmr_gym.rl.training import resolve

    resolve(train_config(parse_args(argv)))


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    from wmr_gym.rl.training import resolve, train

    try:
        config = train_config(args)
        out = resolve(config)["out"]
        if (out / "manifest.json").exists() and not args.force:
            raise ValueError(f"{out} holds a run already: pass --force to train over it, or another --out/--name")
        train(config)
    except ValueError as exc:
        print(f"train.py: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
