"""Loading any policy of the comparison by name: the classical controllers, or a trained SB3 run.

    policy = load_policy("smc")                               # or "kanayama", "mpc"
    policy = load_policy("agents/pretrained/residual_ppo")    # model.zip + vecnormalize.pkl + manifest.json
    policy = load_policy("smc", env=env)                      # bound to that env's robot (its command limits)

Every policy has ``predict(obs) -> (actions, None)`` on raw (unnormalised) WMRTrack observations, single or
batched, ``env_kwargs`` (what the env must add to its observation for it), ``observed`` (a description of its
inputs, for the comparison tables) and ``bind(env)``: it takes the env's command limits (and, for the MPC, its
reference preview). ``wmr_gym.evaluation`` binds a policy to each env it runs it in; unbound, a policy assumes
the nominal robot (``RobotParams()``). The MPC cannot act unbound.
"""

from __future__ import annotations

import json
import pickle
from pathlib import Path
from typing import Any

import numpy as np

from wmr_gym.controllers import CONTROLLERS, PLANNERS, MPCController, SlidingModeController, TrackingController
from wmr_gym.controllers.base import env_command_limits
from wmr_gym.params import RobotParams

POLICY_NAMES = (*CONTROLLERS, *PLANNERS)


def _nominal_limits() -> tuple[float, float]:
    params = RobotParams()
    return params.max_linear_speed_m_per_s, params.max_angular_speed_rad_per_s


class ClassicalPolicy:
    """A TrackingController, normalising its actions with the command limits of the env it is bound to."""

    def __init__(self, name: str, controller: TrackingController) -> None:
        self.name = name
        self.controller = controller.with_limits(*_nominal_limits())
        self.env_kwargs: dict[str, Any] = {}
        self.observed = "error state (10) + reference velocities"

    def bind(self, env: Any) -> ClassicalPolicy:
        """Use ``env``'s command limits (what action +-1 stands for on its robot); returns self."""
        self.controller.with_limits(*env_command_limits(env))
        return self

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        return self.controller.predict(observation, state, episode_start, deterministic)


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
            self.base = SlidingModeController().with_limits(*_nominal_limits())
        inputs = ", ".join(manifest.get("observation", []))
        self.observed = f"{inputs}" + (" (residual on the SMC)" if self.base else "")

    def bind(self, env: Any) -> SB3Policy:
        """Use ``env``'s command limits for the SMC a residual agent corrects; returns self."""
        if self.base is not None:
            self.base.with_limits(*env_command_limits(env))
        return self

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(observation, dtype=np.float32)
        normalised = self.normalizer.normalize_obs(obs) if self.normalizer is not None else obs
        action, _ = self.model.predict(normalised, deterministic=deterministic)
        if self.base is not None:
            from wmr_gym.wrappers import compose

            fade_m, fade_start_m = self.residual.get("fade_m"), self.residual.get("fade_start_m", 0.0)
            action = compose(self.base.predict(obs)[0], action, self.residual["scale"], obs, fade_m, fade_start_m)
        return np.asarray(action, dtype=np.float32), state


def load_policy(spec: str | Path, env: Any = None) -> ClassicalPolicy | MPCPolicy | SB3Policy:
    """``"smc"``, ``"kanayama"``, ``"mpc"``, or a run folder written by agents/train.py; bound to ``env`` if given."""
    if str(spec) in CONTROLLERS:
        policy = ClassicalPolicy(str(spec), CONTROLLERS[str(spec)]())
    elif str(spec) in PLANNERS:
        policy = MPCPolicy(str(spec))
    elif (Path(spec) / "manifest.json").exists() and (Path(spec) / "model.zip").exists():
        policy = SB3Policy(Path(spec))
    else:
        raise ValueError(
            f"policy must be one of {list(POLICY_NAMES)} or a run folder with model.zip and manifest.json, "
            f"got {spec!r}"
        )
    return policy if env is None else policy.bind(env)
