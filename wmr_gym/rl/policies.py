"""Loading any policy of the comparison by name: the classical controllers, or a trained SB3 run.

    policy = load_policy("smc")                               # or "kanayama", "mpc"
    policy = load_policy("smc_tuned")                         # the gains of baselines/tune.py (validation set)
    policy = load_policy("residual_ppo_tuned_frames")         # a shipped agent by name: its seed 0 (seed=k: seed k)
    policy = load_policy("path/to/run")                      # a run folder: manifest.json and its data files
    policy = load_policy("smc", env=env)                      # bound to that env's robot (its command limits)

Every policy has ``predict(obs) -> (actions, None)`` on raw (unnormalised) WMRTrack observations, single or
batched, ``env_kwargs`` (what the env must add to its observation for it), ``observed`` (a description of its
inputs, for the comparison tables) and ``bind(env)``: it takes the env's command limits (and, for the MPC, its
reference preview). ``wmr_gym.experiments.rollouts`` binds a policy to each env it runs it in; unbound, a policy assumes
the nominal robot (``RobotParams()``). The MPC cannot act unbound.
"""

from __future__ import annotations

import difflib
import pickle
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from wmr_gym.controllers import MPCController, TrackingController
from wmr_gym.controllers.base import env_command_limits
from wmr_gym.controllers.registry import (
    REGISTRY,
    ControllerEntry,
    controller_entry,
    tuned_controller,  # noqa: F401  (re-exported)
)
from wmr_gym.controllers.tuned import TUNED_GAINS  # noqa: F401  (re-exported)
from wmr_gym.envs.observation import feature_names
from wmr_gym.model.checks import boolean, refuse_masked, whole
from wmr_gym.model.params import RobotParams
from wmr_gym.rl.manifest import DATA_FILES, RUN_FILES, RunManifest, algorithm_class, file_sha256, run_record  # noqa: F401
from wmr_gym.rl.residual import (
    ResidualSpec,
    agent_observation,
    ahead_index,
    base_law,
    base_observation,
    compose,
    env_action,
)
from wmr_gym.rl.run_files import read_safe_files, run_file

OBSERVATION_KWARGS = ("extra_observations",)  # the env arguments a trained agent's observation layout depends on


def policy_names() -> tuple[str, ...]:
    """The names load_policy takes: every registered controller (``wmr_gym.controllers.registry``)."""
    return tuple(REGISTRY)


def _nominal_limits() -> tuple[float, float]:
    params = RobotParams()
    return params.max_linear_speed_m_per_s, params.max_angular_speed_rad_per_s


def env_features(env: Any) -> tuple[str, ...] | None:
    """The names of the observation entries a WMRTrack env (single, vector or SB3 VecEnv) makes, or None."""
    features = getattr(getattr(env, "unwrapped", env), "observation_features", None)
    if features is None and hasattr(env, "get_attr"):
        features = env.get_attr("observation_features")[0]
    return None if features is None else tuple(features)


class ClassicalPolicy:
    """A TrackingController, normalising its actions with the command limits of the env it is bound to."""

    def __init__(self, name: str, controller: TrackingController) -> None:
        self.name = name
        self.entry: ControllerEntry | None = REGISTRY.get(name)  # what the export and the tables read of it
        self.controller = controller.with_limits(*_nominal_limits())
        self.env_kwargs: dict[str, Any] = {}
        self.observed = "error state (10) + reference velocities"
        # a law that reads the reference ahead (ControllerEntry.reads_ahead) needs the env to observe it
        self.ahead: int | None = None
        if self.entry is not None and self.entry.reads_ahead:
            self.env_kwargs = {"extra_observations": ("reference_ahead",)}
            self.ahead = len(feature_names(()))  # right after the default observation
            self.observed += " + v_r and w_r 0.2 s ahead"

    def bind(self, env: Any) -> ClassicalPolicy:
        """Use ``env``'s command limits (what action +-1 stands for on its robot); returns self."""
        self.controller.with_limits(*env_command_limits(env))
        if self.ahead is not None:
            features = env_features(env)
            if features is not None:
                try:
                    self.ahead = ahead_index(tuple(features), True, self.name)
                except ValueError as exc:
                    raise ValueError(f"{exc}: make the env with **policy.env_kwargs") from exc
        return self

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        return self.controller.predict(base_observation(observation, self.ahead), state, episode_start, deterministic)


