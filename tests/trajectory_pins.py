"""Recorded trajectories that pin the simulation bit for bit across refactors.

    python tests/trajectory_pins.py      # re-record tests/data/trajectory_pins.npz (only when a change is meant to
                                         # alter trajectories, and say so in the commit)

``test_bitexact.py`` recomputes these and compares. Bit-exactness holds on one platform (the same NumPy, pymunk
and CPU features): elsewhere libm and SIMD code may differ in the last bit, so there the poses are compared to
1e-9 m and the hashes are not.
"""

from __future__ import annotations

import hashlib
import platform
from pathlib import Path

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode

from wmr_gym.controllers import SlidingModeController
from wmr_gym.registration import ENV_IDS

PINS = Path(__file__).parent / "data" / "trajectory_pins.npz"
EXTRAS = ("wheel_speeds", "last_action", "error_integral")


def platform_fingerprint() -> str:
    import pymunk
    from numpy._core._multiarray_umath import __cpu_features__

    simd = ",".join(k for k in ("AVX2", "AVX512F", "AVX512_SKX", "FMA3", "ASIMD") if __cpu_features__.get(k))
    return f"numpy {np.__version__}; pymunk {pymunk.version}; {platform.machine()}; {simd}"


def digest(*arrays: np.ndarray) -> str:
    h = hashlib.sha256()
    for a in arrays:
        a = np.ascontiguousarray(a)
        h.update(str((a.dtype.str, a.shape)).encode())
        h.update(a.tobytes())
    return h.hexdigest()


def smc_episode(env_id: str, **kwargs) -> dict[str, np.ndarray]:
    """A whole SMC episode from a random start (seed 0): every observation, reward and info value."""
    env = gym.make(env_id, **kwargs)
    controller = SlidingModeController.for_env(env)
    obs, info = env.reset(seed=0)
    series: dict[str, list] = {"obs": [obs], "reward": [np.nan]}
    for key, value in info.items():
        series[f"info/{key}"] = [value]
    terminated = truncated = False
    while not (terminated or truncated):
        obs, reward, terminated, truncated, info = env.step(controller.predict(obs)[0])
        series["obs"].append(obs)
        series["reward"].append(reward)
        for key, value in info.items():
            series[f"info/{key}"].append(value)
    return {key: np.array(values) for key, values in series.items()}


def vector_episode(autoreset_mode: AutoresetMode) -> dict[str, np.ndarray]:
    """4 robots of WMRTrackRandom-v0 with the agents' extra observations, random actions, episodes of 150 steps,
    through two autoresets."""
    venv = gym.make_vec("WMRTrackRandom-v0", num_envs=4, max_episode_steps=150, autoreset_mode=autoreset_mode,
                        extra_observations=EXTRAS)  # fmt: skip
    rng = np.random.default_rng(42)
    obs, info = venv.reset(seed=11)
    series: dict[str, list] = {"obs": [obs], "pose": [info["pose"]]}
    for key in ("reward", "terminated", "truncated"):
        series[key] = []
    for _ in range(400):
        obs, reward, terminated, truncated, info = venv.step(rng.uniform(-1, 1, (4, 2)))
        for key, value in (("obs", obs), ("pose", info["pose"]), ("reward", reward), ("terminated", terminated),
                           ("truncated", truncated)):  # fmt: skip
            series[key].append(value)
    return {key: np.array(values) for key, values in series.items()}


def compute() -> dict[str, np.ndarray]:
    pins: dict[str, np.ndarray] = {}
    for env_id in ENV_IDS:
        episode = smc_episode(env_id)
        pins[f"{env_id}/pose"] = episode["info/pose"]
        for key, values in episode.items():
            pins[f"{env_id}/sha256/{key}"] = np.array(digest(values))
    extras = smc_episode("WMRTrackRandom-v0", extra_observations=EXTRAS)
    pins["extras/pose"] = extras["info/pose"]
    pins["extras/sha256/obs"] = np.array(digest(extras["obs"]))
    for mode in (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP):
        name = mode.name.lower()
        episode = vector_episode(mode)
        pins[f"vector/{name}/pose"] = episode["pose"]
        for key, values in episode.items():
            pins[f"vector/{name}/sha256/{key}"] = np.array(digest(values))
    return pins


def main() -> None:
    pins = compute()
    pins["platform"] = np.array(platform_fingerprint())
    PINS.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(PINS, **pins)
    print(f"wrote {PINS} ({PINS.stat().st_size / 1e3:.0f} kB) on {platform_fingerprint()}")


if __name__ == "__main__":
    main()
