"""Approximate MPC: a network distilled from an expert controller by DAgger (Ross, Gordon & Bagnell, 2011).

    from wmr_gym.rl.distill import DistillConfig, distill
    manifest = distill(DistillConfig(config_file=Path("agents/configs/distill_mpc.yml"), out=Path("/tmp/student")))

The student is the network of an SB3 PPO run as ``agents/train.py`` would build it from the same rl-zoo3 config (its
env, residual base, frames, extra observations and ``net_arch``), so its run folder is an ordinary one:
``load_policy``, ``evaluate``, ``compare.py`` and the C export read it, and ``train.py --init-from`` fine-tunes it
with PPO. The loop, over ``rounds``:

1. Roll out ``states_per_round`` env steps on the training env (the config's ``WMRTrackRandom-v0``: random
   references, randomised robots, random and near starts) with ``n_envs`` robots. Round 0 is driven by the expert
   (behaviour cloning's data); every later round by the current student (DAgger's: the states the student visits).
2. Label every visited state with the expert's action. The MPC keeps a plan between calls: after each step it is
   told the action actually applied (``MPCController.applied``), so its rate term and wheel estimate follow the
   robot the student drives, not the plan it would have driven.
3. The label is turned into the student's own output: the residual on the base law (``(expert - base) / scale``)
   in the agent's travel and speed frames, clipped to the action space.
4. Fit the student's deterministic action (the actor's mean) to every label so far by mean-squared error (Adam),
   warm-started from the last round, on observations normalised by the data's own mean and variance (saved as the
   run's normaliser, as VecNormalize would).

Each round appends a line to ``distill.csv``: labels, training and held-out loss, the validation split's mean
position error, wall time. Labelling is the cost (about 1.4 ms a state for the MPC): a seed runs in one process on
one torch thread; seeds run side by side (``agents/distill.py --seeds``).
"""

from __future__ import annotations

import platform
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from wmr_gym.envs.observation import feature_names
from wmr_gym.envs.splits import (
    DISTILL_SEED_BASE,
    VALIDATION_ENV_ID,
    VALIDATION_EPISODES,
    VALIDATION_SEED,
    check_training_seeds,
)
from wmr_gym.model.checks import boolean, check_run_name, real, whole
from wmr_gym.registration import NUM_ENVS_LIMIT, check_env_id
from wmr_gym.rl.manifest import BASE_FEATURES, RunManifest, repository_relative, run_command, run_record
from wmr_gym.rl.residual import ResidualSpec
from wmr_gym.rl.run_files import ObservationNormalizer, write_safe_files

MAX_STATES_PER_ROUND = 10_000_000  # every label is kept in memory, with its observation: about 2 GB at this count
CONSTANT_VARIANCE = 1e-10  # an input whose variance is below this is constant: centred, not scaled
EXPERTS = ("mpc", "smc", "smc_tuned", "kanayama", "kanayama_tuned")