class MPCPolicy:
    """The MPC of ``wmr_gym.controllers.mpc``, built for each env it is bound to (it reads the env's preview)."""

    def __init__(self, name: str = "mpc", **options: Any) -> None:
        self.name = name
        self.options = options
        self.controller: MPCController | None = None
        self.env_kwargs: dict[str, Any] = {}
        self.observed = "error state (10) + reference velocities + the reference over its 1.5 s horizon"

    def bind(self, env: Any) -> MPCPolicy:
        """A fresh MPC for ``env`` (its robot, limits and reference preview); returns self."""
        self.controller = MPCController.for_env(env, **self.options)
        return self

    @property
    def stats(self) -> dict[str, Any]:
        """The bound controller's solver statistics (solves, fallbacks, solve times)."""
        return {} if self.controller is None else self.controller.stats

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        if self.controller is None:
            raise ValueError("the MPC policy is not bound to an env: call policy.bind(env) or load_policy('mpc', env)")
        return self.controller.predict(observation, state, episode_start, deterministic)


def residual_options(run: dict[str, Any]) -> dict[str, Any] | None:
    """The ResidualControl arguments (scale, fade_m) of an rl-zoo3 ``env_wrapper`` entry, if there is one."""
    for entry in run.get("env_wrapper") or []:
        if isinstance(entry, dict) and any(name.endswith("ResidualControl") for name in entry):
            kwargs = dict(next(iter(entry.values())) or {})
            scale = kwargs.get("scale", 0.3)
            kwargs["scale"] = tuple(float(x) for x in scale) if isinstance(scale, (list, tuple)) else float(scale)
            return kwargs
    return None


def is_zoo_run(path: Path) -> bool:
    """Whether ``path`` is a run folder of rl-zoo3 (``logs/<algo>/<env_id>_<n>``: <env_id>.zip, <env_id>/)."""
    env_id = Path(path).name.rsplit("_", 1)[0]
    return (Path(path) / f"{env_id}.zip").exists() and (Path(path) / env_id / "config.yml").exists()


def _zoo_yaml(path: Path) -> Any:
    """rl-zoo3's YAML files, which tag their mappings as OrderedDicts: read them without running any other code."""
    import yaml

    def ordered_dict(loader, node):
        return dict(loader.construct_sequence(node.value[0], deep=True)) if node.value else {}

    from wmr_gym.rl.run_files import load_yaml

    tag = "tag:yaml.org,2002:python/object/apply:collections.OrderedDict"
    try:
        return load_yaml(Path(path).read_text(), str(path), {tag: ordered_dict})
    except (OSError, yaml.YAMLError) as exc:
        raise ValueError(f"cannot read the rl-zoo3 file {path}: {exc}") from exc


def zoo_manifest(run_dir: Path) -> RunManifest:
    """The manifest of an rl-zoo3 run folder, from its config.yml (hyperparameters, env_kwargs, env_wrapper) and
    args.yml (algo, env, env_kwargs given on the command line, which override the config's)."""
    run_dir = Path(run_dir)
    env_id = run_dir.name.rsplit("_", 1)[0]
    config = _zoo_yaml(run_dir / env_id / "config.yml") or {}
    args = _zoo_yaml(run_dir / env_id / "args.yml") if (run_dir / env_id / "args.yml").exists() else {}
    try:
        return RunManifest.from_zoo(run_dir, dict(config), dict(args or {}), residual_options(config))
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{run_dir}: not a run folder load_policy can read: {exc}") from None


