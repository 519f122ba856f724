"""The physics-rate convergence study behind the default ``physics_dt_s`` (docs/model.md).

    python scripts/physics_convergence.py

Runs the paper's scenario (SMC, circle, start "paper", 20 s) at several substep lengths and prints the largest
distance between each trajectory and the one at 0.5 ms (2 kHz); then the same at 10 ms and 5 ms for every
registered reference and for the circle with the groove aligned with the substep's start heading instead of the
chord of the next move (``physics.GROOVE_LEAD = 0``).
"""

import gymnasium as gym
import numpy as np

import wmr_gym  # noqa: F401
import wmr_gym.physics
from wmr_gym.controllers import SlidingModeController
from wmr_gym.experiments.rollouts import run_episode

FINE_DT_S = 0.0005


def trajectory(physics_dt_s: float, env_id: str = "WMRTrack-v0") -> np.ndarray:
    env = gym.make(env_id, physics_dt_s=physics_dt_s)
    return run_episode(env, SlidingModeController.for_env(env), seed=0, options={"start": "paper"}).pose


def max_gap_mm(physics_dt_s: float, fine: np.ndarray, env_id: str = "WMRTrack-v0") -> float:
    return 1000.0 * float(np.hypot(*(trajectory(physics_dt_s, env_id)[:, :2] - fine[:, :2]).T).max())


if __name__ == "__main__":
    import argparse

    argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter).parse_args()
    fine = trajectory(FINE_DT_S)
    print("paper scenario (circle):")
    print(f"{'physics_dt_s':>12s} {'substeps':>8s} {'max gap to 2 kHz (mm)':>22s}")
    for dt in (0.01, 0.005, 0.0025, 0.002, 0.001):
        print(f"{dt:12.4f} {round(0.01 / dt):8d} {max_gap_mm(dt, fine):22.2f}")

    print("\nevery reference, SMC from the paper's start (max gap to 2 kHz, mm):")
    print(f"{'env id':>22s} {'10 ms':>7s} {'5 ms':>7s}")
    for env_id in ("WMRTrack-v0", "WMRTrackLine-v0", "WMRTrackFigure8-v0", "WMRTrackSinusoid-v0",
                   "WMRTrackReverse-v0", "WMRTrackHardware-v0"):  # fmt: skip
        reference = trajectory(FINE_DT_S, env_id)
        print(f"{env_id:>22s} {max_gap_mm(0.01, reference, env_id):7.2f} {max_gap_mm(0.005, reference, env_id):7.2f}")

    wmr_gym.physics.GROOVE_LEAD = 0.0
    print(
        f"\ngroove along the start heading (GROOVE_LEAD = 0), circle: 10 ms {max_gap_mm(0.01, fine):.2f} mm, "
        f"5 ms {max_gap_mm(0.005, fine):.2f} mm"
    )
