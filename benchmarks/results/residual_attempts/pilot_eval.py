"""Pilot check of agents on pilot env seeds (90000 to 90011: disjoint from the training draws, the validation set
and the test set): the mean RMS error from random starts (mm) and the mean last-5 s error from near starts (mm) per
reference/preset/start, for each policy spec given (as load_policy takes it).

    python benchmarks/results/residual_attempts/pilot_eval.py smc_tuned \
        agents/pretrained/residual_ppo_tuned_frames/seed_0
"""

import sys

import numpy as np

from wmr_gym.experiments.metrics import tracking_metrics
from wmr_gym.experiments.rollouts import run_vector_episodes
from wmr_gym.experiments.runner import one_thread
from wmr_gym.experiments.testset import TEST_REFERENCES
from wmr_gym.rl.policies import load_policy

PILOT_SEED, EPISODES = 90_000, 12
# (reference, disturbance preset, start, seconds)
CELLS = [
    ("random", "none", "random", 20), ("random", "hardware", "random", 20), ("random", "randomized", "random", 20),
    ("circle", "hardware", "random", 20), ("random", "none", "near", 10), ("circle_reverse", "none", "near", 10),
    ("random_reverse", "none", "near", 10), ("random_fast", "none", "near", 10), ("circle_tight", "none", "near", 10),
]  # fmt: skip


def main(specs: list[str]) -> None:
    one_thread()
    for spec in specs:
        policy = load_policy(spec)
        results = []
        for reference, preset, start, seconds in CELLS:
            env_id, kwargs = TEST_REFERENCES[reference]
            records = run_vector_episodes(env_id, policy, PILOT_SEED, EPISODES, start=start, max_steps=seconds * 100,
                                          disturbance=preset, **kwargs, **policy.env_kwargs)  # fmt: skip
            key = "rms_position_error_m" if start == "random" else "mean_position_error_last_5s_m"
            error_mm = 1000 * np.mean([tracking_metrics(record)[key] for record in records])
            results.append(f"{reference}/{preset}/{start}={error_mm:.2f}")
        print(spec, " ".join(results), flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
