"""The data splits, in one place: which env seeds train, validate and test (docs/usage.md, "Experiments").

Training draws random references from env seeds below ``TEST_SEED`` (seed, seed + 1, ... for its robots);
validation (the evaluations of ``wmr_gym.rl.training``, the trials of baselines/tune.py) and the test set
(``wmr_gym.experiments.testset``) use disjoint env seeds.
"""

VALIDATION_ENV_ID = "WMRTrackRandom-v0"  # the training distribution
VALIDATION_SEED = 20_000  # validation episodes: env seeds 20000..20000+VALIDATION_EPISODES-1
VALIDATION_EPISODES = 8
TEST_SEED = 1000  # test episode k of a cell: env seed 1000 + k