@dataclass(frozen=True)
class DistillConfig:
    """One distillation run.

    Attributes:
        config_file: the student's rl-zoo3 YAML (its ``env_id`` section): env kwargs, residual wrapper, network.
        expert: the controller imitated, a name of ``EXPERTS`` ("mpc"; a classical law for cheap tests).
        env_id: the env whose episodes are rolled out (the training distribution).
        seed: the run's seed (env seeds seed, seed + 1, ...; torch's initialisation and minibatches).
        rounds: DAgger rounds (1: behaviour cloning only).
        states_per_round: labelled states per round, over all robots.
        n_envs: robots rolled out side by side.
        epochs: passes over the aggregated data per round; batch_size: its minibatch; learning_rate: Adam's.
        learning_rate_decay: Adam's rate falls linearly to 0 over each round's fit (False: constant).
        holdout_fraction: the share of each round's states kept out of the fit to measure the held-out loss.
        threads: torch's intra-op threads.
        name: the run's name (None: ``<config stem>_seed<k>``); out: its folder (None: ``agents/runs/<name>``).
        validate: evaluate the student on the validation split after each round.
        verbose: print one line per round.
    """

    config_file: Path
    expert: str = "mpc"
    env_id: str = "WMRTrackRandom-v0"
    seed: int = 0
    rounds: int = 3
    states_per_round: int = 50_000
    n_envs: int = 16
    epochs: int = 30
    batch_size: int = 512
    learning_rate: float = 1e-3
    learning_rate_decay: bool = False
    holdout_fraction: float = 0.05
    threads: int = 1
    name: str | None = None
    out: Path | None = None
    validate: bool = True
    verbose: bool = True

    def __post_init__(self) -> None:
        if not isinstance(self.config_file, (str, Path)) or not Path(self.config_file).is_file():
            raise ValueError(f"config_file must be the path of an rl-zoo3 YAML file, got {self.config_file!r}")
        if self.expert not in EXPERTS:
            raise ValueError(f"expert must be one of {list(EXPERTS)}, got {self.expert!r}")
        for name, low, high in (("seed", 0, 2**31 - 1), ("rounds", 1, 1000),
                                ("states_per_round", 1, MAX_STATES_PER_ROUND), ("n_envs", 1, NUM_ENVS_LIMIT),
                                ("epochs", 1, 100_000), ("batch_size", 1, MAX_STATES_PER_ROUND),
                                ("threads", 1, 256)):  # fmt: skip
            object.__setattr__(self, name, whole(name, getattr(self, name), low, high))  # 2.0 becomes 2
        for name in ("learning_rate_decay", "validate", "verbose"):
            boolean(name, getattr(self, name))
        if self.out is not None:
            if not isinstance(self.out, (str, Path)) or not str(self.out).strip():
                raise ValueError(f"out must be None or the path of a new or empty folder, got {self.out!r}")
            out = Path(self.out)
            if out.exists() and (not out.is_dir() or any(out.iterdir())):
                raise ValueError(f"out must be a new or empty folder, got {str(out)!r}, which "
                                 f"{'is a file' if not out.is_dir() else 'holds files'}")  # fmt: skip
            object.__setattr__(self, "out", out)
        check_env_id(self.env_id)
        check_run_name(self.name)
        real("learning_rate", self.learning_rate, 0.0, 1.0, low_open=True)
        real("holdout_fraction", self.holdout_fraction, 0.0, 0.5)


def residual_target(expert_action: np.ndarray, base_action: np.ndarray, obs: np.ndarray,
                    residual: ResidualSpec) -> np.ndarray:  # fmt: skip
    """The student's output (N, 2) that reproduces the expert's env action (N, 2): the inverse of ResidualControl's
    composition ``clip(base + scale * fade * env_action(a))``, clipped to [-1, 1]. With a fade (``fade_m``) the
    correction is divided by the fade's factor where it is above 0 (0 where the fade removes it: there the base law
    acts alone, whatever the network says; ``target_weights`` gives those states no weight)."""
    from wmr_gym.rl.residual import env_action

    scale = np.asarray(residual.scale, dtype=np.float64)
    in_env_frame = (np.asarray(expert_action, np.float64) - np.asarray(base_action, np.float64)) / scale
    travel, speed = residual.frames
    # the frames act on each component by a factor (a sign, the speed factor k): the inverse divides by it
    factors = np.asarray(env_action(np.ones_like(in_env_frame), obs, travel, speed), dtype=np.float64)
    gain = target_weights(obs, residual, squared=False)
    if gain is not None:
        factors = factors * np.where(gain > 0.0, gain, np.inf)[:, None]  # a removed correction's target: 0
    return np.clip(in_env_frame / factors, -1.0, 1.0)


def target_weights(obs: np.ndarray, residual: ResidualSpec, squared: bool = True) -> np.ndarray | None:
    """Each state's weight in the fit (N,): None without a fade (every state alike). With a fade, the square of
    its factor on the correction, so that the fit minimises the error of the applied action
    ``base + fade * scale * a``, not of the network's output (``squared=False``: the factor itself)."""
    from wmr_gym.rl.residual import fade_gain

    if residual.fade_m is None:
        return None
    gain = np.asarray(fade_gain(obs, residual.fade_m, residual.fade_start_m), dtype=np.float64)
    return gain**2 if squared else gain


