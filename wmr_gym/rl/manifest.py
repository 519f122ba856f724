"""A run folder's manifest: one versioned schema, written and read here only.

    manifest = RunManifest.read(run_dir / "manifest.json")     # any manifest agents/train.py ever wrote
    manifest.write(run_dir / "manifest.json")

Schema 2 (``schema_version: 2``) is what ``wmr_gym.rl.training`` writes. Manifests without a version are schema 1,
what 0.1 wrote (the shipped agents): the same fields, read as they are. An rl-zoo3 run folder has no manifest; its
``config.yml`` and ``args.yml`` are read into the same dataclass (``RunManifest.from_zoo``). Reading checks every
field's type and names the field that is wrong, so a bad manifest fails at load, not at ``predict``.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import uuid
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

SCHEMA_VERSION = 2
ALGORITHMS = ("ppo", "sac")  # the algorithms a run folder may hold: the one table of them (algorithm_class)


def algorithm_class(algo: str) -> Any:
    """The SB3 class of ``algo`` (one of ``ALGORITHMS``); ValueError naming it otherwise."""
    if algo not in ALGORITHMS:
        raise ValueError(f"algo must be one of {list(ALGORITHMS)}, got {algo!r}")
    import stable_baselines3

    return getattr(stable_baselines3, algo.upper())
RUN_FILES = ("model.zip", "vecnormalize.pkl")  # the pickled files (SB3's): read only when trusted
DATA_FILES = ("policy.pt", "policy.json", "normalizer.npz")  # the same policy as data (wmr_gym.rl.run_files)
BASE_FEATURES = ("x_e", "y_e", "theta_e", "v_r", "w_r")


def repository_relative(text: str) -> str:
    """``text`` (a path or a command line) with every absolute path below the repository (or the current folder)
    written relative to it: a manifest records what was run, not the folders of the machine that ran it."""
    roots = {str(Path.cwd().resolve()), str(Path(__file__).resolve().parents[2])}
    for root in sorted(roots, key=len, reverse=True):
        text = text.replace(root.rstrip("/") + "/", "")
    return text


def run_command() -> str:
    """The command line of this process as a manifest records it: ``python`` and its arguments, repository paths
    relative."""
    import sys

    return repository_relative(" ".join([Path(sys.executable).name, *sys.argv]))


def file_sha256(path: Path) -> str:
    """The SHA-256 of a file, hex: what a run's manifest records of its model and statistics."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


