"""Run folders as data: loading a run folder never unpickles anything unless asked to (trusted=True)."""

from __future__ import annotations

import json
import pickle
import shutil
from pathlib import Path

import numpy as np
import pytest

from tests.golden import shipped_runs
from wmr_gym.rl.manifest import file_sha256
from wmr_gym.rl.policies import load_policy

ROOT = Path(__file__).resolve().parents[2]
RUN = ROOT / "wmr_gym" / "agents" / "residual_ppo_tuned_frames" / "seed_0"


class WritesAFile:
    """A pickle payload: unpickling it opens (and so creates) a file, as any code could run instead."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def __reduce__(self):
        return (open, (str(self.path), "w"))


def crafted(tmp_path: Path, keep_data_files: bool) -> tuple[Path, Path]:
    """A copy of a shipped run whose vecnormalize.pkl would write ``marker`` when unpickled, its manifest's
    checksums made to match (the folder's author controls both)."""
    run, marker = tmp_path / "run", tmp_path / "pwned"
    shutil.copytree(RUN, run, ignore=shutil.ignore_patterns("best", "checkpoints"))
    (run / "vecnormalize.pkl").write_bytes(pickle.dumps(WritesAFile(marker)))
    manifest = json.loads((run / "manifest.json").read_text())
    manifest["files"]["vecnormalize.pkl"] = file_sha256(run / "vecnormalize.pkl")
    if not keep_data_files:
        for name in ("policy.pt", "policy.json", "normalizer.npz"):
            (run / name).unlink()
            manifest["files"].pop(name)
    (run / "manifest.json").write_text(json.dumps(manifest))
    return run, marker


def test_a_crafted_pickle_is_never_read_by_default(tmp_path):
    run, marker = crafted(tmp_path, keep_data_files=True)
    policy = load_policy(run)
    action, _ = policy.predict(np.zeros(len(policy.observation_features), np.float32))
    assert action.shape == (2,) and not marker.exists()
    load_policy(run, trusted=True)  # asked to, it unpickles: the payload runs
    assert marker.exists()


def test_a_folder_of_pickles_only_is_refused_everywhere_by_default(tmp_path):
    from wmr_gym.experiments.rollouts import evaluate
    from wmr_gym.experiments.runner import run as run_comparison
    from wmr_gym.experiments.testset import Cell
    from wmr_gym.export import export

    run, marker = crafted(tmp_path, keep_data_files=False)
    message = "holds its policy only as pickled files"
    with pytest.raises(ValueError, match=message):
        load_policy(run)
    with pytest.raises(ValueError, match=message):
        evaluate(str(run), "WMRTrack-v0", seeds=[0], max_steps=5)
    with pytest.raises(ValueError, match=message):
        run_comparison([str(run)], 1, tmp_path / "compare", cells=[Cell("paper", "circle", "none", "paper", 0.1)])
    with pytest.raises(ValueError, match=message):
        export(str(run), tmp_path / "c")
    assert not marker.exists()


def test_a_data_file_from_another_run_is_refused(tmp_path):
    run = tmp_path / "run"
    shutil.copytree(RUN, run, ignore=shutil.ignore_patterns("best", "checkpoints"))
    other = ROOT / "wmr_gym" / "agents" / "residual_ppo_tuned_frames" / "seed_1"
    shutil.copy(other / "policy.pt", run / "policy.pt")
    with pytest.raises(ValueError, match="policy.pt is not the file this run saved"):
        load_policy(run)


@pytest.mark.slow
def test_every_shipped_run_acts_the_same_from_its_data_files_bit_for_bit():
    """Every shipped run that keeps SB3's pickles (each agent's seed 0) acts from its data files as from them."""
    observations = None
    for folder in (run for run in shipped_runs() if (run / "model.zip").exists()):
        safe, pickled = load_policy(folder), load_policy(folder, trusted=True)
        assert type(safe.normalizer).__name__ == "ObservationNormalizer" and safe.trusted is False
        n = len(safe.observation_features)
        if observations is None or observations.shape[1] != n:
            rng = np.random.default_rng(n)
            observations = (rng.normal(size=(256, n)) * 0.2).astype(np.float32)
            observations[128:, 3] = -np.abs(observations[128:, 3]) - 0.05  # driving backwards too
        assert np.array_equal(safe.predict(observations)[0], pickled.predict(observations)[0]), folder
        assert np.array_equal(safe.predict(observations[7])[0], pickled.predict(observations[7])[0]), folder


def tampered(tmp_path: Path, name: str = "run", **manifest_fields) -> Path:
    """A copy of the shipped run whose manifest is changed by ``manifest_fields`` and whose checksums are made to
    match its files again (the folder's author controls both); tamper with its files, then call ``resign``."""
    run = tmp_path / name
    shutil.copytree(RUN, run, ignore=shutil.ignore_patterns("best", "checkpoints"))
    manifest = json.loads((run / "manifest.json").read_text())
    manifest.update(manifest_fields)
    (run / "manifest.json").write_text(json.dumps(manifest))
    return run


def resign(run: Path) -> None:
    manifest = json.loads((run / "manifest.json").read_text())
    for name in list(manifest["files"]):
        if (run / name).is_file():
            manifest["files"][name] = file_sha256(run / name)
    (run / "manifest.json").write_text(json.dumps(manifest))


@pytest.mark.parametrize("field", ["statistics_file", "model_file"])
def test_a_manifest_naming_a_file_outside_its_folder_is_refused(tmp_path, field):
    other = tampered(tmp_path, "other")
    target = {"statistics_file": "../../../../../../../../etc/passwd", "model_file": "../other/model.zip"}[field]
    run = tampered(tmp_path, **{field: target})
    assert other.exists()
    with pytest.raises(ValueError, match=f"the {field} .* lies outside the run folder"):
        load_policy(run, trusted=True)


def test_a_symlinked_file_or_seed_folder_pointing_elsewhere_is_refused(tmp_path):
    other = tampered(tmp_path, "other")
    run = tampered(tmp_path)
    (run / "normalizer.npz").unlink()
    (run / "normalizer.npz").symlink_to(other / "normalizer.npz")
    with pytest.raises(ValueError, match="'normalizer.npz' lies outside the run folder"):
        load_policy(run)
    agent = tmp_path / "agent"
    agent.mkdir()
    (agent / "seed_0").symlink_to(other)
    with pytest.raises(ValueError, match="is a symlink to .*another folder's run"):
        load_policy(agent / "seed_0")


@pytest.mark.parametrize("name", ["manifest.json", "policy.pt"])
def test_a_named_pipe_or_a_device_is_not_read(tmp_path, name):
    import os

    run = tampered(tmp_path)
    (run / name).unlink()
    os.mkfifo(run / name)  # reading it would block for ever
    with pytest.raises(ValueError, match="is not a regular file"):
        load_policy(run)
    (run / name).unlink()
    (run / name).symlink_to("/dev/zero")
    with pytest.raises(ValueError, match="lies outside the run folder|is not a regular file"):
        load_policy(run)


def _normalizer(run: Path, **changes) -> None:
    with np.load(run / "normalizer.npz") as data:
        fields = {key: data[key] for key in data.files}
    fields.update(changes)
    np.savez(run / "normalizer.npz", **fields)
    resign(run)


@pytest.mark.parametrize(
    ("changes", "message"),
    [({"mean": np.full(13, np.inf)}, "mean must hold finite real numbers"),
     ({"var": np.full(13, np.inf)}, "var must hold finite real numbers"),
     ({"var": -np.ones(13)}, "var must be positive"),
     ({"epsilon": np.nan}, "epsilon must hold finite"), ({"epsilon": 0.0}, "epsilon must be one positive number"),
     ({"clip_obs": -1.0}, "clip_obs must be one positive number"),
     ({"mean": np.zeros(13) + 1j}, "mean must hold finite real numbers"),
     ({"norm_obs": False}, "norm_obs=False, but the manifest says normalized=True"),
     ({"norm_obs": "yes"}, "norm_obs must be a boolean")],
    ids=["mean inf", "var inf", "var negative", "epsilon nan", "epsilon 0", "clip negative", "complex",
         "norm_obs against the manifest", "norm_obs a string"],
)  # fmt: skip
def test_a_normaliser_that_cannot_be_is_refused_when_read(tmp_path, changes, message):
    run = tampered(tmp_path)
    _normalizer(run, **changes)
    with pytest.raises(ValueError, match=message):
        load_policy(run)


@pytest.mark.parametrize("content", [b"", b"PK\x03\x04truncated", b"\x93NUMPY"], ids=["empty", "truncated", "npy"])
def test_a_broken_normaliser_file_is_one_clear_error(tmp_path, content):
    run = tampered(tmp_path)
    (run / "normalizer.npz").write_bytes(content)
    resign(run)
    with pytest.raises(ValueError, match="cannot read the statistics .*normalizer.npz"):
        load_policy(run)


def _policy_json(run: Path, change) -> None:
    spec = json.loads((run / "policy.json").read_text())
    change(spec["kwargs"])
    (run / "policy.json").write_text(json.dumps(spec))
    resign(run)


@pytest.mark.parametrize(
    ("change", "message"),
    [(lambda k: k["observation_space"].update(low=[float("nan")] * 13), "bounds must be numbers .*NaN not"),
     (lambda k: k["action_space"].update(low=[1.0, 1.0], high=[-1.0, -1.0]), "with low <= high"),
     (lambda k: k.update(net_arch=[-1]), "net_arch must be a list of at most 16 layer widths"),
     (lambda k: k.update(net_arch=[20000, 20000]), r"each a whole number in \[1, 4096\]"),
     (lambda k: k.update(net_arch={"pi": [64], "vf": [200000, 200000]}), "net_arch must be"),
     (lambda k: k.update(net_arch=[True]), "net_arch must be")],
    ids=["nan bounds", "crossed bounds", "negative width", "1.6 GB", "160 GB in the critic", "a bool"],
)  # fmt: skip
def test_a_policy_json_that_cannot_be_is_refused_before_anything_is_allocated(tmp_path, change, message):
    run = tampered(tmp_path)
    _policy_json(run, change)
    with pytest.raises(ValueError, match=message):
        load_policy(run)


def test_json_nested_too_deeply_is_one_clear_error(tmp_path):
    run = tampered(tmp_path)
    (run / "policy.json").write_text("[" * 200_000 + "]" * 200_000)
    resign(run)
    with pytest.raises(ValueError, match="policy.json: nested too deeply"):
        load_policy(run)


def test_non_finite_weights_are_refused_at_load_and_by_every_export(tmp_path):
    import torch

    from wmr_gym.export.c_float import generate_c
    from wmr_gym.export.common import mlp_layers

    run = tampered(tmp_path)
    state = torch.load(run / "policy.pt", weights_only=True)
    name = next(iter(state))
    state[name][0] = float("nan")
    torch.save(state, run / "policy.pt")
    resign(run)
    with pytest.raises(ValueError, match=f"the tensor '{name}' holds non-finite values"):
        load_policy(run)
    policy = load_policy(RUN)  # in memory, a policy whose weights went bad: the export names the layer
    with torch.no_grad():
        next(iter(policy.model.policy.mlp_extractor.policy_net.parameters()))[0, 0] = float("inf")
    for generate in (lambda p: generate_c(p), lambda p: generate_c(p, fixed_network=True), mlp_layers):
        with pytest.raises(ValueError, match="layer 0's weight holds non-finite values"):
            generate(policy)


def test_a_trusted_load_without_its_normaliser_or_of_another_algo_is_refused(tmp_path):
    run = tampered(tmp_path)
    (run / "vecnormalize.pkl").unlink()
    (run / "normalizer.npz").unlink()
    manifest = json.loads((run / "manifest.json").read_text())
    for name in ("vecnormalize.pkl", "normalizer.npz"):
        manifest["files"].pop(name)
    (run / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(ValueError, match="trained with VecNormalize but its vecnormalize.pkl is missing"):
        load_policy(run, trusted=True)
    run = tampered(tmp_path, "sac", algo="sac")
    with pytest.raises(ValueError, match="cannot load .*model.zip as a sac model|holds a PPO model"):
        load_policy(run, trusted=True)


def test_manifests_record_commands_and_files_relative_to_the_repository():
    from wmr_gym.rl.manifest import repository_relative

    assert repository_relative(f"python {ROOT}/agents/train.py --config {ROOT}/agents/configs/ppo.yml") == (
        "python agents/train.py --config agents/configs/ppo.yml")
    for path in [*ROOT.glob("agents/**/manifest.json"), *ROOT.glob("wmr_gym/agents/**/manifest.json")]:
        manifest = json.loads(path.read_text())
        for field in ("command", "config_file"):
            assert not str(manifest.get(field) or "").startswith("/"), (path, field)
            assert " /" not in str(manifest.get(field) or ""), (path, field)
