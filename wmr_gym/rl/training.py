"""Training an SB3 agent (PPO or SAC, optionally residual) on a WMRTrack env, callable in-process.

    from wmr_gym.rl.training import TrainConfig, train
    manifest = train(TrainConfig(config_file=Path("agents/configs/ppo.yml"), timesteps=4096, out=Path("/tmp/run")))

``agents/train.py`` is the command line over ``train``; ``agents/sweep.py`` runs it for many seeds on Ray.
Hyperparameters come from a section of an rl-zoo3 YAML file (the env id's), with ``hyperparameters`` overriding
entries. The training env is the native vector env through ``wmr_gym.rl.sb3`` (VecMonitor, then VecNormalize,
whose statistics are saved). The evaluation env is the validation split (``wmr_gym.envs.splits``): the same
episodes at every evaluation. The checkpoint rule is fixed in advance: the run's result is its final model
(model.zip); best/ (the best validation return) is kept for reference only. A run folder holds model.zip,
vecnormalize.pkl, manifest.json (``RunManifest``), progress.csv and validation.csv, evaluations.npz and best/ once
an evaluation has run, checkpoints/ every ten evaluations. Ctrl-C stops a run cleanly: what was learnt is saved,
with ``interrupted`` in the manifest.

The config's ``policy_kwargs`` and ``normalize`` strings are parsed, never evaluated (``parse_config_value``).
"""

from __future__ import annotations

import ast
import difflib
import importlib.metadata
import math
import platform
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from wmr_gym.envs.observation import feature_names
from wmr_gym.envs.splits import VALIDATION_ENV_ID, VALIDATION_EPISODES, VALIDATION_SEED, check_training_seeds
from wmr_gym.model.checks import REAL_TYPES, check_run_name, real, whole
from wmr_gym.rl.manifest import (
    ALGORITHMS,
    BASE_FEATURES,
    RunManifest,
    algorithm_class,
    repository_relative,
    run_command,
    run_record,
)
from wmr_gym.rl.policies import residual_options
from wmr_gym.rl.run_files import ACTIVATIONS, write_safe_files

PACKAGES = ("wmr-gym", "gymnasium", "numpy", "pymunk", "stable-baselines3", "torch", "rl-zoo3")
DEFAULT_EVAL_FREQ = 100_000  # env steps between evaluations, for budgets of 500,000 steps and more
RUN_KEYS = ("n_envs", "n_timesteps", "policy", "normalize", "env_kwargs", "env_wrapper",  # not the algorithm's
            # wmr-gym's own: the training robots' first episodes staggered (wmr_gym.rl.sb3); the actor held still
            # for the first steps of a fine-tuning run, while its critic learns (FrozenActor)
            "stagger_episodes", "critic_warmup_steps",
            # Adam as one fused kernel (torch's fused=True, on the CPU since 2.4): the same update, faster
            "fused_optimizer",
            # PPO's exploration noise annealed on a schedule instead of learnt (AnnealedLogStd)
            "log_std_schedule")


@dataclass(frozen=True)
class TrainConfig:
    """One training run.

    Attributes:
        config_file: the rl-zoo3 YAML file; its ``env_id`` section is used.
        algo: "ppo" or "sac".
        env_id: the training env's id.
        residual: residual control on the config's base; None: as the config says (its ``env_wrapper``).
        timesteps: the budget in env steps (over all robots); None: the config's ``n_timesteps``.
        n_envs: robots in the vector env; None: the config's (16 by default).
        seed: the training seed (the robots' env seeds are seed, seed + 1, ...).
        eval_freq: env steps between validation evaluations; 0: none; None: a fifth of the budget, at most
            100,000 (every run prints at least five evaluations).
        threads: torch's intra-op threads.
        hyperparameters: entries of the section to override (already parsed values).
        name: the run's name; None: ``<config stem>_<env_id>_seed<k>``.
        out: the run folder; None: ``agents/runs/<name>`` under the current folder.
        progress_bar: SB3's progress bar (tqdm and rich).
        verbose: print one line per evaluation and one at the end.
        init_from: a run folder (a distilled student, say) whose policy weights and normaliser statistics the run
            starts from, read from its data files (nothing unpickled); its network must be the config's.
    """

    config_file: Path
    algo: str = "ppo"
    env_id: str = "WMRTrackRandom-v0"
    residual: bool | None = None
    timesteps: int | None = None
    n_envs: int | None = None
    seed: int = 0
    eval_freq: int | None = None
    threads: int = 1
    hyperparameters: dict[str, Any] = field(default_factory=dict)
    name: str | None = None
    out: Path | None = None
    progress_bar: bool = False
    verbose: bool = True
    init_from: Path | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.config_file, (str, Path)):
            raise TypeError(f"config_file must be the path of an rl-zoo3 YAML file, got {self.config_file!r}")
        if self.algo not in ALGORITHMS:
            raise ValueError(f"algo must be one of {list(ALGORITHMS)}, got {self.algo!r}")
        for name, low in (("timesteps", 1), ("n_envs", 1), ("threads", 1), ("eval_freq", 0), ("seed", 0)):
            value = getattr(self, name)
            if value is not None and (isinstance(value, bool) or not isinstance(value, int) or value < low):
                raise ValueError(f"{name} must be a whole number >= {low}" + (" or None" if name in
                                 ("timesteps", "n_envs") else "") + f", got {value!r}")  # fmt: skip
        check_run_name(self.name)


