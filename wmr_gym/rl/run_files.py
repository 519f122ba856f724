"""Run folders as data: a trained policy's weights, architecture and normaliser in files that loading never executes.

    python -m wmr_gym.rl.convert agents/pretrained/ppo/seed_0 ...     # write them for runs you trust

SB3's ``model.zip`` holds cloudpickled objects and ``vecnormalize.pkl`` is a pickle: loading either can run any code
the file's author chose. Beside them a run folder holds:

* ``policy.pt``: the policy network's ``state_dict``, read with ``torch.load(weights_only=True)`` (tensors only);
* ``policy.json``: its class (an SB3 policy from an allowlist) and constructor arguments as plain JSON, classes by
  name from allowlists (activations, the optimiser, the features extractor), the spaces as bounds;
* ``normalizer.npz``: VecNormalize's observation statistics (mean, var, epsilon, clip_obs), read with
  ``np.load(allow_pickle=False)``.

``load_policy`` reads these by default; the pickled files are read only with ``trusted=True`` (to continue training,
or for a run folder from before these files, such as rl-zoo3's). The policy built from them acts bit for bit as
the one SB3 loads (the same class, arguments and weights).
"""

from __future__ import annotations

import json
import os
import stat
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

POLICY_CLASSES = ("ActorCriticPolicy", "SACPolicy")
# torch activations by name: the allowlist of policy.json, and of the configs' policy_kwargs (rl.training)
ACTIVATIONS = ("Tanh", "ReLU", "ELU", "LeakyReLU", "SiLU", "GELU", "Sigmoid", "Identity")
OPTIMIZERS = ("Adam", "AdamW", "RMSprop", "SGD")
EXTRACTORS = ("FlattenExtractor",)
MAX_FILE_BYTES = 256 * 2**20  # the largest file a run folder may hold (the shipped ones are under 2 MiB)
MAX_LAYER_WIDTH = 4096  # policy.json's net_arch: a layer's width, and how many layers
MAX_LAYERS = 16


def run_file(run_dir: Path, name: str, what: str = "file") -> Path:
    """``run_dir / name`` once it is safe to read: ``name`` resolves (symlinks followed) inside ``run_dir``, and it
    is a regular file of at most ``MAX_FILE_BYTES`` (a named pipe would hang the reader, /dev/zero fill memory).
    ValueError naming the file otherwise; FileNotFoundError if it does not exist."""
    run_dir = Path(run_dir)
    path = run_dir / name
    if Path(name).is_absolute() or not path.resolve().is_relative_to(run_dir.resolve()):
        raise ValueError(f"{run_dir}: the {what} {name!r} lies outside the run folder (a run folder's files must "
                         "be inside it, symlinks included)")  # fmt: skip
    try:
        info = os.stat(path)
    except FileNotFoundError:
        raise
    except OSError as exc:
        raise ValueError(f"cannot read the {what} {path}: {exc.strerror or exc}") from None
    if not stat.S_ISREG(info.st_mode):
        raise ValueError(f"the {what} {path} is not a regular file (a pipe, device or folder is not read)")
    if info.st_size > MAX_FILE_BYTES:
        raise ValueError(f"the {what} {path} is {info.st_size / 2**20:.0f} MiB, more than a run folder's file may be "
                         f"({MAX_FILE_BYTES // 2**20} MiB)")  # fmt: skip
    return path


def read_json(path: Path, what: str) -> Any:
    """The JSON in ``path`` (checked with ``run_file`` by the caller); ValueError naming it if it cannot be read,
    is not JSON or is nested too deeply to parse."""
    try:
        return json.loads(Path(path).read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError, RecursionError) as exc:
        reason = "nested too deeply" if isinstance(exc, RecursionError) else exc
        raise ValueError(f"cannot read the {what} {path}: {reason}") from None


MAX_YAML_ALIASES = 100  # a config's aliases (&anchor / *alias), and the nodes it expands to
MAX_YAML_NODES = 100_000


