"""``wmr-gym``: what users of the suite do, one subcommand each, from any folder (a clone is not needed).

    wmr-gym list                                        # envs, controllers, agents
    wmr-gym evaluate smc --env WMRTrack-v0 --start paper
    wmr-gym compare --policies mypkg.controllers:make_policy   # your policy on the test set, beside the shipped rows
    wmr-gym export residual_ppo_tuned_frames --out build/wmr     # C99 for the robot
    wmr-gym train ppo_feedforward_speed_e3 --out runs/quick      # train a shipped config (the wheel carries them)
    wmr-gym distill distill_mpc_kanayama --out runs/student      # DAgger from the MPC onto a student
    wmr-gym mcu-cost --policies smc smc:fixed --out out/mcu      # instructions a step on a Cortex-M3 (QEMU)

Each is a layer over the library (``evaluate``, ``wmr_gym.experiments.benchmark``, ``wmr_gym.export``,
``wmr_gym.rl.training``, ``wmr_gym.export.mcu_cost``); a user error is one line on stderr with exit status 2.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from wmr_gym.experiments.cli import folder_argument, real_number, whole_number
from wmr_gym.rl.manifest import ALGORITHMS

PROG = "wmr-gym"


def _list(args: argparse.Namespace) -> int:
    from wmr_gym.controllers.registry import REGISTRY
    from wmr_gym.registration import ENV_IDS
    from wmr_gym.rl.policies import agent_index, shipped_agents

    what = args.what
    if what in ("all", "envs"):
        print("envs:", ", ".join(ENV_IDS))
    if what in ("all", "controllers"):
        print("controllers:", ", ".join(REGISTRY))
    if what in ("all", "agents"):
        described = {a["name"]: a.get("description", "") for a in agent_index()}
        print("agents:")
        for name in shipped_agents():
            print(f"  {name}" + (f": {described[name]}" if described.get(name) else ""))
    if what in ("all", "configs"):
        from wmr_gym.rl.training import shipped_configs

        print("configs:", ", ".join(sorted(shipped_configs())))
    return 0


def _policy(spec: str, trusted: bool) -> Any:
    from wmr_gym.experiments.benchmark import load_user_policy

    return load_user_policy(spec, trusted=trusted)


def _evaluate(args: argparse.Namespace) -> int:
    from wmr_gym.experiments.rollouts import evaluate

    policy: Any = args.policy if ":" not in args.policy and not args.policy.endswith(".zip") else _policy(
        args.policy, args.trusted)  # fmt: skip
    rows = evaluate(policy, args.env, seeds=range(args.seed, args.seed + args.episodes), start=args.start)
    bounds = _bounds(args) if args.oracle else {}
    gap = " gap to the optimum |" if args.oracle else ""
    print(f"| seed | training seed | lost | RMS position error (mm) | last 5 s (mm) |{gap}")
    print("|---|---|---|---|---|" + ("---|" if args.oracle else ""))
    for row in rows:
        last = row.get("mean_position_error_last_5s_m")
        last_mm = "-" if last is None else f"{1000 * last:.2f}"
        bound = bounds.get(row["seed"])
        if bound is not None:
            row["oracle_relaxation_rms_m"] = bound
            row["optimality_gap"] = (row["rms_position_error_m"] - bound) / bound
        gap_text = ("no bound" if bound is None else f"{100 * row['optimality_gap']:.1f} %") if args.oracle else ""
        print(f"| {row['seed']} | {row.get('training_seed', '-')} | {row['terminated']} | "
              f"{1000 * row['rms_position_error_m']:.1f} | {last_mm} |" + (f" {gap_text} |" if args.oracle else ""))
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2, default=float))
    return 0


def _bounds(args: argparse.Namespace) -> dict[int, float | None]:
    """Env seed -> the oracle's bound on that episode's RMS position error (the relaxation, m), or None where the
    episode has none (pushes, noisy sensors); one optimal-control solve an episode (wmr_gym.experiments.optimal)."""
    from wmr_gym.experiments.optimal import solve_episode

    bounds: dict[int, float | None] = {}
    for seed in range(args.seed, args.seed + args.episodes):
        try:
            bounds[seed] = solve_episode(args.env, seed, {"start": args.start}).relaxation.rms_m
        except ValueError as exc:
            if "has no bound" not in str(exc):
                raise
            bounds[seed] = None
    return bounds


def _compare(args: argparse.Namespace) -> int:
    from wmr_gym.experiments.benchmark import markdown, score

    policies = {}
    for spec in args.policies:
        name = spec.rsplit(":", 1)[-1] if ":" in spec else Path(spec).stem or spec
        policies[name] = _policy(spec, args.trusted)
    rows = score(policies, episodes=args.episodes, max_seconds=args.seconds, shipped=not args.no_shipped,
                 progress=not args.quiet, reps=args.reps)  # fmt: skip
    table = markdown(rows)
    print(table, end="")
    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "table.md").write_text(table)
        (args.out / "scores.json").write_text(json.dumps(rows, indent=2))
        print(f"wrote {args.out / 'table.md'} and scores.json", file=sys.stderr)
    return 0


def _export(args: argparse.Namespace) -> int:
    from wmr_gym.export.api import main as export_main

    export_main([args.policy, "--out", str(args.out), *(["--onnx"] if args.onnx else []),
                 *(["--fixed-point"] if args.fixed_point else []), *(["--supervised"] if args.supervised else [])])
    return 0


def _config_path(name: str) -> Path:
    """A YAML file's path, or a shipped config's by name (``wmr-gym list configs``)."""
    from wmr_gym.rl.training import shipped_configs

    if Path(name).is_file():
        return Path(name)
    configs = shipped_configs()
    if name not in configs:
        raise ValueError(f"--config: {name!r} is neither a YAML file nor a shipped config (wmr-gym list configs)")
    return configs[name]


def _train(args: argparse.Namespace) -> int:
    from wmr_gym.rl.training import TrainConfig, train

    bar = not args.quiet and sys.stderr.isatty()
    config = TrainConfig(config_file=_config_path(args.config), algo=args.algo, timesteps=args.timesteps,
                         seed=args.seed, out=args.out, progress_bar=bar)  # fmt: skip
    manifest = train(config)
    print(f"trained {manifest.name}: {manifest.timesteps} steps -> {args.out or 'agents/runs/' + manifest.name}")
    return 0


def _distill(args: argparse.Namespace) -> int:
    from wmr_gym.rl.distill import DistillConfig, distill

    config = DistillConfig(
        config_file=_config_path(args.config), expert=args.expert, seed=args.seed, rounds=args.rounds,
        states_per_round=args.states_per_round, n_envs=args.n_envs, epochs=args.epochs, out=args.out,
        validate=not args.no_validate, verbose=not args.quiet,
    )  # fmt: skip
    from wmr_gym.experiments.progress import progress_bar

    bar = progress_bar(args.rounds, "distill", enabled=not args.quiet, unit="round")  # on a terminal only
    manifest = distill(config, on_round=bar.update)
    bar.close()
    where = args.out or Path("agents") / "runs" / manifest.name
    print(f"distilled {manifest.name}: {manifest.timesteps} labelled states -> {where}")
    return 0


def _mcu_cost(args: argparse.Namespace) -> int:
    from wmr_gym.export.mcu_cost import main as mcu_cost

    argv = [*(["--policies", *args.policies] if args.policies else []), *(["--out", str(args.out)] if args.out else []),
            *(["--quiet"] if args.quiet else [])]  # fmt: skip
    mcu_cost(argv, prog=f"{PROG} mcu-cost")
    return 0


def parser() -> argparse.ArgumentParser:
    top = argparse.ArgumentParser(prog=PROG, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    commands = top.add_subparsers(dest="command", required=True, metavar="COMMAND")

    listing = commands.add_parser("list", help="envs, controllers, agents and configs",
                                  description="What the suite holds. Example: wmr-gym list agents")  # fmt: skip
    listing.add_argument("what", nargs="?", default="all", choices=("all", "envs", "controllers", "agents", "configs"))
    listing.set_defaults(run=_list)

    evaluating = commands.add_parser("evaluate", help="a policy's episodes on one env",
                                     description="Example: wmr-gym evaluate smc --env WMRTrack-v0 --start paper")
    evaluating.add_argument("policy", help="a controller or agent name, a run folder, module:factory or an SB3 .zip")
    evaluating.add_argument("--env", default="WMRTrack-v0", help="an env id (default WMRTrack-v0)")
    evaluating.add_argument("--oracle", action="store_true", help="also each episode's gap to the optimum, "
                            "(RMS - bound) / bound: one optimal-control solve an episode (CasADi, seconds)")
    evaluating.add_argument("--episodes", type=whole_number(1, 1000), default=1, help="episodes (default 1)")
    evaluating.add_argument("--seed", type=whole_number(0, 2**31 - 1), default=0, help="the first env seed")
    evaluating.add_argument("--start", default="random", choices=("random", "paper", "near"))
    evaluating.add_argument("--trusted", action="store_true", help="allow an SB3 .zip (it unpickles)")
    evaluating.add_argument("--json", type=Path, help="also write the rows to this JSON file")
    evaluating.set_defaults(run=_evaluate)

    comparing = commands.add_parser(
        "compare", help="score policies on the test set beside the shipped rows",
        description="Your policy on the benchmark's test set (34 cells x 10 episodes), scored against the paper's "
                    "SMC and shown beside the shipped rows, which are read, not re-run. A module:factory is "
                    "imported only because you name it. Example: wmr-gym compare --policies mypkg.mod:make_policy")
    comparing.add_argument("--policies", nargs="+", required=True,
                           help="module:factory, an SB3 .zip (--trusted), a run folder, or a name")
    comparing.add_argument("--episodes", type=whole_number(1, 1000), default=10,
                           help="episodes a cell (default 10, the shipped rows'; another re-runs the SMC alike)")
    comparing.add_argument("--seconds", type=real_number(0.01, 20.0, low_open=True, unit="s"), default=None,
                           help="shorten every cell (a smoke run: the SMC is re-run on the short cells)")
    comparing.add_argument("--no-shipped", action="store_true", help="the SMC's row and yours only")
    comparing.add_argument("--reps", type=whole_number(10, 100_000), default=2000, help="bootstrap resamples")
    comparing.add_argument("--trusted", action="store_true", help="allow an SB3 .zip (it unpickles)")
    comparing.add_argument("--quiet", action="store_true", help="no progress bar")
    comparing.add_argument("--out", type=folder_argument, help="also write table.md and scores.json here")
    comparing.set_defaults(run=_compare)

    exporting = commands.add_parser("export", help="C99 (float or fixed point) and ONNX of a policy",
                                    description="Example: wmr-gym export smc --out build/smc")  # fmt: skip
    exporting.add_argument("policy", help="a controller or agent name, or a run folder")
    exporting.add_argument("--out", type=folder_argument, required=True, help="folder for wmr_policy.h and .c")
    exporting.add_argument("--onnx", action="store_true")
    exporting.add_argument("--fixed-point", action="store_true")
    exporting.add_argument("--supervised", action="store_true")
    exporting.set_defaults(run=_export)

    training = commands.add_parser("train", help="train an agent from a config (shipped ones by name)",
                                   description="Example: wmr-gym train ppo_feedforward_speed_e3 --out runs/quick")
    training.add_argument("config", help="a shipped config's name (wmr-gym list configs) or a YAML file")
    training.add_argument("--algo", default="ppo", choices=ALGORITHMS)
    training.add_argument("--timesteps", type=whole_number(1, 10**10), default=None, help="default: the config's")
    training.add_argument("--seed", type=whole_number(0, 2**31 - 1), default=0)
    training.add_argument("--out", type=folder_argument, default=None, help="the run folder")
    training.add_argument("--quiet", action="store_true", help="no progress bar")
    training.set_defaults(run=_train)

    distilling = commands.add_parser("distill", help="distil an expert (the MPC) into a student by DAgger",
                                     description="Example: wmr-gym distill distill_mpc_kanayama --out runs/student")
    distilling.add_argument("config", help="a shipped distill config's name (wmr-gym list configs) or a YAML file")
    distilling.add_argument("--expert", default="mpc", help="the controller imitated (default mpc)")
    distilling.add_argument("--seed", type=whole_number(0, 2**31 - 1), default=0)
    distilling.add_argument("--rounds", type=whole_number(1, 1000), default=3, help="DAgger rounds (default 3)")
    distilling.add_argument("--states-per-round", type=whole_number(1, 10_000_000), default=50_000)
    distilling.add_argument("--n-envs", type=whole_number(1, 65_536), default=16)
    distilling.add_argument("--epochs", type=whole_number(1, 100_000), default=30)
    distilling.add_argument("--no-validate", action="store_true", help="skip the validation after each round")
    distilling.add_argument("--out", type=folder_argument, default=None, help="the run folder (new or empty)")
    distilling.add_argument("--quiet", action="store_true", help="no line per round")
    distilling.set_defaults(run=_distill)

    costing = commands.add_parser("mcu-cost", help="instructions a step on an ARM Cortex-M3 (gcc-arm and QEMU)",
                                  description="Example: wmr-gym mcu-cost --policies smc smc:fixed --out out/mcu")
    costing.add_argument("--policies", nargs="+", help="anything the export takes; ':fixed' for fixed point, "
                         "':supervised' for the supervisor, 'mpc:N' the MPC's iteration (default: the shipped set)")
    costing.add_argument("--out", type=folder_argument, default=None, help="folder for mcu_cost.json and .md")
    costing.add_argument("--quiet", action="store_true", help="no progress bar")
    costing.set_defaults(run=_mcu_cost)
    return top


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    try:
        return int(args.run(args))
    except (ValueError, TypeError, FileNotFoundError) as exc:  # a user error: one line, exit status 2
        print(f"{PROG} {args.command}: error: {str(exc).splitlines()[0]}", file=sys.stderr)
        return 2
    except ModuleNotFoundError as exc:
        extra = {"casadi": "mpc", "stable_baselines3": "rl", "torch": "rl", "rliable": "stats", "onnx": "export"}
        name = (exc.name or "").split(".")[0]
        hint = f': pip install "wmr-gym[{extra[name]}]"' if name in extra else ""
        print(f"{PROG} {args.command}: error: {exc}{hint}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