SHIPPED_CONFIGS = Path(__file__).resolve().parents[1] / "configs"  # agents/configs in a clone (a link), in the wheel


def shipped_configs() -> dict[str, Path]:
    """name -> path of every config the shipped agents were trained with (``agents/configs/<name>.yml``), from the
    package (a clone's folder or the wheel's copy)."""
    return {p.stem: p for p in sorted(SHIPPED_CONFIGS.glob("*.yml"))}


def read_configs(path: Path) -> dict[str, Any]:
    """An rl-zoo3 hyperparameter file as its mapping of env ids to sections; ValueError in one line where it cannot
    be read, is not YAML, or is not such a mapping."""
    import yaml

    from wmr_gym.rl.run_files import load_yaml

    try:
        configs = load_yaml(Path(path).read_text(), str(path))
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        raise ValueError(f"cannot read the config {path}: {' '.join(str(exc).split())}") from exc
    if not isinstance(configs, dict):
        raise ValueError(f"{path}: an rl-zoo3 config is a mapping of env ids to sections, got "
                         f"{type(configs).__name__}")  # fmt: skip
    return configs


def load_config(path: Path, env_id: str) -> dict[str, Any]:
    """The env's section of an rl-zoo3 hyperparameter file."""
    configs = read_configs(path)
    if env_id not in configs:
        raise ValueError(f"{path} has no section for {env_id!r}; sections: {sorted(map(str, configs))}")
    if not isinstance(configs[env_id], dict):
        raise ValueError(f"{path}: the section {env_id!r} must be a mapping of hyperparameters, got "
                         f"{type(configs[env_id]).__name__}")  # fmt: skip
    return dict(configs[env_id])


def parse_config_value(text: str, key: str) -> Any:
    """A config string such as ``"dict(net_arch=[64, 64], activation_fn=nn.Tanh)"`` or
    ``"{'norm_obs': True}"`` as a value, without evaluating it: Python literals, ``dict(...)`` with keyword
    arguments, and torch activations by name (``nn.Tanh``, ``torch.nn.ReLU``; see ``ACTIVATIONS``)."""
    try:
        tree = ast.parse(text, mode="eval").body
    except SyntaxError as exc:
        raise ValueError(f"{key}: cannot parse {text!r}: {exc.msg}") from None
    return _literal(tree, key, text)


def _refusal(node: ast.AST, key: str, text: str) -> ValueError:
    return ValueError(f"{key}: {ast.unparse(node)!r} in {text!r} is not allowed (literals, dict(...) and "
                      f"torch activations {list(ACTIVATIONS)} only)")  # fmt: skip


def _literal(node: ast.AST, key: str, text: str) -> Any:
    """A hyperparameter's parsed text as its value: a constant (a negative number too), a list, tuple or dict of
    them, ``dict(...)``, or one of torch's activations by name; anything else (a call, a name) refused."""
    if isinstance(node, ast.Constant):
        return node.value
    if (isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub) and isinstance(node.operand, ast.Constant)
            and isinstance(node.operand.value, (int, float)) and not isinstance(node.operand.value, bool)):
        return -node.operand.value
    if isinstance(node, (ast.List, ast.Tuple, ast.Dict, ast.Call)):
        return _literal_container(node, key, text)
    dotted = ast.unparse(node) if isinstance(node, (ast.Attribute, ast.Name)) else ""
    name = dotted.rsplit(".", 1)[-1]
    if name in ACTIVATIONS and dotted in (name, f"nn.{name}", f"torch.nn.{name}", f"th.nn.{name}"):
        import torch

        return getattr(torch.nn, name)
    raise _refusal(node, key, text)


def _literal_container(node: ast.AST, key: str, text: str) -> Any:
    """A list, tuple, dict display or ``dict(key=value, ...)`` of literals."""
    if isinstance(node, (ast.List, ast.Tuple)):
        values = [_literal(e, key, text) for e in node.elts]
        return values if isinstance(node, ast.List) else tuple(values)
    if isinstance(node, ast.Dict):
        if any(k is None for k in node.keys):
            raise _refusal(node, key, text)
        return {_literal(k, key, text): _literal(v, key, text)  # type: ignore[arg-type]  # no None key: checked above
                for k, v in zip(node.keys, node.values, strict=True)}
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "dict" and not node.args:
        if any(kw.arg is None for kw in node.keywords):
            raise _refusal(node, key, text)
        return {kw.arg: _literal(kw.value, key, text) for kw in node.keywords}
    raise _refusal(node, key, text)


