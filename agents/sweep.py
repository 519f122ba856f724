"""Many training runs at once on Ray: agent configs x seeds x optional hyper-parameter overrides.

    python agents/sweep.py --config agents/configs/ppo.yml agents/configs/residual_ppo.yml --seeds 0 1 2 3 4 \\
        --timesteps 1000000 --out agents/sweeps/main                     # a local Ray on this machine
    ray start --head --port 6379                                         # on the head node
    ray start --address HEAD_IP:6379                                     # on each worker node
    python agents/sweep.py --address HEAD_IP:6379 --config ... --seeds 0 1 2 3 4 5 6 7 8 9 --out /shared/sweep

Each trial is one ``agents/train.py`` run in its own process, a Ray task holding ``--cpus-per-trial`` CPUs (1 by
default; torch gets as many threads), and writes exactly the run folder train.py writes (model.zip,
vecnormalize.pkl, manifest.json with the seed, progress.csv, evaluations) to ``OUT/<config>[-<override>]/seed_<k>/``,
which ``load_policy`` reads. A trial that fails is reported with the end of its output and does not stop the others
(the sweep exits with status 1 if any failed). Running the same command again skips every trial whose folder holds
a finished run (a manifest not marked interrupted): a sweep resumes where it stopped. Without ``--address`` a local
Ray starts with ``--num-cpus`` CPUs (all of this machine's by default); on a cluster the run folders are written on
the nodes that run them, so ``--out`` must be a shared filesystem, and the repository must be at the same path on
every node (or pass ``--ship-code`` to send it with Ray's runtime_env).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

from wmr_gym.experiments.cli import check_distinct, folder_argument, path_argument, whole_number
from wmr_gym.experiments.cluster import ray_address
from wmr_gym.experiments.progress import progress_bar
from wmr_gym.rl.manifest import ALGORITHMS

ROOT = Path(__file__).resolve().parents[1]
TRAIN = ROOT / "agents" / "train.py"


def trial_name(config: Path, overrides: list[str]) -> str:
    """The trial group's folder name: the config's stem, and the overrides if any (``ppo-learning_rate=0.0001``)."""
    return "-".join([config.stem, *(o.replace("/", "_").replace(" ", "") for o in overrides)])


def finished(folder: Path) -> bool:
    """Whether ``folder`` holds a run that ran to its end."""
    manifest = folder / "manifest.json"
    if not manifest.exists() or not (folder / "model.zip").exists():
        return False
    try:
        return not json.loads(manifest.read_text()).get("interrupted", False)
    except json.JSONDecodeError:
        return False


def trial_command(config: Path, seed: int, out: Path, timesteps: int | None, threads: int, overrides: list[str],
                  residual: bool, eval_freq: int | None, algo: str = "ppo") -> list[str]:  # fmt: skip
    command = [sys.executable, str(TRAIN), "--algo", algo, "--config", str(config), "--seed", str(seed),
               "--out", str(out), "--threads", str(threads), "--name", f"{out.parent.name}_seed{seed}",
               "--no-progress-bar"]  # fmt: skip
    if residual:
        command.append("--residual")
    if timesteps is not None:
        command += ["--timesteps", str(timesteps)]
    if eval_freq is not None:
        command += ["--eval-freq", str(eval_freq)]
    for override in overrides:
        command += ["--hyperparameter", override]
    return command


def run_trial(command: list[str], out: str) -> dict[str, Any]:
    """One trial in a subprocess (a Ray task's body): its status, duration and the end of its output."""
    import subprocess

    started = time.perf_counter()
    Path(out).mkdir(parents=True, exist_ok=True)
    with open(Path(out) / "sweep.log", "w") as log:
        done = subprocess.run(command, cwd=str(ROOT), stdout=log, stderr=subprocess.STDOUT)
    tail = (Path(out) / "sweep.log").read_text()[-2000:]
    return {"out": out, "returncode": done.returncode, "seconds": time.perf_counter() - started, "tail": tail}


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="sweep.py", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    parser.add_argument("--config", type=path_argument,
                        nargs="+", required=True, help="rl-zoo3 YAML files (one or several)")
    parser.add_argument("--algo", choices=ALGORITHMS, default="ppo", help="the configs' algorithm (default ppo)")
    parser.add_argument("--seeds", type=whole_number(0), nargs="+", default=[0], help="training seeds (default 0)")
    parser.add_argument("--timesteps", type=whole_number(1), default=None, help="override each config's n_timesteps")
    parser.add_argument("--eval-freq", type=whole_number(0), default=None,
                        help="timesteps between evaluations (train.py's; 0: none)")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="a hyper-parameter override for every trial (repeatable)")  # fmt: skip
    parser.add_argument("--out", type=folder_argument, default=ROOT / "agents" / "sweeps" / "sweep",
                        help="sweep folder")
    parser.add_argument("--quiet", action="store_true", help="no progress bar (it shows on a terminal only)")
    parser.add_argument("--address", default=None, type=ray_address,
                        help="join this Ray cluster, HOST:PORT (default: start a local Ray)")
    parser.add_argument("--num-cpus", type=whole_number(1, 4096), default=None,
                        help="CPUs of the local Ray (default: all)")
    parser.add_argument("--cpus-per-trial", type=whole_number(1, 4096), default=1,
                        help="CPUs (and torch threads) per trial")
    parser.add_argument("--ship-code", action="store_true", help="send the repository to the nodes (runtime_env)")
    args = parser.parse_args(argv)
    check_distinct(parser, "--seeds", args.seeds)  # two trials of one seed would train into the same folder
    check_distinct(parser, "--config", args.config)
    from wmr_gym.rl.training import read_configs

    for config in args.config:
        if not config.is_file():
            parser.error(f"--config {config} {'is not a file' if config.exists() else 'does not exist'}: give an "
                         "rl-zoo3 YAML config (agents/configs/*.yml)")  # fmt: skip
        try:
            read_configs(config)
        except ValueError as exc:
            parser.error(f"--config {exc}")
    if args.num_cpus is not None and args.num_cpus < args.cpus_per_trial:
        parser.error(f"--num-cpus must be at least --cpus-per-trial ({args.cpus_per_trial}), got {args.num_cpus}")
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    import ray

    from wmr_gym.rl.policies import residual_options
    from wmr_gym.rl.training import read_configs

    trials, skipped = [], []
    for config in args.config:
        sections = read_configs(config)  # read by parse_args already: a mapping
        section = sections.get("WMRTrackRandom-v0")  # not a mapping: each trial's check below names it
        residual = residual_options(dict(section) if isinstance(section, dict) else {}) is not None
        for seed in args.seeds:
            out = args.out / trial_name(config, args.overrides) / f"seed_{seed}"
            if finished(out):
                skipped.append(out)
                continue
            command = trial_command(config.resolve(), seed, out.resolve(), args.timesteps, args.cpus_per_trial,
                                    args.overrides, residual, args.eval_freq, args.algo)  # fmt: skip
            trials.append((command, str(out.resolve())))
    print(f"{len(trials)} trials to run, {len(skipped)} finished already (skipped) under {args.out}", flush=True)
    if not trials:
        return 0
    import train  # agents/train.py, beside this script

    for command, out in trials:  # every trial's arguments and config checked before Ray starts
        try:
            train.check(command[2:])
        except ValueError as exc:
            print(f"sweep.py: error: {Path(out).parent.name}: {exc}", file=sys.stderr)
            return 2
    runtime_env = {"working_dir": str(ROOT), "excludes": [".git", ".venv", "out", "logs"]} if args.ship_code else None
    if args.address:
        try:
            ray.init(address=args.address, runtime_env=runtime_env, log_to_driver=False)
        except ConnectionError as exc:  # the address answers but is no Ray head
            print(f"sweep.py: error: --address {args.address}: {exc}", file=sys.stderr)
            return 2
    else:
        ray.init(num_cpus=args.num_cpus, runtime_env=runtime_env, log_to_driver=False, include_dashboard=False)
    remote = ray.remote(num_cpus=args.cpus_per_trial)(run_trial)
    started = time.perf_counter()
    pending = {remote.remote(command, out): out for command, out in trials}
    failures = []
    bar = progress_bar(len(trials), "sweep", enabled=not args.quiet, unit="trial")  # on a terminal only
    while pending:
        done, _ = ray.wait(list(pending), num_returns=1)
        result = ray.get(done[0])
        del pending[done[0]]
        status = "ok" if result["returncode"] == 0 else f"FAILED (status {result['returncode']})"
        bar.update()
        print(f"{status}: {result['out']} in {result['seconds']:.0f} s; {len(pending)} left", flush=True)
        if result["returncode"] != 0:
            failures.append(result)
            print(result["tail"], flush=True)
    bar.close()
    cpus = ray.cluster_resources().get("CPU")
    ray.shutdown()
    wall = time.perf_counter() - started
    summary = {"command": " ".join(["python", "agents/sweep.py", *(argv if argv is not None else sys.argv[1:])]),
               "trials": len(trials), "skipped": len(skipped), "failed": [f["out"] for f in failures],
               "wall_time_s": wall, "cpus_per_trial": args.cpus_per_trial,
               "cpus": cpus}  # fmt: skip
    args.out.mkdir(parents=True, exist_ok=True)
    history = args.out / "sweep.json"  # one entry per sweep run into this folder
    try:
        previous = json.loads(history.read_text()) if history.exists() else []
    except json.JSONDecodeError:
        previous = []
    previous = previous if isinstance(previous, list) else [previous]
    history.write_text(json.dumps([*previous, summary], indent=2))
    ok = len(trials) - len(failures)
    print(f"{ok} of {len(trials)} trials finished in {wall:.0f} s; wrote {args.out}/sweep.json", flush=True)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