def load_yaml(text: str, where: str, constructors: dict[str, Any] | None = None) -> Any:
    """YAML with SafeLoader's types only (and ``constructors``: tag -> function), refusing a document with more than
    ``MAX_YAML_ALIASES`` aliases or one that expands to more than ``MAX_YAML_NODES`` nodes (a "billion laughs"
    document nests aliases to expand exponentially) before it is constructed. ValueError naming ``where``."""
    import yaml

    class Loader(yaml.SafeLoader):
        pass

    for tag, function in (constructors or {}).items():
        Loader.add_constructor(tag, function)
    loader = Loader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        sizes: dict[int, int] = {}

        def expanded(n: Any) -> int:  # nodes reached, an alias counted as often as it is used
            if id(n) in sizes:
                return sizes[id(n)]
            children = n.value if isinstance(n, yaml.SequenceNode) else (
                [x for pair in n.value for x in pair] if isinstance(n, yaml.MappingNode) else [])  # fmt: skip
            sizes[id(n)] = 1 + sum(expanded(c) for c in children)
            return sizes[id(n)]

        total = expanded(node)
        aliases = sum(1 for n in _yaml_nodes(node) if n[1])
        if aliases > MAX_YAML_ALIASES or total > MAX_YAML_NODES:
            raise ValueError(f"{where}: the YAML uses {aliases} aliases and expands to {total} nodes (at most "
                             f"{MAX_YAML_ALIASES} and {MAX_YAML_NODES}): refused before it is read")  # fmt: skip
        return loader.construct_document(node)
    except RecursionError:
        raise ValueError(f"{where}: the YAML is nested too deeply") from None
    finally:
        loader.dispose()


def _yaml_nodes(root: Any) -> list[tuple[Any, bool]]:
    """Every (node, whether this occurrence is an alias: a node met before) of a composed YAML document."""
    import yaml

    seen: set[int] = set()
    out, stack = [], [root]
    while stack:
        node = stack.pop()
        out.append((node, id(node) in seen))
        if id(node) in seen:
            continue
        seen.add(id(node))
        if isinstance(node, yaml.SequenceNode):
            stack.extend(node.value)
        elif isinstance(node, yaml.MappingNode):
            stack.extend(x for pair in node.value for x in pair)
    return out


def check_net_arch(value: Any, where: str) -> None:
    """policy.json's net_arch: a list of layer widths (or SB3's dict of them), each a whole number in
    [1, MAX_LAYER_WIDTH], at most MAX_LAYERS a list, refused before anything is allocated."""
    lists = list(value.values()) if isinstance(value, dict) else [value]
    for widths in lists:
        if not isinstance(widths, list) or len(widths) > MAX_LAYERS or not all(
            isinstance(w, int) and not isinstance(w, bool) and 1 <= w <= MAX_LAYER_WIDTH for w in widths
        ):
            raise ValueError(f"{where}: net_arch must be a list of at most {MAX_LAYERS} layer widths, each a whole "
                             f"number in [1, {MAX_LAYER_WIDTH}] (or a dict of such lists), got {value!r}")  # fmt: skip


class RunningStatistics:
    """The observation statistics of a VecNormalize (``mean``, ``var``), as ``normalizer.obs_rms`` exposes them."""

    def __init__(self, mean: np.ndarray, var: np.ndarray) -> None:
        self.mean = mean
        self.var = var


class ObservationNormalizer:
    """VecNormalize's ``normalize_obs`` without VecNormalize: the same arithmetic on the same statistics."""

    def __init__(self, mean: np.ndarray, var: np.ndarray, epsilon: float, clip_obs: float, norm_obs: bool) -> None:
        self.obs_rms = RunningStatistics(mean, var)
        self.epsilon = epsilon
        self.clip_obs = clip_obs
        self.norm_obs = norm_obs

    def normalize_obs(self, obs: np.ndarray) -> np.ndarray:
        if not self.norm_obs:
            return np.array(obs, copy=True)
        rms = self.obs_rms
        return np.clip((obs - rms.mean) / np.sqrt(rms.var + self.epsilon), -self.clip_obs, self.clip_obs).astype(
            np.float32
        )


def _space_to_json(space: Any) -> dict[str, Any]:
    from gymnasium import spaces

    if not isinstance(space, spaces.Box):
        raise ValueError(f"only Box spaces are stored, got {space!r}")
    return {"type": "Box", "low": space.low.tolist(), "high": space.high.tolist(), "shape": list(space.shape),
            "dtype": str(space.dtype)}  # fmt: skip