class SB3Policy:
    """A trained SB3 model with its VecNormalize observation statistics, optionally residual on the SMC.

    The run folder must be intact: its manifest's checksums must match model.zip and vecnormalize.pkl (a missing
    or swapped statistics file is refused, since the policy would then act on differently scaled inputs), and the
    env it is bound to must produce the observation layout it was trained on.
    """

    def __init__(self, run_dir: Path, trusted: bool = False) -> None:
        run_dir = Path(run_dir)
        manifest = self._read_manifest(run_dir)
        self.trusted = trusted
        self.model, self.normalizer = self._load_network(run_dir, manifest, trusted)
        self.name = manifest.name
        self.manifest = manifest
        # what the env must add to its observation for this agent; the rest of the training env's arguments (its
        # reference, say) describe where it trained, not what it observes, and do not follow it into evaluation
        self.env_kwargs = {k: v for k, v in manifest.env_kwargs.items() if k in OBSERVATION_KWARGS}
        extras = tuple(self.env_kwargs.get("extra_observations", ()))
        self.observation_features = manifest.features or feature_names(extras)
        expected = self.model.observation_space.shape
        if expected != (len(self.observation_features),):
            raise ValueError(f"{run_dir}: the model takes observations of shape {expected}, but the manifest "
                             f"describes {len(self.observation_features)} features")  # fmt: skip
        # how the action composes with a base law, for a residual agent; where the base reads the velocities ahead
        self.residual, self.base, self.base_ahead = self._residual(run_dir, manifest, self.observation_features)
        self._frames = self.residual.frames if self.residual else (False, False)  # the agent's frames
        base = self.residual.controller if self.residual else "smc"
        base_name = REGISTRY[base].label if base in REGISTRY else base
        frames = zip(("travel", "speed"), self._frames, strict=True)
        frame = "".join(f", in the {name} frame" for name, on in frames if on)
        inputs = ", ".join(manifest.observation)
        self.observed = f"{inputs}" + (f" (residual on {base_name}{frame})" if self.base else "")

    @staticmethod
    def _read_manifest(run_dir: Path) -> RunManifest:
        """The run's manifest (agents/train.py's, or rl-zoo3's made up from its files), its files checked."""
        if run_dir.is_symlink() and run_dir.resolve().parent != run_dir.absolute().parent.resolve():
            raise ValueError(f"{run_dir} is a symlink to {run_dir.resolve()}, another folder's run: give that folder "
                             "itself")  # fmt: skip
        if (run_dir / "manifest.json").exists():  # agents/train.py
            manifest = RunManifest.read(run_file(run_dir, "manifest.json", "manifest"))
        else:  # rl-zoo3
            manifest = zoo_manifest(run_dir)
        if manifest.source == "rl-zoo3":  # rl-zoo3 records no checksums: only the statistics' presence is checked
            normalizer = run_dir / manifest.statistics_file
            if manifest.normalized and not normalizer.exists():
                raise ValueError(f"{run_dir} was trained with VecNormalize but {normalizer} is missing")
        else:
            SB3Policy._check_files(run_dir, manifest)
        return manifest

    @staticmethod
    def _load_network(run_dir: Path, manifest: RunManifest, trusted: bool) -> tuple[Any, Any]:
        """(the model, its observation normaliser or None): from the data files, or with ``trusted`` the pickles."""
        if trusted and not (run_dir / manifest.model_file).exists():
            raise ValueError(f"{run_dir} is a data-only copy (no {manifest.model_file}): trusted=True reads the "
                             "pickled model to continue training, so use the repository's run folder")  # fmt: skip
        if (run_dir / "policy.pt").exists() and (run_dir / "policy.json").exists() and not trusted:
            policy, normalizer = read_safe_files(run_dir)  # data only: nothing is unpickled
            if manifest.normalized and normalizer is None:
                raise ValueError(f"{run_dir} was trained with VecNormalize but its normalizer.npz is missing")
            if normalizer is not None and normalizer.norm_obs != manifest.normalized:
                raise ValueError(f"{run_dir}: normalizer.npz says norm_obs={normalizer.norm_obs}, but the "
                                 f"manifest says normalized={manifest.normalized}")  # fmt: skip
            return _LoadedModel(policy), normalizer
        if trusted:
            model, normalizer = SB3Policy._load_pickled(run_dir, manifest)
            if manifest.normalized and normalizer is None:
                raise ValueError(f"{run_dir} was trained with VecNormalize but its {manifest.statistics_file} is "
                                 "missing")  # fmt: skip
            return model, normalizer
        raise ValueError(
            f"{run_dir} holds its policy only as pickled files (model.zip, vecnormalize.pkl), and loading them "
            "can run any code their author chose: load it with trusted=True if you trust where it came from "
            f"(then python -m wmr_gym.rl.convert {run_dir} writes the data files that load without it)"
        )

    @staticmethod
    def _residual(run_dir: Path, manifest: RunManifest,
                  features: tuple[str, ...]) -> tuple[ResidualSpec | None, TrackingController | None, int | None]:
        """(the ResidualSpec, the base law with the gains it trained on, where the base reads ahead), or three Nones
        for a plain agent."""
        if not manifest.residual:
            return None, None, None
        recorded = manifest.residual_base_gains  # agents/train.py records the gains it trained on
        try:
            residual = ResidualSpec.from_mapping(manifest.residual)
            law = base_law(residual.controller)
            if recorded is not None:
                law = type(law)(**recorded)
            ahead = ahead_index(features, residual.base_ahead)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{run_dir / 'manifest.json'}: bad residual base: {exc}") from exc
        return residual, law.with_limits(*_nominal_limits()), ahead

    @staticmethod
    def _load_pickled(run_dir: Path, manifest: RunManifest) -> tuple[Any, Any]:
        """(the SB3 model, the VecNormalize or None) from model.zip and vecnormalize.pkl: cloudpickle and pickle,
        so only for trusted folders (continuing training needs the whole model, optimiser state included)."""
        model_path = run_file(run_dir, manifest.model_file, "model_file")
        cls = algorithm_class(manifest.algo)
        try:
            model = cls.load(model_path, device="cpu")
            model.policy.set_training_mode(False)  # once, instead of at every predict
        except Exception as exc:  # a truncated or foreign zip: SB3 and zipfile raise many kinds
            raise ValueError(f"cannot load {model_path} as a {manifest.algo} model: {exc}") from exc
        if not isinstance(model, cls):
            raise ValueError(f"{model_path} holds a {type(model).__name__} model, but the manifest says "
                             f"algo={manifest.algo!r}")  # fmt: skip
        normalizer = None
        statistics = run_dir / manifest.statistics_file
        if statistics.exists() or statistics.is_symlink():
            statistics = run_file(run_dir, manifest.statistics_file, "statistics_file")
            try:
                with open(statistics, "rb") as f:
                    normalizer = pickle.load(f)  # noqa: S301  (trusted: a VecNormalize without its venv)
            except Exception as exc:
                raise ValueError(f"cannot read the normalisation statistics {statistics}: {exc}") from exc
        return model, normalizer

    @staticmethod
    def _check_files(run_dir: Path, manifest: RunManifest) -> None:
        recorded = manifest.files
        statistics = (run_dir / "vecnormalize.pkl", run_dir / "normalizer.npz")
        if manifest.normalized and not any(path.exists() for path in statistics):
            raise ValueError(f"{run_dir} was trained with VecNormalize but its vecnormalize.pkl is missing")
        if recorded is None:
            warnings.warn(f"{run_dir}/manifest.json records no checksums: its files cannot be checked", stacklevel=4)
            return
        # a data-only copy (the wheel's agents) leaves the pickled files out: its data files are all there
        data_only = "policy.pt" in recorded and all((run_dir / n).exists() for n in DATA_FILES if n in recorded)
        for named, value in (("model_file", manifest.model_file), ("statistics_file", manifest.statistics_file)):
            if (run_dir / value).exists() or (run_dir / value).is_symlink():  # inside the folder, a regular file
                run_file(run_dir, value, named)
        for name in (*RUN_FILES, *DATA_FILES):
            SB3Policy._check_file(run_dir, name, recorded, optional=data_only and name in RUN_FILES)

    @staticmethod
    def _check_file(run_dir: Path, name: str, recorded: dict[str, str], optional: bool) -> None:
        """One of the run's files: inside the folder and regular, present where the manifest records it (unless
        ``optional``), recorded where present, and the file the run saved (its SHA-256)."""
        path = run_dir / name
        if path.exists() or path.is_symlink():
            run_file(run_dir, name)
        if name in recorded and not path.exists() and not optional:
            raise ValueError(f"{path} is missing (the manifest records it)")
        if path.exists() and name not in recorded:
            raise ValueError(f"{path} is not part of this run (the manifest records no such file)")
        if path.exists() and file_sha256(path) != recorded[name]:
            raise ValueError(f"{path} is not the file this run saved (its checksum differs from the manifest's): "
                             "copied from another run, or changed since")  # fmt: skip

    def bind(self, env: Any) -> SB3Policy:
        """Use ``env``'s command limits for the SMC a residual agent corrects, after checking that ``env`` makes
        the observations this agent was trained on; returns self."""
        features = env_features(env)
        if features is not None and tuple(features) != self.observation_features:
            raise ValueError(
                f"the env's observation is {list(features)}, but {self.name} was trained on "
                f"{list(self.observation_features)}: make the env with **policy.env_kwargs"
            )
        if self.base is not None:
            self.base.with_limits(*env_command_limits(env))
        return self

    def _network_action(self, normalised: np.ndarray, deterministic: bool) -> np.ndarray:
        """SB3's BasePolicy.predict, step for step and so bit for bit, without its per-call mode switch and checks
        (half the cost of an evaluation step with a batch of robots)."""
        import torch

        policy = self.model.policy
        batch = np.asarray(normalised).reshape((-1, *policy.observation_space.shape))
        with torch.no_grad():
            actions = policy._predict(torch.as_tensor(batch), deterministic=deterministic)
        actions = actions.cpu().numpy().reshape((-1, *policy.action_space.shape))
        if policy.squash_output:
            actions = policy.unscale_action(actions)
        else:
            actions = np.clip(actions, policy.action_space.low, policy.action_space.high)
        return actions[0] if np.ndim(normalised) == 1 else actions

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        refuse_masked("observation", observation)
        obs = np.asarray(observation, dtype=np.float32)
        if obs.ndim not in (1, 2) or obs.shape[-1] != len(self.observation_features):
            raise ValueError(f"{self.name} takes observations of {len(self.observation_features)} features "
                             f"({', '.join(self.observation_features)}), one (d,) or a batch (N, d), got shape "
                             f"{obs.shape}")  # fmt: skip
        if not np.all(np.isfinite(obs)):
            raise ValueError("observation must be finite (no NaN or inf entries)")
        seen = agent_observation(obs, self.observation_features, *self._frames)
        normalised = self.normalizer.normalize_obs(seen) if self.normalizer is not None else seen
        action = self._network_action(normalised, deterministic)
        if self.base is not None and self.residual is not None:
            action = env_action(action, obs, *self._frames)
            residual = self.residual
            base = self.base.predict(base_observation(obs, self.base_ahead))[0]
            action = compose(base, action, residual.scale, obs, residual.fade_m, residual.fade_start_m)
        return np.asarray(action, dtype=np.float32), state


