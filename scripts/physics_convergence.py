"""The physics-rate convergence study behind the default ``physics_dt_s`` (docs/model.md).

    python scripts/physics_convergence.py

Runs the paper's scenario (SMC, circle, start "paper", 20 s) at several substep lengths and prints the largest
distance between each trajectory and the one at 0.5 ms (2 kHz).
"""

import gymnasium as gym
import numpy as np

import wmr_gym  # noqa: F401
from wmr_gym.controllers import SlidingModeController
from wmr_gym.evaluation import run_episode


def trajectory(physics_dt_s: float) -> np.ndarray:
    env = gym.make("WMRTrack-v0", physics_dt_s=physics_dt_s)
    return run_episode(env, SlidingModeController.for_env(env), seed=0, options={"start": "paper"}).pose


if __name__ == "__main__":
    fine = trajectory(0.0005)
    print(f"{'physics_dt_s':>12s} {'substeps':>8s} {'max gap to 2 kHz (mm)':>22s}")
    for dt in (0.01, 0.005, 0.0025, 0.002, 0.001):
        gap = np.hypot(*(trajectory(dt)[:, :2] - fine[:, :2]).T).max()
        print(f"{dt:12.4f} {round(0.01 / dt):8d} {1000 * gap:22.2f}")