def _space_from_json(data: Any, where: str) -> Any:
    from gymnasium import spaces

    if not (isinstance(data, dict) and data.get("type") == "Box" and data.get("dtype") == "float32"):
        raise ValueError(f"{where}: a space must be a float32 Box, got {data!r}")
    try:
        low, high = np.array(data["low"], np.float32), np.array(data["high"], np.float32)
        shape = tuple(int(n) for n in data["shape"])
    except (KeyError, TypeError, ValueError) as exc:
        raise ValueError(f"{where}: a space's low, high and shape must be lists of numbers: {exc}") from None
    if low.shape != shape or high.shape != shape:
        raise ValueError(f"{where}: the bounds' shapes {low.shape}, {high.shape} are not {shape}")
    if np.isnan(low).any() or np.isnan(high).any() or not (low <= high).all():
        raise ValueError(f"{where}: a space's bounds must be numbers (infinite allowed, NaN not) with low <= high, "
                         f"got low {low.tolist()}, high {high.tolist()}")  # fmt: skip
    return spaces.Box(low, high, shape, np.float32)


def _class_names() -> dict[str, tuple[str, ...]]:
    return {"activation_fn": ACTIVATIONS, "optimizer_class": OPTIMIZERS, "features_extractor_class": EXTRACTORS}


def _resolve_class(key: str, name: Any, where: str) -> type:
    allowed = _class_names()[key]
    if name not in allowed:
        raise ValueError(f"{where}: {key} must be one of {list(allowed)}, got {name!r}")
    if key == "activation_fn":
        import torch

        return getattr(torch.nn, name)
    if key == "optimizer_class":
        import torch

        return getattr(torch.optim, name)
    from stable_baselines3.common import torch_layers

    return getattr(torch_layers, name)


def policy_spec(policy: Any) -> dict[str, Any]:
    """policy.json's content for an SB3 policy: its class and constructor arguments as JSON."""
    name = type(policy).__name__
    if name not in POLICY_CLASSES:
        raise ValueError(f"cannot store a {name}: the policies stored as data are {list(POLICY_CLASSES)}")
    kwargs: dict[str, Any] = {}
    for key, value in policy._get_constructor_parameters().items():
        if key == "lr_schedule":
            continue  # a dummy schedule: the optimiser's state is not stored
        if key in ("observation_space", "action_space"):
            kwargs[key] = _space_to_json(value)
        elif key in _class_names():
            kwargs[key] = value.__name__
        else:
            json.dumps(value)  # a plain value, or this raises
            kwargs[key] = value
    return {"class": name, "kwargs": kwargs, "format": 1}


def build_policy(spec: Any, where: str) -> Any:
    """An SB3 policy from policy.json's content (its weights still to load)."""
    from stable_baselines3.common.policies import ActorCriticPolicy
    from stable_baselines3.sac.policies import SACPolicy

    if not (isinstance(spec, dict) and spec.get("class") in POLICY_CLASSES and isinstance(spec.get("kwargs"), dict)):
        raise ValueError(f"{where}: must hold a policy class of {list(POLICY_CLASSES)} and its kwargs")
    kwargs = dict(spec["kwargs"])
    if "net_arch" in kwargs:
        check_net_arch(kwargs["net_arch"], where)
    for key in ("observation_space", "action_space"):
        kwargs[key] = _space_from_json(kwargs.get(key), where)
    for key in _class_names():
        if key in kwargs:
            kwargs[key] = _resolve_class(key, kwargs[key], where)
    cls = {"ActorCriticPolicy": ActorCriticPolicy, "SACPolicy": SACPolicy}[spec["class"]]
    try:
        return cls(lr_schedule=lambda _: 0.0, **kwargs)
    except TypeError as exc:
        raise ValueError(f"{where}: the constructor arguments do not fit {spec['class']}: {exc}") from None