def split_config(config: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """(run settings, algorithm keyword arguments) of an rl-zoo3 section, its strings parsed."""
    run = {key: config[key] for key in RUN_KEYS if key in config}
    algo = {key: value for key, value in config.items() if key not in RUN_KEYS}
    if isinstance(algo.get("policy_kwargs"), str):
        algo["policy_kwargs"] = parse_config_value(algo["policy_kwargs"], "policy_kwargs")
    if isinstance(run.get("normalize"), str):  # rl-zoo3 writes options as a string, "{'norm_obs': True, ...}"
        run["normalize"] = parse_config_value(run["normalize"], "normalize")
    for key in SCHEDULED:
        if isinstance(algo.get(key), str):
            algo[key] = linear_schedule(algo[key], key)
    return run, algo


SUITE_WRAPPERS = ("wmr_gym.rl.residual.ResidualControl",)  # the env_wrapper names a config may give
SCHEDULED = ("learning_rate", "clip_range")  # the entries rl-zoo3 lets decay linearly: "lin_<initial value>"

SET_BY_TRAIN = ("policy", "env", "seed", "verbose", "device", "tensorboard_log", "_init_setup_model")


def check_algo_kwargs(algo: str, kwargs: dict[str, Any], n_envs: int) -> dict[str, Any]:
    """The algorithm's keyword arguments of a config (and its --hyperparameter overrides) checked before SB3 sees
    them: every key one of the algorithm's own arguments, and the numbers whose wrong values SB3 would meet with an
    assertion, a hang or NaN (a discount above 1 diverges) in their ranges. Whole-valued floats become ints.
    ValueError naming the key otherwise (one line for train.py)."""
    _check_algo_keys(algo, kwargs)
    checked = dict(kwargs)
    try:
        _check_algo_numbers(algo, checked, n_envs)
        _check_entropy(algo, checked)
    except TypeError as exc:
        raise ValueError(str(exc)) from exc
    return checked


def _algo_arguments(algo: str) -> list[str]:
    import inspect

    return sorted(set(inspect.signature(algorithm_class(algo)).parameters) - {"self", *SET_BY_TRAIN})


def _check_algo_keys(algo: str, kwargs: dict[str, Any]) -> None:
    """Every key one of the algorithm's own arguments, else a ValueError with the closest one (or the other
    algorithm's, if the key is one of its)."""
    allowed = _algo_arguments(algo)
    other = next(a for a in ALGORITHMS if a != algo)
    for key in kwargs:
        if key in SET_BY_TRAIN:
            raise ValueError(f"{key} is set by train.py (--seed, the env, the CPU), not by the config")
        if key not in allowed:
            close = difflib.get_close_matches(key, allowed, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            if key in _algo_arguments(other):
                hint = f" (it is a {other.upper()} one: is the config for {other.upper()}? pass --algo {other})"
            raise ValueError(f"{key!r} is not a {algo.upper()} argument{hint}; {algo.upper()} takes {allowed} and "
                             f"train.py's own keys {list(RUN_KEYS)}")  # fmt: skip


def _check_algo_numbers(algo: str, checked: dict[str, Any], n_envs: int) -> None:
    """The counts as whole numbers (in place) and the rates, discounts and coefficients in their ranges."""
    wholes: dict[str, int] = {"ppo": {"n_steps": 1, "batch_size": 2, "n_epochs": 1},
                              "sac": {"buffer_size": 1, "learning_starts": 0, "batch_size": 1,
                                      "target_update_interval": 1}}[algo]  # fmt: skip
    for key, low in wholes.items():
        if key in checked:
            checked[key] = whole(key, checked[key], low)
    if algo == "ppo" and checked.get("n_steps", 2048) * n_envs < 2:
        raise ValueError(f"n_steps x n_envs must be at least 2 (a rollout to take advantages over), got "
                         f"{checked.get('n_steps')} x {n_envs}")  # fmt: skip
    if "gradient_steps" in checked and checked["gradient_steps"] != -1:
        checked["gradient_steps"] = whole("gradient_steps", checked["gradient_steps"], 1)
    for key, bottom, top, low_open in (("gamma", 0.0, 1.0, True), ("gae_lambda", 0.0, 1.0, False),
                                     ("tau", 0.0, 1.0, True), ("vf_coef", 0.0, 1e3, False),
                                     ("max_grad_norm", 0.0, 1e6, True)):  # fmt: skip
        if key in checked:
            real(key, checked[key], bottom, top, low_open=low_open)
    for key in ("clip_range", "learning_rate"):  # a number here; a lin_ schedule was parsed already
        if key in checked and not callable(checked[key]):  # bools, lists and strings too: real() refuses them
            real(key, checked[key], 0.0, 10.0, low_open=True)
    if checked.get("target_kl") is not None:
        real("target_kl", checked["target_kl"], 0.0, 10.0, low_open=True)


def _check_entropy(algo: str, checked: dict[str, Any]) -> None:
    """``ent_coef``: a number >= 0, or SAC's learnt coefficient "auto" or "auto_<positive initial value>"."""
    entropy = checked.get("ent_coef")
    if isinstance(entropy, str) and algo == "sac":
        initial = entropy[5:] if entropy.startswith("auto_") else ("1" if entropy == "auto" else "nan")
        try:
            number = float(initial)
        except ValueError:
            number = float("nan")
        if not (math.isfinite(number) and number > 0):
            raise ValueError(f"ent_coef must be a number >= 0, 'auto' or 'auto_<positive number>', got "
                             f"{entropy!r}")  # fmt: skip
    elif "ent_coef" in checked:
        real("ent_coef", entropy, 0.0, 1e3)


def check_run_keys(algo: str, run: dict[str, Any], algo_kwargs: dict[str, Any]) -> None:
    """A config's run entries and policy_kwargs of the wrong shape, refused by name before anything is built (SB3
    and the env would meet them with a TypeError deep inside): ``policy`` SB3's "MlpPolicy", ``normalize`` true,
    false or VecNormalize's own options, ``env_kwargs`` a mapping, ``env_wrapper`` rl-zoo3's list of names or
    {name: options}, ``policy_kwargs`` the policy's own arguments. ValueError naming the key."""
    if run.get("policy", "MlpPolicy") != "MlpPolicy":
        raise ValueError(f"policy must be 'MlpPolicy' (the WMRTrack observations are vectors), got {run['policy']!r}")
    _check_normalize(run.get("normalize", False))
    env_kwargs = run.get("env_kwargs")
    if env_kwargs is not None and not isinstance(env_kwargs, dict):
        raise ValueError(f"env_kwargs must be a mapping of the env's arguments, got {env_kwargs!r}")
    _check_wrappers(run.get("env_wrapper"))
    policy_kwargs = algo_kwargs.get("policy_kwargs")
    if policy_kwargs is not None:
        _check_policy_kwargs(algo, policy_kwargs)


def _check_normalize(normalize: Any) -> None:
    """``normalize``: true, false or a mapping of VecNormalize's own options (flags and positive numbers)."""
    import inspect

    if isinstance(normalize, bool):
        return
    if not isinstance(normalize, dict):
        raise ValueError(f"normalize must be true, false or a mapping of VecNormalize's options, got {normalize!r}")
    from stable_baselines3.common.vec_env import VecNormalize

    allowed = sorted(set(inspect.signature(VecNormalize).parameters) - {"venv", "training"})
    unknown = sorted(str(k) for k in normalize if k not in allowed)
    if unknown:
        raise ValueError(f"normalize takes VecNormalize's options {allowed}, got {unknown}")
    for key, value in normalize.items():
        if key != "norm_obs_keys":
            _check_normalize_value(key, value)


def _check_normalize_value(key: str, value: Any) -> None:
    """One of VecNormalize's options: its flags true or false, its numbers finite and positive."""
    if key in ("norm_obs", "norm_reward"):
        if not isinstance(value, bool):
            raise ValueError(f"normalize: {key} must be true or false, got {value!r}")
    elif isinstance(value, bool) or not isinstance(value, REAL_TYPES) or not (math.isfinite(value) and value > 0):
        raise ValueError(f"normalize: {key} must be a positive number, got {value!r}")


def _wrapper_entry(entry: Any) -> bool:
    """An entry of rl-zoo3's env_wrapper list: a name, or {name: options or None}."""
    return isinstance(entry, str) or (isinstance(entry, dict) and len(entry) == 1 and all(
        isinstance(k, str) and (v is None or isinstance(v, dict)) for k, v in entry.items()))  # fmt: skip


def _check_wrappers(given: Any) -> None:
    """``env_wrapper``: rl-zoo3's list of names or {name: options}, every name one of the suite's wrappers."""
    wrappers = [given] if isinstance(given, (str, dict)) else given
    if wrappers is not None and not (isinstance(wrappers, list) and all(_wrapper_entry(w) for w in wrappers)):
        raise ValueError(f"env_wrapper must be rl-zoo3's list of wrapper names or {{name: options}}, got "
                         f"{given!r}")  # fmt: skip
    for wrapper in wrappers or []:
        name = wrapper if isinstance(wrapper, str) else next(iter(wrapper))
        if name not in SUITE_WRAPPERS:
            raise ValueError(f"env_wrapper: {name!r} is not one of the suite's wrappers {list(SUITE_WRAPPERS)} (no "
                             "other module is imported from a config)")  # fmt: skip


def _check_policy_kwargs(algo: str, policy_kwargs: Any) -> None:
    """``policy_kwargs``: a mapping of the algorithm's policy's own arguments, ``net_arch`` checked."""
    import inspect

    if not isinstance(policy_kwargs, dict):
        raise ValueError(f"policy_kwargs must be a mapping of the policy's arguments, got {policy_kwargs!r}")
    if "net_arch" in policy_kwargs:
        from wmr_gym.rl.run_files import check_net_arch

        check_net_arch(policy_kwargs["net_arch"], "policy_kwargs")
    from stable_baselines3.common.policies import ActorCriticPolicy
    from stable_baselines3.sac.policies import SACPolicy

    cls = ActorCriticPolicy if algo == "ppo" else SACPolicy
    allowed = sorted(set(inspect.signature(cls).parameters) - {"observation_space", "action_space", "lr_schedule"})
    unknown = sorted(str(k) for k in policy_kwargs if k not in allowed)
    if unknown:
        raise ValueError(f"policy_kwargs takes {cls.__name__}'s arguments {allowed}, got {unknown}")


def linear_schedule(text: str, key: str) -> Any:
    """rl-zoo3's ``lin_<x>``: a value that falls linearly from x at the start of training to 0 at its end
    (SB3's ``LinearSchedule`` of the progress)."""
    from stable_baselines3.common.utils import LinearSchedule

    initial = text[4:] if text.startswith("lin_") else None
    try:
        value = float(initial) if initial is not None else float("nan")
    except ValueError:
        value = float("nan")
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"{key} must be a positive number or 'lin_<positive number>' (rl-zoo3's linear "
                         f"schedule), got {text!r}")  # fmt: skip
    return LinearSchedule(value, 0.0, 1.0)


def git_commit(where: Path) -> str | None:
    """The commit of the repository at ``where`` (with "-dirty" if it has changes), or None outside one."""
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=where, capture_output=True, text=True, check=True)
        dirty = subprocess.run(["git", "status", "--porcelain"], cwd=where, capture_output=True, text=True).stdout
        return out.stdout.strip() + ("-dirty" if dirty.strip() else "")
    except (OSError, subprocess.CalledProcessError):
        return None