class Student:
    """The student's policy in the residual composition: the raw network's deterministic output, its view of the
    env's observation, and the env action that results. ``policy`` is SB3's ActorCriticPolicy."""

    def __init__(self, policy: Any, residual: ResidualSpec | Mapping[str, Any], features: tuple[str, ...],
                 base: Any) -> None:  # fmt: skip
        from wmr_gym.rl.residual import ahead_index

        spec = residual if isinstance(residual, ResidualSpec) else ResidualSpec.from_mapping(residual)
        self.policy, self.residual, self.features, self.base = policy, spec, features, base
        self.base_ahead = ahead_index(features, spec.base_ahead)  # where the base reads ahead
        # VecNormalize's arithmetic (as SB3Policy applies it), on the statistics of the labelled data
        self.normalizer = ObservationNormalizer(np.zeros(len(features)), np.ones(len(features)), 1e-8, 10.0, True)

    def view(self, obs: np.ndarray) -> np.ndarray:
        from wmr_gym.rl.residual import agent_observation

        obs = np.asarray(obs, dtype=np.float32)  # as SB3Policy sees it
        return np.asarray(agent_observation(obs, self.features, *self.residual.frames), dtype=np.float64)

    def normalise(self, view: np.ndarray) -> np.ndarray:
        return self.normalizer.normalize_obs(view)

    def base_action(self, obs: np.ndarray) -> np.ndarray:
        """The base law's action on the env's observation(s), reading the velocities ahead with ``base_ahead``."""
        from wmr_gym.rl.residual import base_observation

        return self.base.predict(base_observation(obs, self.base_ahead))[0]

    def output(self, normalised: Any) -> Any:
        """The actor's mean for normalised views (a torch tensor (N, d) -> (N, 2))."""
        features = self.policy.extract_features(normalised, self.policy.pi_features_extractor)
        return self.policy.action_net(self.policy.mlp_extractor.forward_actor(features))

    def env_actions(self, obs: np.ndarray) -> np.ndarray:
        import torch

        from wmr_gym.rl.residual import compose, env_action

        with torch.no_grad():
            raw = self.output(torch.as_tensor(self.normalise(self.view(obs)), dtype=torch.float32)).numpy()
        residual = self.residual
        action = env_action(np.clip(raw, -1.0, 1.0), obs, *residual.frames)
        return compose(self.base_action(obs), action, residual.scale, obs, residual.fade_m, residual.fade_start_m)


def distill_round_seed(seed: int, round_index: int, rounds: int, n_envs: int) -> int:
    """The env seed of round ``round_index``'s first robot: a fresh block of ``n_envs`` seeds for every (seed,
    round), all from ``DISTILL_SEED_BASE`` on, so that no rollout meets the test or validation seeds (runs before
    this rule used ``1000 seed + 100 round``, which put seed 1's round 0 on the test seeds: docs/deployment.md)."""
    first = DISTILL_SEED_BASE + (seed * rounds + round_index) * n_envs
    check_training_seeds("the distillation's rollout", first, n_envs)
    return first


def _expert(name: str, env: Any) -> Any:
    from wmr_gym.rl.policies import load_policy

    if name == "mpc":
        from wmr_gym.controllers.mpc import MPCController

        return MPCController.for_env(env)
    return load_policy(name).bind(env)


