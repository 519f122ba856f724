"""The data splits, in one place: which env seeds train, validate and test (docs/usage.md, "Experiments").

Training draws random references from env seeds outside the held-out blocks (PPO and SAC: seed, seed + 1, ...
for its robots; the distillation's rounds: from ``DISTILL_SEED_BASE`` on); validation (the evaluations of
``wmr_gym.rl.training``, the trials of baselines/tune.py, the supervisor's and the fade's cells) and the test set
(``wmr_gym.experiments.testset``) use the disjoint blocks ``VALIDATION_SEEDS`` and ``TEST_SEEDS``.
``check_training_seeds`` refuses a training run whose env seeds would meet either block.
"""

VALIDATION_ENV_ID = "WMRTrackRandom-v0"  # the training distribution
VALIDATION_SEED = 20_000  # validation episodes: env seeds 20000..20000+VALIDATION_EPISODES-1
VALIDATION_EPISODES = 8
TEST_SEED = 1000  # test episode k of a cell: env seed 1000 + k
HELD_OUT_BLOCK = 1000  # seeds reserved after each held-out start: every cell's episodes, at 100 seeds a cell
TEST_SEEDS = range(TEST_SEED, TEST_SEED + HELD_OUT_BLOCK)
VALIDATION_SEEDS = range(VALIDATION_SEED, VALIDATION_SEED + HELD_OUT_BLOCK)
DISTILL_SEED_BASE = 100_000  # the distillation's rollouts: past every held-out block


def check_training_seeds(name: str, first: int, count: int) -> None:
    """Refuse training env seeds ``first .. first + count - 1`` (the robots of one reset) that meet a held-out
    block: such a robot would train on the very episodes that validate or test it."""
    for block, what in ((TEST_SEEDS, "test"), (VALIDATION_SEEDS, "validation")):
        if first < block.stop and first + count > block.start:
            raise ValueError(
                f"{name} would train on env seeds {first} to {first + count - 1}, which meet the {what} seeds "
                f"{block.start} to {block.stop - 1}: choose a seed whose robots stay outside both held-out blocks "
                f"({TEST_SEEDS.start} to {TEST_SEEDS.stop - 1} and {VALIDATION_SEEDS.start} to "
                f"{VALIDATION_SEEDS.stop - 1})"
            )
