"""Training throughput: PPO's environment steps per second for each shipped config and for faster setups, in one
run on one machine.

    python benchmarks/bench_training.py                  # every setup, 65,536 steps each; writes results/
    python benchmarks/bench_training.py --small          # a few thousand steps per setup (what CI runs)

Each setup is a config of agents/configs/ with hyperparameter overrides (n_envs, n_steps, batch_size, n_epochs),
built exactly as ``wmr_gym.rl.training.train`` builds it (the native vector env through the SB3 adapter,
VecMonitor, VecNormalize), and timed over ``model.learn(steps)`` with no callbacks, after one warm-up rollout and
update (so that torch's first-call costs are not counted). torch runs on ``--threads`` threads (1, as the sweeps
do), recorded with the machine. Writes results/bench_training.json and results/bench_training.md (the table of
docs/results.md).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

from wmr_gym.experiments.cli import folder_argument, fresh_out, whole_number

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "agents" / "configs"
SHIPPED = ("ppo", "residual_ppo", "ppo_feedforward", "ppo_feedforward_speed", "residual_ppo_tuned_frames")
# the faster setups, on the headline configs: large vectorised rollouts, large minibatches, fewer epochs
FAST = {
    "n64_s64_b1024_e10": {"n_envs": 64, "n_steps": 64, "batch_size": 1024, "n_epochs": 10},
    "n128_s64_b1024_e10": {"n_envs": 128, "n_steps": 64, "batch_size": 1024, "n_epochs": 10},
    "n64_s64_b2048_e10": {"n_envs": 64, "n_steps": 64, "batch_size": 2048, "n_epochs": 10, "learning_rate": 6e-4},
    "n128_s64_b2048_e10": {"n_envs": 128, "n_steps": 64, "batch_size": 2048, "n_epochs": 10, "learning_rate": 6e-4},
    "n256_s64_b4096_e4": {"n_envs": 256, "n_steps": 64, "batch_size": 4096, "n_epochs": 4},
    "n256_s64_b8192_e2": {"n_envs": 256, "n_steps": 64, "batch_size": 8192, "n_epochs": 2},
    # past 3.5 x (docs/results.md): 256 robots x 32 steps, the first episodes staggered
    "n256_s32_b2048_e10_stagger": {"n_envs": 256, "n_steps": 32, "batch_size": 2048, "n_epochs": 10,
                                   "learning_rate": 6e-4, "stagger_episodes": True},
    "n256_s32_b1024_e5_stagger": {"n_envs": 256, "n_steps": 32, "batch_size": 1024, "n_epochs": 5,
                                  "learning_rate": 6e-4, "stagger_episodes": True},
    # the shipped minibatch and rollout size, 3 epochs at twice the learning rate (agents/configs/*_e3.yml)
    "n128_s32_b512_e3": {"n_envs": 128, "n_steps": 32, "batch_size": 512, "n_epochs": 3, "learning_rate": 6e-4},
    # Adam fused into one kernel (fused_optimizer: the same update): alone, and with half the epochs
    "fused": {"fused_optimizer": True},
    "n128_s32_b512_e5_fused": {"n_envs": 128, "n_steps": 32, "batch_size": 512, "n_epochs": 5, "fused_optimizer": True},
    # what keeps the residual agent learning (docs/results.md): all 10 epochs, or longer rollouts
    "n128_s32_b512_e10_fused": {"n_envs": 128, "n_steps": 32, "batch_size": 512, "fused_optimizer": True},
    "n32_s128_b512_e5_fused": {"n_envs": 32, "n_steps": 128, "batch_size": 512, "n_epochs": 5, "fused_optimizer": True},
}
HEADLINE = ("ppo_feedforward_speed", "residual_ppo_tuned_frames")
FIELDS = ("setup", "config", "n_envs", "n_steps", "batch_size", "n_epochs", "gradient_steps_per_rollout",
          "rollout_steps", "timesteps", "seconds", "steps_per_s", "torch_threads")  # fmt: skip


def measure(config_name: str, overrides: dict, steps: int, threads: int) -> dict:
    """Steps per second of ``model.learn(steps)`` for one setup."""
    import torch

    from wmr_gym.rl.training import TrainConfig, build_model, resolve

    config = TrainConfig(config_file=CONFIGS / f"{config_name}.yml", hyperparameters=dict(overrides),
                         threads=threads, eval_freq=0, verbose=False)  # fmt: skip
    plan = resolve(config)
    model, train_env, eval_env = build_model(config, plan)
    kw = plan["algo_kwargs"]
    n_envs = plan["n_envs"]
    n_steps, batch, epochs = kw.get("n_steps", 2048), kw.get("batch_size", 64), kw.get("n_epochs", 10)  # SB3's defaults
    rollout = n_envs * n_steps
    model.learn(rollout)  # warm-up: one rollout and one update
    steps = max(steps, rollout)
    started = time.perf_counter()
    model.learn(steps, reset_num_timesteps=False)
    seconds = time.perf_counter() - started
    train_env.close()
    eval_env.close()
    return {"config": config_name, "n_envs": n_envs, "n_steps": n_steps, "batch_size": batch, "n_epochs": epochs,
            "gradient_steps_per_rollout": epochs * -(-rollout // batch), "rollout_steps": rollout,
            "timesteps": int(model.num_timesteps) - rollout, "seconds": seconds,
            "steps_per_s": (int(model.num_timesteps) - rollout) / seconds,
            "torch_threads": torch.get_num_threads()}  # fmt: skip


OPTIMIZERS = {"default": {}, "foreach": {"foreach": True}, "fused": {"fused": True}}  # torch's Adam, three kernels
# the critic's hidden layers, the actor kept at the shipped 64-64 (what the C export carries): how much of a
# gradient step the critic's arithmetic is
CRITICS = {"64-64": [64, 64], "32-32": [32, 32], "16-16": [16, 16]}


def gradient_step_ms(config_name: str, threads: int, repeats: int = 7,
                     variants: dict[str, tuple[dict, list[int] | None]] | None = None) -> dict[str, float]:  # fmt: skip
    """Milliseconds per PPO gradient step of ``model.train()`` (SB3's whole update: minibatches, loss, backward,
    clip, Adam) for a config, on one filled rollout, for each variant (name -> (Adam's keyword arguments, the
    critic's hidden layers or None for the config's); by default each of Adam's kernels, ``OPTIMIZERS``; SB3's eps
    kept): the best of ``repeats`` updates, the variants alternating."""
    import torch

    from wmr_gym.rl.training import TrainConfig, build_model, resolve

    if variants is None:
        variants = {name: (optimizer, None) for name, optimizer in OPTIMIZERS.items()}
    models, envs = {}, []
    for name, (optimizer, critic) in variants.items():
        config = TrainConfig(config_file=CONFIGS / f"{config_name}.yml", threads=threads, eval_freq=0, verbose=False)
        plan = resolve(config)
        kw = plan["algo_kwargs"]
        policy_kwargs = dict(kw.get("policy_kwargs") or {})
        if critic is not None:
            policy_kwargs["net_arch"] = {**policy_kwargs["net_arch"], "vf": list(critic)}
        kw["policy_kwargs"] = {**policy_kwargs, "optimizer_kwargs": {"eps": 1e-5, **optimizer}}
        model, train_env, eval_env = build_model(config, plan)
        rollout = plan["n_envs"] * kw["n_steps"]
        model.learn(rollout)  # one rollout collected and one update (the warm-up)
        models[name] = (model, kw["n_epochs"] * -(-rollout // kw["batch_size"]))
        envs += [train_env, eval_env]
    torch.set_num_threads(threads)
    best = dict.fromkeys(models, float("inf"))
    for _ in range(repeats):  # the same rollout each time: the update's cost, not its data
        for name, (model, steps_per_update) in models.items():
            started = time.perf_counter()
            model.train()
            best[name] = min(best[name], 1000 * (time.perf_counter() - started) / steps_per_update)
    for env in envs:
        env.close()
    return best


def sac_gradient_step_ms(threads: int, steps: int = 200) -> dict[str, float]:
    """Milliseconds per SAC gradient step (agents/configs/sac.yml: 128-128, gSDE, minibatch 256) with SB3's Adam
    and with the fused one, after 2,000 steps in the buffer; best of two rounds, alternating."""
    from wmr_gym.rl.training import TrainConfig, build_model, resolve

    models, envs = {}, []
    for name, fused in (("default", False), ("fused", True)):
        config = TrainConfig(config_file=CONFIGS / "sac.yml", algo="sac", threads=threads, eval_freq=0, verbose=False,
                             hyperparameters={"learning_starts": 1000, "fused_optimizer": fused})  # fmt: skip
        model, train_env, eval_env = build_model(config, resolve(config))
        model.learn(2000)
        models[name] = model
        envs += [train_env, eval_env]
    best = dict.fromkeys(models, float("inf"))
    for _ in range(2):
        for name, model in models.items():
            started = time.perf_counter()
            model.train(gradient_steps=steps, batch_size=model.batch_size)
            best[name] = min(best[name], 1000 * (time.perf_counter() - started) / steps)
    for env in envs:
        env.close()
    return best


def setups(small: bool) -> list[tuple[str, str, dict]]:
    """(setup name, config, overrides): each shipped config as it is, then the faster setups of the headline ones."""
    shipped = [("shipped", name, {}) for name in (HEADLINE if small else SHIPPED)]
    fast = [(label, name, overrides) for name in HEADLINE for label, overrides in FAST.items()]
    return shipped + (fast[:1] if small else fast)


def table(rows: list[dict]) -> str:
    lines = ["| config | setup | n_envs | n_steps | batch | epochs | gradient steps per rollout | steps/s | x shipped "
             "|",
             "|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
    shipped = {r["config"]: r["steps_per_s"] for r in rows if r["setup"] == "shipped"}
    for r in rows:
        ratio = r["steps_per_s"] / shipped[r["config"]] if r["config"] in shipped else float("nan")
        lines.append(f"| {r['config']} | {r['setup']} | {r['n_envs']} | {r['n_steps']} | {r['batch_size']} | "
                     f"{r['n_epochs']} | {r['gradient_steps_per_rollout']} | {r['steps_per_s']:,.0f} | "
                     f"{ratio:.2f} |")  # fmt: skip
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--small", action="store_true", help="a few thousand steps per setup, fewer setups (CI)")
    parser.add_argument("--steps", type=whole_number(1, 10_000_000), default=None,
                        help="timed steps per setup (default 65536; small 4096)")
    parser.add_argument("--threads", type=whole_number(1, 256), default=1, help="torch threads (default 1)")
    parser.add_argument("--out", type=folder_argument, default=None,
                        help="folder for bench_training.json and .md (default: a new out/bench_training-<time>)")
    parser.add_argument("--gradient-step", action="store_true",
                        help="instead, the cost of one PPO gradient step with each Adam kernel and critic size "
                        "(gradient_step.json)")
    args = parser.parse_args(argv)
    if args.out is None:  # a new folder: never over a tracked result
        args.out = fresh_out("bench_training", ROOT)
    steps = args.steps if args.steps is not None else (4096 if args.small else 65536)
    import wmr_gym  # noqa: F401

    if args.gradient_step:
        config_name = "ppo_feedforward_speed"  # no target_kl: every update takes all its gradient steps
        costs = gradient_step_ms(config_name, args.threads)
        for name, ms in costs.items():
            print(f"{config_name}: one PPO gradient step (minibatch of 512), Adam {name:8s} {ms:.2f} ms", flush=True)
        critics = gradient_step_ms(config_name, args.threads,
                                   variants={name: (OPTIMIZERS["fused"], vf) for name, vf in CRITICS.items()})
        for name, ms in critics.items():
            print(f"{config_name}: one PPO gradient step, fused Adam, actor 64-64, critic {name:5s} {ms:.2f} ms",
                  flush=True)  # fmt: skip
        sac = sac_gradient_step_ms(args.threads)
        for name, ms in sac.items():
            print(f"sac: one gradient step (minibatch of 256), Adam {name:8s} {ms:.2f} ms", flush=True)
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "gradient_step.json").write_text(json.dumps(
            {"config": config_name, "torch_threads": args.threads, "ms_per_gradient_step": costs,
             "ms_per_gradient_step_by_critic": critics, "sac_ms_per_gradient_step": sac,
             "command": " ".join(["python benchmarks/bench_training.py", *(sys.argv[1:] if argv is None else argv)])},
            indent=2))  # fmt: skip
        print(f"wrote {args.out / 'gradient_step.json'}")
        return 0

    rows = []
    for label, config_name, overrides in setups(args.small):
        row = {"setup": label, **measure(config_name, overrides, steps, args.threads)}
        rows.append(row)
        print(f"{config_name:28s} {label:20s} {row['steps_per_s']:9,.0f} steps/s  (n_envs {row['n_envs']}, "
              f"batch {row['batch_size']}, epochs {row['n_epochs']})", flush=True)  # fmt: skip
    result = {"machine": {"platform": platform.platform(), "processor": platform.processor(),
                          "cpus": os.cpu_count(), "python": platform.python_version()},
              "command": " ".join(["python benchmarks/bench_training.py", *(sys.argv[1:] if argv is None else argv)]),
              "rows": rows}  # fmt: skip
    args.out.mkdir(parents=True, exist_ok=True)
    name = "bench_training_small" if args.small else "bench_training"
    (args.out / f"{name}.json").write_text(json.dumps(result, indent=2))
    (args.out / f"{name}.md").write_text(table(rows))
    print(table(rows))
    print(f"wrote {args.out / name}.json and .md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