def rollout(env: Any, expert: Any, student: Student, states: int, seed: int,
            student_drives: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict[str, float]]:  # fmt: skip
    """(views (M, d), targets (M, 2), weights (M,), statistics) of ``states`` steps (rounded up to whole vector
    steps) of ``env`` driven by the student or the expert, every state labelled by the expert; the weights are
    ``target_weights`` (all 1 without a fade)."""
    obs, _ = env.reset(seed=seed)
    if hasattr(expert, "reset"):
        expert.reset()
    views, targets, weights, lost, steps = [], [], [], 0, -(-states // env.num_envs)
    for _ in range(steps):
        expert_action, _ = expert.predict(obs)
        base_action = student.base_action(obs)
        targets.append(residual_target(expert_action, base_action, obs, student.residual))
        weight = target_weights(obs, student.residual)
        weights.append(np.ones(len(obs)) if weight is None else weight)
        views.append(student.view(obs))
        action = student.env_actions(obs) if student_drives else expert_action
        if student_drives and hasattr(expert, "applied"):
            expert.applied(action)
        obs, _, terminated, _, _ = env.step(action)
        lost += int(np.sum(terminated))
    return np.concatenate(views), np.concatenate(targets), np.concatenate(weights), {"lost": float(lost)}


def fit(student: Student, views: np.ndarray, targets: np.ndarray, epochs: int, batch_size: int,
        learning_rate: float, generator: np.random.Generator, decay: bool = False,
        weights: np.ndarray | None = None) -> float:  # fmt: skip
    """Fit the student's output to ``targets`` by MSE on the normalised ``views``; returns the last epoch's loss.
    ``decay``: the rate falls linearly from ``learning_rate`` to 0 over the fit's minibatches (Adam's noise floor
    at a constant rate is then annealed away). ``weights`` (N,), if given: each state's squared error is weighted,
    divided by the mean weight of all states (a minibatch's loss is then an unbiased estimate of the weighted mean)."""
    import torch

    x = torch.as_tensor(student.normalise(views), dtype=torch.float32)
    y = torch.as_tensor(targets, dtype=torch.float32)
    w = None if weights is None else torch.as_tensor(weights / max(float(np.mean(weights)), 1e-12), dtype=torch.float32)
    parameters = [*student.policy.mlp_extractor.policy_net.parameters(), *student.policy.action_net.parameters()]
    optimiser = torch.optim.Adam(parameters, lr=learning_rate)
    steps = epochs * -(-len(x) // batch_size)
    schedule = torch.optim.lr_scheduler.LambdaLR(optimiser, lambda k: 1.0 - k / steps) if decay else None
    loss_value = float("nan")
    for _ in range(epochs):
        order = torch.as_tensor(generator.permutation(len(x)))
        total = 0.0
        for start in range(0, len(x), batch_size):
            batch = order[start : start + batch_size]
            squared = (student.output(x[batch]) - y[batch]) ** 2
            loss = torch.mean(squared) if w is None else torch.mean(w[batch, None] * squared)
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
            if schedule is not None:
                schedule.step()
            total += float(loss.detach()) * len(batch)
        loss_value = total / len(x)
    return loss_value


def held_out_loss(student: Student, views: np.ndarray, targets: np.ndarray, weights: np.ndarray | None = None) -> float:
    """The mean squared error on held-out states, weighted as ``fit`` weights them."""
    import torch

    if len(views) == 0:
        return float("nan")
    with torch.no_grad():
        out = student.output(torch.as_tensor(student.normalise(views), dtype=torch.float32)).numpy()
    squared = (out - targets) ** 2
    if weights is None:
        return float(np.mean(squared))
    return float(np.mean(weights[:, None] * squared) / max(float(np.mean(weights)), 1e-12))


def student_plan(config: DistillConfig) -> tuple[Any, dict[str, Any]]:
    """(the student's TrainConfig, its resolved plan): what ``distill`` checks before it starts, without starting
    (agents/distill.py calls it on every seed first). ValueError where the config is not a student's: no
    residual wrapper, or an entry ``wmr_gym.rl.training.resolve`` refuses."""
    from wmr_gym.rl.training import TrainConfig, resolve

    train_config = TrainConfig(config_file=Path(config.config_file), env_id=config.env_id, seed=config.seed,
                               n_envs=config.n_envs, timesteps=1, threads=config.threads, eval_freq=0,
                               name=config.name or f"{Path(config.config_file).stem}_seed{config.seed}",
                               out=config.out, verbose=False)  # fmt: skip
    plan = resolve(train_config)
    if plan["residual"] is None:
        raise ValueError(f"{config.config_file} configures no residual wrapper: the student is a residual on "
                         "a base law (the feedforward, usually), so that its output is the expert's correction")
    return train_config, plan


def distill(config: DistillConfig, on_round: Callable[[], None] | None = None) -> RunManifest:
    """Distil ``config.expert`` into the student of ``config.config_file`` and write its run folder;
    ``on_round`` is called after each DAgger round (a progress bar's update)."""
    import gymnasium as gym
    import torch
    from gymnasium.vector import AutoresetMode

    from wmr_gym.rl.residual import base_controller
    from wmr_gym.rl.training import base_gains, build_model, git_commit, package_versions

    train_config, plan = student_plan(config)
    residual, out, run = plan["residual"], plan["out"], plan["run"]
    torch.manual_seed(config.seed)
    model, train_env, _ = build_model(train_config, plan)
    env_kwargs = dict(run.get("env_kwargs") or {})
    extras = tuple(env_kwargs.get("extra_observations", ()))
    features = tuple(feature_names(extras))
    env = gym.make_vec(config.env_id, num_envs=config.n_envs, autoreset_mode=AutoresetMode.SAME_STEP, **env_kwargs)
    spec = ResidualSpec.from_mapping(residual)
    base = base_controller(spec.controller, env)
    student = Student(model.policy, spec, features, base)
    expert = _expert(config.expert, env)
    generator = np.random.default_rng(config.seed)
    out.mkdir(parents=True, exist_ok=True)
    log = out / "distill.csv"
    log.unlink(missing_ok=True)
    views: list[np.ndarray] = []
    targets: list[np.ndarray] = []
    weights: list[np.ndarray] = []
    held_views: list[np.ndarray] = []
    held_targets: list[np.ndarray] = []
    held_weights: list[np.ndarray] = []
    faded = spec.fade_m is not None  # then the fit weights each state by its fade (target_weights)
    started = time.perf_counter()
    commit = git_commit(Path(config.config_file).resolve().parent)
    validation = None
    for round_index in range(config.rounds):
        round_seed = distill_round_seed(config.seed, round_index, config.rounds, config.n_envs)
        v, t, w, stats = rollout(env, expert, student, config.states_per_round, round_seed, round_index > 0)
        held = generator.random(len(v)) < config.holdout_fraction
        views.append(v[~held])
        targets.append(t[~held])
        weights.append(w[~held])
        held_views.append(v[held])
        held_targets.append(t[held])
        held_weights.append(w[held])
        all_views, all_targets = np.concatenate(views), np.concatenate(targets)
        # a constant input (v_r / k in the speed frame) would be divided by sqrt(epsilon): its float32 rounding, an
        # ULP of it, would then move the network's input by 1e-3 and the exports' actions off Python's
        variance = all_views.var(axis=0)
        student.normalizer.obs_rms.mean = all_views.mean(axis=0)
        student.normalizer.obs_rms.var = np.where(variance < CONSTANT_VARIANCE, 1.0, variance)
        loss = fit(student, all_views, all_targets, config.epochs, config.batch_size, config.learning_rate,
                   generator, config.learning_rate_decay, np.concatenate(weights) if faded else None)  # fmt: skip
        held_loss = held_out_loss(student, np.concatenate(held_views), np.concatenate(held_targets),
                                  np.concatenate(held_weights) if faded else None)  # fmt: skip
        _save(out, model, train_env, student, len(all_views))
        if config.validate:
            validation = _validate(out, plan, config, env_kwargs, extras, residual)
        round_record = (round_index, len(all_views), int(stats["lost"]), loss, held_loss, validation,
                        time.perf_counter() - started)  # fmt: skip
        _log_round(log, round_record, config.verbose)
        if on_round is not None:
            on_round()
    env.close()
    wall_s = time.perf_counter() - started
    manifest = RunManifest(
        name=plan["name"], algo="ppo", residual=residual, residual_base_gains=base_gains(residual),
        env_id=config.env_id, env_kwargs=env_kwargs, observation=[*BASE_FEATURES, *extras], n_envs=config.n_envs,
        timesteps=int(sum(len(v) for v in views) + sum(len(v) for v in held_views)), wall_time_s=wall_s,
        seed=config.seed,
        validation={"env_id": VALIDATION_ENV_ID, "start": "random",
                    "seeds": [VALIDATION_SEED + i for i in range(VALIDATION_EPISODES)],
                    "rms_position_error_m": validation},
        checkpoint="final", config_file=repository_relative(str(config.config_file)),
        hyperparameters={**plan["section"], "distill": {
            "expert": config.expert, "rounds": config.rounds, "states_per_round": config.states_per_round,
            "epochs": config.epochs, "batch_size": config.batch_size, "learning_rate": config.learning_rate,
            "holdout_fraction": config.holdout_fraction,
            **({"learning_rate_decay": True} if config.learning_rate_decay else {})}},
        git_commit=commit, packages=package_versions(), python=platform.python_version(),
        command=run_command(), date=time.strftime("%Y-%m-%d %H:%M:%S"),
        source="agents/distill.py", **run_record(out, feature_names(extras)),
    )  # fmt: skip
    manifest.write(out / "manifest.json")
    if config.verbose:
        print(f"distilled {config.expert} into {plan['name']} in {wall_s:.0f} s -> {out}", flush=True)
    return manifest


def _log_round(log: Path, record: tuple, verbose: bool) -> None:
    """A DAgger round's line in distill.csv (round, labels, who drove, robots lost, losses, validation error,
    elapsed s) and, ``verbose``, on stdout."""
    round_index, labels, lost, loss, held_loss, validation, elapsed = record
    with open(log, "a") as f:
        if f.tell() == 0:
            f.write("round,labels,driver,lost_in_rollout,train_loss,held_out_loss,validation_rms_error_m,elapsed_s\n")
        error = validation if validation is not None else float("nan")
        f.write(f"{round_index},{labels},{'expert' if round_index == 0 else 'student'},"
                f"{lost},{loss!r},{held_loss!r},{error!r},{elapsed:.1f}\n")  # fmt: skip
    if verbose:
        print(f"round {round_index}: {labels:7d} labels | loss {loss:.2e} (held out {held_loss:.2e}) | "
              f"validation RMS error {1000 * (validation or float('nan')):6.2f} mm | lost in rollout "
              f"{lost} | {elapsed:5.0f} s", flush=True)  # fmt: skip


def _save(out: Path, model: Any, train_env: Any, student: Student, count: int) -> None:
    """The run's files: model.zip (to fine-tune, trusted), vecnormalize.pkl and the safe files load_policy reads,
    with the normaliser set to the data's statistics."""
    statistics = student.normalizer
    train_env.obs_rms.mean = statistics.obs_rms.mean.copy()
    train_env.obs_rms.var = statistics.obs_rms.var.copy()
    train_env.obs_rms.count = float(count)
    train_env.epsilon, train_env.clip_obs = statistics.epsilon, statistics.clip_obs
    model.save(out / "model.zip")
    train_env.save(str(out / "vecnormalize.pkl"))
    write_safe_files(out, model.policy, train_env)


def _validate(out: Path, plan: dict, config: DistillConfig, env_kwargs: dict, extras: tuple, residual: dict) -> float:
    """The student's RMS position error (m), averaged over the validation split's episodes, from its saved files
    (a lost episode counts with its error up to the loss)."""
    import gymnasium as gym

    from wmr_gym.rl.policies import SB3Policy

    provisional = RunManifest(name=plan["name"], algo="ppo", residual=residual, env_id=config.env_id,
                              env_kwargs=env_kwargs, observation=[*BASE_FEATURES, *extras], source="agents/distill.py",
                              **run_record(out, feature_names(extras)))  # fmt: skip
    provisional.write(out / "manifest.json")
    policy = SB3Policy(out)
    venv = gym.make_vec(VALIDATION_ENV_ID, num_envs=VALIDATION_EPISODES, **env_kwargs)
    policy.bind(venv)
    obs, _ = venv.reset(seed=VALIDATION_SEED)
    squares, steps = np.zeros(VALIDATION_EPISODES), np.zeros(VALIDATION_EPISODES)
    alive = np.ones(VALIDATION_EPISODES, dtype=bool)
    while alive.any():
        action, _ = policy.predict(obs)
        obs, _, terminated, truncated, info = venv.step(action)
        squares += np.where(alive, np.asarray(info["position_error"]) ** 2, 0.0)
        steps += alive
        alive &= ~(terminated | truncated)
    venv.close()
    return float(np.mean(np.sqrt(squares / steps)))


__all__ = ["EXPERTS", "DistillConfig", "Student", "distill", "residual_target"]
