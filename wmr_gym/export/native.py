"""The C export compiled for this machine and called from Python (ctypes): to check it against the Python policy.

    from wmr_gym.export.native import NativePolicy
    c = NativePolicy.build("residual_ppo_tuned_frames", Path("/tmp/q"), fixed_point=True)
    action = c.act(obs)                          # wmr_policy_act: the env's observation (float32) to the action

Needs a C compiler (``cc`` or ``gcc``); ``COMPILER`` is None where there is none.
"""

from __future__ import annotations

import ctypes
import shutil
import subprocess
from pathlib import Path
from typing import Any

import numpy as np

from wmr_gym.export.api import export

COMPILER = shutil.which("cc") or shutil.which("gcc")
FLOATS = ctypes.POINTER(ctypes.c_float)
STRICT_FLAGS = ("-std=c99", "-Wall", "-Wextra", "-pedantic", "-Werror", "-O2")


def compile_library(folder: Path) -> ctypes.CDLL:
    """The folder's wmr_policy.c as a shared library, compiled as strictly as the docs promise."""
    if COMPILER is None:
        raise RuntimeError("no C compiler (cc or gcc) found on this machine")
    library = Path(folder) / "libwmr.so"
    subprocess.run([COMPILER, *STRICT_FLAGS, "-shared", "-fPIC", "-o", str(library),
                    str(Path(folder) / "wmr_policy.c"), "-lm"], check=True, capture_output=True)  # fmt: skip
    return ctypes.CDLL(str(library))


class NativePolicy:
    """An exported, compiled controller: ``act(obs)`` calls its ``wmr_policy_act``."""

    def __init__(self, library: ctypes.CDLL) -> None:
        self.library = library

    @classmethod
    def build(cls, spec: str, folder: Path, fixed_point: bool = False) -> NativePolicy:
        """Export ``spec`` (anything load_policy takes) into ``folder`` and compile it."""
        export(spec, Path(folder), fixed_point=fixed_point)
        return cls(compile_library(Path(folder)))

    def act(self, obs: np.ndarray) -> np.ndarray:
        """The action (2,) float32 for one observation in the env's layout."""
        obs = np.ascontiguousarray(obs, dtype=np.float32)
        action = np.zeros(2, np.float32)
        self.library.wmr_policy_act(obs.ctypes.data_as(FLOATS), action.ctypes.data_as(FLOATS))
        return action


def episode_observations(policy: Any, count: int, robots: int = 32, **env_kwargs) -> np.ndarray:
    """``count`` observations (float32) from real episodes of the training env (with ``env_kwargs``), driven by the
    policy itself: ``robots`` of them at once in the vector env, one batched predict per step."""
    import gymnasium as gym

    env = gym.make_vec("WMRTrackRandom-v0", num_envs=robots, **env_kwargs, **policy.env_kwargs)
    policy.bind(env)
    obs, _ = env.reset(seed=0)
    observations: list[np.ndarray] = []
    while len(observations) * robots < count:
        observations.append(obs)
        obs, *_ = env.step(policy.predict(obs)[0])
    env.close()
    return np.concatenate(observations)[:count].astype(np.float32)


__all__ = ["COMPILER", "FLOATS", "NativePolicy", "compile_library", "episode_observations"]