class _LoadedModel:
    """What SB3Policy reads of a model loaded from data files: its policy network and observation space."""

    def __init__(self, policy: Any) -> None:
        self.policy = policy
        self.observation_space = policy.observation_space


# the shipped agents (the zoo): wmr_gym/agents/<agent>/seed_<k>/, in a clone and in the wheel (its data files)
AGENTS = Path(__file__).resolve().parents[1] / "agents"
DEFAULT_SEED = 0  # the seed an agent's name gives when none is asked for


def agent_index() -> list[dict[str, Any]]:
    """The index of shipped agents (name, description, seeds, budget, scores): wmr_gym/agents/index.json."""
    import json

    index = AGENTS / "index.json"
    return list(json.loads(index.read_text())["agents"]) if index.exists() else []


def retired_agents() -> dict[str, dict[str, Any]]:
    """name -> the record of an agent whose weights were retired (its config, seeds, commands, scores and the
    commit that holds its weights): wmr_gym/agents/index.json's ``retired``."""
    import json

    index = AGENTS / "index.json"
    return {a["name"]: a for a in json.loads(index.read_text()).get("retired", [])} if index.exists() else {}


def agent_folder(name: str) -> Path | None:
    """The folder of a shipped agent by name, or None."""
    folder = AGENTS / name
    return folder if name and "/" not in name and folder.is_dir() and agent_seeds(folder) else None


