"""Train an SB3 agent (PPO or SAC, optionally residual on the SMC) on a WMRTrack env.

    python agents/train.py                                   # PPO on WMRTrackRandom-v0, agents/configs/ppo.yml
    python agents/train.py --residual                        # residual PPO (configs/residual_ppo.yml)
    python agents/train.py --algo sac --timesteps 200000
    python agents/train.py --timesteps 4096 --out /tmp/run   # a tiny run (what the tests do)

Hyperparameters come from a YAML file in rl-zoo3's format (``agents/configs/<algo>.yml``, the env id's section).
The training env is the native vector env through ``wmr_gym.rl.sb3`` (VecMonitor, then VecNormalize, whose
statistics are saved). The evaluation env is the validation set: random references and random starts like the
training env's, from env seeds 20000..20007 (disjoint from the training seeds and from the test seeds of
benchmarks/compare.py, 1000 and up), the same eight episodes at every evaluation. The checkpoint rule is fixed in
advance: the run's result is its final model (model.zip); best/ (the best validation return) is kept for reference
only and nothing ships it. Writes to ``--out`` (default agents/runs/<name>): model.zip,
vecnormalize.pkl, manifest.json (configuration, git commit, package versions, seeds, wall time, observation layout,
checksums), progress.csv, and TensorBoard logs when tensorboard is installed; evaluations.npz and best/ (the best
evaluation) once the run has passed --eval-freq steps, checkpoints/ every ten evaluations.

Each evaluation prints one line (steps, mean return, mean position error, elapsed time, steps/s), so a run whose
output goes to a file can be watched. Ctrl-C stops it cleanly: the model and statistics reached so far are saved
to the run folder, with ``"interrupted": true`` in the manifest, and load_policy reads it like any run. The
default PPO run (5 M steps) took 800 s on this 2-core machine.
"""

from __future__ import annotations

import argparse
import importlib.metadata
import json
import platform
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from wmr_gym.envs.observation import feature_names
from wmr_gym.experiments.rollouts import VALIDATION_ENV_ID, VALIDATION_EPISODES, VALIDATION_SEED
from wmr_gym.rl.policies import residual_options, run_record

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "agents" / "configs"
PACKAGES = ("wmr-gym", "gymnasium", "numpy", "pymunk", "stable-baselines3", "torch", "rl-zoo3")


def load_config(path: Path, env_id: str) -> dict[str, Any]:
    """The env's section of an rl-zoo3 hyperparameter file."""
    with open(path) as f:
        configs = yaml.safe_load(f)
    if env_id not in configs:
        raise ValueError(f"{path} has no section for {env_id!r}; sections: {sorted(configs)}")
    return dict(configs[env_id])


def split_config(config: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """(run settings, algorithm keyword arguments) from an rl-zoo3 section."""
    run_keys = ("n_envs", "n_timesteps", "policy", "normalize", "env_kwargs", "env_wrapper")
    run = {key: config[key] for key in run_keys if key in config}
    algo = {key: value for key, value in config.items() if key not in run_keys}
    if isinstance(algo.get("policy_kwargs"), str):
        import torch  # noqa: F401  (policy_kwargs strings may name torch.nn activations, as in rl-zoo3)

        algo["policy_kwargs"] = eval(algo["policy_kwargs"], {"dict": dict, "torch": __import__("torch")})  # noqa: S307
    return run, algo


def git_commit() -> str | None:
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True, check=True)
        dirty = subprocess.run(["git", "status", "--porcelain"], cwd=ROOT, capture_output=True, text=True).stdout
        return out.stdout.strip() + ("-dirty" if dirty.strip() else "")
    except (OSError, subprocess.CalledProcessError):
        return None