def write_safe_files(run_dir: Path, policy: Any, normalizer: Any) -> list[Path]:
    """Write policy.pt, policy.json and (if ``normalizer``) normalizer.npz into ``run_dir``; returns them."""
    import torch

    run_dir = Path(run_dir)
    (run_dir / "policy.json").write_text(json.dumps(policy_spec(policy), indent=2))
    torch.save(policy.state_dict(), run_dir / "policy.pt")
    written = [run_dir / "policy.json", run_dir / "policy.pt"]
    if normalizer is not None:
        np.savez(run_dir / "normalizer.npz", mean=np.asarray(normalizer.obs_rms.mean, np.float64),
                 var=np.asarray(normalizer.obs_rms.var, np.float64), epsilon=float(normalizer.epsilon),
                 clip_obs=float(normalizer.clip_obs), norm_obs=bool(normalizer.norm_obs))  # fmt: skip
        written.append(run_dir / "normalizer.npz")
    return written


def read_safe_files(run_dir: Path) -> tuple[Any, ObservationNormalizer | None]:
    """(the SB3 policy, in evaluation mode, with its weights; the normaliser or None) from a run folder's data
    files; nothing is unpickled."""
    import torch

    run_dir = Path(run_dir)
    where = str(run_dir / "policy.json")
    spec = read_json(run_file(run_dir, "policy.json"), "policy description")
    policy = build_policy(spec, where)
    weights = run_file(run_dir, "policy.pt", "weights")
    try:
        state = torch.load(weights, map_location="cpu", weights_only=True)
        policy.load_state_dict(state)
    except Exception as exc:  # a foreign or truncated file: torch raises many kinds
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        if "Weights only load failed" in reason:
            reason = "it holds objects other than tensors (a pickle), and loading those could run code"
        raise ValueError(f"cannot load the weights {weights} into {spec['class']}: {reason}") from None
    for name, tensor in state.items():
        if not bool(torch.isfinite(tensor).all()):
            raise ValueError(f"{weights}: the tensor {name!r} holds non-finite values (NaN or inf)")
    policy.set_training_mode(False)
    normalizer = None
    if (run_dir / "normalizer.npz").exists():
        normalizer = read_normalizer(run_file(run_dir, "normalizer.npz", "statistics"), policy.observation_space.shape)
    return policy, normalizer


def _check_normalizer_fields(path: Path, fields: dict[str, np.ndarray]) -> None:
    """normalizer.npz's fields: real and finite numbers, norm_obs a boolean, epsilon and clip_obs one positive
    number each; ValueError naming the file and the field otherwise."""
    for key in ("mean", "var", "epsilon", "clip_obs"):
        if fields[key].dtype.kind not in "fiu" or not np.isfinite(fields[key]).all():
            raise ValueError(f"{path}: {key} must hold finite real numbers, got {fields[key]!r}")
    if fields["norm_obs"].dtype != np.bool_ or fields["norm_obs"].shape != ():
        raise ValueError(f"{path}: norm_obs must be a boolean, got {fields['norm_obs']!r}")
    for key in ("epsilon", "clip_obs"):
        if fields[key].shape != () or float(fields[key]) <= 0:
            raise ValueError(f"{path}: {key} must be one positive number, got {fields[key]!r}")


def read_normalizer(path: Path, expected: tuple[int, ...]) -> ObservationNormalizer:
    """normalizer.npz's statistics for observations of shape ``expected``, checked: real and finite, the variance
    positive, epsilon and clip_obs positive; ValueError naming the file and the field otherwise."""
    fields = {}
    try:
        with np.load(path, allow_pickle=False) as data:
            if not isinstance(data, np.lib.npyio.NpzFile):
                raise ValueError("not an .npz archive")
            for key in ("mean", "var", "epsilon", "clip_obs", "norm_obs"):
                fields[key] = np.asarray(data[key])
    except (OSError, KeyError, ValueError, EOFError, TypeError, AttributeError, zipfile.BadZipFile) as exc:
        raise ValueError(f"cannot read the statistics {path}: {exc or type(exc).__name__}") from None
    _check_normalizer_fields(path, fields)
    mean, var = fields["mean"].astype(np.float64), fields["var"].astype(np.float64)
    if mean.shape != expected or var.shape != expected:
        raise ValueError(f"{path}: statistics of shape {mean.shape}, but the policy takes observations of shape "
                         f"{expected}")  # fmt: skip
    if not (var > 0).all():
        raise ValueError(f"{path}: var must be positive, got {var.tolist()}")
    return ObservationNormalizer(mean, var, float(fields["epsilon"]), float(fields["clip_obs"]),
                                 bool(fields["norm_obs"]))  # fmt: skip
