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
RUN = ROOT / "agents" / "pretrained" / "residual_ppo_tuned_frames" / "seed_0"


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
    other = ROOT / "agents" / "pretrained" / "residual_ppo_tuned_frames" / "seed_1"
    shutil.copy(other / "policy.pt", run / "policy.pt")
    with pytest.raises(ValueError, match="policy.pt is not the file this run saved"):
        load_policy(run)


@pytest.mark.slow
def test_every_shipped_run_acts_the_same_from_its_data_files_bit_for_bit():
    observations = None
    for folder in shipped_runs():
        safe, pickled = load_policy(folder), load_policy(folder, trusted=True)
        assert type(safe.normalizer).__name__ == "ObservationNormalizer" and safe.trusted is False
        n = len(safe.observation_features)
        if observations is None or observations.shape[1] != n:
            rng = np.random.default_rng(n)
            observations = (rng.normal(size=(256, n)) * 0.2).astype(np.float32)
            observations[128:, 3] = -np.abs(observations[128:, 3]) - 0.05  # driving backwards too
        assert np.array_equal(safe.predict(observations)[0], pickled.predict(observations)[0]), folder
        assert np.array_equal(safe.predict(observations[7])[0], pickled.predict(observations[7])[0]), folder