def agent_seeds(folder: Path) -> list[int]:
    """The training seeds of an agent folder (its seed_<k>/ run folders), sorted."""
    return sorted(int(p.parent.name.split("_")[1]) for p in Path(folder).glob("seed_*/manifest.json")
                  if p.parent.name.split("_")[1].isdigit())  # fmt: skip


def shipped_agents() -> list[str]:
    """The names of the shipped agents (the folders of wmr_gym/agents/ that have training seeds), sorted."""
    return sorted(p.name for p in AGENTS.iterdir() if agent_seeds(p)) if AGENTS.is_dir() else []


def _agent_run(folder: Path, seed: int | None) -> Path:
    """The run folder of ``seed`` (the default seed if None) of an agent folder."""
    seeds = agent_seeds(folder)
    chosen = DEFAULT_SEED if seed is None else whole("seed", seed, 0)  # 3.0 is seed 3, as evaluate's seeds
    if chosen not in seeds:
        raise ValueError(f"seed must be one of the agent {folder.name}'s training seeds {seeds}, got {seed!r}")
    return folder / f"seed_{chosen}"


def unknown_policy_message(spec: Any) -> str:
    """The error for a policy ``load_policy`` cannot find: the name and the closest match first (or, for a retired
    agent, where its weights and its recipe are), then what a policy may be (``wmr-gym list`` names them all)."""
    close = difflib.get_close_matches(str(spec), [*policy_names(), *shipped_agents()], n=1)
    first = f"unknown policy {str(spec)!r}" + (f" (did you mean {close[0]!r}?)" if close else "")
    retired = retired_agents().get(str(spec))
    if retired is not None:
        first = (f"{spec!r} is a retired agent: its weights left the tree and are kept in the repository's history "
                 f"({retired['weights']}); its config {retired['config_file']} and the command of every seed are in "
                 f"wmr_gym/agents/index.json, and retraining rebuilds it")
    return (f"{first}; a policy is a controller {list(policy_names())}, a shipped agent's name (wmr-gym list "
            "agents), an agent folder of seed_<k>/ runs, or a run folder of agents/train.py or rl-zoo3")


