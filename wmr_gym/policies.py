"""Loading any policy of the comparison by name: the classical controllers, or a trained SB3 run.

    policy = load_policy("smc")                               # or "kanayama"
    policy = load_policy("agents/pretrained/residual_ppo")    # model.zip + vecnormalize.pkl + manifest.json

Every policy has ``predict(obs) -> (actions, None)`` on raw (unnormalised) WMRTrack observations, single or
batched, ``env_kwargs`` (what the env must add to its observation for it) and ``observed`` (a description of its
inputs, for the comparison tables).
"""

from __future__ import annotations

import json
import pickle
from pathlib import Path
from typing import Any

import numpy as np

from wmr_gym.controllers import CONTROLLERS, SlidingModeController, TrackingController
from wmr_gym.params import RobotParams


class ClassicalPolicy:
    """A TrackingController with the nominal robot's command limits."""

    def __init__(self, name: str, controller: TrackingController) -> None:
        params = RobotParams()
        self.name = name
        self.controller = controller.with_limits(params.max_linear_speed_mps, params.max_angular_speed_rad_s)
        self.env_kwargs: dict[str, Any] = {}
        self.observed = "error state (10) + reference velocities"

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        return self.controller.predict(observation, state, episode_start, deterministic)


class SB3Policy:
    """A trained SB3 model with its VecNormalize observation statistics, optionally residual on the SMC."""

    def __init__(self, run_dir: Path) -> None:
        from stable_baselines3 import PPO, SAC

        run_dir = Path(run_dir)
        manifest = json.loads((run_dir / "manifest.json").read_text())
        algo = {"ppo": PPO, "sac": SAC}[manifest["algo"]]
        self.model = algo.load(run_dir / "model.zip", device="cpu")
        normalizer = run_dir / "vecnormalize.pkl"
        self.normalizer = None
        if normalizer.exists():
            with open(normalizer, "rb") as f:
                self.normalizer = pickle.load(f)  # a VecNormalize without its venv: obs_rms, clip_obs, epsilon
        self.name = manifest.get("name", run_dir.name)
        self.manifest = manifest
        self.env_kwargs = dict(manifest.get("env_kwargs") or {})
        self.residual = manifest.get("residual")
        self.base = None
        if self.residual:
            params = RobotParams()
            self.base = SlidingModeController().with_limits(params.max_linear_speed_mps, params.max_angular_speed_rad_s)
        inputs = ", ".join(manifest.get("observation", []))
        self.observed = f"{inputs}" + (" (residual on the SMC)" if self.base else "")

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(observation, dtype=np.float32)
        normalised = self.normalizer.normalize_obs(obs) if self.normalizer is not None else obs
        action, _ = self.model.predict(normalised, deterministic=deterministic)
        if self.base is not None:
            from wmr_gym.wrappers import compose

            fade_m, fade_start_m = self.residual.get("fade_m"), self.residual.get("fade_start_m", 0.0)
            action = compose(self.base.predict(obs)[0], action, self.residual["scale"], obs, fade_m, fade_start_m)
        return np.asarray(action, dtype=np.float32), state


def load_policy(spec: str | Path) -> ClassicalPolicy | SB3Policy:
    """``"smc"``, ``"kanayama"``, or a run folder written by agents/train.py."""
    if str(spec) in CONTROLLERS:
        return ClassicalPolicy(str(spec), CONTROLLERS[str(spec)]())
    path = Path(spec)
    if (path / "manifest.json").exists() and (path / "model.zip").exists():
        return SB3Policy(path)
    raise ValueError(
        f"policy must be one of {sorted(CONTROLLERS)} or a run folder with model.zip and manifest.json, got {spec!r}"
    )