def package_versions() -> dict[str, str | None]:
    versions = {}
    for name in PACKAGES:
        try:
            versions[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            versions[name] = None
    return versions


def base_gains(residual: dict[str, Any] | None) -> dict[str, float] | None:
    """The gains of the SMC a residual agent corrects (recorded, so that a later retuning cannot change a trained
    agent's base); {} for the feedforward, which has none; None for a plain agent."""
    if residual is None:
        return None
    from wmr_gym.controllers import SlidingModeController
    from wmr_gym.rl.residual import base_law

    law = base_law(residual.get("controller", "smc"))
    if not isinstance(law, SlidingModeController):
        return {}  # the feedforward has no gains
    return {name: float(getattr(law, name)) for name in ("c1", "eta1", "eta2", "delta1", "delta2", "min_denominator")}


def make_envs(
    env_id: str, n_envs: int, seed: int, env_kwargs: dict, residual: Any, normalize: Any, gamma: float = 0.99
):
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from wmr_gym.rl.sb3 import make_sb3_vec_env

    train = VecMonitor(make_sb3_vec_env(env_id, n_envs=n_envs, seed=seed, residual=residual, **env_kwargs))
    evaluation = VecMonitor(
        make_sb3_vec_env(VALIDATION_ENV_ID, n_envs=VALIDATION_EPISODES, residual=residual, **env_kwargs)
    )
    if isinstance(normalize, str):  # rl-zoo3 writes options as a string, "{'norm_obs': True, ...}"
        normalize = eval(normalize, {})  # noqa: S307
    if normalize:
        options = {"gamma": gamma, **(normalize if isinstance(normalize, dict) else {})}  # as rl-zoo3 does
        train = VecNormalize(train, **options)
        evaluation = VecNormalize(evaluation, training=False, norm_reward=False)
    return train, evaluation


def build_callbacks(evaluation, out: Path, eval_freq: int, n_envs: int):
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback, EvalCallback

    class ValidationCallback(EvalCallback):
        """EvalCallback on the same validation episodes every time (the eval env is reseeded before each
        evaluation). It also prints a line per evaluation (the mean return, the mean position error over its steps,
        the elapsed time, the training steps per second) and appends it to validation.csv, the learning curve."""

        def _init_callback(self) -> None:
            super()._init_callback()
            self._started, self._errors = time.perf_counter(), []

        def _log_success_callback(self, locals_: dict[str, Any], globals_: dict[str, Any]) -> None:
            super()._log_success_callback(locals_, globals_)
            error = locals_["info"].get("position_error")
            if error is not None:
                self._errors.append(float(error))

        def _on_step(self) -> bool:
            evaluating = self.eval_freq > 0 and self.n_calls % self.eval_freq == 0
            if evaluating:
                self.eval_env.seed(VALIDATION_SEED)
                self._errors = []
            keep_going = super()._on_step()
            if evaluating:
                elapsed = time.perf_counter() - self._started
                error = 1000 * float(np.mean(self._errors)) if self._errors else float("nan")
                with open(out / "validation.csv", "a") as f:
                    if f.tell() == 0:
                        f.write("timesteps,mean_return,mean_position_error_m,elapsed_s\n")
                    f.write(f"{self.num_timesteps},{self.last_mean_reward!r},{error / 1000!r},{elapsed:.1f}\n")
                print(
                    f"{self.num_timesteps:>10d} steps | eval return {self.last_mean_reward:8.1f} | mean position "
                    f"error {error:7.1f} mm | {elapsed:6.0f} s | {self.num_timesteps / elapsed:6.0f} steps/s",
                    flush=True,
                )
            return keep_going

    per_env = max(eval_freq // n_envs, 1)  # EvalCallback counts vector steps
    return CallbackList(
        [
            ValidationCallback(
                evaluation,
                n_eval_episodes=VALIDATION_EPISODES,
                eval_freq=per_env,
                best_model_save_path=str(out / "best"),
                log_path=str(out),
                deterministic=True,
                verbose=0,
            ),
            CheckpointCallback(
                save_freq=max(10 * per_env, 1), save_path=str(out / "checkpoints"), save_vecnormalize=True, verbose=0
            ),
        ]
    )


def train(args: argparse.Namespace) -> dict[str, Any]:
    import torch
    from stable_baselines3 import PPO, SAC

    torch.set_num_threads(args.threads)
    algo_name = args.algo
    config_path = args.config or CONFIGS / (f"residual_{algo_name}.yml" if args.residual else f"{algo_name}.yml")
    if not Path(config_path).exists():
        available = ", ".join(sorted(p.name for p in CONFIGS.glob("*.yml")))
        raise SystemExit(
            f"no configuration {config_path} for {'residual ' if args.residual else ''}{algo_name.upper()}: "
            f"pass --config FILE (an rl-zoo3 YAML with a section for {args.env}); shipped: {available}"
        )
    section = load_config(config_path, args.env)
    for override in args.hyperparameter:  # KEY=VALUE, the value read as YAML (1e-4, [64, 64], true, ...)
        key, sep, value = override.partition("=")
        if not sep or not key:
            raise SystemExit(f"--hyperparameter must be KEY=VALUE, got {override!r}")
        section[key] = yaml.safe_load(value)
    run, algo_kwargs = split_config(section)
    n_envs = args.n_envs or int(run.get("n_envs", 16))
    timesteps = int(args.timesteps or run.get("n_timesteps", 1e6))
    residual = residual_options(run)
    if args.residual and residual is None:
        residual = {"scale": 0.3}
    if not args.residual and residual is not None:
        raise ValueError(f"{config_path} configures a residual agent: pass --residual")
    env_kwargs = dict(run.get("env_kwargs") or {})
    name = args.name or f"{'residual_' if residual else ''}{algo_name}_{args.env}_seed{args.seed}"
    out = args.out or ROOT / "agents" / "runs" / name
    out.mkdir(parents=True, exist_ok=True)
    (out / "validation.csv").unlink(missing_ok=True)  # a rerun into the same folder starts its curve afresh

    train_env, eval_env = make_envs(
        args.env, n_envs, args.seed, env_kwargs, residual, run.get("normalize", False), algo_kwargs.get("gamma", 0.99)
    )
    try:
        import tensorboard  # noqa: F401

        tensorboard_log = str(out / "tensorboard")
    except ImportError:
        tensorboard_log = None
    algo_cls = {"ppo": PPO, "sac": SAC}[algo_name]
    model = algo_cls(
        run.get("policy", "MlpPolicy"),
        train_env,
        seed=args.seed,
        verbose=0,
        device="cpu",
        tensorboard_log=tensorboard_log,
        **algo_kwargs,
    )
    from stable_baselines3.common.logger import configure

    model.set_logger(configure(str(out), ["csv"] + (["tensorboard"] if tensorboard_log else [])))  # progress.csv
    callbacks = build_callbacks(eval_env, out, args.eval_freq, n_envs)
    commit = git_commit()  # the code the run starts from
    started = time.perf_counter()
    interrupted = False
    try:
        model.learn(total_timesteps=timesteps, callback=callbacks, progress_bar=args.progress_bar)
    except KeyboardInterrupt:  # Ctrl-C: keep what was learnt, as a run folder load_policy reads
        interrupted = True
        print(f"\ninterrupted at {model.num_timesteps} steps: saving the model and statistics", flush=True)
    wall_s = time.perf_counter() - started
    model.save(out / "model.zip")
    train_env.save(str(out / "vecnormalize.pkl")) if hasattr(train_env, "save") else None

    manifest = {
        "name": name,
        "algo": algo_name,
        "residual": residual,
        "residual_base_gains": base_gains(residual),
        "env_id": args.env,
        "env_kwargs": env_kwargs,
        "observation": ["x_e", "y_e", "theta_e", "v_r", "w_r", *env_kwargs.get("extra_observations", [])],
        "n_envs": n_envs,
        "timesteps": int(model.num_timesteps),
        "wall_time_s": wall_s,
        "seed": args.seed,
        "validation": {"env_id": VALIDATION_ENV_ID, "start": "random",
                       "seeds": [VALIDATION_SEED + i for i in range(VALIDATION_EPISODES)]},  # fmt: skip
        "checkpoint": "final",
        "config_file": str(Path(config_path).resolve().relative_to(ROOT))
        if ROOT in Path(config_path).resolve().parents
        else str(config_path),
        "hyperparameters": {**run, **{k: repr(v) if k == "policy_kwargs" else v for k, v in algo_kwargs.items()}},
        "git_commit": commit,
        "packages": package_versions(),
        "python": platform.python_version(),
        "command": " ".join([Path(sys.executable).name, *sys.argv]),
        "date": time.strftime("%Y-%m-%d %H:%M:%S"),
        "interrupted": interrupted,
    }
    evaluations = out / "evaluations.npz"
    if evaluations.exists():
        data = np.load(evaluations)
        manifest["final_eval_mean_reward"] = float(data["results"][-1].mean())
        manifest["best_eval_mean_reward"] = float(data["results"].mean(axis=1).max())
    # what load_policy checks: the observation layout and the checksums of model.zip and vecnormalize.pkl
    manifest.update(run_record(out, feature_names(tuple(env_kwargs.get("extra_observations", ())))))
    (out / "manifest.json").write_text(json.dumps(manifest, indent=2, default=str))
    print(f"trained {name}: {model.num_timesteps} steps in {wall_s:.0f} s -> {out}")
    return manifest


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--algo", choices=("ppo", "sac"), default="ppo")
    parser.add_argument("--env", default="WMRTrackRandom-v0", help="training env id (default WMRTrackRandom-v0)")
    parser.add_argument("--residual", action="store_true", help="residual RL on the SMC")
    parser.add_argument("--config", type=Path, default=None, help="rl-zoo3 YAML (default agents/configs/...)")
    parser.add_argument("--timesteps", type=int, default=None, help="override n_timesteps")
    parser.add_argument("--n-envs", type=int, default=None, help="override n_envs")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--eval-freq", type=int, default=100_000,
        help="timesteps between evaluations (a shorter run writes no evaluations.npz, best/)",
    )  # fmt: skip
    parser.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")
    parser.add_argument("--hyperparameter", action="append", default=[], metavar="KEY=VALUE",
                        help="override an entry of the config's section, e.g. learning_rate=1e-4 (repeatable)")
    parser.add_argument("--name", default=None)
    parser.add_argument("--out", type=Path, default=None)
    parser.add_argument("--no-progress-bar", dest="progress_bar", action="store_false")
    return parser.parse_args(argv)


if __name__ == "__main__":
    train(parse_args())