def _check_load_arguments(spec: Any, env: Any) -> None:
    """``load_policy``'s refusals of a spec that is no name or path, of an env given as a string, and of a name
    longer than any folder's."""
    if not isinstance(spec, (str, Path)) and not hasattr(spec, "__fspath__"):  # never a number or a model
        raise TypeError(f"policy must be a name or a run folder (a str or a path), got {spec!r} of type "
                        f"{type(spec).__name__}")
    if env is not None and isinstance(env, (str, bytes)):
        raise TypeError(f"env must be an environment (gym.make({env!r}, **policy.env_kwargs)) or None, got the "
                        f"string {env!r}")  # fmt: skip
    if len(str(spec)) > 4096 or any(len(part) > 255 for part in Path(spec).parts):
        raise ValueError(f"policy must be a name or a run folder, got a name of {len(str(spec))} characters (a "
                         "folder's name has at most 255)")  # fmt: skip


def _run_path(spec: str | Path, seed: int | None) -> Path:
    """The folder ``spec`` names: a shipped agent's or an agent folder's run of ``seed`` (its default seed if None),
    else the path itself."""
    path = Path(spec)
    folder = agent_folder(spec) if isinstance(spec, str) and not path.exists() else None
    if folder is not None:
        return _agent_run(folder, seed)
    if seed is not None or (path.is_dir() and not (path / "manifest.json").exists() and agent_seeds(path)):
        if not agent_seeds(path):
            raise ValueError(f"seed is for an agent (a name or a folder of seed_<k>/ runs), and {spec!r} is not one")
        return _agent_run(path, seed)
    return path


def load_policy(
    spec: str | Path, env: Any = None, trusted: bool = False, seed: int | None = None
) -> ClassicalPolicy | MPCPolicy | SB3Policy:
    """``"smc"``, ``"kanayama"``, their tuned gains ``"smc_tuned"`` and ``"kanayama_tuned"``, ``"mpc"``, a shipped
    agent by name (``"residual_ppo_tuned_frames"``: its seed ``seed``, 0 by default), an agent folder of seed_<k>/
    runs (the same), or a run folder written by agents/train.py or by rl-zoo3 (a folder that is itself a run is
    that run: ``"ppo"`` is the ten-seed agent's seed 0, ``wmr_gym/agents/ppo/seed_3`` its seed 3); bound to
    ``env`` if given. A run
    folder is read from its data files (``wmr_gym.rl.run_files``: nothing is unpickled); ``trusted=True`` reads its
    pickled model.zip and vecnormalize.pkl instead, which can run code: only for folders you trust."""
    policy: ClassicalPolicy | MPCPolicy | SB3Policy
    trusted = boolean("trusted", trusted)  # a truthy string must not opt into unpickling
    _check_load_arguments(spec, env)
    path = _run_path(spec, seed)
    if isinstance(spec, str) and spec in REGISTRY:
        entry = controller_entry(spec)
        policy = MPCPolicy(spec) if entry.planner else ClassicalPolicy(spec, entry.build())
    elif (path / "manifest.json").exists() and ((path / "model.zip").exists() or (path / "policy.pt").exists()):
        policy = SB3Policy(path, trusted)
    elif is_zoo_run(path):
        policy = SB3Policy(path, trusted)
    else:
        raise ValueError(unknown_policy_message(spec))
    return policy if env is None else policy.bind(env)