@dataclass
class RunManifest:
    """What a run folder records about itself.

    The fields load_policy relies on: ``algo`` ("ppo" or "sac"), ``env_id`` and ``env_kwargs`` (the env it trained
    in), ``residual`` (the ResidualControl arguments, or None), ``residual_base_gains`` (the base law's gains at
    training time), ``observation_features`` (the observation layout, one name per entry), ``normalized`` (whether
    a VecNormalize file belongs to it), ``files`` (SHA-256 of model.zip and vecnormalize.pkl; None for rl-zoo3
    runs, which record none) and ``model_file``/``statistics_file`` (their names in the folder). The rest documents
    the run: budget, seed, wall time, code and package versions, the command, evaluations.
    """

    name: str
    algo: str
    env_id: str = "WMRTrackRandom-v0"
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    residual: dict[str, Any] | None = None
    residual_base_gains: dict[str, float] | None = None
    observation: list[str] = field(default_factory=lambda: list(BASE_FEATURES))
    observation_features: list[str] | None = None
    normalized: bool = False
    files: dict[str, str] | None = None
    model_file: str = "model.zip"
    statistics_file: str = "vecnormalize.pkl"
    n_envs: int | None = None
    timesteps: int | None = None
    wall_time_s: float | None = None
    seed: int | None = None
    validation: dict[str, Any] | None = None
    eval: dict[str, Any] | None = None  # schema 1's first runs: the evaluation episodes, before "validation"
    checkpoint: str = "final"
    config_file: str | None = None
    hyperparameters: dict[str, Any] = field(default_factory=dict)
    git_commit: str | None = None
    packages: dict[str, str | None] = field(default_factory=dict)
    python: str | None = None
    command: str | None = None
    date: str | None = None
    interrupted: bool = False
    final_eval_mean_reward: float | None = None
    best_eval_mean_reward: float | None = None
    run_id: str | None = None
    schema_version: int = SCHEMA_VERSION
    source: str = "agents/train.py"  # or "rl-zoo3"

    # field -> the types its JSON value may have (None allowed where the default is None)
    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            allowed = _TYPES[f.name]
            if value is None and f.default is None:
                continue
            if not isinstance(value, allowed) or (isinstance(value, bool) and bool not in _as_tuple(allowed)):
                names = " or ".join(t.__name__ for t in _as_tuple(allowed))
                raise ValueError(f"manifest field {f.name!r} must be {names}, got {type(value).__name__} {value!r}")
        if self.algo not in ALGORITHMS:
            raise ValueError(f"manifest field 'algo' must be one of {list(ALGORITHMS)}, got {self.algo!r}")
        for name in ("observation", "observation_features"):
            entries = getattr(self, name)
            if entries is not None and not all(isinstance(e, str) for e in entries):
                raise ValueError(f"manifest field {name!r} must be a list of names, got {entries!r}")

    @property
    def features(self) -> tuple[str, ...] | None:
        """The observation layout, one name per entry, or None where the manifest does not record it."""
        return None if self.observation_features is None else tuple(self.observation_features)

    @classmethod
    def from_dict(cls, data: Any, where: str = "manifest") -> RunManifest:
        """A manifest from its JSON object (schema 1 or 2); ValueError naming the field that is wrong."""
        if not isinstance(data, dict):
            raise ValueError(f"{where} must hold a JSON object, got {type(data).__name__}")
        version = data.get("schema_version", 1)
        if version not in (1, SCHEMA_VERSION):
            raise ValueError(f"{where}: schema_version must be 1 or {SCHEMA_VERSION}, got {version!r}")
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ValueError(f"{where}: unknown fields {unknown} (a manifest has {sorted(known)})")
        for required in ("name", "algo"):
            if required not in data:
                raise ValueError(f"{where}: the field {required!r} is missing")
        try:
            return cls(**{**data, "schema_version": version})
        except ValueError as exc:
            raise ValueError(f"{where}: {exc}") from None

    @classmethod
    def read(cls, path: Path) -> RunManifest:
        """The manifest in ``path`` (manifest.json)."""
        try:
            data = json.loads(Path(path).read_text())
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise ValueError(f"cannot read the run's manifest {path}: {exc}") from exc
        return cls.from_dict(data, str(path))

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    def write(self, path: Path) -> Path:
        Path(path).write_text(json.dumps(self.to_dict(), indent=2, default=str))
        return Path(path)

    @classmethod
    def from_zoo(cls, run_dir: Path, config: dict, args: dict, residual: dict | None) -> RunManifest:
        """The manifest of an rl-zoo3 run folder (``logs/<algo>/<env_id>_<n>``), from its config.yml and args.yml
        (the command line's env_kwargs override the config's)."""
        run_dir = Path(run_dir)
        env_id = run_dir.name.rsplit("_", 1)[0]
        env_kwargs = {**dict(config.get("env_kwargs") or {}), **dict(args.get("env_kwargs") or {})}
        algo = args.get("algo") or run_dir.parent.name
        return cls(
            name=f"{algo}_{run_dir.name}", algo=algo, env_id=env_id, env_kwargs=env_kwargs, residual=residual,
            observation=[*BASE_FEATURES, *env_kwargs.get("extra_observations", [])],
            normalized=bool(config.get("normalize")) and str(config.get("normalize")) != "False",
            model_file=f"{env_id}.zip", statistics_file=f"{env_id}/vecnormalize.pkl", source="rl-zoo3",
        )  # fmt: skip


def _as_tuple(types: Any) -> tuple[type, ...]:
    return types if isinstance(types, tuple) else (types,)


_TYPES: dict[str, Any] = {
    "name": str, "algo": str, "env_id": str, "env_kwargs": dict, "residual": dict, "residual_base_gains": dict,
    "observation": list, "observation_features": list, "normalized": bool, "files": dict, "model_file": str,
    "statistics_file": str, "n_envs": int, "timesteps": int, "wall_time_s": (int, float), "seed": int,
    "validation": dict, "eval": dict, "checkpoint": str, "config_file": str, "hyperparameters": dict, "git_commit": str,
    "packages": dict, "python": str, "command": str, "date": str, "interrupted": bool,
    "final_eval_mean_reward": (int, float), "best_eval_mean_reward": (int, float), "run_id": str,
    "schema_version": int, "source": str,
}  # fmt: skip


def run_record(out: Path, observation_features: tuple[str, ...]) -> dict[str, Any]:
    """What a run folder records about itself for ``load_policy`` to check: a run id, the observation layout and
    the checksum of each of its files."""
    out = Path(out)
    return {
        "run_id": uuid.uuid4().hex,
        "observation_features": list(observation_features),
        "normalized": (out / "vecnormalize.pkl").exists(),
        "files": {name: file_sha256(out / name) for name in (*RUN_FILES, *DATA_FILES) if (out / name).exists()},
    }