def package_versions() -> dict[str, str | None]:
    versions: dict[str, str | None] = {}
    for name in PACKAGES:
        try:
            versions[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            versions[name] = None
    return versions


def base_gains(residual: dict[str, Any] | None) -> dict[str, float] | None:
    """The gains of the law a residual agent corrects (recorded, so that a later retuning cannot change a trained
    agent's base); {} for the feedforward, which has none; None for a plain agent."""
    if residual is None:
        return None
    from wmr_gym.controllers import KanayamaController, SlidingModeController
    from wmr_gym.rl.residual import ResidualSpec, base_law

    law = base_law(ResidualSpec.from_mapping(residual).controller)
    if isinstance(law, SlidingModeController):
        names: tuple[str, ...] = ("c1", "eta1", "eta2", "delta1", "delta2", "min_denominator")
    elif isinstance(law, KanayamaController):
        names = ("kx", "ky", "ktheta")
    else:
        return {}  # the feedforward has no gains
    return {name: float(getattr(law, name)) for name in names}


def make_envs(
    env_id: str, n_envs: int, seed: int, env_kwargs: dict, residual: Any, normalize: Any, gamma: float = 0.99,
    stagger_episodes: bool = False,
):
    """(training env, validation env) as SB3 VecEnvs, with VecNormalize if ``normalize``; ``stagger_episodes``
    staggers the training robots' first episodes (``wmr_gym.rl.sb3.WMRTrackSB3VecEnv``)."""
    from stable_baselines3.common.vec_env import VecEnvWrapper, VecMonitor, VecNormalize

    from wmr_gym.rl.sb3 import make_sb3_vec_env

    check_training_seeds("the run's seed", seed, n_envs)
    train_env: VecEnvWrapper = VecMonitor(make_sb3_vec_env(env_id, n_envs=n_envs, seed=seed, residual=residual,
                                                          stagger_episodes=stagger_episodes, **env_kwargs))
    evaluation: VecEnvWrapper = VecMonitor(
        make_sb3_vec_env(VALIDATION_ENV_ID, n_envs=VALIDATION_EPISODES, residual=residual, **env_kwargs)
    )
    if normalize:
        options = {"gamma": gamma, **(normalize if isinstance(normalize, dict) else {})}  # as rl-zoo3 does
        train_env = VecNormalize(train_env, **options)
        evaluation = VecNormalize(evaluation, training=False, norm_reward=False)
    return train_env, evaluation


WARMUP_LEARNING_RATE = 3e-4  # the critic's alone while the actor is held still: PPO's usual rate


class WarmupSchedule:
    """A learning-rate schedule that gives ``WARMUP_LEARNING_RATE`` while ``frozen``, else the wrapped one's
    (a class, not a closure, so that the model that holds it pickles)."""

    def __init__(self, schedule: Any) -> None:
        self.schedule = schedule
        self.frozen = False

    def __call__(self, progress_remaining: float) -> float:
        return WARMUP_LEARNING_RATE if self.frozen else float(self.schedule(progress_remaining))


def frozen_actor_callback(steps: int):
    """An SB3 callback that holds a PPO actor still (its weights and log_std take no gradient) for the first
    ``steps`` environment steps, so that a critic that starts untrained (a distilled student's: imitation fits the
    actor alone) learns the actor's values before the first policy update moves it on them. Meanwhile the
    optimiser runs at ``WARMUP_LEARNING_RATE`` (it moves the critic alone), then at the config's rate, which a
    fine-tuning run keeps small for the actor's sake."""
    from stable_baselines3.common.callbacks import BaseCallback

    steps = whole("critic_warmup_steps", steps, 0)

    class FrozenActor(BaseCallback):
        schedule: WarmupSchedule

        def _actor_parameters(self) -> list:
            policy: Any = self.model.policy
            return [*policy.mlp_extractor.policy_net.parameters(), *policy.action_net.parameters(), policy.log_std]

        def _set(self, trainable: bool) -> None:
            self.schedule.frozen = not trainable
            for parameter in self._actor_parameters():
                parameter.requires_grad_(trainable)

        def _on_training_start(self) -> None:
            schedule = self.model.lr_schedule
            self.schedule = schedule if isinstance(schedule, WarmupSchedule) else WarmupSchedule(schedule)
            self.model.lr_schedule = self.schedule
            self._set(self.model.num_timesteps > steps)

        def _on_rollout_end(self) -> None:  # before the update of the rollout just collected
            if self.num_timesteps > steps:  # a rollout that ends within the first ``steps`` updates the critic alone
                self._set(True)

        def _on_step(self) -> bool:
            return True

    return FrozenActor()


def log_std_schedule(value: Any) -> tuple[float, float]:
    """``log_std_schedule`` as (start, end): two finite log standard deviations, each in [-5, 1]; ValueError
    naming the key otherwise."""
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise ValueError(f"log_std_schedule must be [start, end], two log standard deviations, got {value!r}")
    try:
        start, end = (real("log_std_schedule", item, -5.0, 1.0) for item in value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"log_std_schedule must be [start, end], numbers in [-5, 1], got {value!r}") from exc
    return start, end


def annealed_log_std_callback(start: float, end: float):
    """An SB3 callback that sets a PPO policy's log standard deviation (both actions) to ``start`` at the
    beginning of training and moves it linearly to ``end`` over the run's budget, before each update, instead of
    letting the gradient move it. With few gradient steps per transition the learnt log std falls slower than the
    shipped run's (0.15 against 0.09 at 1 M steps: docs/results.md), and the noise then limits how precisely the
    mean is learnt; the schedule gives every setup the same noise at the same step."""
    import torch
    from stable_baselines3.common.callbacks import BaseCallback

    start, end = log_std_schedule([start, end])

    class AnnealedLogStd(BaseCallback):
        def _set(self) -> None:
            done = min(max(1.0 - float(self.model._current_progress_remaining), 0.0), 1.0)
            policy: Any = self.model.policy
            with torch.no_grad():
                policy.log_std.fill_(start + (end - start) * done)

        def _on_training_start(self) -> None:
            policy: Any = self.model.policy
            policy.log_std.requires_grad_(False)
            self._set()

        def _on_rollout_end(self) -> None:  # before the update of the rollout just collected
            self._set()

        def _on_step(self) -> bool:
            return True

    return AnnealedLogStd()


def build_callbacks(evaluation, out: Path, eval_freq: int, n_envs: int, verbose: bool = True):
    """The validation callback (EvalCallback on the same episodes every time, one printed line and a row of
    validation.csv per evaluation) and a checkpoint every ten evaluations; [] when ``eval_freq`` is 0."""
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback, EvalCallback

    class ValidationCallback(EvalCallback):
        def _init_callback(self) -> None:
            super()._init_callback()
            self._started = time.perf_counter()
            self._errors: list[float] = []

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
                if verbose:
                    print(f"{self.num_timesteps:>10d} steps | eval return {self.last_mean_reward:8.1f} | mean "
                          f"position error {error:7.1f} mm | {elapsed:6.0f} s | "
                          f"{self.num_timesteps / elapsed:6.0f} steps/s", flush=True)  # fmt: skip
            return keep_going

    if eval_freq == 0:
        return CallbackList([])
    per_env = max(eval_freq // n_envs, 1)  # EvalCallback counts vector steps
    return CallbackList(
        [
            ValidationCallback(evaluation, n_eval_episodes=VALIDATION_EPISODES, eval_freq=per_env,
                               best_model_save_path=str(out / "best"), log_path=str(out), deterministic=True,
                               verbose=0),  # fmt: skip
            CheckpointCallback(
                save_freq=max(10 * per_env, 1), save_path=str(out / "checkpoints"), save_vecnormalize=True, verbose=0
            ),
        ]
    )


def _relative(path: Path) -> str:
    """``path`` relative to the current folder where it lies below it, else as given."""
    resolved = Path(path).resolve()
    cwd = Path.cwd().resolve()
    return str(resolved.relative_to(cwd)) if cwd in resolved.parents else str(path)


def _check_train_options(algo: str, run: dict[str, Any]) -> None:
    """train.py's own flags true or false, and the PPO-only options given to PPO only."""
    for key in ("stagger_episodes", "fused_optimizer"):
        if not isinstance(run.get(key, False), bool):
            raise ValueError(f"{key} must be true or false, got {run[key]!r}")
    try:  # a config's error, one line (ValueError) however it is wrong
        warmup = whole("critic_warmup_steps", run.get("critic_warmup_steps", 0), 0)
    except TypeError as exc:
        raise ValueError(str(exc)) from exc
    if warmup and algo != "ppo":
        raise ValueError("critic_warmup_steps is for PPO (its actor held still while its critic learns)")
    if "log_std_schedule" in run:
        if algo != "ppo":
            raise ValueError("log_std_schedule is for PPO (its state-independent exploration noise)")
        log_std_schedule(run["log_std_schedule"])


def _checked_residual(run: dict[str, Any]) -> dict[str, Any] | None:
    """The config's ResidualControl options, or None, checked once as the ResidualSpec that the policy, the
    distillation and the exports read."""
    try:
        residual = residual_options(run)
        if residual is not None:
            from wmr_gym.rl.residual import ResidualSpec

            ResidualSpec.from_mapping(residual)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"env_wrapper: the ResidualControl options must be numbers and flags: {exc}") from exc
    return residual


def resolve(config: TrainConfig) -> dict[str, Any]:
    """What a run will do, without training: its section, residual options, n_envs, budget, name and folder."""
    section = load_config(config.config_file, config.env_id)
    section.update(config.hyperparameters)
    run, algo_kwargs = split_config(section)
    _check_train_options(config.algo, run)
    check_run_keys(config.algo, run, algo_kwargs)
    residual = _checked_residual(run)
    try:  # the config's budget and robots: whole numbers (1e6 from YAML is a whole-valued float)
        n_envs = config.n_envs or whole("n_envs", run.get("n_envs", 16), 1, 65536)
        timesteps = whole("n_timesteps", config.timesteps or run.get("n_timesteps", 1e6), 1, 10**12)
    except TypeError as exc:
        raise ValueError(str(exc)) from exc
    algo_kwargs = check_algo_kwargs(config.algo, algo_kwargs, n_envs)
    if config.residual is True and residual is None:
        residual = {"scale": 0.3}
    if config.residual is False and residual is not None:
        raise ValueError(f"{config.config_file} configures a residual agent (env_wrapper), but residual=False")
    name = config.name or f"{Path(config.config_file).stem}_{config.env_id}_seed{config.seed}"
    eval_freq = config.eval_freq if config.eval_freq is not None else max(min(DEFAULT_EVAL_FREQ, timesteps // 5), 1)
    # SB3 trains whole rollouts (PPO: n_envs x n_steps transitions; SAC: n_envs): the budget rounded up to them is
    # what a run trains anyway, and the progress bar's total is then the steps it runs
    chunk = n_envs * int(algo_kwargs.get("n_steps", 2048)) if config.algo == "ppo" else n_envs
    timesteps = -(-timesteps // chunk) * chunk
    out = Path(config.out) if config.out is not None else Path("agents") / "runs" / name
    return {"section": section, "run": run, "algo_kwargs": algo_kwargs, "residual": residual, "n_envs": n_envs,
            "timesteps": timesteps, "eval_freq": eval_freq, "name": name, "out": out}  # fmt: skip


def build_model(config: TrainConfig, plan: dict[str, Any] | None = None, tensorboard_log: str | None = None):
    """(model, training env, validation env) as ``train`` builds them, with torch on ``config.threads`` threads;
    ``plan`` is ``resolve(config)`` (computed if not given)."""
    import torch

    plan = plan or resolve(config)
    run, algo_kwargs = plan["run"], plan["algo_kwargs"]
    torch.set_num_threads(config.threads)
    try:  # a config's env_kwargs of the wrong type: the env's own message, as the config's error
        train_env, eval_env = make_envs(config.env_id, plan["n_envs"], config.seed, dict(run.get("env_kwargs") or {}),
                                        plan["residual"], run.get("normalize", False),
                                        algo_kwargs.get("gamma", 0.99), run.get("stagger_episodes", False))  # fmt: skip
    except TypeError as exc:
        raise ValueError(f"env_kwargs: {exc}") from exc
    algo_cls = algorithm_class(config.algo)
    if run.get("fused_optimizer", False):
        fused = fused_policy_kwargs(config.algo, algo_kwargs.get("policy_kwargs"))
        algo_kwargs = {**algo_kwargs, "policy_kwargs": fused}
    model = algo_cls(run.get("policy", "MlpPolicy"), train_env, seed=config.seed, verbose=0, device="cpu",
                     tensorboard_log=tensorboard_log, **algo_kwargs)  # fmt: skip
    return model, train_env, eval_env


def fused_policy_kwargs(algo: str, policy_kwargs: dict[str, Any] | None) -> dict[str, Any]:
    """``policy_kwargs`` with Adam fused into one kernel: SB3's own optimizer arguments otherwise (its PPO policies
    give Adam eps = 1e-5 when they are given none, so that is kept), plus ``fused=True``."""
    policy_kwargs = dict(policy_kwargs or {})
    default = {"eps": 1e-5} if algo == "ppo" else {}  # ActorCriticPolicy's default; SAC's is Adam's own
    optimizer_kwargs = policy_kwargs.get("optimizer_kwargs")
    policy_kwargs["optimizer_kwargs"] = {**(default if optimizer_kwargs is None else optimizer_kwargs), "fused": True}
    return policy_kwargs


def initialise_from(model: Any, train_env: Any, run_dir: Path) -> None:
    """Start ``model`` (PPO) from the policy of ``run_dir`` (its weights: actor, critic and log_std as saved) and
    ``train_env``'s VecNormalize from its statistics, read from the folder's data files; ValueError where the
    networks or the observation layouts differ."""
    from wmr_gym.rl.run_files import read_safe_files

    policy, normalizer = read_safe_files(run_dir)
    try:
        model.policy.load_state_dict(policy.state_dict())
    except RuntimeError as exc:  # torch's message names the mismatched tensors
        raise ValueError(f"init_from {run_dir}: its network is not the config's: {exc}") from exc
    if normalizer is not None:
        if not hasattr(train_env, "obs_rms"):
            raise ValueError(f"init_from {run_dir}: it normalises its observations, the config does not")
        if train_env.obs_rms.mean.shape != normalizer.obs_rms.mean.shape:
            raise ValueError(f"init_from {run_dir}: observations of shape {normalizer.obs_rms.mean.shape}, the "
                             f"config's env gives {train_env.obs_rms.mean.shape}")  # fmt: skip
        train_env.obs_rms.mean = normalizer.obs_rms.mean.copy()
        train_env.obs_rms.var = normalizer.obs_rms.var.copy()
        train_env.obs_rms.count = 1e6  # the statistics are kept, not relearnt: they move as the data does


def train(config: TrainConfig) -> RunManifest:
    """Train one run as ``config`` says and write its folder; returns its manifest."""
    from stable_baselines3.common.logger import configure

    plan = resolve(config)
    run, residual, out = plan["run"], plan["residual"], plan["out"]
    env_kwargs = dict(run.get("env_kwargs") or {})
    out.mkdir(parents=True, exist_ok=True)
    (out / "validation.csv").unlink(missing_ok=True)  # a rerun into the same folder starts its curve afresh
    try:
        import tensorboard  # noqa: F401

        tensorboard_log: str | None = str(out / "tensorboard")
    except ImportError:
        tensorboard_log = None
    model, train_env, eval_env = build_model(config, plan, tensorboard_log)
    if config.init_from is not None:
        initialise_from(model, train_env, Path(config.init_from))
    model.set_logger(configure(str(out), ["csv"] + (["tensorboard"] if tensorboard_log else [])))  # progress.csv
    callbacks = build_callbacks(eval_env, out, plan["eval_freq"], plan["n_envs"], config.verbose)
    if run.get("critic_warmup_steps"):  # checked by resolve
        callbacks.callbacks.append(frozen_actor_callback(run["critic_warmup_steps"]))  # learn() initialises it
    if "log_std_schedule" in run:  # checked by resolve
        callbacks.callbacks.append(annealed_log_std_callback(*run["log_std_schedule"]))
    commit = git_commit(Path(config.config_file).resolve().parent)  # the code the run starts from
    started = time.perf_counter()
    interrupted = False
    try:
        model.learn(total_timesteps=plan["timesteps"], callback=callbacks, progress_bar=config.progress_bar)
    except KeyboardInterrupt:  # Ctrl-C: keep what was learnt, as a run folder load_policy reads
        interrupted = True
        print(f"\ninterrupted at {model.num_timesteps} steps: saving the model and statistics", flush=True)
    wall_s = time.perf_counter() - started
    model.save(out / "model.zip")  # the whole model, pickled: to continue training (trusted=True)
    if hasattr(train_env, "save"):
        train_env.save(str(out / "vecnormalize.pkl"))
    write_safe_files(out, model.policy, train_env if hasattr(train_env, "obs_rms") else None)  # what load_policy reads
    evaluations = out / "evaluations.npz"
    final_eval = best_eval = None
    if evaluations.exists():
        data = np.load(evaluations)
        final_eval = float(data["results"][-1].mean())
        best_eval = float(data["results"].mean(axis=1).max())
    extras = tuple(env_kwargs.get("extra_observations", ()))
    manifest = RunManifest(
        name=plan["name"], algo=config.algo, residual=residual, residual_base_gains=base_gains(residual),
        env_id=config.env_id, env_kwargs=env_kwargs, observation=[*BASE_FEATURES, *extras], n_envs=plan["n_envs"],
        timesteps=int(model.num_timesteps), wall_time_s=wall_s, seed=config.seed,
        validation={"env_id": VALIDATION_ENV_ID, "start": "random",
                    "seeds": [VALIDATION_SEED + i for i in range(VALIDATION_EPISODES)]},
        checkpoint="final", config_file=repository_relative(_relative(config.config_file)),
        hyperparameters=plan["section"],  # as the config writes them (policy_kwargs and normalize as text)
        git_commit=commit, packages=package_versions(), python=platform.python_version(),
        command=run_command(), date=time.strftime("%Y-%m-%d %H:%M:%S"),
        interrupted=interrupted, final_eval_mean_reward=final_eval, best_eval_mean_reward=best_eval,
        **run_record(out, feature_names(extras)),
    )  # fmt: skip
    manifest.write(out / "manifest.json")
    if config.verbose:
        print(f"trained {plan['name']}: {model.num_timesteps} steps in {wall_s:.0f} s -> {out}", flush=True)
    return manifest
